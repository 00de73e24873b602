"""Proven ranges of sympy expressions (tstoolbox.model.interval): sound, tight, refusals."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from tstoolbox import InvalidInputError
from tstoolbox.symbolic import UnboundedTermError, enclose

x, y = sp.symbols("x y")

CASES = [
    (sp.sinc(x), {x: (-6.0, 6.0)}),
    (sp.sinc(x), {x: (-20.0, 3.0)}),
    (sp.sinc(x), {x: (0.3, 0.4)}),
    (sp.sinc(3 * x) * x, {x: (-2.0, 2.0)}),
    (sp.cos(x) / (1 - sp.Rational(1, 4) * sp.cos(x) ** 2), {x: (-1.0, 1.0)}),
    (y**2 * sp.sinc(x) * sp.cos(x) / (1 - 0.04 * sp.cos(x) ** 2), {x: (-1.5, 1.5), y: (-2.0, 2.0)}),
    (1 / (x**2 - x + 1), {x: (0.0, 1.0)}),  # naive interval evaluation divides by [0, 2]
    (sp.atan(x) * sp.tanh(y) + sp.cosh(x), {x: (-1.0, 2.0), y: (-1.0, 1.0)}),
    (sp.exp(-x) * sp.sqrt(y) + sp.Abs(x - 0.5), {x: (-1.0, 1.0), y: (0.5, 2.0)}),
    (sp.asin(x / 2) - sp.acos(y / 3) + sp.sinh(x), {x: (-1.0, 1.5), y: (-2.0, 1.0)}),
    (x**3 - 2 * x * y + sp.log(y), {x: (-1.0, 1.0), y: (0.2, 1.0)}),
]


def _dense(expr: sp.Expr, box: dict) -> np.ndarray:
    """Values on a dense grid (an independent look at the range)."""
    syms = sorted(expr.free_symbols, key=lambda s: s.name)
    axes = [np.linspace(*box[s], 801 if len(syms) == 1 else 161) for s in syms]
    grid = np.meshgrid(*axes, indexing="ij")
    f = sp.lambdify(syms, expr, "numpy")
    return np.broadcast_to(np.asarray(f(*grid), dtype=float), grid[0].shape).ravel()


@pytest.mark.parametrize(("expr", "box"), CASES, ids=[str(c[0])[:40] for c in CASES])
def test_enclosure_contains_the_range_and_is_tight(expr, box) -> None:
    r = enclose(expr, box, rtol=1e-3)
    v = _dense(expr, box)
    width = v.max() - v.min()
    assert r.lo <= v.min() and v.max() <= r.hi  # proven bounds contain every grid value
    # tight: at most ~2 rtol of the width plus the grid's own miss of the extremes
    assert r.hi - r.lo <= width * (1 + 3e-3) + 1e-6 * max(1.0, np.abs(v).max()), (r, width)
    assert r.lo <= r.sampled_lo <= r.sampled_hi <= r.hi


def test_sinc_is_enclosed_without_division_by_zero() -> None:
    r = enclose(sp.sinc(x), {x: (-1e-30, 1e-30)})
    assert r.lo <= 1.0 <= r.hi and r.hi - r.lo < 1e-12
    r = enclose(sp.sinc(x), {x: (2000.0, 2010.0)})  # beyond the tabulated extrema
    v = np.sinc(np.linspace(2000.0, 2010.0, 100001) / np.pi)
    assert r.lo <= v.min() and v.max() <= r.hi
    r = enclose(sp.sinc(x), {x: (-10.0, 10.0)})
    assert r.hi == 1.0 and abs(r.lo - (-0.21723362821122166)) < 1e-11


def test_refusals_name_the_term() -> None:
    with pytest.raises(UnboundedTermError, match=r"1/x"):
        enclose(1 / x, {x: (-1.0, 1.0)})
    with pytest.raises(UnboundedTermError, match=r"x - 0\.3.*denominator"):
        enclose(y / (x - 0.3), {x: (0.0, 1.0), y: (1.0, 2.0)})
    with pytest.raises(UnboundedTermError, match="log"):
        enclose(sp.log(x), {x: (-1.0, 1.0)})
    with pytest.raises(UnboundedTermError, match="unbounded"):
        enclose(x * y, {x: (-1.0, 1.0), y: (-np.inf, 1.0)})
    with pytest.raises(InvalidInputError, match=r"does not bound|no bounds"):
        enclose(x * y, {x: (-1.0, 1.0)})
    with pytest.raises(InvalidInputError, match="erf"):
        enclose(sp.erf(x), {x: (-1.0, 1.0)})
