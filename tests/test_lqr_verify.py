"""lqr_then_verify: dlqr per vertex, verify_pdc on Disk(0, 1+Δr), min_radius by bisection."""

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import InvalidInputError, TSModel, UnstabilizableError, lqr_then_verify


def _model(seed=0, r=4, n=3, m=1, dt=0.05):
    rng = np.random.default_rng(seed)
    A = np.eye(n) + dt * rng.normal(size=(r, n, n))
    B = dt * (1.0 + 0.1 * rng.normal(size=(r, n, m)))
    return TSModel.from_vertices(A, B, dt=dt)


def test_gains_are_minus_dlqr_and_certificate_checked():
    import control

    model = _model()
    Q, R = np.eye(3), np.eye(1)
    res = lqr_then_verify(model, Q, R)
    for i in range(model.n_vertices):
        Kd, _, _ = control.dlqr(model.A[i], model.B[i], Q, R)
        np.testing.assert_allclose(res.K[i], -Kd, rtol=1e-10, atol=1e-12)
    assert res.radius == pytest.approx(1.0005)
    assert res.certificate.region == ts.Disk(0.0, 1.0005)
    assert res.certificate.conditions == "tanaka-wang"  # random B_i differ
    assert res.status == res.certificate.status


def test_min_radius_bracket_and_meaning():
    model = _model(seed=0)
    res = lqr_then_verify(model, np.eye(3), 0.5 * np.eye(1), radius_tol=1e-4)
    assert res.status == "feasible"
    # necessary: every vertex loop alone has spectral radius below any certified radius
    assert np.abs(res.vertex_poles).max() <= res.min_radius_lower <= res.min_radius
    assert res.min_radius - res.min_radius_lower <= 1e-4
    assert res.asymptotically_stable == (res.min_radius < 1)
    # the certificate of the last feasible solve really is one: check it independently
    c = res.min_radius_certificate
    X = np.asarray(c.X)
    rho = c.region.radius
    Kcl = model.A[:, None] + model.B[:, None] @ res.K[None, :]
    for i in range(4):
        for j in range(i, 4):
            G = 0.5 * (Kcl[i, j] + Kcl[j, i])
            # G X Gᵀ ≺ ρ² X  ⇔  ‖X^{-1/2} G X^{1/2}‖ < ρ
            w, V = np.linalg.eigh(X)
            Xh, Xih = (V * np.sqrt(w)) @ V.T, (V / np.sqrt(w)) @ V.T
            assert np.linalg.norm(Xih @ G @ Xh, 2) < rho
    # below the lower end of the bracket, verify_pdc must not certify
    low = ts.verify_pdc(model, res.K, ts.Disk(0, res.min_radius_lower * (1 - 1e-3)))
    assert low.status != "feasible"
    assert "ρ" in res.summary() and "asymptotically stable" in res.summary()


def test_loss_of_control_authority_is_not_certified_stable():
    # B_2 = -B_1: at h = (1/2, 1/2) the blended input matrix vanishes and the open-loop
    # eigenvalue 1.05 cannot be moved, so no radius below 1.05 exists for any gains.
    A = np.array([[1.05, 0.1], [0.0, 0.9]])
    B = np.array([[0.0], [0.1]])
    model = TSModel.from_vertices(np.stack([A, A]), np.stack([B, -B]), dt=0.1)
    res = lqr_then_verify(model, np.eye(2), np.eye(1), delta_r=5e-4)
    assert res.status != "feasible"
    assert not res.asymptotically_stable
    assert res.min_radius_lower >= 1.05 - 1e-9
    assert "NO asymptotic stability" in res.summary()
    assert "NO asymptotic stability" in repr(res)


def test_common_B_uses_diagonal_conditions():
    rng = np.random.default_rng(7)
    A = np.eye(2) + 0.05 * rng.normal(size=(4, 2, 2))
    model = TSModel.from_vertices(A, np.array([[0.0], [0.05]]), dt=0.05)
    res = lqr_then_verify(model, np.eye(2), np.eye(1))
    assert res.certificate.conditions == "diagonal"
    assert len([c for c in res.certificate.lmis if c.name.startswith("region")]) == 4


def test_errors():
    model = _model()
    cont = TSModel.from_vertices(model.A, model.B)
    with pytest.raises(InvalidInputError, match="DISCRETE"):
        lqr_then_verify(cont, np.eye(3), np.eye(1))
    with pytest.raises(InvalidInputError, match="Q must have shape"):
        lqr_then_verify(model, np.eye(2), np.eye(1))
    with pytest.raises(InvalidInputError, match="R must be positive definite"):
        lqr_then_verify(model, np.eye(3), np.zeros((1, 1)))
    with pytest.raises(InvalidInputError, match="symmetric"):
        lqr_then_verify(model, np.array([[1, 1, 0], [0, 1, 0], [0, 0, 1.0]]), np.eye(1))
    with pytest.raises(InvalidInputError, match="finite"):
        lqr_then_verify(model, np.full((3, 3), np.nan), np.eye(1))
    with pytest.raises(InvalidInputError, match="delta_r"):
        lqr_then_verify(model, np.eye(3), np.eye(1), delta_r=-2.0)
    # vertex 1 (0-based) has an uncontrollable unstable mode (x1 is decoupled from u and grows)
    A = np.array([[[0.9, 0.0], [0.1, 0.8]], [[1.2, 0.0], [0.0, 0.8]]])
    B = np.array([[[1.0], [1.0]], [[0.0], [1.0]]])
    with pytest.raises(UnstabilizableError, match="vertex 1 is"):
        lqr_then_verify(TSModel.from_vertices(A, B, dt=0.1), np.eye(2), np.eye(1))
