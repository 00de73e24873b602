"""quadratic_stability and verify_pdc on cases with known answers, and their error paths."""

import math

import control
import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import (
    ConicSector,
    Disk,
    HalfPlane,
    InvalidInputError,
    TSModel,
    VerticalStrip,
    quadratic_stability,
    verify_pdc,
)


def _spectral(A):
    return np.abs(np.linalg.eigvals(A)).max()


@pytest.mark.parametrize("seed", range(6))
def test_single_vertex_discrete_matches_eigenvalues(seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(3, 3))
    rho = rng.uniform(0.5, 1.5)
    A *= rho / _spectral(A)
    cert = quadratic_stability(TSModel.from_vertices(A, np.zeros((3, 1)), dt=0.1))
    assert cert.status == ("feasible" if rho < 1 else "infeasible")
    if cert.feasible:
        # the returned P is a Lyapunov matrix: Aᵀ P A − P ≺ 0, P ≻ 0
        P = np.asarray(cert.P)
        assert np.linalg.eigvalsh(A.T @ P @ A - P).max() < 0
        assert np.linalg.eigvalsh(P).min() > 0


@pytest.mark.parametrize("seed", range(4))
def test_single_vertex_continuous_matches_eigenvalues(seed):
    rng = np.random.default_rng(10 + seed)
    A = rng.normal(size=(4, 4))
    shift = np.linalg.eigvals(A).real.max() + (0.3 if seed % 2 else -0.3)
    A = A - shift * np.eye(4)
    cert = quadratic_stability(TSModel.from_vertices(A, np.zeros((4, 1))))
    hurwitz = np.linalg.eigvals(A).real.max() < 0
    assert cert.status == ("feasible" if hurwitz else "infeasible")


@pytest.mark.parametrize(
    "region",
    [
        Disk(0.2, 0.6),
        HalfPlane(0.4),
        ConicSector(math.pi / 4),
        VerticalStrip(-3.0, -0.5),
        HalfPlane(0.2) & ConicSector(math.pi / 3),
    ],
)
def test_region_lmi_exact_for_one_matrix(region):
    # Chilali–Gahinet: for ONE matrix the region LMI is feasible iff all eigenvalues are in D
    rng = np.random.default_rng(3)
    for _ in range(4):
        A = rng.normal(size=(3, 3))
        ev = np.linalg.eigvals(A)
        if np.any(np.abs(region.distance(ev)) < 1e-2):
            continue  # too close to the boundary to expect a clean verdict
        cert = quadratic_stability(TSModel.from_vertices(A, np.zeros((3, 1))), region)
        assert cert.status == ("feasible" if region.contains(ev) else "infeasible"), (ev, cert)


def test_polytope_certificate_covers_convex_combinations():
    rng = np.random.default_rng(5)
    A = 0.5 * rng.normal(size=(4, 3, 3)) / 3 + 0.3 * np.eye(3)
    model = TSModel.from_vertices(A, np.zeros((3, 1)), dt=0.01)
    cert = quadratic_stability(model)
    assert cert.feasible and cert.conditions == "vertex"
    P = np.asarray(cert.P)
    h = rng.dirichlet(np.ones(4), size=500)
    Ah = np.einsum("ki,iab->kab", h, A)
    # common Lyapunov function on the whole polytope
    assert np.linalg.eigvalsh(np.swapaxes(Ah, 1, 2) @ P @ Ah - P).max() < 0


def _pdc_model(seed, r=3, common=False):
    rng = np.random.default_rng(seed)
    A = np.eye(2) + 0.1 * rng.normal(size=(r, 2, 2))
    B0 = np.array([[0.0], [0.1]])
    B = np.stack([B0 if common else B0 * (1 + 0.2 * rng.normal()) for _ in range(r)])
    return TSModel.from_vertices(A, B, dt=0.1)


def test_verify_pdc_condition_selection():
    m_common = _pdc_model(0, common=True)
    K = -np.broadcast_to(control.dlqr(m_common.A[0], m_common.B[0], np.eye(2), np.eye(1))[0],
                         (3, 1, 2))
    c = verify_pdc(m_common, K)
    assert c.conditions == "diagonal"
    assert sum(lmi.name.startswith("region") for lmi in c.lmis) == 3
    assert "equal" in c.description
    m = _pdc_model(0)
    # a common gain makes every pair implied: (B_i − B_j)(K_i − K_j) = 0
    c = verify_pdc(m, K)
    assert c.conditions == "tanaka-wang" and c.extra["n_implied_pairs"] == 3
    assert sum(lmi.name.startswith("region") for lmi in c.lmis) == 3
    K = np.stack([-control.dlqr(m.A[i], m.B[i], np.eye(2), np.eye(1))[0] for i in range(3)])
    c = verify_pdc(m, K)
    assert c.conditions == "tanaka-wang"
    assert sum(lmi.name.startswith("region") for lmi in c.lmis) == 3 + 3
    # B0 = B1 ≠ B2: pair (0,1) is implied by the diagonal conditions and skipped
    B = m.B.copy()
    B[1] = B[0]
    c = verify_pdc(TSModel.from_vertices(m.A, B, dt=0.1), K)
    assert c.extra["n_implied_pairs"] == 1
    assert sum(lmi.name.startswith("region") for lmi in c.lmis) == 3 + 2
    # all r² terms when asked
    c = verify_pdc(m, K, relaxation="none")
    assert c.conditions == "none"
    assert sum(lmi.name.startswith("region") for lmi in c.lmis) == 9


