"""Liu–Zhang, Kim–Lee and Fang built dense against factored (`KronAff`), end to end.

``tstoolbox.lmi.blocks.relaxations`` keeps the slack relaxations' LMIs factored from Υ blocks
of ``FACTORED_MIN_BLOCK`` rows and ``FACTORED_MIN_RULES`` rules on. This benchmark runs
``pdc_synthesis(model, relaxation=…, objective="margin")`` with both forms, alternated in one
process (CPU time, median of ``--repeat`` pairs; one pair for the largest models), on seeded
models of ``benchmarks/bench_auto_solver.random_model``, and prints both times, their ratio
and both verdicts and margins (which should agree).

    python benchmarks/bench_slack_relaxations.py            # about 2 minutes
    python benchmarks/bench_slack_relaxations.py --quick    # without n = 4, r = 8
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from bench_auto_solver import random_model  # benchmarks/ is the script's own directory

import tstoolbox as ts
from tstoolbox.lmi.blocks import relaxations as rx

__all__ = ["main"]

#: (n, r, dt): discrete models have Υ blocks of 2n rows, continuous ones of n
MODELS = [(4, 4, 0.05), (8, 4, None), (5, 4, 0.05), (4, 2, 0.05), (8, 2, None), (2, 8, 0.05),
          (4, 8, None), (4, 8, 0.05)]


def main(argv: list[str] | None = None) -> int:
    keep = (rx.FACTORED_MIN_BLOCK, rx.FACTORED_MIN_RULES)  # the rule, restored at the end
    warnings.simplefilter("ignore")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="without the n = 4, r = 8 models")
    ap.add_argument("--repeat", type=int, default=3, help="pairs per model (median)")
    args = ap.parse_args(argv)
    print(f"defaults: factored from blocks of {keep[0]} rows and {keep[1]} rules")
    print("| model | relaxation | dense [ms] | factored [ms] | factored / dense | verdicts, margins |")
    print("|---|---|---:|---:|---:|---|")
    try:
        for n, r, dt in MODELS:
            if args.quick and n * r >= 32:
                continue
            model = random_model(n, r, dt)
            for rel in ("liu-zhang", "kim-lee", "fang"):
                if rel == "fang" and r > 4:  # r slack matrices 𝕏_k: minutes dense at r = 8
                    continue
                out: dict[str, list[tuple[float, str, float]]] = {"dense": [], "factored": []}
                for _ in range(1 if n * r >= 32 else args.repeat):
                    for mode, rule in (("dense", (10**9, 10**9)), ("factored", (0, 0))):
                        rx.FACTORED_MIN_BLOCK, rx.FACTORED_MIN_RULES = rule
                        c0 = time.process_time()
                        d = ts.pdc_synthesis(model, relaxation=rel, objective="margin")
                        out[mode].append((time.process_time() - c0, d.status,
                                          float(d.certificate.margin)))
                md = float(np.median([x[0] for x in out["dense"]]))
                mf = float(np.median([x[0] for x in out["factored"]]))
                (_, sd, gd), (_, sf, gf) = out["dense"][-1], out["factored"][-1]
                label = f"n = {n}, r = {r}, {'discrete' if dt else 'continuous'}"
                print(f"| {label} | {rel} | {1e3 * md:.1f} | {1e3 * mf:.1f} | {mf / md:.2f} | "
                      f"{sd} {gd:.3g}, {sf} {gf:.3g} |", flush=True)
    finally:
        rx.FACTORED_MIN_BLOCK, rx.FACTORED_MIN_RULES = keep
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
