"""The built-in IPM on the benchmark models: iterations, stops and paired times against a baseline.

    python benchmarks/bench_ipm.py [--cases 2,4 4,8 8,16 12,32] [--seeds 0 1 2 3]
                                   [--base DIR] [--pairs 4] [--json FILE]

For each (n, r) and seed, the program `bench_lmi.py` solves (`bench_lmi._capture_program`:
Tanaka–Wang PDC synthesis on a disk, the toolbox's default options, scaled as the pipeline
scales it) is solved by ``ipm_solve`` alone: iterations, status and stopping reason, and the
**CPU time** of the median of a few solves (one BLAS thread) — and, for seed 0 of the two
largest cases, the end-to-end ``pdc_synthesis`` call (`bench_lmi.run_toolbox`).

With ``--base DIR`` (a checkout of the baseline, e.g. ``git archive 35e66c3 | tar -x -C DIR``)
each measurement runs in ``--pairs`` pairs of fresh processes, baseline and this tree in turn
(A B A B …), and the table gives the medians and the median of the per-pair ratios — the
numbers of docs/performance.md's "Eighth session" paragraph. A shared machine is noisy: read
the ratios, and the iterations (which do not depend on the load).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["main", "measure"]

ROOT = Path(__file__).resolve().parents[1]


def measure(cases: list[tuple[int, int]], seeds: list[int]) -> dict[str, Any]:
    """Every measurement of the module docstring on the tree ``tstoolbox`` imports from."""
    import tstoolbox  # first: bench_lmi would put this tree's root on sys.path

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_lmi as b

    from tstoolbox.lmi.backends import ipm
    from tstoolbox.lmi.engine.pipeline import blas_single_thread

    out: dict[str, Any] = {"tstoolbox": tstoolbox.__file__, "solves": {}, "end_to_end": {}}
    with blas_single_thread():
        for n, r in cases:
            reps = 15 if n * r <= 32 else 7 if n * r <= 128 else 3
            for seed in seeds:
                prog = b._capture_program(b.random_model(n, r, seed))
                res = ipm.ipm_solve(prog, y0=prog.initial_vector())  # warm-up
                times = []
                for _ in range(reps):
                    c0 = time.process_time()
                    res = ipm.ipm_solve(prog, y0=prog.initial_vector())
                    times.append(time.process_time() - c0)
                out["solves"][f"{n},{r},{seed}"] = {
                    "iterations": res.iterations, "status": res.status, "reason": res.reason,
                    "cpu_s": statistics.median(times)}
        for n, r in sorted(cases, key=lambda c: c[0] * c[1])[-2:]:
            m = b.random_model(n, r, 0)
            b.run_toolbox(m)
            runs = [b.run_toolbox(m) for _ in range(5 if n * r <= 128 else 3)]
            out["end_to_end"][f"{n},{r}"] = {"cpu_s": statistics.median(x.cpu for x in runs),
                                             "status": runs[-1].status}
    return out


def _child(tree: Path, cases: list[tuple[int, int]], seeds: list[int]) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=f"{tree}{os.pathsep}{tree / 'cases'}")
    code = (f"import sys, json; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
            f"import bench_ipm; print(json.dumps(bench_ipm.measure({cases!r}, {seeds!r})))")
    res = subprocess.run([sys.executable, "-c", code], env=env, cwd=tree, capture_output=True,
                         text=True, check=True)
    out = json.loads(res.stdout.strip().splitlines()[-1])
    if not out["tstoolbox"].startswith(str(tree)):
        raise RuntimeError(f"the child imported {out['tstoolbox']}, not the tree {tree}")
    return out


def _case(text: str) -> tuple[int, int]:
    n, r = text.split(",")
    return int(n), int(r)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the benchmark (see the module docstring); returns the measurements."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=_case, nargs="+",
                    default=[(2, 4), (4, 8), (8, 16), (12, 32)], help="n,r pairs")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    ap.add_argument("--base", type=Path, default=None, help="baseline tree to compare with")
    ap.add_argument("--pairs", type=int, default=4, help="process pairs with --base")
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args(argv)
    trees = [("new", ROOT)] + ([("base", a.base.resolve())] if a.base is not None else [])
    runs: dict[str, list[dict[str, Any]]] = {k: [] for k, _ in trees}
    for _ in range(a.pairs if a.base is not None else 1):
        for k, tree in reversed(trees):  # the baseline first in each pair
            runs[k].append(_child(tree, a.cases, a.seeds))
    new, base = runs["new"], runs.get("base")

    def med(rs: list[dict[str, Any]], part: str, key: str) -> float:
        return statistics.median(x[part][key]["cpu_s"] for x in rs)

    def ratio(part: str, key: str) -> float:
        assert base is not None
        return statistics.median(n[part][key]["cpu_s"] / b[part][key]["cpu_s"]
                                 for n, b in zip(new, base, strict=True))

    print(f"{'case':16s} {'iterations':>14s} {'CPU new':>10s} {'CPU base':>10s} {'ratio':>7s}"
          "   stop (new)")
    tot = {"new": 0, "base": 0}
    for key, s in new[0]["solves"].items():
        its = str(s["iterations"])
        tot["new"] += s["iterations"]
        cb = rb = float("nan")
        if base:
            its = f"{base[0]['solves'][key]['iterations']} -> {its}"
            tot["base"] += base[0]["solves"][key]["iterations"]
            cb, rb = med(base, "solves", key), ratio("solves", key)
        print(f"IPM {key:12s} {its:>14s} {med(new, 'solves', key):10.4f} {cb:10.4f} {rb:7.3f}"
              f"   {s['status']}: {s['reason'][:70]}")
    print(f"{'all iterations':16s} {(str(tot['base']) + ' -> ') if base else ''}{tot['new']}")
    for key in new[0]["end_to_end"]:
        cb = rb = float("nan")
        if base:
            cb, rb = med(base, "end_to_end", key), ratio("end_to_end", key)
        print(f"end to end {key:5s} {'':>14s} {med(new, 'end_to_end', key):10.4f} {cb:10.4f}"
              f" {rb:7.3f}")
    if a.json is not None:
        a.json.write_text(json.dumps(runs, indent=1))
    return runs


if __name__ == "__main__":
    main()
