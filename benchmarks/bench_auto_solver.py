"""Where ``solver="auto"`` should switch between native Clarabel and the built-in IPM.

``tstoolbox.lmi.backends.resolve`` gives the tiniest programs (``TINY_MAX_BLOCK``,
``TINY_MAX_ROWS``) to native Clarabel and the rest to the IPM. This benchmark times both
solvers end to end (``objective="margin"``, CPU time, median of ``--calls`` warm calls, the
two solvers alternated) over random TS models of n states and r rules, continuous and
discrete, with three relaxations, plus H∞ syntheses and observers, and prints the program's
size as the rule sees it (scalar LMI rows, largest block), both verdicts, the time ratio
Clarabel / IPM and the solver ``auto`` picks now.

    python benchmarks/bench_auto_solver.py            # n = 2 … 5 (about 3 minutes)
    python benchmarks/bench_auto_solver.py --quick    # n = 2, 3 (under a minute)

Speed is only half of the rule: the verdicts and their properties (an infeasible proved by a
checked Farkas certificate, answers equal in any units) decide too — see
``docs/performance.md``, "Eleventh session", for a wider rule that was measured and dropped.
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

import tstoolbox as ts
from tstoolbox.lmi import backends
from tstoolbox.lmi.engine import pipeline

__all__ = ["cases", "main", "measure", "random_model"]


def random_model(n: int, r: int, dt: float | None = None, seed: int = 0) -> ts.TSModel:
    """A seeded TS model near a random nominal (``m = max(1, n // 2)`` inputs)."""
    rng = np.random.default_rng([seed, n, r])
    A0 = rng.standard_normal((n, n)) / np.sqrt(n)
    B0 = rng.standard_normal((n, max(1, n // 2)))
    A = A0 + 0.2 * rng.standard_normal((r, n, n)) / np.sqrt(n)
    B = B0 + 0.1 * rng.standard_normal((r, n, B0.shape[1]))
    if dt:
        return ts.TSModel.from_vertices(np.eye(n) + dt * A, dt * B, dt=dt)
    return ts.TSModel.from_vertices(A, B)


def cases(ns: tuple[int, ...]) -> list[tuple[str, Callable[[str], Any]]]:
    """(label, call taking the solver name) for every measured problem."""
    out: list[tuple[str, Callable[[str], Any]]] = []
    for n in ns:
        for r in (2, 4, 8):
            for dt in (None, 0.05):
                for rel in ("tanaka-wang", "tuan", "liu-zhang"):
                    if rel == "liu-zhang" and n * r > 20:  # blocks of n r: far above the rule
                        continue
                    model = random_model(n, r, dt)
                    out.append((f"pdc n={n} r={r} {'discrete' if dt else 'continuous'} {rel}",
                                lambda s, m=model, rel=rel: ts.pdc_synthesis(
                                    m, relaxation=rel, objective="margin", solver=s)))
    for n in ns[:3]:
        for r in (2, 4):
            model = random_model(n, r)
            out.append((f"hinf n={n} r={r}", lambda s, m=model, n=n: ts.hinf_synthesis(
                m, Bw=np.ones((n, 1)), Cz=np.eye(n)[:1], Dzu=np.ones((1, max(1, n // 2))),
                solver=s)))
            out.append((f"observer n={n} r={r}", lambda s, m=model, n=n: ts.observer_synthesis(
                m, C=np.eye(n)[:1], solver=s)))
    return out


def measure(call: Callable[[str], Any], calls: int) -> dict[str, Any]:
    """Both solvers on one problem: medians (CPU s), verdicts, the program's size."""
    sizes: list[tuple[int, int]] = []
    real = pipeline.resolve

    def spy(backend: Any, solver: str, *, n_rows: int = 0, max_block: int = 0) -> Any:
        sizes.append((n_rows, max_block))
        return real(backend, solver, n_rows=n_rows, max_block=max_block)

    pipeline.resolve = spy
    try:
        for s in ("ipm", "clarabel"):  # warm-up, and the sizes
            call(s)
        times: dict[str, list[float]] = {"ipm": [], "clarabel": []}
        status: dict[str, str] = {}
        for _ in range(calls):
            for s in times:
                c0 = time.process_time()
                d = call(s)
                times[s].append(time.process_time() - c0)
                status[s] = d.status
    finally:
        pipeline.resolve = real
    rows, block = max(sizes)
    _, auto = backends.resolve("auto", "auto", n_rows=rows, max_block=block)
    med = {s: float(np.median(v)) for s, v in times.items()}
    return {"rows": rows, "block": block, "auto": auto, "time": med, "status": status,
            "ratio": med["clarabel"] / med["ipm"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="n = 2, 3 only")
    ap.add_argument("--calls", type=int, default=7, help="warm calls per solver (median)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    ns = (2, 3) if args.quick else (2, 3, 4, 5)
    print(f"| problem | rows | largest block | IPM [ms] | Clarabel [ms] | Clarabel / IPM | "
          f"verdicts (IPM, Clarabel) | auto (rule: blocks ≤ {backends.TINY_MAX_BLOCK}, rows ≤ "
          f"{backends.TINY_MAX_ROWS}) |")
    print("|---|---:|---:|---:|---:|---:|---|---|")
    for label, call in cases(ns):
        try:
            m = measure(call, args.calls)
        except Exception as exc:  # a problem that fails to build: say so, go on
            print(f"| {label} | | | | | | {type(exc).__name__}: {exc} | |")
            continue
        print(f"| {label} | {m['rows']} | {m['block']} | {1e3 * m['time']['ipm']:.2f} | "
              f"{1e3 * m['time']['clarabel']:.2f} | {m['ratio']:.2f} | {m['status']['ipm']}, "
              f"{m['status']['clarabel']} | {m['auto']} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
