"""The toolbox closed loop serves the pendubot case study: its own PDC and simulations
(cases/pendubot/controller.py, simulate.py) are reproduced by PDCController + simulate, the
Figure 4 inner speed loop through the actuator hook and the TS run through a discrete map."""

from __future__ import annotations

import numpy as np
import pendubot
import pytest

import tstoolbox as ts


@pytest.fixture(scope="module")
def setup():
    design = pendubot.paper_design()
    heading = lambda y: np.stack([np.cos(y[..., 8]), np.sin(y[..., 8])], axis=-1)  # noqa: E731
    pdc = ts.PDCController(design.model, design.K, state_index=range(8), n_measured=9, premise_fn=heading)
    x0 = pendubot.initial_state(theta1=[0.15, -0.1, 0.05], theta2=[0.15, 0.1, 0.0], theta3=[np.pi / 4, 2.0, -1.0])
    return design, pdc, pendubot.PDC(design.K, design.model), x0


def test_the_law_is_the_pendubots(setup):
    _design, pdc, old, x0 = setup
    np.testing.assert_allclose(pdc(x0), old(x0[:, :8], x0[:, 8]), atol=1e-12)


def test_plant_runs_match_both_actuation_schemes(setup):
    _design, pdc, old, x0 = setup
    p = pendubot.Parameters()
    f = lambda s, u: pendubot.plant_rhs(s, u, p)  # noqa: E731
    new = ts.simulate(f, pdc, x0, T=0.5, n_sub=5)
    ref = pendubot.simulate_plant(old, x0, T=0.5)
    np.testing.assert_allclose(new.x, ref.states, atol=1e-11)
    np.testing.assert_allclose(new.u, ref.u, atol=1e-9)
    assert new.stayed_in_box.all() and new.dt == 0.01
    Ts, tau = 0.01, 0.002
    lag = lambda u, s, x: (Ts * u / tau) * np.exp(-s / tau)  # noqa: E731  (ω_ref − ω = Ts α)
    new_v = ts.simulate(f, pdc, x0, T=0.5, n_sub=10, actuator=lag)
    ref_v = pendubot.simulate_plant(old, x0, T=0.5, scheme="velocity", tau=tau)
    np.testing.assert_allclose(new_v.x, ref_v.states, atol=1e-11)


def test_ts_run_as_a_discrete_map(setup):
    design, pdc, old, x0 = setup
    m, k_r, Ts = design.model, pendubot.Parameters().r / pendubot.Parameters().w, design.model.dt

    def step(s, u):  # the discrete TS model, with θ3 propagated from the wheel speeds
        h = m.memberships(np.stack([np.cos(s[:, 8]), np.sin(s[:, 8])], axis=1))
        Ah, Bh = m.blend_weights(h)
        x = np.einsum("nij,nj->ni", Ah, s[:, :8]) + np.einsum("nij,nj->ni", Bh, u)
        th = s[:, 8] + k_r * (Ts * (s[:, 4] - s[:, 5]) + 0.5 * Ts**2 * (u[:, 0] - u[:, 1]))
        return np.column_stack([x, th])

    new = ts.simulate(step, pdc, x0, T=0.5, discrete=True)
    ref = pendubot.simulate_ts(m, old, x0, T=0.5)
    assert new.plant == "discrete" and new.method == "discrete"
    np.testing.assert_allclose(new.x, ref.states, atol=1e-12)
    with pytest.raises(ts.InvalidInputError, match="needs a sample time"):
        ts.simulate(step, lambda t, x: np.zeros((len(x), 2)), x0, T=0.5, discrete=True)
