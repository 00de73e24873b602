"""Many small problems (issue 25): warm calls, the Fang grid, one design against many plants.

    python benchmarks/bench_maps.py [--base DIR] [--calls 100] [--plants 1000] [--workers 2]
                                    [--bisect-points 35] [--json FILE]

Every measurement is **CPU time** (``time.process_time``; the 2-core machine is shared, so the
wall clock says little; it is printed beside), BLAS limited to one thread by the toolbox itself:

* **warm call**: median of ``--calls`` end-to-end ``pdc_synthesis(..., objective="margin")``
  calls (certificate, Farkas check and final check included) on the Fang et al. (2006)
  Example 1 model at (a, b) = (5, 3), Tanaka–Wang and Liu–Zhang, after three warm-up calls —
  the verdict-only call a feasibility map runs (issue 25's target);
* **warm default call**: the same with the default ``objective="gain"`` (issue 29: a second,
  certified phase for small gains; median of ``max(40, calls // 5)`` calls) — a separate line,
  it has no issue-25 target;
* **grid**: the 285 points of the Fang grid (`relaxations.GRID`) for Tanaka–Wang, Tuan,
  Pólya(2) and Liu–Zhang, ``objective="margin"``, one call at a time in one process; total CPU
  time and every verdict;
* **map**: the same four grids as one ``feasibility_map`` on a process pool of ``--workers``
  workers with its batched solves (``batch=True``, the default): wall time, CPU time of this
  process and of the workers (``RUSAGE_CHILDREN``), and the verdicts compared point by point
  with the serial grid;
* **verify_many**: one Tanaka–Wang design (decay rate 0.5, ``objective="margin"``) of a seeded 2-state, 3-rule model
  checked against ``--plants`` plants sampled around it (relative perturbations of A_i, B_i
  with a spread from 0 to 80 %: feasible and infeasible answers): the default (its programs
  solved as IPM stacks where the tree has them), ``stack=False`` (one `verify_pdc` pipeline
  a plant), and ``verify_pdc`` one at a time with the default solver (verdicts must be
  identical; with ``stack=False`` the margins too) and with ``solver="ipm"`` (what the
  stacked certificates equal up to rounding: the largest relative margin difference);
* **bisection maps**: ``feasibility_map`` over ``--bisect-points`` points of the Fang grid
  (every third value of a and b) with a method that bisects — ``max_decay_rate`` of a
  Liu–Zhang PDC design (``rtol=1e-3``) — and with the default two-phase Liu–Zhang
  ``pdc_synthesis`` (``objective="gain"``: the gain phase is a bisection), each serially
  (``executor="serial"``: CPU of this process) with ``batch=True`` (every step stacked, in
  lockstep, where the tree has it) and ``batch=False``; the verdicts must agree.

With ``--base DIR`` (a checkout of the baseline, e.g. ``git archive 6b3ced0 | tar -x -C DIR``)
the same measurements run on that tree too, in a child process after the current tree's
(``verify_many`` is replaced there by the loop of ``verify_pdc``), and the ratios and the
verdict comparison of the grid are printed. The two children run one after the other, minutes
apart: on a shared machine whose speed changes by up to 2× from one minute to the next, those
ratios compare the machine's phases as much as the code. So ``--base`` also runs the **paired
warm calls**: both trees imported in one child process, their warm Tanaka–Wang and Liu–Zhang
calls alternated one by one (``--calls`` pairs, after warm-up pairs), and the median of the
per-pair CPU ratios printed; the four grids point by point alternated (the ratio of the
CPU totals, and whether every verdict is the same); and five ``verify_many`` calls of each
tree alternated — the rows that compare the code.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["main", "measure", "paired", "plants"]

ROOT = Path(__file__).resolve().parents[1]
#: label → relaxation spelling (strings only: the child process builds them)
GRID_METHODS = {"Tanaka–Wang": "tanaka-wang", "Tuan": "tuan", "Pólya d=2": "polya2",
                "Liu–Zhang": "liu-zhang"}
A0 = np.array([[[0.5, 1.0], [-1.0, -0.3]], [[0.2, 2.0], [-0.5, 0.1]],
               [[-0.4, 1.5], [-2.0, 0.3]]])
B0 = np.array([[[0.0], [1.0]], [[0.0], [1.5]], [[0.3], [0.8]]])


def plants(ts: Any, n: int, seed: int = 0) -> list:
    """``n`` seeded plants around (A0, B0): entries times ``1 + σ ξ``, σ from 0 to 0.8."""
    rng = np.random.default_rng(seed)
    out = []
    for s in np.linspace(0.0, 0.8, n):
        out.append(ts.TSModel.from_vertices(A0 * (1 + s * rng.standard_normal(A0.shape)),
                                            B0 * (1 + s * rng.standard_normal(B0.shape))))
    return out


def _relaxation(ts: Any, name: str) -> Any:
    return ts.lmi.Polya(2) if name == "polya2" else name


def _margin(ts: Any) -> dict[str, str]:
    """``objective="margin"`` where the tree has it (issue 29), else nothing."""
    import inspect

    return ({"objective": "margin"} if "objective" in inspect.signature(ts.pdc_synthesis).parameters
            else {})


def _median_call(fn: Any, n: int) -> tuple[float, float, Any]:
    """(CPU ms, wall ms, last result): medians of ``n`` calls after three warm-up calls."""
    for _ in range(3):
        fn()
    cpu, wall = [], []
    for _ in range(n):
        t, w = time.process_time(), time.perf_counter()
        d = fn()
        cpu.append(time.process_time() - t)
        wall.append(time.perf_counter() - w)
    return 1e3 * float(np.median(cpu)), 1e3 * float(np.median(wall)), d


def _map(ts: Any, rx: Any, workers: int) -> dict[str, Any]:
    """The four grids as one feasibility_map on a pool of ``workers`` processes."""
    import inspect
    import resource

    methods = {label: _relaxation(ts, rel) for label, rel in GRID_METHODS.items()}
    kw: dict[str, Any] = {}
    params = inspect.signature(ts.feasibility_map).parameters
    if "batch" in params:
        kw["batch"] = True
    ch0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t, w = time.process_time(), time.perf_counter()
    fmap = ts.feasibility_map(rx.fang_example1, rx.GRID, methods, max_workers=workers,
                              progress=False, **kw)
    wall = time.perf_counter() - w
    cpu = time.process_time() - t
    ch1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    child = (ch1.ru_utime - ch0.ru_utime) + (ch1.ru_stime - ch0.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "workers_cpu_s": child, "workers": workers,
            "batched": bool(kw), "verdicts": {label: fmap.status[k].ravel().tolist()
                                              for k, label in enumerate(fmap.methods)}}


def measure(calls: int, n_plants: int, workers: int = 2,
            bisect_points: int = 35) -> dict[str, Any]:
    """Every measurement of the module docstring on the tree ``tstoolbox`` imports from."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import tstoolbox as ts  # first: relaxations.py would put this tree's root on sys.path

    rx = importlib.import_module("relaxations")
    GRID, fang_example1 = rx.GRID, rx.fang_example1
    warnings.simplefilter("ignore")
    out: dict[str, Any] = {"tstoolbox": ts.__file__}
    m = fang_example1(5.0, 3.0)
    vo = _margin(ts)
    for rel in ("tanaka-wang", "liu-zhang"):
        cpu, wall, d = _median_call(lambda rel=rel: ts.pdc_synthesis(m, relaxation=rel, **vo),
                                    calls)
        out[f"warm {rel}"] = {"median_ms": cpu, "wall_ms": wall, "status": d.status,
                              "solver": d.certificate.solver}
        cpu, wall, d = _median_call(lambda rel=rel: ts.pdc_synthesis(m, relaxation=rel),
                                    max(40, calls // 5))
        out[f"default {rel}"] = {"median_ms": cpu, "wall_ms": wall, "status": d.status,
                                 "solver": d.certificate.solver}
    for label, rel in GRID_METHODS.items():
        r = _relaxation(ts, rel)
        t, w = time.process_time(), time.perf_counter()
        verdicts = [ts.pdc_synthesis(fang_example1(float(a), float(b)), relaxation=r,
                                     **vo).status
                    for a in GRID["a"] for b in GRID["b"]]
        out[f"grid {label}"] = {"cpu_s": time.process_time() - t,
                                "wall_s": time.perf_counter() - w, "verdicts": verdicts}
    if workers > 0:
        out["map"] = _map(ts, rx, workers)
    out["verify_many"] = _verify_many(ts, n_plants, vo)
    if bisect_points > 0:
        out["bisect"] = _bisection_maps(ts, rx, bisect_points)
    return out


def _verify_many(ts: Any, n_plants: int, vo: dict[str, str]) -> dict[str, Any]:
    """The verify_many measurements of the module docstring."""
    import inspect

    K = ts.pdc_synthesis(ts.TSModel.from_vertices(A0, B0), decay_rate=0.5, **vo).K
    ms = plants(ts, n_plants)
    one = getattr(ts, "verify_many", None)
    stacks = one is not None and "stack" in inspect.signature(one).parameters
    t, w = time.process_time(), time.perf_counter()
    many = one(ms, K) if one is not None else [ts.verify_pdc(x, K) for x in ms]
    t_many, w_many = time.process_time() - t, time.perf_counter() - w
    t = time.process_time()
    unstacked = one(ms, K, stack=False) if stacks else many
    t_unstacked = time.process_time() - t
    t = time.process_time()
    single = [ts.verify_pdc(x, K) for x in ms]
    t_single = time.process_time() - t
    ipm = [ts.verify_pdc(x, K, solver="ipm") for x in ms]
    same = all(a.status == b.status for a, b in zip(many, single, strict=True))
    bits = all(a.status == b.status and a.margin == b.margin
               for a, b in zip(unstacked, single, strict=True))
    rel = max(abs(a.margin - b.margin) / max(abs(b.margin), 1e-300)
              for a, b in zip(many, ipm, strict=True))
    return {"cpu_s": t_many, "wall_s": w_many, "unstacked_cpu_s": t_unstacked,
            "one_at_a_time_cpu_s": t_single, "identical": bool(same),
            "unstacked_bit_for_bit": bool(bits), "stacked": bool(stacks),
            "same_verdicts_as_ipm": all(a.status == b.status
                                        for a, b in zip(many, ipm, strict=True)),
            "max_rel_margin_vs_ipm": float(rel), "batched": one is not None,
            "statuses": {s: sum(c.status == s for c in many)
                         for s in ("feasible", "infeasible", "inaccurate")}}


def _bisection_maps(ts: Any, rx: Any, n_points: int) -> dict[str, Any]:
    """The bisection maps of the module docstring (serial: CPU of this process)."""
    import inspect

    grid = {"a": rx.GRID["a"][::3], "b": rx.GRID["b"][::3]}
    while len(grid["a"]) * len(grid["b"]) > n_points and len(grid["b"]) > 1:
        grid["b"] = grid["b"][:-1]

    def decay(m: Any) -> Any:
        return ts.max_decay_rate(m, relaxation="liu-zhang")

    def gain(m: Any) -> Any:
        return ts.pdc_synthesis(m, relaxation="liu-zhang")

    has_batch = "batch" in inspect.signature(ts.feasibility_map).parameters
    out: dict[str, Any] = {"points": len(grid["a"]) * len(grid["b"])}
    for label, fn in (("decay rate", decay), ("gain phase", gain)):
        row: dict[str, Any] = {}
        for b in ((True, False) if has_batch else (False,)):
            kw = {"batch": b} if has_batch else {}
            t, w = time.process_time(), time.perf_counter()
            fm = ts.feasibility_map(rx.fang_example1, grid, {label: fn}, executor="serial",
                                    progress=False, **kw)
            row["batched" if b else "one_at_a_time"] = {
                "cpu_s": time.process_time() - t, "wall_s": time.perf_counter() - w,
                "verdicts": fm.status.ravel().tolist()}
        if "batched" not in row:
            row["batched"] = row["one_at_a_time"]
        row["same"] = row["batched"]["verdicts"] == row["one_at_a_time"]["verdicts"]
        out[label] = row
    return out


def _child(tree: Path, calls: int, n_plants: int, workers: int,
           bisect_points: int) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=f"{tree}{os.pathsep}{tree / 'cases'}")
    code = (f"import sys, json; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
            f"import bench_maps; print(json.dumps(bench_maps.measure({calls}, {n_plants}, "
            f"{workers}, {bisect_points})))")
    res = subprocess.run([sys.executable, "-c", code], env=env, cwd=tree, capture_output=True,
                         text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def _load_trees(trees: dict[str, str]) -> dict[str, tuple[Any, Any, dict[str, Any]]]:
    """Each tree's ``tstoolbox`` and ``relaxations``, imported in turn into this process and
    kept apart: ``name → (tstoolbox, relaxations, the tree's tstoolbox modules)`` (`paired`;
    an editable install's finder is dropped, so that each tree imports its own files)."""
    sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
    sets = {}
    for name, tree in trees.items():
        for k in [k for k in sys.modules if k.split(".")[0] in ("tstoolbox", "relaxations")]:
            del sys.modules[k]
        sys.path[:0] = [tree, os.path.join(tree, "benchmarks")]
        ts = importlib.import_module("tstoolbox")
        rx = importlib.import_module("relaxations")
        assert os.path.realpath(ts.__file__).startswith(os.path.realpath(tree)), ts.__file__
        del sys.path[:2]
        sets[name] = (ts, rx, {k: v for k, v in sys.modules.items()
                               if k.split(".")[0] == "tstoolbox"})
    return sets


def _alternated(sets: dict[str, tuple[Any, Any, dict[str, Any]]], fn: Any,
                reps: int) -> dict[str, list[float]]:
    """CPU seconds of ``fn(name, tstoolbox, relaxations)`` per tree, the trees alternated
    ``reps`` times (each call with its own tree's modules in ``sys.modules``)."""
    res: dict[str, list[float]] = {name: [] for name in sets}
    for _ in range(reps):
        for name, (ts, rx, mods) in sets.items():
            sys.modules.update(mods)
            t = time.process_time()
            fn(name, ts, rx)
            res[name].append(time.process_time() - t)
    return res


def paired(trees: dict[str, str], calls: int, n_plants: int) -> dict[str, Any]:
    """The paired measurements of the module docstring, in this process: ``trees`` maps
    "new" and "base" to their roots (run in a fresh process: `_paired`)."""
    warnings.simplefilter("ignore")
    sets = _load_trees(trees)
    out: dict[str, Any] = {}
    models = {name: rx.fang_example1(5.0, 3.0) for name, (_, rx, _) in sets.items()}
    for rel in ("tanaka-wang", "liu-zhang"):
        def warm(name: str, ts: Any, rx: Any, rel: str = rel) -> None:
            ts.pdc_synthesis(models[name], relaxation=rel, **_margin(ts))

        _alternated(sets, warm, 10)
        res = _alternated(sets, warm, calls)
        out[rel] = {"new_ms": 1e3 * float(np.median(res["new"])),
                    "base_ms": 1e3 * float(np.median(res["base"])),
                    "pair_ratio": float(np.median(np.array(res["new"]) / res["base"]))}
    grid = sets["base"][1].GRID
    for label, rel in GRID_METHODS.items():  # the grids, point by point alternated
        tot = {name: 0.0 for name in sets}
        verdicts: dict[str, list[str]] = {name: [] for name in sets}
        for a in grid["a"]:
            for b in grid["b"]:
                def point(name: str, ts: Any, rx: Any, a: Any = a, b: Any = b,
                          rel: str = rel, seen: dict[str, list[str]] = verdicts) -> None:
                    m = rx.fang_example1(float(a), float(b))
                    seen[name].append(ts.pdc_synthesis(
                        m, relaxation=_relaxation(ts, rel), **_margin(ts)).status)

                for name, t in _alternated(sets, point, 1).items():
                    tot[name] += t[0]
        out["grid " + label] = {"new_s": tot["new"], "base_s": tot["base"],
                                "ratio": tot["new"] / tot["base"],
                                "same": verdicts["new"] == verdicts["base"]}
    if n_plants:
        jobs = {}
        for name, (ts, _, mods) in sets.items():
            sys.modules.update(mods)
            K = ts.pdc_synthesis(ts.TSModel.from_vertices(A0, B0), decay_rate=0.5,
                                 **_margin(ts)).K
            jobs[name] = (plants(ts, n_plants), K)
        res = _alternated(sets, lambda name, ts, rx: ts.verify_many(*jobs[name]), 5)
        out["verify_many"] = {"new_s": float(np.median(res["new"])),
                              "base_s": float(np.median(res["base"])),
                              "pair_ratio": float(np.median(np.array(res["new"]) / res["base"])),
                              "reps": 5}
    return out


def _paired(base: Path, calls: int, n_plants: int) -> dict[str, Any]:
    """`paired` in a fresh process (no tree imported yet): the new tree and ``base``."""
    trees = {"new": str(ROOT), "base": str(base)}
    code = (f"import sys, json; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
            f"import bench_maps; print(json.dumps(bench_maps.paired({trees!r}, {calls}, "
            f"{n_plants})))")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=str(base))
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the benchmark (see the module docstring); returns the measurements."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, default=None, help="baseline tree to compare with")
    ap.add_argument("--calls", type=int, default=100)
    ap.add_argument("--plants", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2,
                    help="pool size of the feasibility_map run (0: skip it)")
    ap.add_argument("--bisect-points", type=int, default=35,
                    help="points of the bisection maps (0: skip them)")
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args(argv)
    runs: dict[str, Any] = {"new": _child(ROOT, a.calls, a.plants, a.workers, a.bisect_points)}
    if a.base is not None:
        runs["base"] = _child(a.base.resolve(), a.calls, a.plants, a.workers, a.bisect_points)
    if a.base is not None:
        runs["paired"] = _paired(a.base.resolve(), a.calls, a.plants)
    new, base = runs["new"], runs.get("base")
    print(f"{'measurement (CPU)':28s} {'new':>12s} {'base':>12s} {'ratio':>7s}")
    for rel, p in runs.get("paired", {}).items():
        if rel == "verify_many":
            print(f"{'paired verify_many [s]':28s} {p['new_s']:12.2f} {p['base_s']:12.2f} "
                  f"{p['pair_ratio']:7.3f}   (one process, {p['reps']} calls of each "
                  f"alternated: median of the per-pair CPU ratios)")
            continue
        if rel.startswith("grid "):
            print(f"{'paired ' + rel + ' [s]':28s} {p['new_s']:12.2f} {p['base_s']:12.2f} "
                  f"{p['ratio']:7.3f}   (one process, points alternated; verdicts identical: "
                  f"{p['same']})")
            continue
        print(f"{'paired warm ' + rel + ' [ms]':28s} {p['new_ms']:12.2f} {p['base_ms']:12.2f} "
              f"{p['pair_ratio']:7.3f}   (one process, calls alternated: median of "
              f"{a.calls} per-pair CPU ratios — the row that compares the code)")
    for what in ("warm", "default"):
        for rel in ("tanaka-wang", "liu-zhang"):
            k = f"{what} {rel}"
            b = base[k]["median_ms"] if base else float("nan")
            print(f"{k + ' [ms]':28s} {new[k]['median_ms']:12.2f} {b:12.2f} "
                  f"{new[k]['median_ms'] / b:7.2f}   ({new[k]['status']}, {new[k]['solver']}; "
                  f"wall {new[k]['wall_ms']:.2f} ms)")
    total_new = total_base = 0.0
    for label in GRID_METHODS:
        k = f"grid {label}"
        n_f = sum(v == "feasible" for v in new[k]["verdicts"])
        b = base[k]["cpu_s"] if base else float("nan")
        same = "" if not base else (
            "verdicts identical" if new[k]["verdicts"] == base[k]["verdicts"] else
            f"{sum(x != y for x, y in zip(new[k]['verdicts'], base[k]['verdicts'], strict=True))} "
            "verdicts differ")
        total_new += new[k]["cpu_s"]
        total_base += b
        print(f"{k + ' [s]':28s} {new[k]['cpu_s']:12.2f} {b:12.2f} {new[k]['cpu_s'] / b:7.2f}"
              f"   ({n_f} feasible; {same})")
    print(f"{'grid, all four [s]':28s} {total_new:12.2f} {total_base:12.2f} "
          f"{total_new / total_base:7.2f}")
    if "map" in new:
        mp = new["map"]
        bm = base.get("map") if base else None
        same = all(mp["verdicts"][label] == new[f"grid {label}"]["verdicts"]
                   for label in GRID_METHODS)
        print(f"{'map, 4 grids, wall [s]':28s} {mp['wall_s']:12.2f} "
              f"{bm['wall_s'] if bm else float('nan'):12.2f} "
              f"{mp['wall_s'] / bm['wall_s'] if bm else float('nan'):7.2f}   "
              f"({mp['workers']} workers, batched: {mp['batched']}; CPU {mp['cpu_s']:.2f} s here "
              f"+ {mp['workers_cpu_s']:.2f} s in the workers; verdicts as one call at a time: "
              f"{same})")
    v = new["verify_many"]
    b = base["verify_many"]["cpu_s"] if base else float("nan")
    print(f"{'verify_many [s]':28s} {v['cpu_s']:12.2f} {b:12.2f} {v['cpu_s'] / b:7.2f}   "
          f"({a.plants} plants, {v['statuses']}; wall {v.get('wall_s', float('nan')):.2f} s; "
          f"stacked: {v.get('stacked')}, verdicts as verify_pdc: {v['identical']}, as "
          f"verify_pdc(solver='ipm'): {v.get('same_verdicts_as_ipm')}, margins within "
          f"{v.get('max_rel_margin_vs_ipm', float('nan')):.1e} relative of it)")
    if "unstacked_cpu_s" in v:
        print(f"{'verify_many(stack=False) [s]':28s} {v['unstacked_cpu_s']:12.2f} {b:12.2f} "
              f"{v['unstacked_cpu_s'] / b:7.2f}   (verify_pdc one at a time "
              f"{v['one_at_a_time_cpu_s']:.2f} s; bit for bit: {v['unstacked_bit_for_bit']})")
    for label in ("decay rate", "gain phase"):
        if "bisect" not in new:
            break
        r = new["bisect"][label]
        rb = base["bisect"][label]["batched"] if base and "bisect" in base else None
        for kind in ("batched", "one_at_a_time"):
            bb = rb["cpu_s"] if rb and kind == "batched" else (
                base["bisect"][label]["one_at_a_time"]["cpu_s"] if base and "bisect" in base
                else float("nan"))
            print(f"{f'{label} map, {kind[:7]} [s]':28s} {r[kind]['cpu_s']:12.2f} {bb:12.2f} "
                  f"{r[kind]['cpu_s'] / bb:7.2f}   ({new['bisect']['points']} points, serial; "
                  f"wall {r[kind]['wall_s']:.2f} s; verdicts equal: {r['same']})")
    if a.json is not None:
        a.json.write_text(json.dumps(runs, indent=1), encoding="utf-8")
    return runs


if __name__ == "__main__":
    main()
