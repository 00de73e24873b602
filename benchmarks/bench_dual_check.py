"""Cost of the Farkas check (`tstoolbox.lmi.engine.certificate.dual_check`) on large infeasible problems.

Run from the repository root::

    python benchmarks/bench_dual_check.py            # n = 8, r = 16 and n = 12, r = 32

For each size, the benchmark generator of ``bench_lmi.py`` (a seeded random discrete TS model,
pairwise Tanaka–Wang conditions) is asked for an impossible pole radius (``Disk(0, 0.05)``), so
the answer is "infeasible" and its verdict rests on the dual check. Reported: the solver's own
time of that solve (the baseline, same process), the dual check's time (best of three calls on
the captured program and duals) and their ratio, and the check's outcome.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_lmi import random_model

import tstoolbox as ts
import tstoolbox.lmi.engine.certificate as certificate
from tstoolbox.lmi.engine.pipeline import blas_single_thread


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="8:16,12:32", help="n:r pairs, comma separated")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    captured: list[tuple] = []
    original = certificate.dual_check

    def capture(prog, duals, *a, **k):  # type: ignore[no-untyped-def]
        captured.append((prog, duals))
        return original(prog, duals, *a, **k)

    certificate.dual_check = capture
    print("| n | r | LMIs | status | solver time [s] | dual check [s] | ratio | margin_bound | support |")
    print("|---|---|---|---|---|---|---|---|---|")
    try:
        for pair in args.sizes.split(","):
            n, r = (int(v) for v in pair.split(":"))
            model = random_model(n, r)
            captured.clear()
            d = ts.pdc_synthesis(model, ts.Disk(0.0, 0.05), relaxation="tanaka-wang",
                                 scaling=None)
            c = d.certificate
            prog, duals = captured[-1]
            best = float("inf")
            with blas_single_thread():
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    chk = original(prog, duals)
                    best = min(best, time.perf_counter() - t0)
            assert chk is not None
            print(f"| {n} | {r} | {len(prog.lmis)} | {c.status} | {c.solver_time:.2f} | "
                  f"{best:.2f} | {best / c.solver_time:.2f} | {chk.margin_bound:.1e} | "
                  f"{chk.support} |")
    finally:
        certificate.dual_check = original
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
