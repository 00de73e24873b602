"""PDC observers and observer-based output feedback, checked by switching simulations."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError

A2 = np.array([[[0.0, 1.0], [1.0, -0.3]], [[0.0, 1.0], [4.0, 0.2]]])
B2 = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])
C2 = np.array([[[1.0, 0.0]], [[1.0, 0.3]]])  # per-vertex output: the double sum matters


def _switching(r, steps, rng, hold=3):
    """Memberships switching every `hold` steps: random simplex points and bare vertices."""
    h = rng.dirichlet(np.ones(r) * 0.2, size=steps // hold + 1)
    vert = rng.integers(0, 2, size=len(h)).astype(bool)
    h[vert] = np.eye(r)[rng.integers(0, r, size=int(vert.sum()))]
    return h.repeat(hold, axis=0)[:steps]


def _error_matrix(model, L, C, h):
    """Σ_i Σ_j h_i h_j (A_i − L_i C_j)."""
    Ah = np.tensordot(h, model.A, 1)
    Lh = np.tensordot(h, L, 1)
    Ch = np.tensordot(h, C, 1)
    return Ah - Lh @ Ch


@pytest.mark.parametrize("relaxation", ["tanaka-wang", "tuan", "none"])
def test_continuous_error_decays_at_the_certified_rate_under_switching(relaxation) -> None:
    model = ts.TSModel.from_vertices(A2, B2)
    alpha = 1.5
    obs = ts.observer_synthesis(model, C2, relaxation=relaxation, decay_rate=alpha)
    assert obs.status == "feasible" and obs.conditions != "diagonal"
    assert obs.L.shape == (2, 2, 1) and obs.decay_rate == alpha
    L = np.asarray(obs.L)
    P = np.asarray(obs.P)
    kappa = obs.condition_number
    rng = np.random.default_rng(7)
    dt, steps = 0.01, 600
    for _ in range(3):
        e = rng.normal(size=2)
        e0 = np.linalg.norm(e)
        V0 = e @ P @ e
        hs = _switching(2, steps, rng)
        G = np.stack([_error_matrix(model, L, obs.C, h) for h in hs])
        Phi = sla.expm(G * dt)  # exact propagation over each interval of constant h (batched)
        for k in range(steps):
            e = Phi[k] @ e
            t = (k + 1) * dt
            assert np.linalg.norm(e) <= np.sqrt(kappa) * np.exp(-alpha * t) * e0 * (1 + 1e-9)
            assert e @ P @ e <= V0 * np.exp(-2 * alpha * t) * (1 + 1e-9)
    # frozen error dynamics at random memberships: poles left of −α
    for h in rng.dirichlet(np.ones(2), size=50):
        assert np.linalg.eigvals(_error_matrix(model, L, obs.C, h)).real.max() < -alpha


def test_discrete_error_contracts_by_rho_per_step() -> None:
    dt = 0.05
    Ad = np.stack([sla.expm(a * dt) for a in A2])
    model = ts.TSModel.from_vertices(Ad, dt * B2, dt=dt)
    obs = ts.observer_synthesis(model, C2, decay_rate=2.0)
    assert obs.status == "feasible"
    rho = np.exp(-2.0 * dt)
    assert obs.region.contains(np.array([0.99 * rho])) and not obs.region.contains(
        np.array([1.01 * rho]))
    L, kappa = np.asarray(obs.L), obs.condition_number
    rng = np.random.default_rng(1)
    # full observer run on the plant with an input, premises known to both (measured)
    x, xh = rng.normal(size=2), np.zeros(2)
    e0 = np.linalg.norm(x - xh)
    hs = _switching(2, 300, rng, hold=1)
    for k, h in enumerate(hs):
        u = np.array([np.sin(0.3 * k)])
        Ah, Bh = np.tensordot(h, model.A, 1), np.tensordot(h, model.B, 1)
        y = np.tensordot(h, obs.C, 1) @ x
        yh = np.tensordot(h, obs.C, 1) @ xh
        x, xh = Ah @ x + Bh @ u, Ah @ xh + Bh @ u + np.tensordot(h, L, 1) @ (y - yh)
        assert np.linalg.norm(x - xh) <= np.sqrt(kappa) * rho ** (k + 1) * e0 * (1 + 1e-9)


def test_unobservable_unstable_mode_is_infeasible() -> None:
    A = np.array([[[1.0, 0.0], [0.0, -1.0]]] * 2) + np.array([[[0, 0], [0, 0]], [[0, 0], [1, 0]]])
    model = ts.TSModel.from_vertices(A, [[0.0], [1.0]])
    obs = ts.observer_synthesis(model, [[0.0, 1.0]])  # x1 (unstable at vertex 0) unseen there
    assert obs.status == "infeasible" and obs.L is None
    assert obs.certificate.dual is not None and obs.certificate.dual.passed


def test_output_feedback_joint_loop_is_certified_and_converges() -> None:
    model = ts.TSModel.from_vertices(A2, B2)
    des = ts.output_feedback_synthesis(model, C2, controller={"decay_rate": 0.5},
                                       observer={"decay_rate": 2.0})
    assert des.status == "feasible" and des.certificate.problem == "verify_pdc"
    assert des.certificate.X.shape == (4, 4)
    assert des.controller.status == des.observer.status == "feasible"
    K, L = np.asarray(des.K), np.asarray(des.L)
    # independent: simulate plant + observer + PDC on the estimate under switching memberships
    rng = np.random.default_rng(3)
    x, xh = np.array([0.8, -0.5]), np.zeros(2)
    dt = 0.005
    hs = _switching(2, 4000, rng)
    norms = []
    for h in hs:
        Ah, Bh = np.tensordot(h, model.A, 1), np.tensordot(h, model.B, 1)
        Ch, Kh, Lh = (np.tensordot(h, a, 1) for a in (des.observer.C, K, L))
        u = Kh @ xh
        dx = Ah @ x + Bh @ u
        dxh = Ah @ xh + Bh @ u + Lh @ (Ch @ x - Ch @ xh)
        x, xh = x + dt * dx, xh + dt * dxh  # explicit Euler, small step
        norms.append(np.linalg.norm(np.concatenate([x, x - xh])))
    assert norms[-1] < 1e-3 * norms[0]
    assert "Ma, Sun & He" in des.summary()


def test_bad_input() -> None:
    model = ts.TSModel.from_vertices(A2, B2)
    with pytest.raises(InvalidInputError, match="C must have shape"):
        ts.observer_synthesis(model, np.ones((1, 3)))
    with pytest.raises(InvalidInputError, match="needs C"):
        ts.observer_synthesis(model)
    with pytest.raises(InvalidInputError, match="decay_rate"):
        ts.observer_synthesis(model, [[1.0, 0.0]], decay_rate=-1.0)
    with pytest.raises(InvalidInputError, match="controller must be a dict"):
        ts.output_feedback_synthesis(model, [[1.0, 0.0]], controller=1.0)
    with pytest.raises(InvalidInputError, match="decay_rat"):
        ts.observer_synthesis(model, [[1.0, 0.0]], decay_rat=1.0)


def test_max_gain_bounds_the_observer_gains() -> None:
    model = ts.TSModel.from_vertices(A2, B2)
    free = ts.observer_synthesis(model, C2, decay_rate=1.0)
    capped = ts.observer_synthesis(model, C2, decay_rate=1.0, max_gain=30.0)
    assert capped.status == "feasible"
    assert np.linalg.norm(capped.L, 2, axis=(1, 2)).max() <= 30.0 * (1 + 1e-6)
    assert np.linalg.norm(free.L, 2, axis=(1, 2)).max() > 30.0
    for h in np.random.default_rng(0).dirichlet(np.ones(2), size=30):
        assert np.linalg.eigvals(_error_matrix(model, capped.L, capped.C, h)).real.max() < -1.0
