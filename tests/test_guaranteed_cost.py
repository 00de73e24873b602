"""Guaranteed-cost PDC: the bound λ checked by simulation (no certificate code) and against LQR."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from tstoolbox import TSModel
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi import guaranteed_cost_synthesis

A1 = np.array([[0.0, 1.0], [1.0, 0.0]])
A2 = np.array([[0.0, 1.0], [-2.0, -0.5]])
B1 = np.array([[0.0], [1.0]])
B2 = np.array([[0.0], [2.0]])
Q = np.diag([1.0, 0.5])
R = np.array([[0.3]])


def _memberships(kind: str, rng: np.random.Generator):
    """h_1(t) for a few admissible membership signals (h_2 = 1 − h_1)."""
    if kind == "sine":
        return lambda t: 0.5 * (1 + np.sin(3.0 * t))
    if kind == "switch":  # square wave, period 0.4 s
        return lambda t: float(int(t / 0.2) % 2)
    if kind == "fast-switch":
        return lambda t: float(int(t / 0.02) % 2)
    levels = rng.uniform(0.0, 1.0, 400)  # random piecewise constant, 0.05 s pieces
    return lambda t: float(levels[min(int(t / 0.05), levels.size - 1)])


def _costs_continuous(A, B, K, h1s, x0s, T=20.0, dt=5e-3) -> np.ndarray:
    """J = ∫ xᵀQx + uᵀRu dt of the closed loop for each membership signal ``h1s[k]`` from
    ``x0s[k]``: RK4 on (x, J), all runs at once (the switch times are on the grid)."""
    x0s = np.asarray(x0s, dtype=float)

    def f(t, z):
        x = z[:, :2]
        h = np.array([[h(t), 1.0 - h(t)] for h in h1s])  # (runs, 2)
        Kh = np.einsum("ri,imn->rmn", h, K)
        u = np.einsum("rmn,rn->rm", Kh, x)
        dx = (np.einsum("ri,iab,rb->ra", h, A, x) + np.einsum("ri,iam,rm->ra", h, B, u))
        dJ = np.einsum("ra,ab,rb->r", x, Q, x) + np.einsum("rm,mk,rk->r", u, R, u)
        return np.hstack([dx, dJ[:, None]])

    z = np.hstack([x0s, np.zeros((len(h1s), 1))])
    t = 0.0
    for _ in range(round(T / dt)):
        tm = t + 0.5 * dt - 1e-12  # a piecewise-constant h is evaluated inside the step
        k1 = f(t + 1e-12, z)
        k2 = f(tm, z + 0.5 * dt * k1)
        k3 = f(tm, z + 0.5 * dt * k2)
        k4 = f(t + dt - 1e-12, z + dt * k3)
        z = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
    # the tail is negligible
    assert np.all(np.linalg.norm(z[:, :2], axis=1) < 1e-6 * np.linalg.norm(x0s, axis=1))
    return z[:, 2]


@pytest.mark.parametrize("relaxation", ["tanaka-wang", "tuan"])
def test_simulated_cost_below_the_bound(relaxation: str) -> None:
    model = TSModel.from_vertices([A1, A2], [B1, B2])
    x0 = np.array([1.0, -0.5])
    des = guaranteed_cost_synthesis(model, Q, R, x0=x0, relaxation=relaxation)
    assert des.status == "feasible", des.summary()
    assert des.bracket.converged and des.bracket.other_proved
    lam = des.cost_bound
    assert des.cost_lower <= lam <= des.cost_lower * (1 + 1e-4) + 1e-12
    rng = np.random.default_rng(7)
    A, B = np.stack([A1, A2]), np.stack([B1, B2])
    h1s = [_memberships(k, rng) for k in ("sine", "switch", "fast-switch", "random")]
    h1s += [lambda t, c=c: c for c in (0.0, 0.5, 1.0)]
    costs = _costs_continuous(A, B, des.K, h1s, [x0] * len(h1s))
    assert max(costs) <= lam * (1 + 1e-6), (costs, lam)
    assert max(costs) > 0.3 * lam  # the bound is not vacuous here


def test_bound_without_x0_holds_for_every_initial_state() -> None:
    model = TSModel.from_vertices([A1, A2], [B1, B2])
    des = guaranteed_cost_synthesis(model, Q, R)
    assert des.status == "feasible", des.summary()
    A, B = np.stack([A1, A2]), np.stack([B1, B2])
    rng = np.random.default_rng(3)
    x0s = rng.normal(size=(3, 2))
    J = _costs_continuous(A, B, des.K, [_memberships("random", rng) for _ in x0s], x0s)
    assert np.all(J <= des.cost_bound * np.sum(x0s**2, axis=1) * (1 + 1e-6))
    assert np.all(J <= np.einsum("ra,ab,rb->r", x0s, des.P, x0s) * (1 + 1e-6))


@pytest.mark.parametrize("scale", [1.0, 1e-6, 1e6])
def test_one_vertex_matches_lqr(scale: float) -> None:
    A = np.array([[0.0, 1.0], [-1.0, 0.3]]) * scale
    B = np.array([[0.0], [1.0]]) * scale
    x0 = np.array([1.0, 2.0])
    des = guaranteed_cost_synthesis(TSModel.from_vertices([A], [B]), Q, R, x0=x0, rtol=1e-5)
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    ref = float(x0 @ P @ x0)
    assert des.status == "feasible", des.summary()
    assert ref * (1 - 1e-6) <= des.cost_bound <= ref * (1 + 1e-4), (des.cost_bound, ref)
    Klqr = -np.linalg.solve(R, B.T @ P)
    np.testing.assert_allclose(des.K[0], Klqr, rtol=2e-2, atol=2e-2 * np.abs(Klqr).max())


def test_discrete_one_vertex_matches_lqr_and_two_vertices_simulate() -> None:
    A = np.array([[1.0, 0.1], [0.05, 1.0]])
    B = np.array([[0.0], [0.1]])
    x0 = np.array([0.5, -1.0])
    des = guaranteed_cost_synthesis(TSModel.from_vertices([A], [B], dt=0.1), Q, R, x0=x0,
                                    rtol=1e-5)
    ref = float(x0 @ scipy.linalg.solve_discrete_are(A, B, Q, R) @ x0)
    assert ref * (1 - 1e-6) <= des.cost_bound <= ref * (1 + 1e-4), (des.cost_bound, ref)
    A2d = np.array([[1.0, 0.1], [-0.1, 0.97]])
    B2d = np.array([[0.0], [0.15]])
    model = TSModel.from_vertices([A, A2d], [B, B2d], dt=0.1)
    des2 = guaranteed_cost_synthesis(model, Q, R, x0=x0)
    assert des2.status == "feasible", des2.summary()
    rng = np.random.default_rng(11)
    As, Bs = np.stack([A, A2d]), np.stack([B, B2d])
    for seq in (rng.uniform(size=3000), (np.arange(3000) % 2).astype(float)):
        x, J = x0.copy(), 0.0
        for h1 in seq:
            h = np.array([h1, 1 - h1])
            u = np.tensordot(h, des2.K, 1) @ x
            J += x @ Q @ x + u @ R @ u
            x = np.tensordot(h, As, 1) @ x + np.tensordot(h, Bs, 1) @ u
        assert np.linalg.norm(x) < 1e-8
        assert J <= des2.cost_bound * (1 + 1e-9), (J, des2.cost_bound)


def test_bad_inputs_are_named() -> None:
    model = TSModel.from_vertices([A1, A2], [B1, B2])
    with pytest.raises(InvalidInputError, match="Q must be positive semidefinite"):
        guaranteed_cost_synthesis(model, -np.eye(2), R)
    with pytest.raises(InvalidInputError, match="R must be positive definite"):
        guaranteed_cost_synthesis(model, Q, np.zeros((1, 1)))
    with pytest.raises(InvalidInputError, match=r"Q must be a symmetric \(2, 2\)"):
        guaranteed_cost_synthesis(model, np.eye(3), R)
    with pytest.raises(InvalidInputError, match="x0 must be a nonzero vector of 2"):
        guaranteed_cost_synthesis(model, Q, R, x0=[1.0, 2.0, 3.0])
    with pytest.raises(InvalidInputError, match="max_solves"):
        guaranteed_cost_synthesis(model, Q, R, max_solves=0)


def test_unstabilizable_vertex_gives_no_bound() -> None:
    # B_2 = −B_1: at h = (1/2, 1/2) no input acts and A has the eigenvalue +1
    model = TSModel.from_vertices([A1, A1], [B1, -B1])
    des = guaranteed_cost_synthesis(model, Q, R, x0=[1.0, 0.0], max_solves=8)
    assert des.status != "feasible" and np.isnan(des.cost_bound) and des.K is None