def test_verify_pdc_closed_loop_in_region_at_random_memberships():
    m = _pdc_model(1)
    K = np.stack([-control.dlqr(m.A[i], m.B[i], np.eye(2), np.eye(1))[0] for i in range(3)])
    c = verify_pdc(m, K, Disk(0, 0.99))
    assert c.feasible
    rng = np.random.default_rng(0)
    h = rng.dirichlet(np.ones(3), size=400)
    G = m.A[:, None] + m.B[:, None] @ K[None]  # G_ij = A_i + B_i K_j
    Acl = np.einsum("ki,kj,ijab->kab", h, h, G)
    assert np.abs(np.linalg.eigvals(Acl)).max() < 0.99


def test_pole_placement_cross_check():
    A = np.array([[1.0, 0.1], [0.3, 0.95]])
    B = np.array([[0.0], [0.1]])
    poles = [0.55, 0.65]
    Kp = control.place(A, B, poles)
    model = TSModel.from_vertices(A[None], B[None], dt=0.1)
    K = -np.asarray(Kp)[None]
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A + B @ K[0]).real), poles, atol=1e-8)
    assert verify_pdc(model, K, Disk(0.6, 0.1)).status == "feasible"
    assert verify_pdc(model, K, Disk(0.6, 0.04)).status == "infeasible"
    assert verify_pdc(model, K, Disk(0.0, 0.6)).status == "infeasible"


def test_certificate_api():
    m = _pdc_model(1)
    K = np.stack([-control.dlqr(m.A[i], m.B[i], np.eye(2), np.eye(1))[0] for i in range(3)])
    c = verify_pdc(m, K)
    w = c.worst()
    assert w.kind == "strict" and w.satisfied and w.max_eig <= -c.required_margin * w.scale
    assert c.margin == pytest.approx(min(-x.max_eig / x.scale for x in c.lmis
                                         if x.kind == "strict"))
    assert c.violated() == ()
    assert c.total_time >= c.solver_time > 0
    assert "FEASIBLE" in c.summary() and "Certificate(" in repr(c)
    with pytest.raises(AttributeError):
        c.status = "infeasible"  # frozen
    bad = verify_pdc(m, K, Disk(0, 0.5))
    assert bad.status == "infeasible" and bad.dual is not None and bad.dual.passed
    assert bad.violated() and bad.worst().violation > 0


def test_error_paths():
    m = _pdc_model(0)
    K = np.zeros((3, 1, 2))
    with pytest.raises(InvalidInputError, match=r"K must have shape \(r, m, n\) = \(3, 1, 2\)"):
        verify_pdc(m, np.zeros((1, 2)))
    with pytest.raises(InvalidInputError, match="finite"):
        verify_pdc(m, np.full((3, 1, 2), np.nan))
    with pytest.raises(InvalidInputError, match="TSModel"):
        verify_pdc("model", K)
    with pytest.raises(InvalidInputError, match="region must be"):
        verify_pdc(m, K, region=0.9)
    with pytest.raises(InvalidInputError, match="relaxation"):
        verify_pdc(m, K, relaxation="magic")
    with pytest.raises(InvalidInputError, match="unknown option"):
        quadratic_stability(m, tolerance=1)
    with pytest.raises(InvalidInputError, match="backend"):
        quadratic_stability(m, backend="mosek")
    with pytest.raises(InvalidInputError, match="solver"):
        quadratic_stability(m, backend="picos", solver="clarabel")
    with pytest.raises(InvalidInputError, match="solver"):
        quadratic_stability(m, solver="gurobi")
    with pytest.raises(InvalidInputError, match="margin"):
        quadratic_stability(m, margin=-1e-3)
    assert isinstance(ts.TSToolboxError, type)


def test_badly_scaled_states_are_rescaled_and_mapped_back():
    # the same system in units that differ by 10⁴: x̂ = S x
    rng = np.random.default_rng(8)
    A0 = np.eye(3) + 0.05 * (rng.normal(size=(3, 3)) + 0.05 * rng.normal(size=(2, 3, 3)))
    B0 = 0.05 * (rng.normal(size=(3, 1)) + 0.05 * rng.normal(size=(2, 3, 1)))
    K0 = np.stack([-control.dlqr(A0[i], B0[i], np.eye(3), np.eye(1))[0] for i in range(2)])
    S = np.diag([1e-2, 1.0, 1e2])
    Si = np.linalg.inv(S)
    A, B, K = S @ A0 @ Si, S @ B0, K0 @ Si
    model = TSModel.from_vertices(A, B, dt=0.1)
    c = verify_pdc(model, K, Disk(0, 0.999))
    ref = verify_pdc(TSModel.from_vertices(A0, B0, dt=0.1), K0, Disk(0, 0.999))
    assert c.status == ref.status == "feasible"
    assert "scaled states" in c.description
    # X and P are in the ORIGINAL coordinates: the Lyapunov inequalities hold there
    P = np.asarray(c.P)
    G = A[:, None] + B[:, None] @ K[None]
    for i in range(2):
        for j in range(2):
            Gs = 0.5 * (G[i, j] + G[j, i])
            assert np.linalg.eigvalsh(Gs.T @ P @ Gs - 0.999**2 * P).max() < 0
    unscaled = verify_pdc(model, K, Disk(0, 0.999), scaling=None)
    assert "scaled states" not in unscaled.description
    with pytest.raises(InvalidInputError, match="scaling"):
        verify_pdc(model, K, scaling="magic")
    with pytest.raises(InvalidInputError, match="scaling"):
        verify_pdc(model, K, scaling=np.ones(2))
