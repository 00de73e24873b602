"""Closed-loop simulation: vectorized RK4 vs solve_ivp for batches of initial states.

The plant is the pendubot's full nonlinear model (9 states, 2 inputs) under the paper's PDC,
sampled at 10 ms with a zero-order hold, 5 s per run. Compared, in one process:

- ``tstoolbox.simulate`` with fixed-step RK4 (``n_sub`` steps per sample, vectorized over the
  batch) and with ``method="solve_ivp"`` (RK45 on the whole batch as one ODE, restarted at
  every sample);
- the naive user loop: one ``solve_ivp`` per initial state and per sample;
- the pendubot's own vectorized RK4 loop (``pendubot.simulate_plant``), the baseline the
  toolbox's general loop replaces.

Accuracy is the largest state difference from a reference run (RK4 with 40 steps per sample).

Times are CPU seconds of this process (``time.process_time``) with one BLAS thread.

Run: ``python benchmarks/bench_simulate.py`` (a few minutes; ``--quick``: under a minute).
"""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "cases")]

import pendubot  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import tstoolbox as ts  # noqa: E402


def best_of(fn, repeat: int) -> tuple[float, object]:
    """Best CPU time (process_time, one BLAS thread) of ``repeat`` runs: on a machine shared
    with other jobs it varies far less than the wall clock."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def per_run(f, pdc, x0: np.ndarray, T: float, Ts: float = 0.01) -> None:
    """The naive loop: one solve_ivp per initial state and per sample, input held."""
    for s0 in x0:
        s = s0.copy()
        for _k in range(round(T / Ts)):
            u = pdc(s)
            s = solve_ivp(partial(held, f, u), (0, Ts), s, rtol=1e-8, atol=1e-10).y[:, -1]


def held(f, u: np.ndarray, t: float, y: np.ndarray) -> np.ndarray:
    return f(y, u)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small batches, 1 s runs")
    args = ap.parse_args()
    T = 1.0 if args.quick else 5.0
    sizes = [1, 10, 100] if args.quick else [1, 10, 100, 1000]
    repeat = 1 if args.quick else 2

    design = pendubot.paper_design()
    params = pendubot.Parameters()
    old = pendubot.PDC(design.K, design.model)
    pdc = ts.PDCController(
        design.model, design.K, state_index=range(8), n_measured=9,
        premise_fn=lambda y: np.stack([np.cos(y[..., 8]), np.sin(y[..., 8])], axis=-1),
    )

    def f(s, u):  # the public, validating right-hand side, as a user would call it
        return pendubot.plant_rhs(s, u, params)

    from pendubot.plant import _constants, _rhs

    consts = _constants(params)

    def f_lean(s, u):  # the unchecked kernel the pendubot's own loop calls
        return _rhs(s, u, consts)

    rng = np.random.default_rng(0)
    print(f"pendubot plant, PDC at 10 ms (ZOH), T = {T:g} s; best of {repeat}; CPU seconds")
    print(f"{'N':>5} {'rk4 n_sub=5':>12} {'err':>8} {'rk4 lean f':>11} {'solve_ivp':>10} {'err':>8} "
          f"{'ivp per run':>12} {'pendubot rk4':>13}")
    for N in sizes:
        x0 = pendubot.initial_state(
            theta1=rng.uniform(-0.15, 0.15, N), theta2=rng.uniform(-0.15, 0.15, N),
            theta3=rng.uniform(-np.pi, np.pi, N),
        )
        ref = ts.simulate(f, pdc, x0, T=T, n_sub=40).x
        t_rk4, r_rk4 = best_of(partial(ts.simulate, f, pdc, x0, T=T, n_sub=5), repeat)
        t_lean, _ = best_of(partial(ts.simulate, f_lean, pdc, x0, T=T, n_sub=5), repeat)
        t_ivp, r_ivp = best_of(
            partial(ts.simulate, f, pdc, x0, T=T, method="solve_ivp", rtol=1e-8, atol=1e-10), repeat
        )
        t_old, _ = best_of(partial(pendubot.simulate_plant, old, x0, T=T), repeat)
        e_rk4 = np.abs(r_rk4.x - ref).max()  # type: ignore[union-attr]
        e_ivp = np.abs(r_ivp.x - ref).max()  # type: ignore[union-attr]
        if N <= 10:
            t_naive, _ = best_of(partial(per_run, f, pdc, x0, T), 1)
            naive = f"{t_naive:12.3f}"
        else:
            naive = f"{'-':>12}"
        print(f"{N:5d} {t_rk4:12.3f} {e_rk4:8.1e} {t_lean:11.3f} {t_ivp:10.3f} {e_ivp:8.1e} {naive} "
              f"{t_old:13.3f}", flush=True)


def step_size_table(repeat: int) -> None:
    """CPU time and error against a fine reference for step choices, on two more plants:
    the ball and beam of examples/ball_and_beam_closed_loop.py (20 ms, slow dynamics) and the
    pendubot's Figure 4 velocity scheme (an inner lag of τ = 2 ms inside 10 ms samples)."""
    import contextlib
    import io
    import os
    import runpy
    import tempfile

    here = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
        os.chdir(tmp)  # the example saves its figures in the working directory
        try:
            ex = runpy.run_path(str(ROOT / "examples" / "ball_and_beam_closed_loop.py"), run_name="bench")
        finally:
            os.chdir(here)
    plant, pdc, x0 = ex["plant"], ex["pdc"], ex["x0"]
    ref = ts.simulate(plant, pdc, x0, T=8.0, n_sub=40).x
    print("\nball and beam, N = 200, T = 8 s, dt = 20 ms; CPU seconds, max error vs RK4 n_sub=40")
    for label, kw in [
        ("rk4 n_sub=10 (default)", {}),
        ("rk4 n_sub=2", {"n_sub": 2}),
        ("solve_ivp rtol=1e-8", {"method": "solve_ivp", "rtol": 1e-8, "atol": 1e-10}),
    ]:
        t, r = best_of(partial(ts.simulate, plant, pdc, x0, T=8.0, **kw), repeat)
        print(f"  {label:24s} {t:6.2f}  {np.abs(r.x - ref).max():.1e}")  # type: ignore[union-attr]

    design, params = pendubot.paper_design(), pendubot.Parameters()
    from pendubot.plant import _constants, _rhs

    consts = _constants(params)
    P = ts.PDCController(
        design.model, design.K, state_index=range(8), n_measured=9,
        premise_fn=lambda y: np.stack([np.cos(y[..., 8]), np.sin(y[..., 8])], axis=-1),
    )
    rng = np.random.default_rng(0)
    X0 = pendubot.initial_state(
        theta1=rng.uniform(-0.15, 0.15, 100), theta2=rng.uniform(-0.15, 0.15, 100),
        theta3=rng.uniform(-3, 3, 100),
    )
    Ts, tau = 0.01, 0.002

    def f(s, u):
        return _rhs(s, u, consts)

    def lag(u, s, x):
        return (Ts * u / tau) * np.exp(-s / tau)

    ref = ts.simulate(f, P, X0, T=2.0, n_sub=80, actuator=lag).x
    print("pendubot, Figure 4 velocity scheme (τ = 2 ms), N = 100, T = 2 s; vs RK4 n_sub=80")
    for label, kw in [
        ("rk4 n_sub=10", {"n_sub": 10}),
        ("rk4 n_sub=20", {"n_sub": 20}),
        ("solve_ivp rtol=1e-8", {"method": "solve_ivp", "rtol": 1e-8, "atol": 1e-10}),
    ]:
        t, r = best_of(partial(ts.simulate, f, P, X0, T=2.0, actuator=lag, **kw), repeat)
        print(f"  {label:24s} {t:6.2f}  {np.abs(r.x - ref).max():.1e}")  # type: ignore[union-attr]


if __name__ == "__main__":
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        main()
        step_size_table(1 if "--quick" in sys.argv else 2)
