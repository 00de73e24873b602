"""Every proven premise bound is within its ``rtol`` of the sampled range, or the report says
why (issue 28) — on the models of the examples and the piecewise models. The tanh-smoothing
case of the issue (proven [−29.0, 28.7] against sampled [−4.3, 21.4]) was the dependency
effect of interval arithmetic in six variables with the branch and bound's budget exhausted
and no word in the report: a sum of terms in disjoint variables is now enclosed part by part
(exact sum of ranges), and a bound that stays loose names the premise and the budget."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from _piecewise_models import MODELS

import tstoolbox as ts
from tstoolbox.model.interval import enclose

x1, x2, x3, x4, x5, x6, u = sp.symbols("x1:7 u")
S6 = [x1, x2, x3, x4, x5, x6]
BOX6 = {s: (-2.0, 2.0) for s in S6}
EPS = sp.Rational(1, 5)
D = 1 - EPS**2 * sp.cos(x3) ** 2
# smoothed Coulomb friction between neighbouring masses (tanh), a six-state chain
FRICTION = ((x1 - x2) * sp.tanh(3 * (x1 - x2)) + (x3 - x4) * sp.tanh(3 * (x3 - x4))
            - x5 * x6 * sp.tanh(x5 - x6))
CHAIN = [x2, -x1 - x2, x4, -x3 - x4, x6, -x5 - FRICTION * x6 + u]

CATALOG = {
    "tora": ([x2, (-x1 + EPS * x4**2 * sp.sin(x3) - EPS * sp.cos(x3) * u) / D, x4,
              (EPS * sp.cos(x3) * (x1 - EPS * x4**2 * sp.sin(x3)) + u) / D], [x1, x2, x3, x4],
             {x1: (-1, 1), x2: (-1, 1), x3: (-1, 1), x4: (-2, 2)}),
    "pendulum": ([x2, sp.sin(x1) - x2 * sp.Abs(x2) / 4 + (1 + x1**2) * u], [x1, x2],
                 {x1: (-1.5, 1.5), x2: (-3.0, 3.0)}),
    "tanh friction chain": (CHAIN, S6, BOX6),
    **{k: v[:3] for k, v in MODELS.items()},
}


@pytest.mark.parametrize("name", list(CATALOG))
def test_every_bound_is_within_rtol_or_the_report_says_why(name) -> None:
    rhs, states, box = CATALOG[name]
    model = ts.from_sympy(rhs, states, [u], box)
    text = model.report()
    for j, q in enumerate(model.premises):
        r = q.range
        assert r.lo <= r.sampled_lo <= r.sampled_hi <= r.hi
        if r.gap > 2e-3:
            assert r.exhausted and f"z{j} {q.name}: proven bounds" in text, (name, q.name, r)


def test_the_tanh_smoothing_premise_is_tight_now() -> None:
    model = ts.from_sympy(CHAIN, S6, [u], BOX6)
    (q,) = [q for q in model.premises if q.expr.has(sp.tanh)]
    r = q.range
    assert not r.exhausted and r.gap <= 2e-3, r
    # the true range, each term attained alone (at corners and on the diagonals): the premise
    # is -FRICTION/x6-part oriented by from_sympy, one of [lo, hi] = ±[-(8 tanh 12 + 4 tanh 4), 4 tanh 4]
    true = sorted(abs(v) for v in (8 * np.tanh(12) + 4 * np.tanh(4), 4 * np.tanh(4)))
    got = sorted(abs(b) for b in (r.lo, r.hi))
    width = r.hi - r.lo
    assert all(t <= g <= t + 2e-3 * width for t, g in zip(true, got, strict=True)), (r, true)


def test_a_bound_left_loose_by_the_budget_is_named_with_the_fix() -> None:
    # six variables, not separable: the budget runs out on the upper side
    z = x4 * x5 * (x1 - x6) + (x3 - x4) * (1 - x1**2 - x2**2) * sp.tanh(4 * x3)
    rhs = [x2, -x1 - x2, x4, -x3 - x4, x6, -x5 - z * x6 + u]
    model = ts.from_sympy(rhs, S6, [u], BOX6, max_boxes=300)
    text = model.report()
    (j, q), = [(j, q) for j, q in enumerate(model.premises) if q.expr.has(sp.tanh)]
    assert q.range.exhausted and q.range.gap > 2e-3
    assert (f"z{j} {q.name}: proven bounds {q.range.gap:.1e} wider than the sampled range, "
            "beyond rtol: the branch-and-bound budget (300 interval evaluations per side) ran "
            "out on the") in text
    assert "Tighten: a smaller box, or a larger max_boxes." in text
    # the fix named, applied: a larger budget gives a tighter bound
    tight = enclose(q.expr, BOX6, max_boxes=1200)
    assert tight.gap < q.range.gap


def test_separable_sums_are_enclosed_part_by_part() -> None:
    e = FRICTION
    r = enclose(e, BOX6)
    assert "separable sum" in r.method and r.gap <= 2e-3
    g = np.linspace(-2, 2, 41)
    f = sp.lambdify([x5, x6], -x5 * x6 * sp.tanh(x5 - x6), "numpy")
    X5, X6 = np.meshgrid(g, g)
    assert r.lo <= float(f(X5, X6).min()) + 0.0  # the x1..x4 terms are >= 0, 0 on the diagonal
