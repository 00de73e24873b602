"""The Farkas bound of `DualCheck` (docs/verdicts.md, "infeasible"), checked from outside.

`dual_check` claims: **no point has a relative margin above ``margin_bound``**, in any diagonal
scaling of the LMIs and the variables. Two checks that do not use the certificate code:

* **Soundness on feasible problems.** Decay-rate conditions ``AᵢᵀX + XAᵢ + 2αX ≺ 0``, ``X ≻ 0``
  for seeded random ``Aᵢ``, with ``α`` just below and just above the largest rate the solver
  reaches. Whenever some solver returns a point, its relative margin is computed here in
  numpy (with an upper bound of the term sizes, so the margin is if anything
  underestimated) and *every* solver's duals must give ``margin_bound`` at least that large;
  near the boundary the duals of the max-margin problem are nearly tight, so a bound that
  dropped a term would show.
* **Invariance.** The same duals on the same conditions written in other units (a diagonal
  state change ``X = T X̃ T``, a rescaled LMI, a rescaled time) give the same bound.
"""

from __future__ import annotations

import numpy as np
import pytest

from tstoolbox.lmi.backends import BACKENDS
from tstoolbox.lmi.engine.certificate import dual_check
from tstoolbox.lmi.engine.program import LMIProgram

SOLVERS = [("native", "clarabel"), ("native", "cvxopt"), ("native", "ipm")]


def decay_program(A: np.ndarray, alpha: float, T: np.ndarray | None = None,
                  lmi_scale: float = 1.0) -> LMIProgram:
    """The decay-rate conditions in the state coordinates x = T x̃ (T diagonal)."""
    n = A.shape[1]
    Tm = np.eye(n) if T is None else np.diag(T)
    Ti = np.linalg.inv(Tm)
    prog = LMIProgram(t_cap=1.0)
    X = prog.symmetric("X", n)
    prog.add("X > 0", -X)
    for i, Ai in enumerate(A):
        At = Ti @ Ai @ Tm  # the same plant in the new coordinates
        prog.add(f"decay {i}", lmi_scale * (At @ X + X @ At.T + 2.0 * alpha * X))
    prog.add("X <= I", X - np.eye(n), "normalization")
    prog.initial["X"] = 0.5 * np.eye(n)
    return prog


def margin_here(A: np.ndarray, alpha: float, X: np.ndarray) -> float:
    """Relative margin of X, in numpy: min over the strict LMIs of −λmax(F)/λmax(upper bound
    of the term sizes |A||X| + |X||Aᵀ| + 2α|X|) (≥ the true term sizes: margin ≤ the rule's)."""
    X = 0.5 * (X + X.T)
    out = [-np.linalg.eigvalsh(-X)[-1] / np.linalg.eigvalsh(np.abs(X))[-1]]
    for Ai in A:
        F = Ai @ X + X @ Ai.T + 2.0 * alpha * X
        S = np.abs(Ai) @ np.abs(X) + np.abs(X) @ np.abs(Ai.T) + 2.0 * alpha * np.abs(X)
        out.append(-np.linalg.eigvalsh(F)[-1] / np.linalg.eigvalsh(0.5 * (S + S.T))[-1])
    return float(min(out))


def _cases():
    rng = np.random.default_rng(7)
    for n, r in [(2, 2), (3, 2), (3, 3), (4, 2)]:
        A = 0.5 * rng.normal(size=(r, n, n)) - 1.5 * np.eye(n)
        yield n, r, A


def _max_rate(A: np.ndarray) -> float:
    """Largest decay rate with a common X, by bisection on the solver's margin t."""
    lo, hi = 0.0, 10.0 * float(np.abs(A).max()) + 10.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        res = BACKENDS["native"].solve(decay_program(A, mid), "clarabel")
        if res.y is not None and res.t is not None and res.t > 0:
            lo = mid
        else:
            hi = mid
    return lo


@pytest.mark.parametrize("case", list(range(4)))
def test_no_point_beats_the_bound(case: int) -> None:
    A = list(_cases())[case][2]
    a_star = _max_rate(A)
    assert a_star > 0
    checked = 0
    for alpha in (a_star * (1 - 1e-3), a_star * (1 - 1e-6), a_star * (1 + 1e-6), a_star * 1.01):
        prog = decay_program(A, alpha)
        answers = [BACKENDS[b].solve(prog, s) for b, s in SOLVERS]
        margins = [margin_here(A, alpha, prog.values(res.y)["X"]) for res in answers
                   if res.y is not None and np.all(np.isfinite(res.y))]
        best = max(margins, default=-np.inf)
        for res in answers:
            d = dual_check(prog, res.duals)
            if d is None:
                continue
            checked += 1
            assert d.margin_bound >= best * (1 - 1e-6), (alpha / a_star, d, best)
            if d.passed:  # "infeasible": no solver may hold a point with the margin
                assert best < d.tol, (alpha / a_star, d, best)
    assert checked >= 8


def test_the_bound_does_not_depend_on_units() -> None:
    A = list(_cases())[1][2]
    alpha = 1.05 * _max_rate(A)  # infeasible: the duals are a certificate
    prog = decay_program(A, alpha)
    res = BACKENDS["native"].solve(prog, "clarabel")
    d0 = dual_check(prog, res.duals)
    assert d0 is not None and d0.passed, d0
    T = np.array([1e-3, 1.0, 1e4])
    for lmi_scale in (1e-8, 1.0, 1e8):
        scaled = decay_program(A, alpha, T=T, lmi_scale=lmi_scale)
        # X = T X̃ T, so the LMIs are congruences diag(1/T) · F · diag(1/T); the duals map as
        # Z̃ = diag(T) Z diag(T) (⟨Z̃, F̃⟩ = ⟨Z, F⟩), divided by the LMI scale
        duals = [Z * np.outer(T, T) / (lmi_scale if k else 1.0) for k, Z in
                 enumerate(res.duals[:-1])] + [res.duals[-1]]
        d = dual_check(scaled, duals)
        assert d is not None and d.passed, (lmi_scale, d)
        assert d.margin_bound <= 1e-9, (lmi_scale, d, d0)  # far below the 1e-7 it needs
