"""Best certified decay rate / smallest disk, checked against eigenvalues and simulations."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError

A2 = np.array([[[0.0, 1.0], [1.0, -0.3]], [[0.0, 1.0], [4.0, 0.2]]])
B2 = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])


def test_one_vertex_equals_minus_spectral_abscissa() -> None:
    rng = np.random.default_rng(5)
    A = rng.normal(size=(3, 3))
    A = A - (np.linalg.eigvals(A).real.max() + 0.7) * np.eye(3)  # abscissa −0.7
    m = ts.TSModel.from_vertices(A[None], np.zeros((3, 1)))
    res = ts.max_decay_rate(m, np.zeros((1, 1, 3)), rtol=1e-4)
    alpha_true = -np.linalg.eigvals(A).real.max()
    assert res.status == "feasible"
    assert alpha_true * (1 - 2e-4) <= res.decay_rate <= alpha_true
    assert res.upper >= alpha_true * (1 - 1e-12)  # the necessary bound is the abscissa itself
    assert all(c.satisfied for c in res.checks)


def test_one_vertex_discrete_radius_equals_spectral_radius() -> None:
    A = np.array([[0.6, 0.5], [0.0, -0.4]])  # non-normal: X = I would certify ‖A‖ = 0.83
    m = ts.TSModel.from_vertices(A[None], np.zeros((2, 1)), dt=0.1)
    res = ts.min_disk_radius(m, np.zeros((1, 1, 2)), rtol=1e-4)
    assert res.status == "feasible"
    assert 0.6 <= res.radius <= 0.6 * (1 + 2e-4)
    assert res.decay_rate == pytest.approx(-np.log(res.radius) / 0.1)
    off = ts.min_disk_radius(m, np.zeros((1, 1, 2)), center=0.1, rtol=1e-4)
    assert 0.5 <= off.radius <= 0.5 * (1 + 2e-4)  # |0.6 − 0.1| and |−0.4 − 0.1|


def test_synthesis_rate_holds_under_switching() -> None:
    model = ts.TSModel.from_vertices(A2, B2)
    res = ts.max_decay_rate(model, synthesis={"max_gain": 50.0}, rtol=1e-2)
    assert res.status == "feasible" and res.design is not None
    alpha, K, X = res.decay_rate, np.asarray(res.K), np.asarray(res.X)
    assert np.linalg.norm(K, 2, axis=(1, 2)).max() <= 50.0 * (1 + 1e-6)
    kappa = np.linalg.cond(X)
    rng = np.random.default_rng(2)
    dt = 0.01
    hs = rng.dirichlet(np.ones(2) * 0.2, size=200).repeat(2, axis=0)
    G = np.stack([np.tensordot(h, A2, 1) + np.tensordot(h, B2, 1) @ np.tensordot(h, K, 1)
                  for h in hs])
    Phi = sla.expm(G * dt)
    x = np.array([1.0, -2.0])
    x0 = np.linalg.norm(x)
    for k in range(len(hs)):
        x = Phi[k] @ x
        assert np.linalg.norm(x) <= np.sqrt(kappa) * np.exp(-alpha * (k + 1) * dt) * x0 * (
            1 + 1e-9)
    # frozen closed loops: poles left of −α; the analysis of these gains certifies at least α
    assert np.linalg.eigvals(G).real.max() < -alpha
    ana = ts.max_decay_rate(model, K, rtol=1e-3)
    assert ana.decay_rate >= alpha * (1 - 1e-6)
    # a sector constraint kept at every step can only lower the optimum
    sec = ts.max_decay_rate(model, synthesis={"max_gain": 50.0}, rtol=1e-2,
                            region=ts.ConicSector(np.pi / 6))
    assert sec.status == "feasible" and sec.decay_rate <= alpha * (1 + 1.1e-2)


def test_matches_lqr_then_verify_min_radius() -> None:
    dt = 0.05
    Ad = np.stack([sla.expm(a * dt) for a in A2])
    model = ts.TSModel.from_vertices(Ad, dt * B2, dt=dt)
    lqr = ts.lqr_then_verify(model, np.eye(2), np.eye(1), radius_tol=1e-5)
    res = ts.min_disk_radius(model, lqr.K, rtol=1e-5)
    assert res.status == "feasible"
    assert abs(res.radius - lqr.min_radius) <= 2e-5


def test_bad_input() -> None:
    model = ts.TSModel.from_vertices(A2, B2)
    with pytest.raises(InvalidInputError, match="synthesis options apply only without K"):
        ts.max_decay_rate(model, np.zeros((2, 1, 2)), synthesis={"max_gain": 1.0})
    with pytest.raises(InvalidInputError, match="must not set"):
        ts.max_decay_rate(model, synthesis={"decay_rate": 1.0})
    with pytest.raises(InvalidInputError, match="rtol"):
        ts.max_decay_rate(model, rtol=0.0)
    with pytest.raises(InvalidInputError, match="center"):
        ts.min_disk_radius(model, center=float("nan"))
