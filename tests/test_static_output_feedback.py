"""Static output feedback PDC (issue 22 item 3): checks that do not reuse the theorem's LMIs.

The design's claim is about the closed loop ``ΣΣ h_i h_j (A_i + B_i F_j C)``; it is checked by
[verify_pdc][tstoolbox.verify_pdc] of ``K = F C`` (another theorem), the vertex eigenvalues,
``P``'s Lyapunov inequality at sampled memberships (numpy), and a simulation with
``u = Σ h_j(y) F_j y`` whose memberships switch. The double integrator with position output is
not stabilizable by any static output feedback (``x'' = f x₁`` has the poles ``±√f``): every
sufficient condition must say "infeasible", with a checked Farkas certificate.
"""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import InvalidInputError, Premise, TSModel

RNG_SEED = 20261224


def _switching_model(dt: float | None = None) -> TSModel:
    """x1 measured, the premise z = tanh(40 x1) ∈ [−1, 1] of the measured state: the
    memberships switch each time x1 changes sign."""
    z = Premise("z", (-1.0, 1.0), func=lambda x, e: np.tanh(40.0 * x[..., 0]))
    if dt is None:
        A = [[[1.0, 0.5], [0.0, -1.0]], [[2.0, 0.5], [0.3, -1.0]]]
        B = [[[1.0], [0.5]], [[1.5], [0.5]]]
    else:
        A = [[[1.02, 0.05], [0.0, 0.9]], [[1.05, 0.05], [0.02, 0.9]]]
        B = [[[0.1], [0.05]], [[0.15], [0.05]]]
    return TSModel.from_vertices(A, B, premises=[z], dt=dt)


C1 = np.array([[1.0, 0.0]])


def _closed(model: TSModel, F: np.ndarray, C: np.ndarray, h: np.ndarray) -> np.ndarray:
    r = model.n_vertices
    return sum(h[i] * h[j] * (model.A[i] + model.B[i] @ F[j] @ C)
               for i in range(r) for j in range(r))


def _sampled_decrease(model: TSModel, F: np.ndarray, C: np.ndarray, P: np.ndarray) -> float:
    """max over sampled memberships of λ_max of the Lyapunov inequality, relative to ‖P‖."""
    rng = np.random.default_rng(RNG_SEED)
    hs = [*np.eye(model.n_vertices), *rng.dirichlet(np.ones(model.n_vertices), 300)]
    worst = -np.inf
    for h in hs:
        G = _closed(model, F, C, h)
        Q = G.T @ P @ G - P if model.is_discrete else G.T @ P + P @ G
        worst = max(worst, float(np.linalg.eigvalsh(0.5 * (Q + Q.T))[-1]) / np.linalg.norm(P, 2))
    return worst


@pytest.mark.parametrize("dt", [None, 0.1])
def test_feasible_design_is_a_certified_closed_loop(dt: float | None) -> None:
    model = _switching_model(dt)
    d = ts.static_output_feedback_synthesis(model, C1)
    assert d.status == "feasible", d.summary()
    assert d.F is not None and d.F.shape == (2, 1, 1) and d.K is not None and d.P is not None
    np.testing.assert_allclose(d.K, d.F @ C1, rtol=0, atol=0)
    # another theorem verifies the closed loop of K = F C
    assert ts.verify_pdc(model, d.F @ C1).status == "feasible"
    # the frozen vertex loops
    for i in range(2):
        ev = np.linalg.eigvals(model.A[i] + model.B[i] @ d.F[i] @ C1)
        assert (np.abs(ev).max() < 1) if dt else (ev.real.max() < 0)
    # V = xᵀPx decreases for every sampled membership (P from the design)
    assert _sampled_decrease(model, d.F, C1, d.P) < 0
    # the structure: X C-invariant (C X = N C with the default complement)
    X = d.X
    N = C1 @ X @ C1.T @ np.linalg.inv(C1 @ C1.T)
    np.testing.assert_allclose(C1 @ X, N @ C1, atol=1e-12 * np.linalg.norm(X))


def test_switching_simulation_with_output_law_converges() -> None:
    model = _switching_model()
    d = ts.static_output_feedback_synthesis(model, C1)
    F = np.asarray(d.F)

    def law(t: float, x: np.ndarray) -> np.ndarray:
        h = model.memberships(model.premise_values(x))          # h from y = x1 only
        y = x @ C1.T                                             # (N, p)
        return np.einsum("nr,rmp,np->nm", h, F, y)

    x0 = [[0.8, -0.6], [-0.5, 0.9], [0.3, 0.3]]
    sim = ts.simulate(model, law, x0, T=10.0, output_dt=0.02, n_sub=1)
    x = np.asarray(sim.x)                                        # (N, T, n)
    assert x.shape[-1] == 2
    P = np.asarray(d.P)
    V = np.einsum("...i,ij,...j->...", x, P, x)
    assert np.all(V[:, -1] < 1e-6 * V[:, 0])
    assert np.all(np.diff(V, axis=-1) <= 1e-9 * V[:, :1])        # V never increases
    # the memberships did switch: x1 changed sign along the way
    assert np.any(np.diff(np.sign(x[:, :, 0]), axis=-1) != 0)


