"""LMI benchmark: build and solve times of PDC synthesis vs state dimension n and vertices r.

Run from the repository root::

    python benchmarks/bench_lmi.py --quick                       # a few minutes
    python benchmarks/bench_lmi.py --write-doc docs/performance.md   # full grid, into the docs

What is measured, for each (n, r) on a seeded random discrete-time TS model with distinct B_i
(so the pairwise Tanaka–Wang conditions are all needed: r(r+1)/2 region LMIs), disk region
|z| < 0.95, pure feasibility:

* tstoolbox: ``pdc_synthesis(model, region=Disk(0, 0.95), relaxation="tanaka-wang")`` with the
  default ``solver="auto"``; its ``total_time`` (build + solve + numpy verification of every
  LMI), ``solver_time`` (the solver's own report) and the overhead ratio
  ``(total − solver) / solver``. Best of ``--repeat`` runs.
* naive: the same LMIs written the obvious way in cvxpy — one ``cp.bmat`` block and one
  ``<< -eps I`` constraint per LMI, ``X >> I`` — solved by Clarabel through cvxpy, in the same
  process right after; build (expression construction + cvxpy compilation), the solver's own time
  and the total, with a Clarabel time limit (``--naive-time-limit``). Its answer is checked in
  numpy too (largest eigenvalue of every LMI at the returned point).
* the 136-LMI case (n = 8, r = 16) end to end — model construction + synthesis + verified
  certificate — for every back end/solver of the toolbox and for naive cvxpy with Clarabel,
  CVXOPT and SCS; optionally profiled with cProfile (``--profile``).

The random systems: a nominal ``A0`` with spectral radius 1.2 (open-loop unstable), ``B0`` with
``m = max(1, n // 4)`` inputs, and vertices ``A_i = A0 + 0.03‖A0‖ E_i / √n``,
``B_i = B0 + 0.03‖B0‖ F_i / √n`` (E_i, F_i standard normal), seeded by ``(seed, n, r)``; small
enough a spread that the LMIs are feasible (the table shows each verdict).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import math
import os
import platform
import pstats
import re
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import cvxpy as cp  # noqa: E402

import tstoolbox as ts  # noqa: E402

RADIUS = 0.95
SPREAD = 0.03
NAIVE_EPS = 1e-6
FULL_N = (2, 4, 8, 12)
FULL_R = (2, 4, 8, 16, 32)
QUICK_N = (2, 4, 8)
QUICK_R = (2, 4, 8, 16)
DOC_BEGIN = "<!-- bench_lmi:begin -->"
DOC_END = "<!-- bench_lmi:end -->"


# --------------------------------------------------------------------------- systems
def random_model(n: int, r: int, seed: int = 0) -> ts.TSModel:
    """Seeded discrete-time TS model near an unstable but stabilizable nominal (distinct B_i)."""
    m = max(1, n // 4)
    rng = np.random.default_rng([seed, n, r])
    R = rng.standard_normal((n, n))
    A0 = 1.2 * R / np.max(np.abs(np.linalg.eigvals(R)))
    B0 = rng.standard_normal((n, m))
    A = A0 + SPREAD * np.linalg.norm(A0, 2) * rng.standard_normal((r, n, n)) / np.sqrt(n)
    B = B0 + SPREAD * np.linalg.norm(B0, 2) * rng.standard_normal((r, n, m)) / np.sqrt(n)
    return ts.TSModel.from_vertices(A, B, dt=0.01)


def n_lmis(r: int) -> int:
    """Region LMIs of pairwise Tanaka–Wang with distinct B_i: r diagonal + r(r−1)/2 pairs."""
    return r * (r + 1) // 2


# --------------------------------------------------------------------------- toolbox
@dataclass
class ToolboxRun:
    status: str
    total: float  # wall time of the pdc_synthesis call
    reported_total: float  # the certificate's own total_time
    solver_time: float
    build_time: float  # the certificate's build_time
    solver: str
    margin: float
    max_eig: float
    n_lmis: int  # LMIs checked (strict ones)

    @property
    def overhead(self) -> float:
        return (self.total - self.solver_time) / self.solver_time


def run_toolbox(model: ts.TSModel, **kw: object) -> ToolboxRun:
    t0 = time.perf_counter()
    design = ts.pdc_synthesis(model, region=ts.Disk(0.0, RADIUS), relaxation="tanaka-wang", **kw)
    wall = time.perf_counter() - t0
    cert = design.certificate
    status = cert.status
    if status == "feasible" and independent_max_eig(model, design) >= 0:
        status = "WRONG: certificate fails the independent check"
    return ToolboxRun(
        status=status,
        total=wall,
        reported_total=float(cert.total_time),
        solver_time=float(cert.solver_time),
        build_time=float(cert.build_time),
        solver=str(cert.solver),
        margin=float(cert.margin),
        max_eig=float(_cert_max_eig(cert)),
        n_lmis=sum(1 for c in cert.lmis if c.kind == "strict"),
    )


def tanaka_wang_blocks(model: ts.TSModel, X: np.ndarray, M: np.ndarray) -> list[np.ndarray]:
    """The pairwise disk LMIs Υ_ii and Υ_ij + Υ_ji (i < j) in numpy, written out directly."""
    A, B = model.A, model.B
    r = A.shape[0]
    out = []
    for i in range(r):
        for j in range(i, r):
            G = A[i] @ X + B[i] @ M[j] + A[j] @ X + B[j] @ M[i]
            w = 2.0
            if i == j:
                G, w = G / 2, 1.0
            out.append(np.block([[-w * RADIUS * X, G], [G.T, -w * RADIUS * X]]))
    return out


def independent_max_eig(model: ts.TSModel, design: object) -> float:
    """Largest eigenvalue of the design's LMIs rebuilt here from X and M_j = K_j X, and of −X.

    Independent of the toolbox's own certificate check; also requires every vertex closed loop
    A_i + B_i K_i to have its poles in the disk.
    """
    X, K = np.asarray(design.X), np.asarray(design.K)
    M = K @ X
    worst = max(float(np.linalg.eigvalsh(F).max()) for F in tanaka_wang_blocks(model, X, M))
    worst = max(worst, float(np.linalg.eigvalsh(-X).max()))
    poles = np.abs(np.linalg.eigvals(model.A + model.B @ K)).max()
    return worst if poles < RADIUS else max(worst, poles - RADIUS)


def _cert_max_eig(cert: object) -> float:
    """Largest eigenvalue over the rebuilt strict LMIs of the certificate."""
    strict = [c.max_eig for c in cert.lmis if c.kind == "strict"]
    return float(max(strict)) if strict else math.nan


def best_toolbox(model: ts.TSModel, repeat: int, budget: float = 10.0, **kw: object) -> ToolboxRun:
    """Best of ``repeat`` runs, stopping early once ``budget`` seconds have been spent."""
    runs = [run_toolbox(model, **kw)]
    while len(runs) < repeat and sum(r.total for r in runs) < budget:
        runs.append(run_toolbox(model, **kw))
    return min(runs, key=lambda r: r.total)


# --------------------------------------------------------------------------- naive cvxpy
@dataclass
class NaiveRun:
    status: str  # cvxpy's status
    verified: bool  # every LMI negative definite at the returned point (numpy eigenvalues)
    max_eig: float
    expr_time: float  # building the cvxpy expressions and constraints
    compile_time: float  # cvxpy's canonicalization (prob.compilation_time)
    solver_time: float  # the solver's own report
    total: float  # expressions + prob.solve()
    timed_out: bool

    @property
    def build(self) -> float:
        return self.expr_time + self.compile_time


def run_naive(model: ts.TSModel, solver: str = "CLARABEL", time_limit: float = 60.0) -> NaiveRun:
    """The LMIs written the obvious way: one cvxpy constraint per LMI."""
    A, B = model.A, model.B
    r, n, _ = A.shape
    m = B.shape[2]
    t0 = time.perf_counter()
    X = cp.Variable((n, n), symmetric=True)
    M = [cp.Variable((m, n)) for _ in range(r)]
    cons = [X >> np.eye(n)]
    for i in range(r):
        for j in range(i, r):
            # Υ_ij + Υ_ji for the disk |z| < ρ: [[-2ρX, G], [Gᵀ, -2ρX]] ≺ 0, G = G_ij + G_ji
            G = A[i] @ X + B[i] @ M[j] + A[j] @ X + B[j] @ M[i]
            if i == j:
                G = G / 2
                w = 1.0
            else:
                w = 2.0
            blk = cp.bmat([[-w * RADIUS * X, G], [G.T, -w * RADIUS * X]])
            cons.append(blk << -NAIVE_EPS * np.eye(2 * n))
    prob = cp.Problem(cp.Minimize(0), cons)
    expr_time = time.perf_counter() - t0
    opts: dict[str, object] = {}
    if solver == "CLARABEL":
        opts["time_limit"] = float(time_limit)
    elif solver == "SCS":
        opts["time_limit_secs"] = float(time_limit)
    t_call = time.perf_counter()
    try:
        prob.solve(solver=solver, **opts)
        status = str(prob.status)
    except cp.error.SolverError as exc:
        status = f"error: {exc}"
    total = time.perf_counter() - t0
    call = time.perf_counter() - t_call
    stats = prob.solver_stats
    compile_time = float(prob.compilation_time or 0.0)
    if stats is not None and stats.solve_time:
        solver_time = float(stats.solve_time)
    else:  # cvxpy reports no solve time for CVXOPT: the solve call minus the compilation
        solver_time = call - compile_time
    verified, worst = False, math.nan
    if X.value is not None and all(v.value is not None for v in M):
        Xv = 0.5 * (X.value + X.value.T)
        Mv = np.stack([v.value for v in M])
        worst = max(float(np.linalg.eigvalsh(F).max()) for F in tanaka_wang_blocks(model, Xv, Mv))
        worst = max(worst, float(np.linalg.eigvalsh(-Xv).max()))
        verified = worst < 0
    timed_out = total >= time_limit or "limit" in status.lower()
    return NaiveRun(status, verified, worst, expr_time, compile_time, solver_time, total, timed_out)


# --------------------------------------------------------------------------- reporting
def machine_info() -> dict[str, object]:
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import clarabel
    import cvxopt
    import scipy

    try:
        import picos

        picos_v = picos.__version__
    except ImportError:  # pragma: no cover
        picos_v = "absent"
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "cvxpy": cp.__version__,
        "clarabel": clarabel.__version__,
        "cvxopt": cvxopt.__version__,
        "picos": picos_v,
        "platform": platform.platform(),
    }


def fmt(x: float, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if x >= 100:
        return f"{x:.0f}"
    return f"{x:.{digits}g}"


def grid_table(rows: list[dict[str, object]]) -> str:
    head = (
        "| n | r | region LMIs | toolbox verdict | toolbox total [s] | solver's own [s] | build + check "
        "[s] | overhead (total−solver)/solver | naive verdict | naive build [s] | naive solver's "
        "own [s] | naive total [s] | naive/toolbox total |\n"
        "|---:|---:|---:|---|---:|---:|---:|---:|---|---:|---:|---:|---:|\n"
    )
    lines = []
    for row in rows:
        tb, nv = row["toolbox"], row.get("naive")
        if nv is None:
            nv_cells = "not run | – | – | – | –"
        else:
            st = "verified" if nv["verified"] else f"not verified ({nv['status']})"
            if nv["timed_out"]:
                st = "time limit"
            total = f"> {fmt(nv['total'])}" if nv["timed_out"] else fmt(nv["total"])
            ratio = nv["total"] / tb["total"]
            ratio_s = f"> {ratio:.1f}×" if nv["timed_out"] else f"{ratio:.1f}×"
            nv_cells = (
                f"{st} | {fmt(nv['expr_time'] + nv['compile_time'])} | {fmt(nv['solver_time'])} "
                f"| {total} | {ratio_s}"
            )
        ov = (tb["total"] - tb["solver_time"]) / tb["solver_time"]
        lines.append(
            f"| {row['n']} | {row['r']} | {row['lmis']} | {tb['status']} | {fmt(tb['total'])} | "
            f"{fmt(tb['solver_time'])} | {fmt(tb['total'] - tb['solver_time'])} | {ov:.2f} | "
            f"{nv_cells} |"
        )
    return head + "\n".join(lines) + "\n"


def case_table(rows: list[dict[str, object]]) -> str:
    head = (
        "| formulation | solver | verdict | end to end [s] | solver's own [s] | "
        "overhead (total−solver)/solver |\n|---|---|---|---:|---:|---:|\n"
    )
    out = []
    for row in rows:
        ov = (
            (row["total"] - row["solver_time"]) / row["solver_time"]
            if row["solver_time"]
            else math.nan
        )
        out.append(
            f"| {row['formulation']} | {row['solver']} | {row['verdict']} | {fmt(row['total'])} | "
            f"{fmt(row['solver_time'])} | {fmt(ov, 2)} |"
        )
    return head + "\n".join(out) + "\n"


# --------------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help=f"n in {QUICK_N}, r in {QUICK_R}")
    ap.add_argument("--n", type=int, nargs="+", help="state dimensions (overrides the grid)")
    ap.add_argument("--r", type=int, nargs="+", help="vertex counts (overrides the grid)")
    ap.add_argument("--repeat", type=int, default=3, help="toolbox runs per case (best kept)")
    ap.add_argument(
        "--naive-time-limit",
        type=float,
        default=None,
        help="Clarabel time limit for the naive formulation [s] (default 60, quick 20)",
    )
    ap.add_argument("--no-naive", action="store_true", help="skip the naive cvxpy runs")
    ap.add_argument("--no-case", action="store_true", help="skip the 136-LMI case")
    ap.add_argument("--profile", action="store_true", help="cProfile the 136-LMI case")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, help="also write the raw results here")
    ap.add_argument(
        "--write-doc",
        type=Path,
        help="replace the generated block of the 'LMI solve' section of this file",
    )
    args = ap.parse_args(argv)

    ns = tuple(args.n) if args.n else (QUICK_N if args.quick else FULL_N)
    rs = tuple(args.r) if args.r else (QUICK_R if args.quick else FULL_R)
    limit = (
        args.naive_time_limit
        if args.naive_time_limit is not None
        else (20.0 if args.quick else 60.0)
    )
    command = "python benchmarks/bench_lmi.py " + " ".join(
        shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:])
    )
    info = machine_info()
    load0 = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    print(f"# {command}\n# {info['cpu']}, {info['cores']} cores, load {load0}", flush=True)

    # warm-up: imports, solver first-call costs
    best_toolbox(random_model(2, 2, args.seed), 1)
    if not args.no_naive:
        run_naive(random_model(2, 2, args.seed), time_limit=limit)

    rows: list[dict[str, object]] = []
    for n in ns:
        for r in rs:
            model = random_model(n, r, args.seed)
            tb = best_toolbox(model, args.repeat)
            row: dict[str, object] = {"n": n, "r": r, "lmis": n_lmis(r), "toolbox": asdict(tb)}
            line = (
                f"n={n:2d} r={r:2d} LMIs={n_lmis(r):3d}  toolbox {tb.status:10s} total "
                f"{tb.total:8.3f} s solver {tb.solver_time:8.3f} s overhead {tb.overhead:5.2f}"
            )
            if not args.no_naive:
                nv = run_naive(model, time_limit=limit)
                row["naive"] = asdict(nv)
                line += (
                    f" | naive {('verified' if nv.verified else nv.status):10s} total "
                    f"{nv.total:8.3f} s solver {nv.solver_time:8.3f} s  ratio {nv.total / tb.total:6.1f}"
                )
            print(line, flush=True)
            rows.append(row)

    case_rows: list[dict[str, object]] = []
    profile_text = ""
    if not args.no_case:
        n, r = 8, 16
        case_limit = max(limit, 60.0)
        combos = [
            ("tstoolbox", "auto", {}),
            ("tstoolbox", "native/clarabel", {"backend": "native", "solver": "clarabel"}),
        ]
        if not args.quick:
            combos += [
                ("tstoolbox", "native/cvxopt", {"backend": "native", "solver": "cvxopt"}),
                ("tstoolbox", "cvxpy/clarabel", {"backend": "cvxpy", "solver": "clarabel"}),
                (
                    "tstoolbox",
                    "cvxpy/scs",
                    {
                        "backend": "cvxpy",
                        "solver": "scs",
                        "solver_settings": {"time_limit_secs": case_limit},
                    },
                ),
                ("tstoolbox", "cvxpy/cvxopt", {"backend": "cvxpy", "solver": "cvxopt"}),
                ("tstoolbox", "picos/cvxopt", {"backend": "picos", "solver": "cvxopt"}),
            ]
        for formulation, label, kw in combos:
            times = []
            for _ in range(args.repeat if label in ("auto", "native/clarabel") else 1):
                t0 = time.perf_counter()
                model = random_model(n, r, args.seed)  # end to end: from the vertex matrices
                try:
                    res = run_toolbox(model, **kw)
                except ts.TSToolboxError as exc:
                    print(f"136-LMI case {label}: {type(exc).__name__}: {exc}", flush=True)
                    res = None
                    break
                times.append((time.perf_counter() - t0, res))
            if res is None:
                continue
            total, res = min(times, key=lambda x: x[0])
            case_rows.append(
                {
                    "formulation": formulation,
                    "solver": f"{label} → {res.solver}" if label == "auto" else label,
                    "verdict": res.status
                    + (
                        f" (margin {res.margin:.1e}, max eig {res.max_eig:.2e})"
                        if res.status == "feasible"
                        else ""
                    ),
                    "total": total,
                    "solver_time": res.solver_time,
                }
            )
            print(
                f"136-LMI case {label:16s} {res.status:10s} end-to-end {total:7.3f} s "
                f"solver {res.solver_time:7.3f} s",
                flush=True,
            )
        if not args.no_naive:
            for solver in ("CLARABEL", "CVXOPT", "SCS"):
                t0 = time.perf_counter()
                model = random_model(n, r, args.seed)
                nv = run_naive(model, solver=solver, time_limit=case_limit)
                total = time.perf_counter() - t0
                case_rows.append(
                    {
                        "formulation": "naive cvxpy",
                        "solver": solver.lower(),
                        "verdict": (
                            "verified"
                            if nv.verified
                            else f"not verified ({nv.status}, max eig {nv.max_eig:.1e})"
                        ),
                        "total": total,
                        "solver_time": nv.solver_time,
                    }
                )
                print(
                    f"136-LMI case naive {solver:10s} {nv.status:10s} verified={nv.verified} "
                    f"end-to-end {total:7.3f} s solver {nv.solver_time:7.3f} s",
                    flush=True,
                )
        if args.profile:
            model = random_model(n, r, args.seed)
            pr = cProfile.Profile()
            pr.enable()
            ts.pdc_synthesis(model, region=ts.Disk(0.0, RADIUS), relaxation="tanaka-wang")
            pr.disable()
            buf = io.StringIO()
            pstats.Stats(pr, stream=buf).sort_stats("cumulative").print_stats(25)
            profile_text = buf.getvalue()
            print(profile_text)

    load1 = os.getloadavg()
    result = {
        "command": command,
        "started": started,
        "machine": info,
        "load_start": load0,
        "load_end": load1,
        "grid": rows,
        "case_136": case_rows,
        "naive_time_limit": limit,
    }
    if args.json:
        args.json.write_text(json.dumps(result, indent=2, default=str))
    block = render_block(result)
    print(block)
    if args.write_doc:
        write_doc(args.write_doc, block)
        print(f"wrote the generated block of the 'LMI solve' section of {args.write_doc}")
    return 0


def render_block(res: dict[str, object]) -> str:
    m = res["machine"]
    lines = [
        DOC_BEGIN,
        f"Generated by `{res['command']}` on {res['started']}: {m['cpu']}, {m['cores']} cores, "
        f"Python {m['python']}, numpy {m['numpy']}, cvxpy {m['cvxpy']}, Clarabel {m['clarabel']}, "
        f"CVXOPT {m['cvxopt']}, picos {m['picos']}. Load average (1, 5, 15 min) "
        f"{tuple(round(x, 2) for x in res['load_start'])} at the start and "
        f"{tuple(round(x, 2) for x in res['load_end'])} at the end.",
        "",
    ]
    if res["grid"]:
        lines += [
            "**Grid** (pairwise Tanaka–Wang, distinct B_i, disk |z| < 0.95; toolbox best of "
            f"the repeats; naive cvxpy+Clarabel once, time limit {res['naive_time_limit']:g} s):",
            "",
            grid_table(res["grid"]),
        ]
    if res["case_136"]:
        lines += [
            "**The 136-LMI case** (n = 8, r = 16, end to end from the vertex matrices):",
            "",
            case_table(res["case_136"]),
        ]
    lines.append(DOC_END)
    return "\n".join(lines)


def write_doc(path: Path, block: str) -> None:
    text = path.read_text(encoding="utf-8") if path.exists() else "# Performance\n"
    if DOC_BEGIN in text and DOC_END in text:
        pat = re.compile(re.escape(DOC_BEGIN) + ".*?" + re.escape(DOC_END), re.S)
        text = pat.sub(lambda _: block, text, count=1)
    elif "## LMI solve" in text:
        head, tail = text.split("## LMI solve", 1)
        nxt = tail.find("\n## ")
        section = tail if nxt < 0 else tail[:nxt]
        rest = "" if nxt < 0 else tail[nxt:]
        text = head + "## LMI solve" + section.rstrip() + "\n\n" + block + "\n" + rest
    else:
        text = text.rstrip() + "\n\n## LMI solve\n\n" + block + "\n"
    path.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    raise SystemExit(main())
