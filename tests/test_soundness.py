"""Soundness of the verdicts (issue 9): no "infeasible" on feasible problems, no "feasible" that an
independent numpy check rejects, and no verdict that changes when the data or time is rescaled.

The independent checks here do not use the certificate code: they take the returned X and K,
form the closed-loop matrices themselves and test the Lyapunov inequality at the vertices and at
sampled memberships.
"""

from __future__ import annotations

import numpy as np
import pytest

from tstoolbox import TSModel, pdc_synthesis, verify_pdc
from tstoolbox.lmi.backends import BACKENDS
from tstoolbox.lmi.engine.certificate import dual_check
from tstoolbox.lmi.engine.program import LMIProgram

# (backend, solver) pairs of every back end that is installed here
COMBOS = [(b, s) for b in ("native", "cvxpy", "picos") for s in BACKENDS[b].solvers
          if BACKENDS[b].available(s)]

A_ISSUE = np.array([[[0.0, 1.0], [2.0, -1.0]], [[0.0, 1.0], [-1.0, -1.0]]])
B_ISSUE = np.array([[[0.0], [1.0]], [[0.0], [0.5]]])


def closed_loop_ok(model: TSModel, K: np.ndarray, P: np.ndarray, n_samples: int = 200,
                   seed: int = 0) -> bool:
    """Independent check: V = xᵀPx decreases for the blended PDC loop at sampled memberships.

    A(h) = Σ_i Σ_j h_i h_j (A_i + B_i K_j); continuous: A(h)ᵀP + P A(h) ≺ 0, discrete:
    A(h)ᵀ P A(h) − P ≺ 0, at every vertex and at ``n_samples`` random h on the simplex.
    """
    r = model.n_vertices
    rng = np.random.default_rng(seed)
    H = np.vstack([np.eye(r), rng.dirichlet(np.ones(r), size=n_samples)])
    G = model.A[:, None] + np.einsum("inm,jmk->ijnk", model.B, K)  # (r, r, n, n)
    Acl = np.einsum("si,sj,ijnk->snk", H, H, G)
    P = 0.5 * (P + P.T)
    if np.linalg.eigvalsh(P)[0] <= 0:
        return False
    if model.is_discrete:
        L = np.swapaxes(Acl, 1, 2) @ P @ Acl - P
    else:
        L = np.swapaxes(Acl, 1, 2) @ P + P @ Acl
    return bool(np.all(np.linalg.eigvalsh(0.5 * (L + np.swapaxes(L, 1, 2)))[:, -1] < 0))


# the symmetries of the problem: time scaling (A, B → cA, cB) and input scaling (B → cB)
@pytest.mark.parametrize(("sa", "sb"), [(1.0, 1e-8), (1e-10, 1e-10), (1e10, 1e10),
                                        (1.0, 1e-10), (1.0, 1e10)])
def test_issue_example_stays_feasible_under_scaling_with_every_solver(sa: float, sb: float) -> None:
    # a feasible problem (the unscaled one is feasible with every solver) stays so with every
    # back end: the input and time units are reductions (powers of ten from the data norms),
    # so every solver sees the numbers of the unscaled problem
    model = TSModel.from_vertices(A_ISSUE * sa, B_ISSUE * sb)
    for backend, solver in COMBOS:
        d = pdc_synthesis(model, backend=backend, solver=solver)
        assert d.status == "feasible", (backend, solver, d.certificate.summary())
        assert closed_loop_ok(model, d.K, d.P), (backend, solver)


def test_issue_example_is_feasible_with_every_solver() -> None:
    model = TSModel.from_vertices(A_ISSUE, B_ISSUE)
    for backend, solver in COMBOS:
        d = pdc_synthesis(model, backend=backend, solver=solver)
        assert d.status == "feasible", (backend, solver, d.certificate.summary())


@pytest.mark.parametrize(("sa", "sb"), [(1.0, 1.0), (1.0, 1e-8), (1e10, 1e10), (1.0, 1e10),
                                        (1e-10, 1e-10), (1.0, 1e-10)])
def test_default_solver_verdict_does_not_change_under_scaling(sa: float, sb: float) -> None:
    model = TSModel.from_vertices(A_ISSUE * sa, B_ISSUE * sb)
    d = pdc_synthesis(model)
    assert d.status == "feasible", d.certificate.summary()
    assert closed_loop_ok(model, d.K, d.P)


