"""Piecewise terms in from_sympy (issue 28, item 1): Chua's diode, a dead zone, Coulomb
friction (smoothed, and with sign), a saturating spring. Exact reconstruction at random states
and at the branch boundaries, proven bounds that contain the sampled ranges
(the C premise functions at and near every boundary: tests/codegen/test_premises_piecewise.py)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from _piecewise_models import DEAD, M0, M1, MODELS, points, ts_and_true, u, x1, x2
from mpmath import iv

import tstoolbox as ts
from tstoolbox import InvalidInputError
from tstoolbox.codegen.premises_c import float32_threshold
from tstoolbox.model.interval import enclose, interval_function
from tstoolbox.model.piecewise import to_piecewise
from tstoolbox.symbolic import NotFactorizableError

D = sp.Rational(3, 10)


@pytest.mark.parametrize("name", list(MODELS))
def test_piecewise_models_are_exact_at_random_states_and_at_the_boundaries(name) -> None:
    rhs, states, box, boundaries = MODELS[name]
    model = ts.from_sympy(rhs, states, [u], box)
    assert model.symbolic.reconstruction_error <= 1e-9
    X = points(box, states, boundaries, seed=3)
    U = np.random.default_rng(4).normal(size=(len(X), 1)) * 3
    G, F, scale = ts_and_true(model, rhs, states, X, U)
    assert np.max(np.abs(G - F) / scale) <= 1e-9
    # the proven bounds contain the values at every point (random and at the boundaries), up
    # to the float64 rounding of evaluating the premise (a few ulps of its size)
    Z = model.premise_values(X)
    for j, q in enumerate(model.premises):
        ulps = 1e-14 * max(abs(q.lo), abs(q.hi))
        assert q.lo - ulps <= Z[:, j].min() and Z[:, j].max() <= q.hi + ulps, (q.name, q.bounds)
        r = q.range
        assert r.lo <= r.sampled_lo and r.sampled_hi <= r.hi
        assert r.gap <= 2e-3, (q.name, r)  # and tight: within rtol = 1e-3 per side


def test_chua_has_one_piecewise_premise_with_the_exact_slope_range() -> None:
    rhs, states, box, _ = MODELS["chua"]
    model = ts.from_sympy(rhs, states, [u], box)
    (q,) = model.premises
    assert isinstance(q.expr, sp.Piecewise)
    # the diode's divided difference g(x)/x ranges over [m0 + (m1 - m0)/3 ... m1] on |x| <= 3:
    # its premise 15.6 (1 + g(x)/x) (A[0, 0] = -15.6 (1 + g/x)) ranges over 15.6 (1 + [m1, m0 + (m1 - m0)/3])
    lo = 15.6 * (1 + float(M1))
    hi = 15.6 * (1 + float(M0 + (M1 - M0) / 3))
    got = sorted(abs(b) for b in q.bounds)
    np.testing.assert_allclose(got, sorted([abs(lo), abs(hi)]), rtol=1e-12)


def test_enclosure_is_per_branch_over_the_part_of_the_box_its_condition_leaves() -> None:
    # 1 - d/x is unbounded on the box, bounded where x > d: only the restricted branch is finite
    x = sp.Symbol("x")
    dz = sp.Piecewise((1 - D / x, x > D), (1 + D / x, x < -D), (0, True))
    r = enclose(dz, {x: (-2.0, 3.0)})
    assert (r.lo, r.hi) == (pytest.approx(0.0, abs=1e-15), pytest.approx(0.9, abs=1e-15))
    assert r.lo <= 0.0
    assert r.n_boxes <= 4  # no subdivision needed: each branch is monotone on its part
    # Max / Min / sign / Heaviside against dense sampling, proven and tight
    y = sp.Symbol("y")
    for e, bx in [(sp.Max(x, y**2 - 1), {x: (-1.0, 0.5), y: (-1.0, 1.0)}),
                  (sp.Min(x, 1 - x) * y, {x: (-1.0, 2.0), y: (0.5, 1.0)}),
                  (sp.sign(x - 0.25) * (1 + y**2), {x: (-1.0, 1.0), y: (-1.0, 1.0)}),
                  (sp.Heaviside(x) + x, {x: (-1.0, 1.0)})]:
        r = enclose(e, bx)
        f = sp.lambdify(sorted(e.free_symbols, key=str), e, "numpy")
        g = [np.linspace(*bx[s], 201) for s in sorted(e.free_symbols, key=str)]
        vals = np.asarray(f(*np.meshgrid(*g)), float)
        assert r.lo <= vals.min() + 1e-15 and vals.max() <= r.hi + 1e-15
        assert r.gap <= 2e-3, (e, r)
    # a point interval on a boundary takes the convention of the model: sign(0) = 0
    f = interval_function(sp.sign(x), [x])
    assert (float(f([iv.mpf(0)]).a), float(f([iv.mpf(0)]).b)) == (0.0, 0.0)


def test_piecewise_forms_keep_the_boundary_conventions() -> None:
    x = sp.Symbol("x")
    for e in (sp.Abs(x + 1), sp.sign(2 - x), sp.Heaviside(x - 1), sp.Max(x, 1 - x),
              sp.Min(x, 2 * x), 2 * x + sp.Abs(x + 1) - sp.Abs(x - 1), DEAD.subs(x1, x)):
        pw = to_piecewise(e)
        assert isinstance(pw, sp.Piecewise)
        for v in (-1.0, 0.0, 0.3, -0.3, 0.5, 1.0, 2.0, 1.7):
            assert float(pw.subs(x, v)) == pytest.approx(float(e.subs(x, v)), abs=1e-15), (e, v)


def test_a_jump_at_zero_is_refused_and_the_fix_named_works() -> None:
    box = {x1: (-2.0, 2.0), x2: (-3.0, 3.0)}
    with pytest.raises(NotFactorizableError, match=r"divided difference .* unbounded .* "
                       r"Smooth it \(sign\(v\) -> tanh\(v/eps\)"):
        ts.from_sympy([x2, -x1 - 0.3 * x2 - 2 * sp.sign(x2) + u], [x1, x2], [u], box)
    model = ts.from_sympy([x2, -x1 - 0.3 * x2 - 2 * sp.tanh(x2 / 0.05) + u], [x1, x2], [u], box)
    assert model.symbolic.reconstruction_error <= 1e-9


def test_a_piecewise_without_a_true_branch_is_refused_naming_the_fix() -> None:
    box = {x1: (-2.0, 2.0), x2: (-3.0, 3.0)}
    bad = sp.Piecewise((x1, x1 > 0), (2 * x1, x1 < -1))
    with pytest.raises(InvalidInputError, match=r"rhs\[1\]: .* is not defined everywhere .* "
                       r"add a last branch \(expr, True\)"):
        ts.from_sympy([x2, -bad + u], [x1, x2], [u], box)
    ts.from_sympy([x2, -sp.Piecewise((x1, x1 > 0), (2 * x1, True)) + u], [x1, x2], [u], box)


def test_float32_thresholds_agree_with_the_float64_test_for_every_float32_input() -> None:
    rng = np.random.default_rng(0)
    for c in (0.1, -0.3, 1.0 / 3.0, 2.5, -1e-7, 1e20):
        c32 = np.float32(c)
        xs = np.array([np.nextafter(c32, np.float32(-np.inf)), c32,
                       np.nextafter(c32, np.float32(np.inf)),
                       *rng.normal(c, abs(c) * 1e-6 + 1e-30, 50).astype(np.float32)],
                      dtype=np.float32)
        for op, f in (("<", np.less), ("<=", np.less_equal), (">", np.greater),
                      (">=", np.greater_equal)):
            t, _ = float32_threshold(c, op)
            np.testing.assert_array_equal(f(xs, np.float32(t)), f(xs.astype(float), c))


def test_the_estimated_premise_observer_refuses_a_piecewise_premise() -> None:
    # sign(x2 - 0.1) x1: the derivative of each branch is 0, the jump makes the Lipschitz
    # constant infinite: a bound from the branches' derivatives would be a false certificate
    rhs, states, box, _ = MODELS["sign premise"]
    model = ts.from_sympy(rhs, states, [u], box)
    with pytest.raises(InvalidInputError, match=r"is piecewise: its Lipschitz constant.* not "
                       r"proven here .* \(add them to C"):
        ts.observer_synthesis(model, np.array([[1.0, 0.0]]), premises="estimated")
    # the fix named: measure the state the premise depends on
    assert ts.observer_synthesis(model, np.eye(2), premises="measured").status == "feasible"


def test_piecewise_outputs_and_piecewise_premises_given_by_the_user() -> None:
    box = {x1: (-2.0, 2.0), x2: (-3.0, 3.0)}
    rhs = [x2, -x1 - x2 * sp.Abs(x2) + u]
    # an output with a dead zone of the position: y = dz(x1), factorized like the drift
    m = ts.from_sympy(rhs, [x1, x2], [u], box, outputs=[DEAD, x1 * sp.sign(x2)])
    X = np.random.default_rng(1).uniform([-2, -3], [2, 3], (2000, 2))
    X[:10, 0] = [0.3, -0.3, 0.3 + 1e-12, -0.3 - 1e-12, 0.0, 2.0, -2.0, 1.0, 0.29, -0.31]
    X[10:15, 1] = 0.0
    h = m.memberships(m.premise_values(X))
    Cz = np.tensordot(h, m.C, axes=(1, 0))
    y = np.einsum("nij,nj->ni", Cz, X)
    f = sp.lambdify([x1, x2], [DEAD, x1 * sp.sign(x2)], "numpy")
    ref = np.stack([np.broadcast_to(np.asarray(v, float), (len(X),)) for v in f(*X.T)], 1)
    np.testing.assert_allclose(y, ref, atol=1e-12)
    # the premise given by the user as a piecewise expression is honoured
    mu = ts.from_sympy(rhs, [x1, x2], [u], box, premises={"absv": sp.Abs(x2)})
    assert [q.name for q in mu.premises] == ["absv"] and mu.premises[0].bounds == (0.0, 3.0)
    assert mu.symbolic.reconstruction_error <= 1e-9
