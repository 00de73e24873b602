"""Closed-loop simulations: Figure 3 scenario, TS vs nonlinear plant, integrator, Figure 4 scheme."""

from __future__ import annotations

import numpy as np
import pendubot
import pytest
from pendubot import initial_state, rk4_hold, simulate_plant, simulate_ts, track_lemniscate
from pendubot.plant import plant_rhs
from scipy.integrate import solve_ivp

import tstoolbox

LIM = np.deg2rad(10.0)


@pytest.fixture(scope="module")
def fig3(design: pendubot.PaperDesign, pdc: pendubot.PDC) -> dict[str, pendubot.Simulation]:
    x0 = initial_state()  # θ1 = θ2 = 0.15 rad, θ3 = π/4
    kw = {"T": 5.0, "noise_std": 10.0, "seed": 0}
    return {
        "ts": simulate_ts(design.model, pdc, x0, **kw),
        "plant": simulate_plant(pdc, x0, **kw),
        "velocity": simulate_plant(pdc, x0, scheme="velocity", tau=0.002, **kw),
    }


@pytest.mark.parametrize("run", ["ts", "plant", "velocity"])
def test_figure3_scenario(fig3: dict[str, pendubot.Simulation], run: str) -> None:
    sim = fig3[run]
    th1, th2 = sim.signal("theta1")[0], sim.signal("theta2")[0]
    after = sim.t >= 0.25
    # The pendulum never leaves ±10°, and after the first quarter second neither angle does …
    assert np.abs(th2).max() <= LIM
    assert np.abs(th1[after]).max() <= LIM and np.abs(th2[after]).max() <= LIM
    # … and both settle (noise σ = 10 rad/s² keeps them within a fraction of a degree).
    assert np.abs(sim.states[0, -100:, 2:4]).max() < np.deg2rad(0.5)
    # The cart pitch does overshoot 10° early on (contrary to the paper's claim): to catch a
    # forward-leaning pendulum the pivot must accelerate forward, and since r + 2 L1 σ3 < 0
    # this requires α < 0 first, which pitches the cart further forward (see errata.md).
    assert sim.u[0, 0, 0] < 0 and th1[1] > th1[0]
    assert np.abs(th1).max() > LIM


def test_rk4_matches_solve_ivp_over_one_sample() -> None:
    rng = np.random.default_rng(5)
    s0 = np.zeros(9)
    s0[2:4] = rng.uniform(-0.3, 0.3, 2)
    s0[4:8] = rng.uniform(-2, 2, 4)
    s0[8] = 0.7
    a = np.array([30.0, -12.0])
    sol = solve_ivp(lambda t, s: plant_rhs(s, a), (0, 0.01), s0, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(rk4_hold(s0, a, 0.01), sol.y[:, -1], rtol=1e-9, atol=1e-11)


def test_ts_model_is_the_linearization_of_the_plant(design: pendubot.PaperDesign, pdc: pendubot.PDC) -> None:
    x0 = initial_state(theta1=0.004, theta2=-0.003, theta3=2.0, x=0.01)
    a = simulate_ts(design.model, pdc, x0, T=2.0)
    b = simulate_plant(pdc, x0, T=2.0)
    scale = np.abs(a.states[0]).max(axis=0) + 1e-12
    assert (np.abs(a.states[0] - b.states[0]).max(axis=0) / scale).max() < 1e-3


def test_runs_are_vectorized_over_initial_conditions(design: pendubot.PaperDesign, pdc: pendubot.PDC) -> None:
    x0 = initial_state(theta1=[0.05, -0.1, 0.02], theta2=[0.0, 0.05, -0.08], theta3=[0.0, 1.0, -2.5])
    batch = simulate_plant(pdc, x0, T=0.5)
    for i in range(3):
        single = simulate_plant(pdc, x0[i], T=0.5)
        np.testing.assert_allclose(batch.states[i], single.states[0], rtol=1e-12, atol=1e-15)
    ts_batch = simulate_ts(design.model, pdc, x0, T=0.5)
    np.testing.assert_allclose(ts_batch.states[1], simulate_ts(design.model, pdc, x0[1], T=0.5).states[0], atol=1e-15)


def test_velocity_scheme_is_first_order_lag(pdc: pendubot.PDC) -> None:
    """One sample of Figure 4: ω[k+1] = ω[k] + Ts α (1 − e^{−Ts/τ}) exactly, for each wheel."""
    tau, Ts = 0.004, 0.01
    x0 = initial_state(theta1=0.02, theta2=0.01, omega_R=1.0, omega_L=-0.5)
    sim = simulate_plant(pdc, x0, T=Ts, scheme="velocity", tau=tau, n_sub=200)
    alpha = sim.u[0, 0]
    expected = x0[4:6] + Ts * alpha * (1 - np.exp(-Ts / tau))
    np.testing.assert_allclose(sim.states[0, 1, 4:6], expected, rtol=1e-9)  # RK4 error ~ h⁴


def test_tracking_short_run(pdc: pendubot.PDC) -> None:
    res = track_lemniscate(pdc, T=10.0, noise_std=10.0)
    st = res.stats
    assert st.peak_theta1 < np.deg2rad(5) and st.peak_theta2 < np.deg2rad(5)
    assert st.max_ex < 0.1 and st.max_ey < 0.1
    assert st.rms_ex == pytest.approx(np.sqrt(np.mean(res.error_x**2)))
    # The reference is the displaced point of a robot whose axle runs on the path.
    p = pendubot.Parameters()
    np.testing.assert_allclose(np.hypot(res.x_ref - res.ref.x, res.y_ref - res.ref.y), p.P)


def test_simulation_input_errors(design: pendubot.PaperDesign, pdc: pendubot.PDC) -> None:
    with pytest.raises(tstoolbox.TSToolboxError, match=r"x0 must have shape \(9,\)"):
        simulate_plant(pdc, np.zeros(8))
    with pytest.raises(tstoolbox.TSToolboxError, match="multiple of Ts"):
        simulate_ts(design.model, pdc, initial_state(), T=0.015)
    with pytest.raises(tstoolbox.TSToolboxError, match="scheme"):
        simulate_plant(pdc, initial_state(), scheme="torque")
    with pytest.raises(tstoolbox.TSToolboxError, match="unknown state names"):
        initial_state(theta4=0.1)