def test_inaccurate_message_names_a_solver_to_try() -> None:
    # an absolute eigenvalue tolerance used to accept these duals: now they are judged PSD-part
    # first, and the failure says what to do
    prog = LMIProgram()
    X = prog.symmetric("X", 1)
    prog.add("X > 0", -X)
    prog.add("stable", -X)  # feasible: X = 1 works
    prog.add("bound", X - 1e11 * np.eye(1), "nonstrict")
    prog.initial["X"] = 0.5 * np.eye(1)
    # Z on the strict LMIs cancels only with a *negative* dual on the bound: the old check saw
    # min_eig = −2e-9 ≥ −1e-8 and a value of +200 ≥ 0 and called this a Farkas certificate
    d = dual_check(prog, [np.eye(1) * 0.5, np.eye(1) * 0.5, -2e-9 * np.eye(1)])
    assert d is not None and not d.passed
    # a genuine certificate (2X ≺ 0 next to X ≻ 0) passes, and stays passed under rescaling
    for c in (1e-10, 1.0, 1e10):
        prog = LMIProgram()
        X = prog.symmetric("X", 1)
        prog.add("X > 0", -X)
        prog.add("unstable", c * X)
        prog.add("normalization", X - np.eye(1), "normalization")
        prog.initial["X"] = 0.5 * np.eye(1)
        d = dual_check(prog, [c * np.eye(1), np.eye(1), np.zeros((1, 1))])
        assert d is not None and d.passed and d.margin_bound <= 1e-12, (c, d)
        # duals leaning on the normalization: it is not part of the system judged, so its dual
        # is dropped and the rest projected back onto the equality constraints — here that
        # leaves a genuine certificate of the strict LMIs (the problem *is* infeasible)
        d = dual_check(prog, [1.5 * c * np.eye(1), np.eye(1), 0.5 * c * np.eye(1)])
        assert d is not None and d.passed and d.margin_bound <= 1e-12, (c, d)
        # ... but on a feasible problem (X ≻ 0 and −cX ≺ 0) duals that cancel only against the
        # normalization's (−Z₁ − cZ₂ + W = 0, value −tr W < 0) prove nothing
        prog = LMIProgram()
        X = prog.symmetric("X", 1)
        prog.add("X > 0", -X)
        prog.add("stable", -c * X)
        prog.add("normalization", X - np.eye(1), "normalization")
        d = dual_check(prog, [0.5 * np.eye(1), 0.5 / c * np.eye(1), np.eye(1)])
        assert d is None or not d.passed, (c, d)


def test_tiny_B_pairs_are_not_dropped() -> None:
    # issue 9, point 2: B = ±[0; 1e-13], K = ±[[−2, −2]]/1e-13. The B_i differ (relative to their
    # size they are opposite), the cross terms B_i K_j are O(1), and the blended loop
    # A + ½(B_1 K_2 + B_2 K_1) has an eigenvalue at 1: no pair may be dropped.
    A = np.array([[[0.0, 1.0], [1.0, 0.0]]] * 2)
    B = np.array([[[0.0], [1e-13]], [[0.0], [-1e-13]]])
    K = np.array([[[-2.0, -2.0]], [[2.0, 2.0]]]) / 1e-13
    model = TSModel.from_vertices(A, B)
    assert not model.common_B
    cert = verify_pdc(model, K)
    assert cert.conditions == "tanaka-wang" and cert.extra["n_implied_pairs"] == 0
    assert cert.status == "infeasible", cert.summary()
    # independent: the blended loop at h = (½, ½) is unstable
    G = 0.25 * sum(A[i] + B[i] @ K[j] for i in range(2) for j in range(2))
    assert np.linalg.eigvals(G).real.max() >= 1.0 - 1e-9
    # the same check at unit scale (B = ±[0; 1], K = ±[[−2, −2]]) gives the same verdict
    cert1 = verify_pdc(TSModel.from_vertices(A, B * 1e13), K * 1e-13)
    assert cert1.status == cert.status and cert1.conditions == cert.conditions


def test_identical_B_still_uses_the_diagonal_conditions() -> None:
    A = np.array([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]])
    B = np.array([[0.0], [1e-13]])
    model = TSModel.from_vertices(A, B)
    K = np.array([[[-4.0, -3.0]], [[-5.0, -3.0]]]) / 1e-13
    cert = verify_pdc(model, K)
    assert cert.conditions == "diagonal" and cert.status == "feasible"
    P = cert.P
    assert closed_loop_ok(model, K, P)