def test_complement_changes_the_condition() -> None:
    # x'' = a x + ..., u = f x1: stabilizable (f < −2), but a diagonal X cannot prove it:
    # (1, 1) entry of A X + X Aᵀ + B F C X + (·)ᵀ is 0 for X = diag
    A = [[[0.0, 1.0], [1.0, -1.0]], [[0.0, 1.0], [2.0, -1.0]]]
    m = TSModel.from_vertices(A, [[0.0], [1.0]])
    assert ts.static_output_feedback_synthesis(m, C1).status == "infeasible"
    d = ts.static_output_feedback_synthesis(m, C1, complement=[[0.5, 1.0]])
    assert d.status == "feasible"
    assert ts.verify_pdc(m, d.F @ C1).status == "feasible"
    assert _sampled_decrease(m, d.F, C1, d.P) < 0


@pytest.mark.parametrize("scale", [1.0, 1e-8, 1e8])
@pytest.mark.parametrize("R", [None, [[0.5, 1.0]], [[-2.0, 1.0]]])
def test_double_integrator_position_output_is_infeasible(scale: float, R: object) -> None:
    # x'' = u, y = x1: u = f y gives s² − f, never Hurwitz
    for f in np.linspace(-100, 100, 41):
        assert np.linalg.eigvals(np.array([[0.0, 1.0], [f, 0.0]])).real.max() >= 0
    m = TSModel.from_vertices([[[0.0, scale], [0.0, 0.0]]], [[0.0], [scale]])
    d = ts.static_output_feedback_synthesis(m, C1, complement=R)
    assert d.status == "infeasible", d.summary()
    assert d.F is None and d.certificate.dual is not None and d.certificate.dual.passed


@pytest.mark.filterwarnings("ignore::tstoolbox.FragileDesignWarning")
def test_verdict_survives_units() -> None:
    model = _switching_model()
    for c in (1e-6, 1e6):  # time units
        scaled = TSModel.from_vertices(c * np.asarray(model.A), c * np.asarray(model.B))
        d = ts.static_output_feedback_synthesis(scaled, C1)
        assert d.status == "feasible"
        assert ts.verify_pdc(scaled, d.F @ C1).status == "feasible"
    # states x = T x̃: C̃ = C T, the default complement (null(C̃)) is the same subspace
    T = np.diag([1e5, 1e-4])
    Ti = np.linalg.inv(T)
    At = np.stack([Ti @ a @ T for a in model.A])
    Bt = np.stack([Ti @ b for b in model.B])
    d = ts.static_output_feedback_synthesis(TSModel.from_vertices(At, Bt), C1 @ T)
    assert d.status == "feasible"
    for i in range(2):  # the same output law, in the original states
        assert np.linalg.eigvals(model.A[i] + model.B[i] @ d.F[i] @ C1).real.max() < 0
    assert ts.verify_pdc(TSModel.from_vertices(At, Bt), d.F @ C1 @ T).status == "feasible"


def test_refusals() -> None:
    model = _switching_model()
    with pytest.raises(InvalidInputError, match="full row rank"):
        ts.static_output_feedback_synthesis(model, [[1.0, 0.0], [2.0, 0.0]])
    with pytest.raises(InvalidInputError, match=r"C must have shape \(p, 2\)"):
        ts.static_output_feedback_synthesis(model, [[1.0, 0.0, 0.0]])
    with pytest.raises(InvalidInputError, match="C is required"):
        ts.static_output_feedback_synthesis(model)
    with pytest.raises(InvalidInputError, match="singular"):
        ts.static_output_feedback_synthesis(model, C1, complement=[[2.0, 0.0]])
    with pytest.raises(InvalidInputError, match=r"complement must have shape \(1, 2\)"):
        ts.static_output_feedback_synthesis(model, C1, complement=[[1.0, 0.0, 1.0]])
    with pytest.raises(InvalidInputError, match="premises must be"):
        ts.static_output_feedback_synthesis(model, C1, premises="estimated")
    # the premise depends on x1, which y = x2 does not measure
    with pytest.raises(InvalidInputError, match=r"premise 'z' depends on the unmeasured.*x1"):
        ts.static_output_feedback_synthesis(model, [[0.0, 1.0]])
    # model.C differing between vertices
    mc = TSModel.from_vertices(model.A, model.B, C=[[[1.0, 0.0]], [[0.0, 1.0]]])
    with pytest.raises(InvalidInputError, match="differs between vertices"):
        ts.static_output_feedback_synthesis(mc)


