"""Verdicts under changes of units, with every installed back end (issue 9).

The family of tests/test_soundness_units.py — input units (B → B/c, K → cK), time units
(continuous: A, B → cA, cB, decay rates → cα) and A alone (A → cA, K → cK, α → cα) — on
PDC synthesis and verify_pdc, continuous and discrete, one region inside and one outside the
feasibility boundary each. Counts, per back end/solver, how many variants get the verdict of the
unscaled problem; the same run with the unit reductions of the pipeline switched off
(``choose_unit_scaling`` returning None) is the baseline.

Usage: ``python benchmarks/bench_units.py [--factors 1e-10,1e10] [--no-baseline]``.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from test_soundness_units import A_C, A_D, B_C, B_D, DT, _region  # noqa: E402

import tstoolbox.lmi.engine.pipeline as pipeline  # noqa: E402
from tstoolbox import TSModel, pdc_synthesis, verify_pdc  # noqa: E402
from tstoolbox.lmi.backends import BACKENDS  # noqa: E402

COMBOS = [(b, s) for b in ("native", "cvxpy", "picos") for s in BACKENDS[b].solvers
          if BACKENDS[b].available(s)]
CASES = [("synthesis", False, 0.5), ("synthesis", False, 1e4), ("synthesis", True, 0.9),
         ("synthesis", True, 0.1), ("verify", False, 0.5), ("verify", False, 2.0),
         ("verify", True, 0.95), ("verify", True, 0.5)]


def _variants(disc: bool, p: float, factors: list[float]):
    out = [(f"B/{c:g}", 1.0, 1.0 / c, c, p) for c in factors]
    if not disc:
        out += [(f"time*{c:g}", c, c, 1.0, c * p) for c in factors]
        out += [(f"A*{c:g}", c, 1.0, c, c * p) for c in factors]
    return out


def run(factors: list[float]) -> tuple[dict[str, list[int]], list[tuple]]:
    tally: dict[str, list[int]] = {}
    diffs: list[tuple] = []
    for kind, disc, p in CASES:
        A, B, dt = (A_D, B_D, DT) if disc else (A_C, B_C, None)
        m0 = TSModel.from_vertices(A, B, dt=dt)
        K = (pdc_synthesis(m0, _region(disc, 0.9 if disc else 0.5)).K
             if kind == "verify" else None)
        for be, so in COMBOS:
            def solve(model, reg, KK, be=be, so=so, kind=kind):
                if kind == "synthesis":
                    return pdc_synthesis(model, reg, backend=be, solver=so).status
                return verify_pdc(model, KK, reg, backend=be, solver=so).status

            ref = solve(m0, _region(disc, p), K)
            for label, fa, fb, fk, pp in _variants(disc, p, factors):
                got = solve(TSModel.from_vertices(A * fa, B * fb, dt=dt),
                            _region(disc, p if disc else pp), None if K is None else K * fk)
                t = tally.setdefault(f"{be}/{so}", [0, 0])
                t[0] += got == ref
                t[1] += 1
                if got != ref:
                    diffs.append((f"{be}/{so}", kind, "discrete" if disc else "continuous", p,
                                  label, ref, got))
    return tally, diffs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--factors", default="1e-10,1e10", help="comma-separated factors c")
    ap.add_argument("--no-baseline", action="store_true",
                    help="skip the run with the unit reductions switched off")
    args = ap.parse_args(argv)
    factors = [float(f) for f in args.factors.split(",")]
    warnings.simplefilter("ignore")
    runs = [("unit reductions on", None)]
    if not args.no_baseline:
        runs.append(("baseline: unit reductions off", lambda *a, **k: None))
    results = {}
    for name, patch in runs:
        saved = pipeline.choose_unit_scaling
        if patch is not None:
            pipeline.choose_unit_scaling = patch
        t0 = time.process_time()
        try:
            results[name] = run(factors)
        finally:
            pipeline.choose_unit_scaling = saved
        print(f"{name}: {time.process_time() - t0:.0f} s CPU")
    names = list(results)
    print("| back end/solver | " + " | ".join(f"same verdict ({n})" for n in names) + " |")
    print("|---|" + "---|" * len(names))
    for combo in results[names[0]][0]:
        cells = [f"{results[n][0][combo][0]} / {results[n][0][combo][1]}" for n in names]
        print(f"| {combo} | " + " | ".join(cells) + " |")
    for n in names:
        for d in results[n][1]:
            print(f"[{n}] changed: {d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
