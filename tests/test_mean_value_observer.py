"""Issue 28 item 3: mean-value (Jacobian-polytope) observers, checked by independent means.

The FitzHugh–Nagumo neuron ``v' = v − v³/3 − w + I``, ``w' = ε (v + a − b w)`` with a constant
input current ``I`` and the membrane potential ``v`` measured. Independent of the toolbox: the
Jacobian written by hand, the mean-value matrix ``∫₀¹ ∂f/∂x(x̂ + s(x − x̂)) ds`` by Gauss–Legendre
quadrature, the plant and the observer integrated with scipy.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError

EPS, A_, B_, CUR = 0.08, 0.7, 0.8, 0.5
BOX = {"v": (-2.5, 2.5), "w": (-1.5, 2.5)}
C = np.array([[1.0, 0.0]])


def _fhn_sym() -> tuple[list, list, list]:
    v, w, cur = sp.symbols("v w I")
    return ([v - v**3 / 3 - w + cur, EPS * (v + A_ - B_ * w)], [v, w], [cur])


def _f(x: np.ndarray, cur: float = CUR) -> np.ndarray:
    v, w = x[..., 0], x[..., 1]
    return np.stack([v - v**3 / 3 - w + cur, EPS * (v + A_ - B_ * w)], axis=-1)


def _jac(x: np.ndarray) -> np.ndarray:
    """∂f/∂x by hand."""
    v = np.asarray(x)[..., 0]
    J = np.empty((*v.shape, 2, 2))
    J[..., 0, 0], J[..., 0, 1] = 1.0 - v**2, -1.0
    J[..., 1, 0], J[..., 1, 1] = EPS, -EPS * B_
    return J


def _mean_value_matrix(x: np.ndarray, xh: np.ndarray, k: int = 8) -> np.ndarray:
    s, wq = np.polynomial.legendre.leggauss(k)  # exact for the quadratic J along the segment
    s, wq = 0.5 * (s + 1.0), 0.5 * wq
    return sum(wi * _jac(xh + si * (x - xh)) for si, wi in zip(s, wq, strict=True))


def _model() -> ts.JacobianTSModel:
    rhs, states, inputs = _fhn_sym()
    return ts.jacobian_model(rhs, states, inputs, BOX, outputs=[states[0]])


def _box_points(rng: np.random.Generator, n: int) -> np.ndarray:
    lo = np.array([BOX["v"][0], BOX["w"][0]])
    hi = np.array([BOX["v"][1], BOX["w"][1]])
    return rng.uniform(lo, hi, size=(n, 2))


def test_jacobian_polytope_reproduces_the_hand_jacobian_and_covers_mean_value_matrices() -> None:
    m = _model()
    assert m.is_jacobian_model and m.n_vertices == 2 and m.C is not None
    np.testing.assert_array_equal(m.C[0], C)
    assert m.B[0].tolist() == [[1.0], [0.0]]  # ∂f/∂I, constant
    rng = np.random.default_rng(1)
    X = _box_points(rng, 400)
    z = m.premise_values(X)
    blend = np.tensordot(m.memberships(z), m.A, axes=(1, 0))
    np.testing.assert_allclose(blend, _jac(X), rtol=0, atol=1e-12)
    # every mean-value matrix of a pair of box points is a convex combination of the vertices:
    # here J11 = 1 − ζ with ζ = ∫ v² ds ∈ [0, 6.25] and the other entries constant
    Xh = _box_points(rng, 400)
    Mv = _mean_value_matrix(X, Xh)
    lo, hi = m.A[:, 0, 0].min(), m.A[:, 0, 0].max()
    assert np.all((Mv[:, 0, 0] >= lo - 1e-12) & (Mv[:, 0, 0] <= hi + 1e-12))
    np.testing.assert_allclose(Mv[:, 1:, :], np.broadcast_to(m.A[0, 1:, :], Mv[:, 1:, :].shape))
    # the mean value theorem itself, numerically: f(x) − f(x̂) = M (x − x̂)
    np.testing.assert_allclose(_f(X) - _f(Xh), np.einsum("nij,nj->ni", Mv, X - Xh),
                               rtol=0, atol=1e-12)


def test_affinely_related_entries_share_a_premise() -> None:
    x1, x2 = sp.symbols("x1 x2")
    # ∂f1/∂x1 = x1², ∂f2/∂x1 = 3 x1² + 1: one premise; ∂f2/∂x2 = cos x2 another
    m = ts.jacobian_model([x1**3 / 3 + x2, x1**3 + x1 + sp.sin(x2)], [x1, x2], [],
                          {x1: (-1.0, 1.0), x2: (-1.0, 1.0)})
    assert [str(q.expr) for q in m.premises] == ["x1**2", "cos(x2)"]
    rng = np.random.default_rng(2)
    X = rng.uniform(-1.0, 1.0, (200, 2))
    blend = np.tensordot(m.memberships(m.premise_values(X)), m.A, axes=(1, 0))
    J = np.stack([np.stack([X[:, 0]**2, np.ones(200)], -1),
                  np.stack([3 * X[:, 0]**2 + 1, np.cos(X[:, 1])], -1)], 1)
    np.testing.assert_allclose(blend, J, rtol=0, atol=1e-12)


def test_common_gain_observer_converges_on_the_nonlinear_plant() -> None:
    m = _model()
    alpha = 0.05
    d = ts.observer_synthesis(m, C, common_gain=True, decay_rate=alpha, max_gain=50.0)
    assert d.status == "feasible" and d.mean_value and d.common_gain
    assert "unmeasured premises" in d.summary()
    Lc = d.gain
    assert Lc.shape == (2, 1) and np.all(d.L == Lc)
    k = np.sqrt(d.condition_number)
    rng = np.random.default_rng(3)
    for _ in range(4):
        x0 = rng.uniform([-1.5, -0.5], [1.5, 1.5])
        xh0 = x0 + rng.uniform(-0.8, 0.8, 2)

        def rhs(t: float, s: np.ndarray) -> np.ndarray:
            x, xh = s[:2], s[2:]
            return np.concatenate([_f(x), _f(xh) + Lc @ (C @ (x - xh))])

        T = 60.0
        sol = solve_ivp(rhs, (0.0, T), np.concatenate([x0, xh0]), rtol=1e-9, atol=1e-11,
                        dense_output=True, max_step=0.05)
        t = np.linspace(0.0, T, 601)
        S = sol.sol(t).T
        inside = np.all((S[:, [0, 2]] >= -2.5) & (S[:, [0, 2]] <= 2.5)
                        & (S[:, [1, 3]] >= -1.5) & (S[:, [1, 3]] <= 2.5))
        assert inside  # the certificate's hypothesis: x and x̂ stay in the box
        e = np.linalg.norm(S[:, :2] - S[:, 2:], axis=1)
        # the certified bound, ‖e(t)‖ ≤ √κ(P) e^{−αt} ‖e(0)‖, along the whole run
        assert np.all(e <= k * np.exp(-alpha * t) * e[0] * (1 + 1e-6) + 1e-9)
        assert e[-1] <= 1e-2 * e[0]  # converged (the slow mode is w, rate εb = 0.064)


def test_verify_observer_agrees_with_vertex_eigenvalues_and_sampled_jacobians() -> None:
    m = _model()
    alpha = 0.05
    Lc = ts.observer_synthesis(m, C, common_gain=True, decay_rate=alpha, max_gain=50.0).gain
    v = ts.verify_observer(m, C, Lc, decay_rate=alpha)
    assert v.status == "feasible" and v.mean_value and v.common_gain
    assert v.conditions == "diagonal (common gain)"
    P = v.P
    assert np.all(np.linalg.eigvalsh(P) > 0)
    for Ai in m.A:  # vertex eigenvalues
        assert np.linalg.eigvals(Ai - Lc @ C).real.max() < -alpha
    rng = np.random.default_rng(4)
    Mv = _mean_value_matrix(_box_points(rng, 500), _box_points(rng, 500))
    G = Mv - Lc @ C
    Q = np.einsum("ij,njk->nik", P, G)
    Q = Q + np.swapaxes(Q, 1, 2) + 2 * alpha * P
    assert np.linalg.eigvalsh(Q).max(axis=1).max() < 0
    # a gain that does not work: L = 0 leaves J11 = 1 − v² > 0 near v = 0
    bad = ts.verify_observer(m, C, np.zeros((2, 1)))
    assert bad.status == "infeasible"
    assert bad.certificate.dual is not None and bad.certificate.dual.passed
    assert np.linalg.eigvals(m.A[0]).real.max() > 0  # the independent reason
    # the same gain per vertex (r, n, p) is the common gain
    again = ts.verify_observer(m, C, np.broadcast_to(Lc, (2, 2, 1)), decay_rate=alpha)
    assert again.status == "feasible" and again.common_gain


def _infeasible_model() -> ts.JacobianTSModel:
    """x1' = x2²/2, x2' = x2, y = x1: J = [[0, x2], [0, 1]], x2 ∈ [−1, 1]. Each vertex is
    observable (J12 = ±1 ≠ 0), but no common L makes both A(±1) − L C Hurwitz: with
    G = [[−l1, z], [−l2, 1]] the trace needs l1 > 1 and det = −l1 + z l2 > 0 for z = ±1 needs
    l1 < −|l2|."""
    x1, x2 = sp.symbols("x1 x2")
    return ts.jacobian_model([x2**2 / 2, x2], [x1, x2], [], {x1: (-1.0, 1.0), x2: (-1.0, 1.0)},
                             outputs=[x1])


def test_common_gain_infeasible_with_a_checked_farkas_bound() -> None:
    m = _infeasible_model()
    for Ai in m.A:  # each vertex alone is observable
        assert np.linalg.matrix_rank(np.vstack([C, C @ Ai])) == 2
    d = ts.observer_synthesis(m, C, common_gain=True)
    assert d.status == "infeasible" and d.L is None
    dc = d.certificate.dual
    assert dc is not None and dc.passed
    # independent: on a grid of gains, some vertex of A_i − L C is never Hurwitz
    grid = np.linspace(-50.0, 50.0, 41)
    for l1 in grid:
        for l2 in grid:
            L = np.array([[l1], [l2]])
            assert max(np.linalg.eigvals(Ai - L @ C).real.max() for Ai in m.A) >= 0
    assert ts.verify_observer(m, C, [[2.0], [0.5]]).status == "infeasible"


def test_refusals_name_the_argument() -> None:
    m = _model()
    with pytest.raises(InvalidInputError, match="common_gain=True"):
        ts.observer_synthesis(m, C)
    with pytest.raises(InvalidInputError, match="common_gain"):
        ts.observer_synthesis(m, C, common_gain=1)
    with pytest.raises(InvalidInputError, match=r"L must have shape \(n, p\) = \(2, 1\)"):
        ts.verify_observer(m, C, np.zeros((3, 1)))
    rhs, states, inputs = _fhn_sym()
    with pytest.raises(InvalidInputError, match=r"outputs.*linear in the states"):
        ts.jacobian_model(rhs, states, inputs, BOX, outputs=[states[0] ** 2])
    u = inputs[0]
    with pytest.raises(InvalidInputError, match="give their bounds in box"):
        ts.jacobian_model([rhs[0] * (1 + u**2), rhs[1]], states, inputs, BOX)
    with pytest.raises(InvalidInputError, match="box does not bound w"):
        ts.jacobian_model(rhs, states, inputs, {"v": (-1.0, 1.0)})
    with pytest.raises(InvalidInputError, match="constant on the box"):
        ts.jacobian_model([states[1], -states[0]], states, [], BOX)


def test_per_vertex_gains_on_a_jacobian_model_need_every_pair_and_measured_premises() -> None:
    m = _model()  # its premise v² is a function of y = v: measured
    Lc = ts.observer_synthesis(m, C, common_gain=True, decay_rate=0.05, max_gain=50.0).gain
    Ls = np.stack([Lc, Lc + np.array([[0.5], [0.0]])])
    v = ts.verify_observer(m, C, Ls)
    assert v.conditions == "every pair (mean value)" and not v.common_gain
    assert len(v.certificate.lmis) >= 4 + 1  # 2 × 2 pairs and P ≻ 0
    assert v.status == "feasible"
    # with w measured instead, the premise v² is not: per-vertex gains are refused
    Cw = np.array([[0.0, 1.0]])
    with pytest.raises(InvalidInputError, match="vsq"):
        ts.verify_observer(m, Cw, np.array([[[1.0], [0.0]], [[2.0], [0.0]]]))


def test_common_gain_on_a_measured_premise_model_matches_per_vertex_theory() -> None:
    A = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
    m = ts.TSModel.from_vertices(A, [[0.0], [1.0]])
    d = ts.observer_synthesis(m, [[1.0, 0.0]], common_gain=True, decay_rate=1.0)
    assert d.status == "feasible" and d.common_gain and not d.mean_value
    assert np.all(d.L == d.L[0])
    for Ai in d.model.A:
        assert np.linalg.eigvals(Ai - d.gain @ np.array([[1.0, 0.0]])).real.max() < -1.0
    assert ts.verify_observer(m, [[1.0, 0.0]], d.gain, decay_rate=1.0).status == "feasible"


@pytest.mark.filterwarnings("ignore::tstoolbox.FragileDesignWarning")  # κ(P) in such units
@pytest.mark.parametrize("c", [1e-6, 1.0, 1e6])
@pytest.mark.parametrize("t", [1e-5, 1.0, 1e5])
def test_verdicts_do_not_depend_on_time_and_state_units(c: float, t: float) -> None:
    """Time units (A → cA, L → cL, α → cα) and state units (x = T x̃: A → T⁻¹AT, C → CT,
    L → T⁻¹L) change no verdict of verify_observer or of the common-gain synthesis."""
    m = _model()
    alpha = 0.05
    Lc = ts.observer_synthesis(m, C, common_gain=True, decay_rate=alpha, max_gain=50.0).gain
    T = np.diag([t, 1.0 / t])
    Ti = np.linalg.inv(T)
    As = np.array([c * Ti @ Ai @ T for Ai in m.A])
    ms = ts.TSModel.from_vertices(As, np.zeros((2, 1)))
    Cs = C @ T
    assert ts.verify_observer(ms, Cs, c * Ti @ Lc, decay_rate=c * alpha).status == "feasible"
    assert ts.verify_observer(ms, Cs, np.zeros((2, 1))).status == "infeasible"
    assert ts.observer_synthesis(ms, Cs, common_gain=True,
                                 decay_rate=c * alpha).status == "feasible"
    mi = _infeasible_model()
    Ai = np.array([c * Ti @ A @ T for A in mi.A])
    d = ts.observer_synthesis(ts.TSModel.from_vertices(Ai, np.zeros((2, 1))), Cs,
                              common_gain=True)
    assert d.status == "infeasible" and d.certificate.dual is not None
    assert d.certificate.dual.passed


def test_discrete_common_gain_and_per_vertex_verification_agree_with_spectral_checks() -> None:
    AD = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    m = ts.TSModel.from_vertices(AD, np.zeros((2, 1)), dt=0.1)
    Cd = np.array([[1.0, 0.0]])
    d = ts.observer_synthesis(m, Cd, common_gain=True, region=ts.Disk(0.0, 0.9))
    assert d.status == "feasible" and d.common_gain
    for Ai in AD:  # vertex eigenvalues inside the disk, and the returned P decreases
        G = Ai - d.gain @ Cd
        assert np.abs(np.linalg.eigvals(G)).max() < 0.9
        assert np.linalg.eigvalsh(G.T @ d.P @ G - 0.81 * d.P).max() < 0
    v = ts.verify_observer(m, Cd, d.gain, ts.Disk(0.0, 0.9))
    assert v.status == "feasible"
    # per-vertex gains of the (measured-premise) synthesis verify with the same relaxation
    pv = ts.observer_synthesis(m, Cd, decay_rate=1.0)
    assert ts.verify_observer(m, Cd, pv.L, decay_rate=1.0).status == "feasible"
    # and a gain that puts vertex 0 outside the unit disk is refuted
    bad = np.array([[0.0], [5.0]])
    assert np.abs(np.linalg.eigvals(AD[0] - bad @ Cd)).max() > 1.0
    r = ts.verify_observer(m, Cd, bad)
    assert r.status == "infeasible" and r.certificate.dual is not None
    assert r.certificate.dual.passed


def _hr(x: np.ndarray, cur: float = 3.0) -> np.ndarray:
    """Hindmarsh–Rose (a=1, b=3, c=1, d=5, r=0.005, s=4, x_R=−1.6), by hand."""
    X, Y, Z = x[..., 0], x[..., 1], x[..., 2]
    return np.stack([Y - X**3 + 3 * X**2 - Z + cur, 1 - 5 * X**2 - Y,
                     0.005 * (4 * (X + 1.6) - Z)], axis=-1)


def test_hindmarsh_rose_common_gain_holds_at_sampled_mean_value_matrices() -> None:
    """Three states, two premises (−3x² + 6x and x); the mean-value matrices are formed from
    central differences of the hand-written f (no sympy) and Gauss–Legendre quadrature."""
    x, y, z, cur = sp.symbols("x y z I")
    box = {x: (-2.0, 2.5), y: (-30.0, 2.0), z: (-1.0, 5.0)}
    m = ts.jacobian_model([y - x**3 + 3 * x**2 - z + cur, 1 - 5 * x**2 - y,
                           sp.Rational(5, 1000) * (4 * (x + sp.Rational(8, 5)) - z)],
                          [x, y, z], [cur], box, outputs=[x])
    assert m.n_vertices == 4
    alpha = 0.004
    d = ts.observer_synthesis(m, common_gain=True, decay_rate=alpha, max_gain=1000.0)
    assert d.status == "feasible" and d.mean_value
    Lc, Cx = d.gain, np.array([[1.0, 0.0, 0.0]])
    rng = np.random.default_rng(5)
    lo, hi = np.array([b[0] for b in box.values()]), np.array([b[1] for b in box.values()])
    X, Xh = rng.uniform(lo, hi, (300, 3)), rng.uniform(lo, hi, (300, 3))
    s, wq = np.polynomial.legendre.leggauss(8)
    h = 1e-5
    Mv = np.zeros((300, 3, 3))
    for si, wi in zip(0.5 * (s + 1), 0.5 * wq, strict=True):
        pt = Xh + si * (X - Xh)
        for k in range(3):
            dx = np.zeros(3)
            dx[k] = h
            Mv[:, :, k] += wi * (_hr(pt + dx) - _hr(pt - dx)) / (2 * h)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", Mv, X - Xh), _hr(X) - _hr(Xh),
                               rtol=1e-6, atol=1e-6)
    Q = np.einsum("ij,njk->nik", d.P, Mv - Lc @ Cx)
    Q = Q + np.swapaxes(Q, 1, 2) + 2 * alpha * d.P
    assert np.linalg.eigvalsh(Q).max() < 0
    assert ts.verify_observer(m, Cx, Lc, decay_rate=alpha).status == "feasible"
