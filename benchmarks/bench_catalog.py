"""Benchmarks of the design catalog (issue 11): H∞, observers, decay rate, domains.

Times each new problem on random stabilizable TS models (seeded), reports the number of
feasibility solves of the certified bisection, and compares the H∞ bisection against a
baseline run in the same process: one cvxpy SDP that minimizes γ directly (γ a decision
variable of the bounded real lemma, solved by Clarabel, *not* re-checked).

    python benchmarks/bench_catalog.py            # the table of docs/performance.md
    python benchmarks/bench_catalog.py --quick    # smaller grid (about a minute)

Timings on the shared 2-core machine are noisy (other jobs run); ratios within one run are the
meaningful numbers.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import tstoolbox as ts


def random_model(n: int, r: int, seed: int, discrete: bool = False) -> ts.TSModel:
    rng = np.random.default_rng(seed)
    A0 = rng.normal(size=(n, n)) / np.sqrt(n)
    A = np.stack([A0 + 0.3 * rng.normal(size=(n, n)) / np.sqrt(n) for _ in range(r)])
    B0 = rng.normal(size=(n, 1))
    B = np.stack([B0 * (1 + 0.2 * rng.uniform(-1, 1)) for _ in range(r)])
    if discrete:
        dt = 0.05
        return ts.TSModel.from_vertices(np.eye(n) + dt * A, dt * B, dt=dt)
    return ts.TSModel.from_vertices(A, B)


def cvxpy_hinf(model: ts.TSModel, Bw: np.ndarray, Cz: np.ndarray, Dzu: np.ndarray) -> float:
    """Baseline: min γ s.t. the Tanaka–Wang BRL LMIs (continuous), γ a variable (cvxpy), with
    X ⪯ 1e4 I and ‖M_j‖ bounded (without bounds Clarabel fails on the cheap-control limit);
    nan when the solver fails. The answer is not re-checked."""
    import cvxpy as cp

    n, m, r = model.n_states, model.n_inputs, model.n_vertices
    X = cp.Variable((n, n), symmetric=True)
    Ms = [cp.Variable((m, n)) for _ in range(r)]
    g = cp.Variable()
    nw, nz = Bw.shape[1], Cz.shape[0]
    eps = 1e-7
    cons = [X >> eps * np.eye(n)]

    def ups(i: int, j: int):
        GX = model.A[i] @ X + model.B[i] @ Ms[j]
        CX = Cz @ X + Dzu @ Ms[j]
        return cp.bmat([[GX + GX.T, Bw, CX.T], [Bw.T, -g * np.eye(nw), np.zeros((nw, nz))],
                        [CX, np.zeros((nz, nw)), -g * np.eye(nz)]])

    mb = 1e3 * max(1.0, float(np.linalg.norm(model.A, 2, axis=(1, 2)).max())
                   / float(np.linalg.norm(model.B, 2, axis=(1, 2)).max()))
    cons += [X << 1e4 * np.eye(n)] + [cp.sigma_max(Mj) <= mb * 1e4 for Mj in Ms]
    size = n + nw + nz
    for i in range(r):
        cons.append(ups(i, i) << -eps * np.eye(size))
        for j in range(i + 1, r):
            S = ups(i, j) + ups(j, i)
            cons.append(0.5 * (S + S.T) << -eps * np.eye(size))
    try:
        cp.Problem(cp.Minimize(g), cons).solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return float("nan")
    return float("nan") if g.value is None else float(g.value)


def timed(fn, *args, **kwargs):
    t = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t


def stabilizable_model(n: int, r: int) -> ts.TSModel:
    """The first seeded random model that PDC synthesis can stabilize (pairwise conditions)."""
    for seed in range(100):
        model = random_model(n, r, seed=1000 * n + 10 * r + seed)
        if ts.pdc_synthesis(model, max_gain=100.0).status == "feasible":
            return model
    raise RuntimeError(f"no stabilizable random model for n={n}, r={r}")


def row(problem, n, r, ns, t, result, baseline=""):
    print(f"| {problem} | {n} | {r} | {ns} | {t:.2f} | {1e3 * t / max(ns, 1):.0f} | {result} | "
          f"{baseline} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    grid = [(2, 2), (4, 4)] if args.quick else [(2, 2), (4, 4), (6, 8), (8, 4)]
    print("| problem | n | r | solves | time [s] | per solve [ms] | result | baseline |")
    print("|---|---:|---:|---:|---:|---:|---|---|")
    ts.pdc_synthesis(random_model(2, 2, 0))  # warm-up (imports, first-solve start-up)
    for n, r in grid:
        model = stabilizable_model(n, r)
        rng = np.random.default_rng(1)
        Bw = rng.normal(size=(n, 1))
        Cz = np.vstack([np.eye(n)[:1], np.zeros((1, n))])
        Dzu = np.vstack([np.zeros((1, 1)), [[0.1]]])
        res, t = timed(ts.hinf_synthesis, model, Bw=Bw, Cz=Cz, Dzu=Dzu, gamma_rtol=1e-3)
        g0, tb = timed(cvxpy_hinf, model, Bw, Cz, Dzu)
        row("hinf_synthesis", n, r, res.bracket.n_solves, t,
            f"γ = {res.gamma:.4g} ({res.status}, bracket rel. width "
            f"{(res.gamma - res.gamma_lower) / res.gamma:.1e})",
            f"cvxpy min γ = {g0:.4g} in {tb:.2f} s (time ratio {t / tb:.2f})")
        if res.K is not None:
            ana, t = timed(ts.hinf_analysis, model, np.asarray(res.K), Bw=Bw, Cz=Cz, Dzu=Dzu,
                           gamma_rtol=1e-3)
            row("hinf_analysis (designed K)", n, r, ana.bracket.n_solves, t,
                f"γ = {ana.gamma:.4g} ({ana.status}; ‖K‖ = "
                f"{np.linalg.norm(res.K, 2, axis=(1, 2)).max():.3g})")
        cap, t = timed(ts.hinf_synthesis, model, Bw=Bw, Cz=Cz, Dzu=Dzu, gamma_rtol=1e-3,
                       max_gain=200.0)
        row("hinf_synthesis (‖K‖ ≤ 200)", n, r, cap.bracket.n_solves, t,
            f"γ = {cap.gamma:.4g} ({cap.status})")
        if cap.K is not None:
            ana, t = timed(ts.hinf_analysis, model, np.asarray(cap.K), Bw=Bw, Cz=Cz, Dzu=Dzu,
                           gamma_rtol=1e-3)
            row("hinf_analysis (those K)", n, r, ana.bracket.n_solves, t,
                f"γ = {ana.gamma:.4g} ({ana.status})")
        obs, t = timed(ts.observer_synthesis, model, np.eye(n)[: max(1, n // 2)], decay_rate=0.5)
        row(f"observer_synthesis (p = {max(1, n // 2)})", n, r, 1, t, obs.status)
        dec, t = timed(ts.max_decay_rate, model, synthesis={"max_gain": 100.0}, rtol=1e-3)
        row("max_decay_rate (synthesis, ‖K‖ ≤ 100)", n, r, dec.bracket.n_solves, t,
            f"α = {dec.decay_rate:.4g}")
        dom, t = timed(ts.domain_synthesis, model, [(-1.0, 1.0)] * n, input_bound=10.0,
                       rtol=1e-2)
        row("domain_synthesis (‖u‖ ≤ 10)", n, r, dom.bracket.n_solves, t,
            f"s = {dom.scale:.4g} ({dom.status})")


if __name__ == "__main__":
    main()
