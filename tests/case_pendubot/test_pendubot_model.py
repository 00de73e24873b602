"""σ's, kinematics, nonlinear plant and linear model of the pendubot, checked independently."""

from __future__ import annotations

import numpy as np
import pytest
from pendubot import (
    Parameters,
    discrete_ts_model,
    kinematic_matrix,
    kinematic_sigmas,
    linear_model,
    plant_rhs,
    point_velocity,
    rk4_hold,
    sigmas,
    ts_model,
)

import tstoolbox

PARAMS = [Parameters(), Parameters(m1=1.3, m2=0.25, L1=0.2, L2=0.5, r=0.05, w=0.2, P=0.02)]


# --- an independent Euler–Lagrange computation: positions -> finite-difference Jacobians ------
def _positions(q: np.ndarray, p: Parameters) -> tuple[np.ndarray, np.ndarray]:
    s, t1, t2 = q
    c1 = np.array([s + p.l1 * np.sin(t1), p.l1 * np.cos(t1)])
    c2 = np.array([s + p.L1 * np.sin(t1) + p.l2 * np.sin(t2), p.L1 * np.cos(t1) + p.l2 * np.cos(t2)])
    return c1, c2


def _jac(f, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = [(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(len(q))]
    return np.stack(cols, axis=-1)


def _mass3(q: np.ndarray, p: Parameters) -> np.ndarray:
    """3×3 mass matrix in (s, θ1, θ2) from T = Σ ½ m |v|² + ½ I θ'²."""
    J1 = _jac(lambda z: _positions(z, p)[0], q)
    J2 = _jac(lambda z: _positions(z, p)[1], q)
    return p.m1 * J1.T @ J1 + p.m2 * J2.T @ J2 + np.diag([0.0, p.I1, p.I2])


def _grad_U(q: np.ndarray, p: Parameters, h: float = 1e-4) -> np.ndarray:
    U = lambda z: p.g * (p.m1 * _positions(z, p)[0][1] + p.m2 * _positions(z, p)[1][1])  # noqa: E731
    return np.array([(U(q + h * e) - U(q - h * e)) / (2 * h) for e in np.eye(3)])


@pytest.mark.parametrize("p", PARAMS)
def test_sigmas_match_independent_euler_lagrange(p: Parameters) -> None:
    q0 = np.zeros(3)
    M = _mass3(q0, p)
    M0, b = M[1:, 1:], M[1:, 0]
    # Gravity stiffness: Hessian of U in (θ1, θ2) by differences of its gradient.
    h = 1e-4
    H = np.stack([(_grad_U(q0 + h * e, p) - _grad_U(q0 - h * e, p))[1:] / (2 * h) for e in np.eye(3)[1:]], axis=1)
    A = -np.linalg.solve(M0, H)  # θ'' = A θ + c s''
    c = -np.linalg.solve(M0, b) * p.r / 2  # per unit (α_R + α_L)
    s = sigmas(p)
    assert set(s) == {f"sigma{i}" for i in range(1, 7)}
    expected = {"sigma1": A[0, 0], "sigma2": A[0, 1], "sigma3": c[0], "sigma4": A[1, 0], "sigma5": A[1, 1], "sigma6": c[1]}
    for k, v in expected.items():
        assert s[k] == pytest.approx(v, rel=1e-6, abs=1e-9), k


def test_sigma_signs_for_table2() -> None:
    s = sigmas()
    # Lost in the extraction: σ2, σ3, σ4 < 0; σ6 > 0 because m1 l1² + I1 − m1 l1 L1 < 0 here.
    assert s["sigma1"] > 0 and s["sigma5"] > 0
    assert s["sigma2"] < 0 and s["sigma3"] < 0 and s["sigma4"] < 0
    assert s["sigma6"] > 0


@pytest.mark.parametrize("p", PARAMS)
def test_plant_accelerations_match_independent_model_at_rest(p: Parameters) -> None:
    rng = np.random.default_rng(1)
    for _ in range(5):
        t1, t2 = rng.uniform(-0.8, 0.8, 2)
        aR, aL = rng.normal(0, 5, 2)
        q = np.array([0.0, t1, t2])
        M = _mass3(q, p)
        rhs = -_grad_U(q, p)[1:] - M[1:, 0] * p.r / 2 * (aR + aL)
        expected = np.linalg.solve(M[1:, 1:], rhs)
        state = np.zeros(9)
        state[2:4] = t1, t2
        got = plant_rhs(state, [aR, aL], p)[6:8]
        np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("p", PARAMS)
def test_plant_conserves_energy_with_wheels_at_rest(p: Parameters) -> None:
    """Coriolis/centrifugal terms: with α = 0 and the wheels at rest, T + U is constant."""
    rng = np.random.default_rng(2)
    s = np.zeros((4, 9))
    s[:, 2:4] = rng.uniform(-1.0, 1.0, (4, 2))
    s[:, 6:8] = rng.uniform(-3.0, 3.0, (4, 2))

    def energy(st: np.ndarray) -> np.ndarray:
        out = []
        for row in st:
            q = np.array([0.0, row[2], row[3]])
            qd = np.array([0.0, row[6], row[7]])
            U = p.g * (p.m1 * _positions(q, p)[0][1] + p.m2 * _positions(q, p)[1][1])
            out.append(0.5 * qd @ _mass3(q, p) @ qd + U)
        return np.array(out)

    E0 = energy(s)
    for _ in range(50):
        s = rk4_hold(s, np.zeros((4, 2)), 0.01, p, n_sub=20)
    assert np.abs(s[:, 2:4]).max() > 0.1  # it actually moved
    np.testing.assert_allclose(energy(s), E0, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("p", PARAMS)
def test_kinematics_displaced_point(p: Parameters) -> None:
    """x_P = x_c + P (cos, sin) with the unicycle axle centre; θ3' = (r/w)(ω_R − ω_L)."""
    rng = np.random.default_rng(3)
    th, wR, wL = rng.uniform(-3, 3, (3, 20))
    v = p.r / 2 * (wR + wL)
    om = p.r / p.w * (wR - wL)
    xd, yd, td = point_velocity(th, wR, wL, p)
    np.testing.assert_allclose(td, om)
    np.testing.assert_allclose(xd, v * np.cos(th) - p.P * np.sin(th) * om, atol=1e-15)
    np.testing.assert_allclose(yd, v * np.sin(th) + p.P * np.cos(th) * om, atol=1e-15)
    J = kinematic_matrix(np.cos(th), np.sin(th), p)
    np.testing.assert_allclose(np.einsum("nij,jn->in", J, np.stack([wR, wL])), np.stack([xd, yd]), atol=1e-15)
    # (12) in the σ7…σ10 notation:
    s = kinematic_sigmas(th, p)
    np.testing.assert_allclose(J[:, 0, 0], (s["sigma10"] - s["sigma7"]) / (2 * p.w))
    np.testing.assert_allclose(J[:, 0, 1], (s["sigma10"] + s["sigma7"]) / (2 * p.w))
    np.testing.assert_allclose(J[:, 1, 0], (s["sigma9"] + s["sigma8"]) / (2 * p.w))
    np.testing.assert_allclose(J[:, 1, 1], (s["sigma9"] - s["sigma8"]) / (2 * p.w))
    np.testing.assert_allclose(np.linalg.det(J), -(p.r**2) * p.P / p.w)
    assert np.linalg.det(kinematic_matrix(0.0, 0.0, p)) == 0.0


@pytest.mark.parametrize("p", PARAMS)
@pytest.mark.parametrize("theta3", [0.0, np.pi / 4, 2.0, -2.7])
def test_linear_model_matches_finite_differences_of_plant(p: Parameters, theta3: float) -> None:
    x0 = np.zeros(9)
    x0[8] = theta3
    x0[4:6] = 0.3, -0.2  # the kinematic rows are linear in the wheel speeds anyway
    h = 1e-6
    f = lambda s, a: plant_rhs(s, a, p)[:8]  # noqa: E731
    A_fd = np.stack([(f(x0 + h * e, np.zeros(2)) - f(x0 - h * e, np.zeros(2))) / (2 * h) for e in np.eye(9)[:8]], axis=1)
    B_fd = np.stack([(f(x0, h * e) - f(x0, -h * e)) / (2 * h) for e in np.eye(2)], axis=1)
    A, B = linear_model(p).evaluate(np.array([np.cos(theta3), np.sin(theta3)]))
    np.testing.assert_allclose(A, A_fd, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(B, B_fd, rtol=1e-6, atol=1e-9)


def test_ts_model_vertices_and_discretization() -> None:
    p = Parameters()
    lpv = linear_model(p)
    ts = ts_model(p)
    corners = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]], dtype=float)  # paper's h1…h4
    for i, z in enumerate(corners):
        np.testing.assert_allclose(ts.A[i], lpv.evaluate(z)[0])
    d = discrete_ts_model(p, 0.01)
    assert d.dt == 0.01 and d.discretization.matches_frozen_blend and d.discretization.input_matrix_varies
    # Discrete H_i: x, y rows are (Ts²/2) J(ρ_i) (the wheel-speed rows are Ts I).
    for i, z in enumerate(corners):
        np.testing.assert_allclose(d.B[i, :2], 0.5 * 0.01**2 * kinematic_matrix(*z, p), rtol=1e-12, atol=1e-18)
        Ad, Bd = tstoolbox.zoh(*lpv.evaluate(z), 0.01)
        np.testing.assert_allclose(d.A[i], Ad)
        np.testing.assert_allclose(d.B[i], Bd)


def test_rho_origin_makes_xy_uncontrollable() -> None:
    """At ρ = (0, 0) (inside the box, on no heading) every closed loop has eigenvalue 1 twice."""
    import control

    d = discrete_ts_model()
    A, B = d.blend(np.array([0.0, 0.0]))
    assert np.linalg.matrix_rank(control.ctrb(A, B)) == 6
    K = np.random.default_rng(4).normal(size=(2, 8)) * 100
    ev = np.linalg.eigvals(A + B @ K)
    assert np.sum(np.isclose(ev, 1.0, atol=1e-9)) == 2


def test_parameters_validation() -> None:
    with pytest.raises(tstoolbox.TSToolboxError, match="m1"):
        Parameters(m1=-1.0)
    with pytest.raises(tstoolbox.TSToolboxError, match="params"):
        sigmas("table2")  # type: ignore[arg-type]
    with pytest.raises(tstoolbox.TSToolboxError, match=r"\(\.\.\., 9\)"):
        plant_rhs(np.zeros(8), np.zeros(2))
