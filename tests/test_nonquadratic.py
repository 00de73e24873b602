"""nonquadratic_synthesis (Guerra & Vermeiren 2004): independent checks of the non-PDC design.

The checks never reuse the LMI/certificate code: the decrease V(x⁺) − V(x) < 0 is evaluated on
the closed loop for sampled (h, h⁺) pairs (vertices, edges and random interior points), and
switching simulations run the law under adversarial membership sequences.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tstoolbox import (
    Disk,
    HalfPlane,
    InvalidInputError,
    TSModel,
    nonquadratic_synthesis,
    pdc_synthesis,
)
from tstoolbox.lmi import Polya

# Two-rule discrete plant where every quadratic PDC relaxation is infeasible (checked Farkas
# certificates) but the fuzzy Lyapunov design exists; found by a seeded random search.
A_HARD = np.array([[[0.42, 0.47], [1.24, -1.63]], [[1.57, 1.14], [0.52, 2.15]]])
B_HARD = np.array([[[0.0], [0.06]], [[0.0], [0.25]]])


def hard_model(scale: float = 1.0) -> TSModel:
    return TSModel.from_vertices(A_HARD, B_HARD * scale, dt=1.0)


def _samples(r: int, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    eye = np.eye(r)
    edges = [0.5 * (eye[i] + eye[j]) for i in range(r) for j in range(i + 1, r)]
    return np.vstack([eye, *edges, rng.dirichlet(np.ones(r), size=n)])


def _decrease(model: TSModel, F, G, P, h, hp, rho: float = 1.0) -> np.ndarray:
    """max eig of A_cl(h)ᵀ P(h⁺)⁻¹ A_cl(h) − ρ² P(h)⁻¹ for all pairs (h, h⁺), from scratch."""
    Ah = np.einsum("ki,iab->kab", h, model.A)
    Bh = np.einsum("ki,iab->kab", h, model.B)
    K = np.einsum("ki,iab->kab", h, F) @ np.linalg.inv(np.einsum("ki,iab->kab", h, G))
    Acl = Ah + Bh @ K
    Pinv = np.linalg.inv(np.einsum("ki,iab->kab", h, P))
    Pinv_next = np.linalg.inv(np.einsum("ki,iab->kab", hp, P))
    # all pairs: D[a, b] = Acl(h_a)ᵀ P(h⁺_b)⁻¹ Acl(h_a) − ρ² P(h_a)⁻¹
    D = (np.swapaxes(Acl, 1, 2)[:, None] @ Pinv_next[None] @ Acl[:, None]
         - rho**2 * Pinv[:, None])
    return np.linalg.eigvalsh(D)[..., -1] / np.linalg.norm(Pinv, 2, axis=(1, 2))[:, None]


def test_quadratic_fails_nonquadratic_succeeds():
    model = hard_model()
    for relax in ("none", "tanaka-wang", "tuan", Polya(2), "liu-zhang"):
        q = pdc_synthesis(model, relaxation=relax)
        assert q.status == "infeasible", (relax, q.certificate.summary())
    d = nonquadratic_synthesis(model)
    assert d.status == "feasible", d.certificate.summary()
    assert d.F.shape == (2, 1, 2) and d.G.shape == (2, 2, 2) and d.X.shape == (2, 2, 2)
    assert d.certificate.original_margin > 0
    # independent: V(x⁺) < V(x) for sampled (h, h⁺) (all 66 × 66 pairs)
    hs = _samples(2, 64, seed=1)
    worst = _decrease(model, d.F, d.G, d.X, hs, hs)
    assert worst.max() < 0, worst.max()
    # P_k ≻ 0
    assert np.all(np.linalg.eigvalsh(d.X) > 0)


def test_switching_simulation_converges_and_V_decreases():
    model = hard_model()
    d = nonquadratic_synthesis(model)
    rng = np.random.default_rng(7)
    for trial in range(20):
        x = rng.normal(size=2)
        # adversarial-ish: random vertices and interior points, switching every step
        hseq = rng.dirichlet(0.2 * np.ones(2), size=81)
        V = [float(d.lyapunov(x, hseq[0]))]
        for t in range(80):
            u = d.control(x, hseq[t])
            A, B = model.blend_weights(hseq[t])
            x = A @ x + B @ u
            V.append(float(d.lyapunov(x, hseq[t + 1])))
        assert np.all(np.diff(V) < 0), trial
        assert V[-1] < 1e-6 * V[0]
    # the open loop diverges (vertex 1 alone is unstable)
    x = np.ones(2)
    for _ in range(40):
        x = model.A[1] @ x
    assert np.linalg.norm(x) > 1e3


def test_control_matches_gain_and_vectorizes():
    d = nonquadratic_synthesis(hard_model())
    h = np.random.default_rng(3).dirichlet(np.ones(2), size=5)
    x = np.random.default_rng(4).normal(size=(5, 2))
    u = d.control(x, h)
    for k in range(5):
        Fh = np.tensordot(h[k], d.F, axes=1)
        Gh = np.tensordot(h[k], d.G, axes=1)
        assert np.allclose(u[k], Fh @ np.linalg.solve(Gh, x[k]), rtol=1e-10, atol=1e-12)
        assert np.allclose(d(x[k], h[k]), u[k])
    assert d.gain(h).shape == (5, 1, 2)


@pytest.mark.parametrize("relax", ["none", "tanaka-wang", "tuan", Polya(1), "liu-zhang"])
def test_relaxations_all_certify_and_decrease(relax):
    rng = np.random.default_rng(11)
    A = np.eye(2) + 0.05 * rng.normal(size=(3, 2, 2)) + np.array([[0.0, 0.1], [0.05, 0.0]])
    B = 0.1 * (np.array([[0.0], [1.0]]) + 0.5 * rng.normal(size=(3, 2, 1)))
    model = TSModel.from_vertices(A, B, dt=0.1)
    d = nonquadratic_synthesis(model, relaxation=relax)
    assert d.status == "feasible", d.certificate.summary()
    hs = _samples(3, 40, seed=2)
    assert _decrease(model, d.F, d.G, d.X, hs, hs).max() < 0


def test_contains_quadratic_pdc_on_a_map():
    # whatever quadratic PDC (same relaxation) finds, the non-quadratic design finds
    rng = np.random.default_rng(5)
    nq_only = 0
    for trial in range(12):
        A = rng.normal(size=(2, 2, 2)) * 0.9
        B = np.zeros((2, 2, 1))
        B[:, 1, 0] = rng.normal(size=2) * 0.3
        model = TSModel.from_vertices(A, B, dt=1.0)
        q = pdc_synthesis(model).status
        nq = nonquadratic_synthesis(model).status
        assert "inaccurate" not in (q, nq), trial
        if q == "feasible":
            assert nq == "feasible", trial
        nq_only += q == "infeasible" and nq == "feasible"
    assert nq_only >= 1


def test_unrelaxed_with_a_common_B_pdc_is_not_contained():
    """docs/theory.md: containment holds for the relaxations, not for relaxation="none" with a
    common B. PDC then uses only the r diagonal conditions (the cross terms cancel: exact for a
    common X), while the non-quadratic design imposes every Υ_ijk ≺ 0 — here the cross loop
    A_1 + B K_2 = 3 is unstable, so no P_j = G_j = X solution exists, and nothing else either."""
    model = TSModel.from_vertices([[[1.5]], [[-1.5]]], [[[1.0]], [[1.0]]], dt=1.0)
    q = pdc_synthesis(model, relaxation="none")
    assert q.status == "feasible" and q.certificate.conditions == "diagonal"
    nq = nonquadratic_synthesis(model, relaxation="none")
    assert nq.status == "infeasible" and nq.certificate.dual.passed, nq.certificate.summary()
    # with the relaxations whose pair conditions the diagonal ones imply, it is contained
    for relax in ("tanaka-wang", "tuan", "liu-zhang"):
        assert nonquadratic_synthesis(model, relaxation=relax).status == "feasible", relax
    # and the theory page says so where it states the containment (it once claimed it always)
    theory = (Path(__file__).resolve().parents[1] / "docs" / "theory.md").read_text("utf-8")
    claim = theory[theory.index("Quadratic PDC is the special case"):][:1200]
    assert 'relaxation="none"' in claim and "[[[1.5]], [[-1.5]]]" in claim


def test_decay_rate_is_certified_by_sampling_and_simulation():
    model = hard_model()
    d = nonquadratic_synthesis(model, decay_rate=0.05)
    assert d.status == "feasible", d.certificate.summary()
    rho = float(np.exp(-0.05))
    assert d.radius == pytest.approx(rho)
    hs = _samples(2, 40, seed=3)
    assert _decrease(model, d.F, d.G, d.X, hs, hs, rho=rho).max() < 0
    # ‖x_t‖ ≤ √κ ρ^t ‖x_0‖ along a switching run
    kappa = np.linalg.eigvalsh(d.X)[:, -1].max() / np.linalg.eigvalsh(d.X)[:, 0].min()
    rng = np.random.default_rng(0)
    x0 = x = np.array([1.0, -1.0])
    for t in range(1, 60):
        h = rng.dirichlet(0.3 * np.ones(2))
        A, B = model.blend_weights(h)
        x = A @ x + B @ d.control(x, h)
        assert np.linalg.norm(x) <= np.sqrt(kappa) * rho**t * np.linalg.norm(x0) * (1 + 1e-9)
    # a decay that is too fast is refused with a checked certificate
    assert nonquadratic_synthesis(model, decay_rate=5.0).status == "infeasible"


def test_disk_off_center_places_frozen_eigenvalues():
    rng = np.random.default_rng(2)
    A = np.eye(2) + 0.1 * rng.normal(size=(2, 2, 2))
    B = 0.1 * rng.normal(size=(2, 2, 1)) + np.array([[0.0], [0.1]])
    model = TSModel.from_vertices(A, B, dt=0.1)
    region = Disk(0.5, 0.45)
    d = nonquadratic_synthesis(model, region)
    assert d.status == "feasible", d.certificate.summary()
    h = np.random.default_rng(1).dirichlet(np.ones(2), size=200)
    Acl = model.blend_weights(h)[0] + model.blend_weights(h)[1] @ d.gain(h)
    assert region.contains(np.linalg.eigvals(Acl))
    assert d.radius is None or d.radius == 1.0


def test_scale_invariance_of_the_verdict():
    for s in (1e-6, 1e6):
        assert nonquadratic_synthesis(hard_model(s)).status == "feasible", s
    T = np.diag([1e4, 1e-3])  # states in very different units
    A = np.linalg.inv(T) @ A_HARD @ T
    B = np.linalg.inv(T) @ B_HARD
    d = nonquadratic_synthesis(TSModel.from_vertices(A, B, dt=1.0))
    assert d.status == "feasible", d.certificate.summary()


def test_bad_input():
    with pytest.raises(InvalidInputError, match="discrete"):
        nonquadratic_synthesis(TSModel.from_vertices(A_HARD, B_HARD))
    with pytest.raises(InvalidInputError, match="Disk"):
        nonquadratic_synthesis(hard_model(), HalfPlane(0.1))
    with pytest.raises(InvalidInputError, match="decay_rate"):
        nonquadratic_synthesis(hard_model(), decay_rate=-1.0)
    with pytest.raises(InvalidInputError, match="relaxation"):
        nonquadratic_synthesis(hard_model(), relaxation="bogus")
    with pytest.raises(InvalidInputError, match="unknown option"):
        nonquadratic_synthesis(hard_model(), x0=1.0)
    d = nonquadratic_synthesis(hard_model())
    with pytest.raises(InvalidInputError, match="h must"):
        d.control([1.0, 0.0], [0.5, 0.6])
    with pytest.raises(InvalidInputError, match="x must"):
        d.control([1.0, 0.0, 0.0], [0.5, 0.5])
    bad = nonquadratic_synthesis(hard_model(), decay_rate=5.0)
    with pytest.raises(InvalidInputError, match="no control law"):
        bad.gain([0.5, 0.5])
    assert "NonQuadraticDesign(status='infeasible'" in repr(bad)
