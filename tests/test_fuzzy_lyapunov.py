"""fuzzy_lyapunov_synthesis (continuous, |ḣ_k| ≤ φ_k): independent checks of the design.

* Sampled decrease: −Σ ḣ_k X_k + A_cl(h) X(h) + X(h) A_cl(h)ᵀ ≺ 0 at sampled memberships h and at
  every vertex of the admissible rate set {|ḣ_k| ≤ φ_k, Σ ḣ_k = 0}, computed from the returned
  X_k, M_k only (no LMI code).
* Simulation with `tstoolbox.simulate`: its `hdot_max` confirms the run respected the assumed
  bound, and V(x(t)) = xᵀ X(h)⁻¹ x decreases along it.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tstoolbox import (
    Disk,
    InvalidInputError,
    Premise,
    TSModel,
    fuzzy_lyapunov_synthesis,
    pdc_synthesis,
    simulate,
)
from tstoolbox.lmi import Polya

# B changes sign between the vertices: no common quadratic Lyapunov function (every relaxation
# infeasible, checked Farkas certificates), but slowly varying memberships can be handled.
A_HARD = np.array([[[-0.44, -1.17], [1.74, -0.5]], [[0.33, -0.26], [1.58, 1.32]]])
B_HARD = np.array([[[0.0], [0.63]], [[0.0], [-2.2]]])
Z = Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])


def hard_model() -> TSModel:
    return TSModel.from_vertices(A_HARD, B_HARD, premises=[Z])


def _rate_vertices(phi: np.ndarray) -> np.ndarray:
    """Vertices of {ḣ : |ḣ_k| ≤ φ_k, Σ ḣ_k = 0} (points of the box with one free coordinate)."""
    r = phi.size
    pts = []
    for free in range(r):
        for signs in itertools.product((-1.0, 1.0), repeat=r - 1):
            hd = np.zeros(r)
            others = [k for k in range(r) if k != free]
            hd[others] = np.array(signs) * phi[others]
            hd[free] = -hd[others].sum()
            if abs(hd[free]) <= phi[free] * (1 + 1e-12):
                pts.append(hd)
    return np.array(pts)


def _worst_decrease(model: TSModel, d, hs: np.ndarray) -> float:
    X, M = d.X, d.M
    worst = -np.inf
    for h in hs:
        Xh = np.tensordot(h, X, axes=1)
        Acl = np.tensordot(h, model.A, axes=1) + np.tensordot(h, model.B, axes=1) @ (
            np.tensordot(h, M, axes=1) @ np.linalg.inv(Xh))
        base = Acl @ Xh + Xh @ Acl.T
        for hd in _rate_vertices(d.hdot_bound):
            L = base - np.tensordot(hd, X, axes=1) + 2 * d.decay_rate * Xh
            worst = max(worst, np.linalg.eigvalsh(L)[-1] / np.linalg.norm(Xh, 2))
    return worst


def test_quadratic_fails_fuzzy_lyapunov_succeeds_for_slow_memberships():
    model = hard_model()
    for relax in ("none", "tanaka-wang", "tuan", Polya(2), "liu-zhang"):
        assert pdc_synthesis(model, relaxation=relax).status == "infeasible", relax
    d = fuzzy_lyapunov_synthesis(model, hdot_bound=0.1)
    assert d.status == "feasible", d.certificate.summary()
    assert "|dh_k/dt| <= phi_k = [0.1, 0.1]" in d.assumption
    assert d.certificate.extra["assumption"] == d.assumption
    hs = np.vstack([np.eye(2), np.random.default_rng(0).dirichlet(np.ones(2), size=200)])
    assert _worst_decrease(model, d, hs) < 0
    assert np.all(np.linalg.eigvalsh(d.X) > 0)
    assert np.all(np.linalg.eigvalsh(d.X + d.Y) > -1e-9 * np.linalg.norm(d.X, 2, axis=(1, 2)).max())
    # fast memberships: no certificate (the bound is part of the theorem, not decoration)
    assert fuzzy_lyapunov_synthesis(model, hdot_bound=0.5).status == "infeasible"


def test_simulation_respects_the_rate_bound_and_V_decreases():
    model = hard_model()
    phi = 0.1
    d = fuzzy_lyapunov_synthesis(model, hdot_bound=phi)

    def law(t, x):
        return d.control(x, model.memberships(model.premise_values(x)))

    x0 = np.array([[0.05, 0.0], [0.0, 0.04], [-0.03, 0.03]])
    res = simulate(model, law, x0, T=30.0, output_dt=0.05)
    assert not np.any(res.left_box)
    assert res.hdot_max is not None and res.hdot_max.max() <= phi, res.hdot_max
    h = model.memberships(model.premise_values(res.x))
    V = d.lyapunov(res.x.reshape(-1, 2), h.reshape(-1, 2)).reshape(res.x.shape[:2])
    assert np.all(np.diff(V, axis=1) < 1e-12 * V[:, :1]), np.diff(V, axis=1).max()
    assert np.all(V[:, -1] < 1e-4 * V[:, 0])


def test_contains_quadratic_pdc_and_decay_rate():
    rng = np.random.default_rng(4)
    A = rng.normal(size=(3, 2, 2)) * 0.5
    B = np.zeros((3, 2, 1))
    B[:, 1, 0] = 1.0 + 0.3 * rng.normal(size=3)
    model = TSModel.from_vertices(A, B)
    q = pdc_synthesis(model, decay_rate=0.5)
    assert q.status == "feasible"
    for relax in ("tanaka-wang", "liu-zhang"):
        d = fuzzy_lyapunov_synthesis(model, hdot_bound=[5.0, 5.0, 5.0], decay_rate=0.5,
                                     relaxation=relax)
        assert d.status == "feasible", (relax, d.certificate.summary())
        hs = np.vstack([np.eye(3), rng.dirichlet(np.ones(3), size=60)])
        assert _worst_decrease(model, d, hs) < 0


def test_scale_invariance():
    for s in (1e-5, 1e5):
        m = TSModel.from_vertices(A_HARD, B_HARD * s)
        assert fuzzy_lyapunov_synthesis(m, hdot_bound=0.1).status == "feasible", s
    T = np.diag([1e3, 1e-3])
    m = TSModel.from_vertices(np.linalg.inv(T) @ A_HARD @ T, np.linalg.inv(T) @ B_HARD)
    assert fuzzy_lyapunov_synthesis(m, hdot_bound=0.1).status == "feasible"


def test_bad_input():
    model = hard_model()
    with pytest.raises(InvalidInputError, match="hdot_bound"):
        fuzzy_lyapunov_synthesis(model, hdot_bound=-1.0)
    with pytest.raises(InvalidInputError, match="hdot_bound"):
        fuzzy_lyapunov_synthesis(model, hdot_bound=[0.1, 0.1, 0.1])
    with pytest.raises(InvalidInputError, match="continuous"):
        fuzzy_lyapunov_synthesis(TSModel.from_vertices(A_HARD, B_HARD, dt=0.1), hdot_bound=0.1)
    with pytest.raises(InvalidInputError, match="HalfPlane"):
        fuzzy_lyapunov_synthesis(model, hdot_bound=0.1, region=Disk(-2.0, 1.0))
    with pytest.raises(InvalidInputError, match="unknown option"):
        fuzzy_lyapunov_synthesis(model, hdot_bound=0.1, x0=1.0)
    bad = fuzzy_lyapunov_synthesis(model, hdot_bound=0.5)
    with pytest.raises(InvalidInputError, match="no control law"):
        bad.control([0.1, 0.0], [0.5, 0.5])
    assert "FuzzyLyapunovDesign(status='infeasible'" in repr(bad)
