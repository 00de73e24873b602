"""The pendubot case study runs on the toolbox's closed loop: `pendubot.PDC` is a
`tstoolbox.PDCController` and `pendubot.simulate_plant` / `simulate_ts` are `tstoolbox.simulate`
runs. Checked here against plain reference loops written independently of both (the plant's own
fixed-step RK4 `pendubot.plant.rk4_hold`, the vertex formula of the law, the TS map)."""

from __future__ import annotations

import numpy as np
import pendubot
import pytest
from pendubot.plant import rk4_hold

import tstoolbox as ts


@pytest.fixture(scope="module")
def setup():
    design = pendubot.paper_design()
    pdc = pendubot.PDC(design.K, design.model)
    x0 = pendubot.initial_state(theta1=[0.15, -0.1, 0.05], theta2=[0.15, 0.1, 0.0], theta3=[np.pi / 4, 2.0, -1.0])
    return design, pdc, x0


def _vertex_law(design, x, th):
    """u = Σ_j h_j(cos θ3, sin θ3) K_j x from the vertex order of pendubot.ts_model (h1..h4 at
    the corners (c, s) = (−1,−1), (−1,1), (1,−1), (1,1)), written out by hand."""
    c, s = np.cos(th), np.sin(th)
    w0c, w1c = (1 - c) / 2, (1 + c) / 2
    w0s, w1s = (1 - s) / 2, (1 + s) / 2
    h = np.stack([w0c * w0s, w0c * w1s, w1c * w0s, w1c * w1s], axis=-1)
    return np.einsum("nr,rij,nj->ni", h, design.K, x)


def test_pdc_is_a_toolbox_controller_with_the_papers_law(setup):
    design, pdc, x0 = setup
    assert isinstance(pdc, ts.PDCController) and pdc.n_measured == 9 and pdc.dt == design.model.dt
    want = _vertex_law(design, x0[:, :8], x0[:, 8])
    np.testing.assert_allclose(pdc(x0[:, :8], x0[:, 8]), want, atol=1e-9)
    np.testing.assert_allclose(pdc(x0), want, atol=1e-9)  # the plant vector, θ3 last
    np.testing.assert_allclose(pdc.gain_at(x0[:, 8]) @ np.ones(8), _vertex_law(design, np.ones((3, 8)), x0[:, 8]), atol=1e-9)
    with pytest.raises(ts.InvalidInputError, match=r"\(\.\.\., 8\)"):
        pdc(np.ones((3, 7)), np.zeros(3))


def _reference_plant(design, x0, T, Ts=0.01, scheme="acceleration", tau=0.002, n_sub=5):
    s = x0.copy()
    out = [s]
    for _k in range(round(T / Ts)):
        u = _vertex_law(design, s[:, :8], s[:, 8])
        if scheme == "acceleration":
            s = rk4_hold(s, u, Ts, n_sub=n_sub)
        else:
            jump = Ts * u / tau
            s = rk4_hold(s, lambda _st, t, jump=jump: jump * np.exp(-t / tau), Ts, n_sub=n_sub)
        out.append(s)
    return np.stack(out, axis=1)


def test_plant_runs_match_a_reference_loop_in_both_actuation_schemes(setup):
    design, pdc, x0 = setup
    sim = pendubot.simulate_plant(pdc, x0, T=0.5)
    np.testing.assert_allclose(sim.states, _reference_plant(design, x0, 0.5), atol=1e-10)
    sim_v = pendubot.simulate_plant(pdc, x0, T=0.5, scheme="velocity", tau=0.002)
    np.testing.assert_allclose(sim_v.states, _reference_plant(design, x0, 0.5, scheme="velocity", n_sub=10), atol=1e-10)
    # and the same run straight through tstoolbox.simulate with the PDC as the controller
    p = pendubot.Parameters()
    direct = ts.simulate(lambda s, u: pendubot.plant_rhs(s, u, p), pdc, x0, T=0.5, n_sub=5)
    np.testing.assert_allclose(direct.x, sim.states, atol=1e-12)
    assert direct.stayed_in_box.all()


def test_ts_run_matches_the_ts_map(setup):
    design, pdc, x0 = setup
    m, k_r, Ts = design.model, pendubot.Parameters().r / pendubot.Parameters().w, design.model.dt
    s = x0.copy()
    ref = [s]
    for _k in range(50):
        u = _vertex_law(design, s[:, :8], s[:, 8])
        h = m.memberships(np.stack([np.cos(s[:, 8]), np.sin(s[:, 8])], axis=1))
        x = np.einsum("nr,rij,nj->ni", h, m.A, s[:, :8]) + np.einsum("nr,rij,nj->ni", h, m.B, u)
        th = s[:, 8] + k_r * (Ts * (s[:, 4] - s[:, 5]) + 0.5 * Ts**2 * (u[:, 0] - u[:, 1]))
        s = np.column_stack([x, th])
        ref.append(s)
    sim = pendubot.simulate_ts(m, pdc, x0, T=0.5)
    np.testing.assert_allclose(sim.states, np.stack(ref, axis=1), atol=1e-10)


def test_a_delayed_loop_applies_each_command_one_sample_late(setup):
    """The realistic option's delay line relies on tstoolbox.simulate calling a sampled law once
    per sample: with no noise and no saturation, the applied input is the command shifted by one."""
    _design, pdc, x0 = setup
    R = pendubot.Realism(alpha_max=None, omega_max=None, angle_noise=(0.0, 0.0), rate_noise=0.0, delay=1)
    sim = pendubot.simulate_plant(pdc, x0, T=0.3, realism=R)
    s, u = sim.states[:, 0], np.zeros((3, 2))
    for k in range(30):
        s = rk4_hold(s, u, 0.01, n_sub=5)
        u = sim.u[:, k]
    np.testing.assert_allclose(sim.states[:, -1], s, atol=1e-10)