def test_model_C_is_the_default_output() -> None:
    model = _switching_model().replace(C=np.array([[[1.0, 0.0]]] * 2))
    d = ts.static_output_feedback_synthesis(model)
    assert d.status == "feasible" and d.C.tolist() == [[1.0, 0.0]]


@pytest.mark.filterwarnings("ignore::tstoolbox.FragileDesignWarning")
def test_two_outputs_two_inputs_at_a_decay_rate_near_its_limit() -> None:
    # p = 2 (X₁₁ is 2 × 2), rows of C not orthonormal; α = 1.98 is near the largest certified
    # rate (2: the state x3's own −2 is out of reach of y), so a wrong K X = F C X relation
    # would leave the real loop short of the rate somewhere
    A = [[[0.5, 1.0, 0.0], [0.0, -1.0, 1.0], [0.2, 0.0, -2.0]],
         [[1.0, 1.0, 0.0], [0.3, -1.0, 1.0], [0.2, 0.5, -2.0]]]
    B = [[[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]], [[1.2, 0.0], [0.0, 0.2], [0.0, 1.0]]]
    m = TSModel.from_vertices(A, B)
    C = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    alpha = 1.98
    d = ts.static_output_feedback_synthesis(m, C, decay_rate=alpha)
    assert d.status == "feasible" and d.F is not None and d.F.shape == (2, 2, 2)
    assert ts.verify_pdc(m, d.F @ C, ts.HalfPlane(alpha)).status == "feasible"
    for i in range(2):
        assert np.linalg.eigvals(m.A[i] + m.B[i] @ d.F[i] @ C).real.max() < -alpha
    P = np.asarray(d.P)
    rng = np.random.default_rng(RNG_SEED)
    for h in [*np.eye(2), *rng.dirichlet(np.ones(2), 200)]:
        G = _closed(m, d.F, C, h)
        Q = G.T @ P + P @ G + 2 * alpha * P
        assert np.linalg.eigvalsh(0.5 * (Q + Q.T))[-1] < 0


@pytest.mark.parametrize("dt", [None, 0.1])
def test_pole_region_pins_the_output_gain(dt: float | None) -> None:
    # one state measured through y = 2x: the poles a + b F_i · 2 must lie in a small disk, so
    # any error in the scale of F (K = F C) shows
    a = [[[1.0]], [[1.5]]] if dt is None else [[[1.1]], [[1.2]]]
    m = TSModel.from_vertices(a, [[1.0]], dt=dt)
    reg = ts.Disk(-3.0, 0.2) if dt is None else ts.Disk(0.3, 0.05)
    d = ts.static_output_feedback_synthesis(m, [[2.0]], region=reg)
    assert d.status == "feasible"
    poles = np.ravel(d.closed_loop_poles)
    assert np.all(np.abs(poles - reg.center) < reg.radius)
    assert ts.verify_pdc(m, d.F @ np.array([[2.0]]), reg).status == "feasible"


def test_closed_loop_check_judges_the_loop_of_F_C_itself() -> None:
    import dataclasses

    from tstoolbox.lmi.problems.static_output import StaticOutputFeedbackProblem, closed_loop_check

    model = _switching_model()
    d = ts.static_output_feedback_synthesis(model, C1)
    cert = d.certificate
    assert cert.extra["closed_loop_margin"] > 0
    problem = StaticOutputFeedbackProblem(model, C1, np.array([[0.0, 1.0]]), None,
                                          "tanaka-wang", None)
    assert closed_loop_check(problem, cert).status == "feasible"
    # the same X with gains that destabilize: the loop of K, not the solve's M_j, is judged
    wrong = dataclasses.replace(cert, K=-np.asarray(cert.K))
    again = closed_loop_check(problem, wrong)
    assert again.status == "inaccurate" and "K = F C" in again.message


@pytest.mark.parametrize("dt", [1e-3, 0.1, 10.0])
@pytest.mark.parametrize("R", [None, [[0.5, 1.0]], [[-2.0, 1.0]]])
def test_discrete_double_integrator_position_output_is_not_certified(dt: float,
                                                                     R: object) -> None:
    # x⁺ = [[1, dt], [0, 1]] x + [dt²/2; dt] u, u = f x1: the product of the poles is
    # 1 + f dt²/2 (< 1 needs f < 0) and p(1) = f dt² (> 0 needs f > 0): never Schur
    A = np.array([[1.0, dt], [0.0, 1.0]])
    B = np.array([[dt**2 / 2], [dt]])
    for f in np.linspace(-50, 50, 41) / dt**2:
        assert np.abs(np.linalg.eigvals(A + f * B @ C1)).max() >= 1 - 1e-12
    d = ts.static_output_feedback_synthesis(TSModel.from_vertices([A], [B], dt=dt), C1,
                                            complement=R)
    assert d.status != "feasible"
    if dt >= 0.1:
        assert d.status == "infeasible" and d.certificate.dual.passed, d.summary()
    elif d.status == "infeasible":
        assert d.certificate.dual.passed
