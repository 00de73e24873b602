"""Soundness benchmark (the long version of tests/test_soundness_random.py).

Run from the repository root::

    python benchmarks/bench_soundness.py --seeds 0:60            # ~10-20 min on 2 cores
    python benchmarks/bench_soundness.py --seeds 0:12 --json out.json

For every seed: a random TS model (continuous or discrete, n 2–5, m 1–2, r 2–8, common or
distinct B; the kind — open-loop stability, verification of per-vertex LQR gains, PDC
synthesis — is ``seed % 3``), bisected with the built-in IPM to its feasibility boundary in the
region parameter (decay rate ``Re s < −p`` or pole radius ``|z| < p``), then solved just inside
and just outside with every installed back end/solver. Counted: verdicts per solver and side,
"feasible" answers that fail the independent numpy check (must be 0), "infeasible" answers
where another solver has a certified feasible point (must be 0), and the scaling family
(time and input scaling by 1e±10: verdict changes of the default solver, must be 0).
"""

from __future__ import annotations

import argparse
import collections
import json
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from _soundness import COMBOS, random_case, run_case  # noqa: E402

from tstoolbox import TSModel  # noqa: E402


def scaling_changes(case, bracket) -> tuple[int, int]:
    """(verdict changes, solves) of the default solver under time/input scaling by 1e±10."""
    good, bad = bracket
    m = case.model
    disc = m.is_discrete
    step = 0.05 * max(abs(good), abs(bad), 1.0)
    points = [good + step if disc else good - step, max(bad - step, 1e-3) if disc else bad + step]
    changes = solves = 0
    for c in (1e-10, 1e10):
        variants = [(TSModel.from_vertices(m.A, m.B / c, dt=m.dt),
                     None if case.K is None else case.K * c, 1.0)]
        if not disc:
            variants.append((TSModel.from_vertices(m.A * c, m.B * c), case.K, c))
        for model, K, ps in variants:
            scaled = type(case)(case.seed, model, case.kind, K)
            for p in points:
                ref = case.solve(p, "auto", "auto").status
                got = scaled.solve(p * ps, "auto", "auto").status
                solves += 1
                changes += got != ref
    return changes, solves


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0:30", help="range a:b of seeds (default 0:30)")
    ap.add_argument("--no-scaling", action="store_true", help="skip the 1e±10 scaling family")
    ap.add_argument("--json", type=Path, help="write the raw outcomes here")
    args = ap.parse_args(argv)
    a, b = (int(x) for x in args.seeds.split(":"))
    t0 = time.perf_counter()
    table: dict[tuple[str, str], collections.Counter] = collections.defaultdict(
        collections.Counter)
    problems: list[str] = []
    skipped = 0
    sc_changes = sc_solves = 0
    raw = []
    for seed in range(a, b):
        case = random_case(seed)
        t1 = time.perf_counter()
        out = run_case(case)
        if out.bracket is None:
            skipped += 1
            print(f"seed {seed:3d} {case.kind:9s} {case.model!r}: no bracket (skipped)",
                  flush=True)
            continue
        for (where, combo), st in out.statuses.items():
            table[(combo, where)][st] += 1
        problems += out.problems
        ch = 0
        if not args.no_scaling:
            ch, ns = scaling_changes(case, out.bracket)
            sc_changes += ch
            sc_solves += ns
        raw.append({"seed": seed, "kind": case.kind, "model": repr(case.model),
                    "bracket": out.bracket,
                    "statuses": {f"{w} {c}": s for (w, c), s in out.statuses.items()},
                    "problems": out.problems, "scaling_changes": ch})
        print(f"seed {seed:3d} {case.kind:9s} {case.model!r}: p* in [{out.bracket[0]:.5g}, "
              f"{out.bracket[1]:.5g}], {len(out.problems)} problem(s), {ch} scaling change(s), "
              f"{time.perf_counter() - t1:.1f} s", flush=True)
    wall = time.perf_counter() - t0
    n_cases = b - a - skipped
    print()
    print(f"## Soundness: {n_cases} cases (seeds {a}..{b - 1}, {skipped} without a bracket), "
          f"{wall:.0f} s wall, Python {platform.python_version()}")
    print()
    print("| back end/solver | inside: feasible / inaccurate / infeasible | "
          "outside: infeasible / inaccurate / feasible |")
    print("|---|---|---|")
    for be, so in COMBOS:
        c = f"{be}/{so}"
        i, o = table[(c, "inside")], table[(c, "outside")]
        print(f"| {c} | {i['feasible']} / {i['inaccurate']} / {i['infeasible']} | "
              f"{o['infeasible']} / {o['inaccurate']} / {o['feasible']} |")
    print()
    print(f"contradictions (feasible failing the independent check, or infeasible against a "
          f"certified feasible point): {len(problems)}")
    for p in problems:
        print("  ", p)
    if not args.no_scaling:
        print(f"scaling family (time and input scaling by 1e±10, default solver): "
              f"{sc_changes} verdict changes in {sc_solves} solves")
    if args.json:
        args.json.write_text(json.dumps(raw, indent=1))
    return 1 if problems or sc_changes else 0


if __name__ == "__main__":
    raise SystemExit(main())
