"""Rigorous ranges of sympy expressions over boxes: interval arithmetic plus branch and bound.

The enclosure is computed with mpmath's interval context (``mpmath.iv``: every operation rounds
outward, so the interval it returns contains every real value of the operation on its inputs).
The evaluator below walks a sympy expression once and compiles it into nested closures over
``iv.mpf`` values. Functions that ``mpmath.iv`` does not provide, or provides too loosely, are
enclosed from their monotone pieces:

* ``sinc(t) = sin(t)/t`` (continued by 1 at 0): even, with its extrema at 0 and at the roots of
  ``tan t = t``; the range over ``[a, b]`` is the hull of the values at the endpoints and at the
  critical points inside, each evaluated as a small interval (no 0/0 anywhere);
* ``atan``, ``asin``, ``tanh``, ``sinh``, ``exprel`` (increasing), ``acos`` (decreasing),
  ``cosh`` and ``Abs`` (decreasing then increasing at 0), ``tanhc``, ``atanc`` (even, decreasing
  in ``|t|``): endpoint values, evaluated as point intervals (``tanhc``, ``atanc``, ``exprel``
  near 0 from Taylor bounds with a proven remainder, see `tstoolbox.model.functions`).

Plain interval evaluation over-estimates the range when a variable occurs several times (the
dependency effect: ``cos t / (1 - 0.1 cos² t)``). [enclose][tstoolbox.model.interval.enclose]
therefore subdivides the box (branch and bound, bisecting the widest side of the box that holds
the current lower, resp. upper, bound) until the outer bound is within ``rtol`` of the width
from the best value actually attained at a sample point. The outer bounds are proven; the inner
(sampled) ones are values of the function, so the true range lies between them and the reported
gap says how tight the enclosure is.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mpmath
import numpy as np
import sympy as sp
from mpmath import iv

from ..errors import InvalidInputError
from .functions import atanc, exprel, tanhc
from .piecewise import has_piecewise, to_piecewise

__all__ = ["RangeBound", "UnboundedTermError", "enclose", "interval_function"]

IvFun = Callable[[Sequence[Any]], Any]

# roots of tan t = t (t > 0): the critical points of sinc, up to |t| = 1000
_SINC_CRIT: np.ndarray | None = None


class UnboundedTermError(InvalidInputError):
    """A term of a premise has no finite bound (or is undefined) somewhere on the box."""


def _sinc_critical() -> np.ndarray:
    global _SINC_CRIT
    if _SINC_CRIT is None:
        roots = []
        for k in range(1, 320):
            # the k-th positive root lies in (k pi, k pi + pi/2); Newton from the asymptote
            t = (k + 0.5) * math.pi - 1.0 / ((k + 0.5) * math.pi)
            for _ in range(50):
                f = math.tan(t) - t
                t_new = t - f / (math.tan(t) ** 2)  # d/dt (tan t - t) = tan² t
                if abs(t_new - t) < 1e-15 * t:
                    t = t_new
                    break
                t = t_new
            roots.append(t)
        _SINC_CRIT = np.array(roots)
    return _SINC_CRIT


def _lo(x: Any) -> float:
    return float(x.a)


def _hi(x: Any) -> float:
    return float(x.b)


def _point_sinc(t: float) -> Any:
    """Enclosure of sinc at a point, and at a tiny interval around a critical point."""
    if t == 0.0:
        return iv.mpf(1)
    x = iv.mpf(t)
    return iv.sin(x) / x


def _iv_sinc(x: Any) -> Any:
    a, b = _lo(x), _hi(x)
    if not (math.isfinite(a) and math.isfinite(b)):
        return iv.mpf([-0.22, 1.0])  # |sinc| <= 1 and its minimum is sinc(4.4934) = -0.2172
    pts = [_point_sinc(a), _point_sinc(b)]
    if a <= 0.0 <= b:
        pts.append(iv.mpf(1))
    crit = _sinc_critical()
    far = float(crit[-1])
    if b > far or a < -far:  # beyond the tabulated extrema |sinc(t)| <= 1/|t| < 1/far
        pts.append(iv.mpf([-1.0 / far, 1.0 / far]))
    ts = np.concatenate([crit, -crit])
    for t in ts[(ts >= a) & (ts <= b)]:
        # an extremum: enclose sinc over [t - d, t + d] (0 not inside) so that rounding of the
        # root itself cannot lose the extreme value
        t = float(t)
        d = 1e-12 * abs(t)  # the Newton root is accurate to ~1e-15 relative
        x_ = iv.mpf([max(a, t - d), min(b, t + d)])
        pts.append(iv.sin(x_) / x_)
    lo = min(_lo(p) for p in pts)
    hi = max(_hi(p) for p in pts)
    return iv.mpf([lo, hi])


def _monotone(point: Callable[[Any], Any], increasing: bool) -> Callable[[Any], Any]:
    def f(x: Any) -> Any:
        a, b = _lo(x), _hi(x)
        fa, fb = point(iv.mpf(a)), point(iv.mpf(b))
        if not increasing:
            fa, fb = fb, fa
        return iv.mpf([_lo(fa), _hi(fb)])

    return f


def _valley(point: Callable[[Any], Any], at: float, value: Any) -> Callable[[Any], Any]:
    """Decreasing on (-inf, at], increasing on [at, inf) (cosh, Abs)."""

    def f(x: Any) -> Any:
        a, b = _lo(x), _hi(x)
        fa, fb = point(iv.mpf(a)), point(iv.mpf(b))
        hi = max(_hi(fa), _hi(fb))
        lo = _lo(value) if a <= at <= b else min(_lo(fa), _lo(fb))
        return iv.mpf([lo, hi])

    return f


def _atan_point(x: Any) -> Any:
    return iv.atan2(x, iv.mpf(1))


def _asin_point(x: Any) -> Any:
    if _lo(x) < -1 or _hi(x) > 1:
        raise ValueError("asin of a value outside [-1, 1]")
    return iv.atan2(x, iv.sqrt(1 - x * x)) if abs(_lo(x)) < 1 else iv.mpf(
        math.copysign(1, _lo(x))) * iv.pi / 2


def _tanh_point(x: Any) -> Any:
    if _lo(x) >= 0:
        e = iv.exp(-2 * x)
        return (1 - e) / (1 + e)
    e = iv.exp(2 * x)
    return (e - 1) / (e + 1)


def _sinh_point(x: Any) -> Any:
    return (iv.exp(x) - iv.exp(-x)) / 2


def _cosh_point(x: Any) -> Any:
    return (iv.exp(x) + iv.exp(-x)) / 2


def _abs_point(x: Any) -> Any:
    return x if _lo(x) >= 0 else -x


def _check_log(x: Any) -> Any:
    if _lo(x) <= 0:
        raise ValueError("log of a value <= 0")
    return iv.log(x)


def _check_sqrt(x: Any) -> Any:
    if _lo(x) < 0:
        raise ValueError("square root of a negative value")
    return iv.sqrt(x)


# below this |t| the quotients g(t)/t are enclosed from their Taylor bounds (remainder <= t⁴/5,
# i.e. <= 2e-13); above it, as the quotient of point intervals (relative loss <= 1e-16/|t|).
_SERIES_BELOW = 1e-3


def _series_point(x: Any, c4: Any) -> Any:
    """``[1 - t²/3, 1 - t²/3 + c4 t⁴]`` at a point interval ``x`` (t = x)."""
    t2 = x * x
    base = 1 - t2 / 3
    return iv.mpf([_lo(base), _hi(base + c4 * t2 * t2)])


def _tanhc_point(x: Any) -> Any:
    """tanh(t)/t at a point. For all real t: t - t³/3 <= tanh t <= t - t³/3 + 2t⁵/15 (t >= 0;
    both differences have derivatives of one sign, from |tanh t| <= |t| and
    tanh² t >= (t - t³/3)²), so tanh(t)/t lies in [1 - t²/3, 1 - t²/3 + 2t⁴/15]; used for
    small |t|, where the quotient of interval values would lose digits."""
    if abs(_lo(x)) <= _SERIES_BELOW and abs(_hi(x)) <= _SERIES_BELOW:
        return _series_point(x, iv.mpf(2) / 15)
    return _tanh_point(x) / x


def _atanc_point(x: Any) -> Any:
    """atan(t)/t at a point. For t >= 0: t - t³/3 <= atan t <= t - t³/3 + t⁵/5 (derivatives
    t⁴/(1+t²) >= 0 and -t⁶/(1+t²) <= 0), so atan(t)/t lies in [1 - t²/3, 1 - t²/3 + t⁴/5]."""
    if abs(_lo(x)) <= _SERIES_BELOW and abs(_hi(x)) <= _SERIES_BELOW:
        return _series_point(x, iv.mpf(1) / 5)
    return _atan_point(x) / x


def _exprel_point(x: Any) -> Any:
    """(exp(t) - 1)/t = ∫_0^1 exp(s t) ds at a point. For small |t|, Taylor with Lagrange
    remainder under the integral: 1 + t/2 + t²/6 + (t³/24) e^θ with θ in [-|t|, |t|]."""
    a = max(abs(_lo(x)), abs(_hi(x)))
    if a <= _SERIES_BELOW:
        return 1 + x / 2 + x * x / 6 + x * x * x / 24 * iv.exp(iv.mpf([-a, a]))
    return (iv.exp(x) - 1) / x


def _even_decreasing(point: Callable[[Any], Any]) -> Callable[[Any], Any]:
    """Even, decreasing in |t| from 1 at t = 0 (tanhc, atanc): endpoints, and 1 if 0 is inside."""

    def f(x: Any) -> Any:
        a, b = _lo(x), _hi(x)
        fa, fb = point(iv.mpf(a)), point(iv.mpf(b))
        lo = min(_lo(fa), _lo(fb))
        if a <= 0.0 <= b:
            return iv.mpf([lo, 1])
        return iv.mpf([lo, max(_hi(fa), _hi(fb))])

    return f


_UNARY: dict[Any, Callable[[Any], Any]] = {
    tanhc: _even_decreasing(_tanhc_point),
    atanc: _even_decreasing(_atanc_point),
    exprel: _monotone(_exprel_point, True),
    sp.sin: iv.sin,
    sp.cos: iv.cos,
    sp.tan: iv.tan,
    sp.exp: iv.exp,
    sp.log: _check_log,
    sp.sinc: _iv_sinc,
    sp.atan: _monotone(_atan_point, True),
    sp.asin: _monotone(_asin_point, True),
    sp.acos: _monotone(lambda x: iv.pi / 2 - _asin_point(x), True),  # swapped below
    sp.tanh: _monotone(_tanh_point, True),
    sp.sinh: _monotone(_sinh_point, True),
    sp.cosh: _valley(_cosh_point, 0.0, iv.mpf(1)),
    sp.Abs: _valley(_abs_point, 0.0, iv.mpf(0)),
}
# acos is decreasing: evaluate acos(a) for the upper end, acos(b) for the lower end
_UNARY[sp.acos] = _monotone(lambda x: iv.pi / 2 - _asin_point(x), False)


#: named in the refusal of a function without an enclosure
_SUPPORTED = ", ".join(sorted([f.__name__ for f in _UNARY]
                              + ["Piecewise", "Heaviside", "Max", "Min", "sign"]))


def _const(value: sp.Expr) -> Any:
    if value is sp.pi:
        return iv.pi
    if value is sp.E:
        return iv.e
    if isinstance(value, sp.Integer):
        return iv.mpf(int(value))
    if isinstance(value, sp.Rational):
        return iv.mpf(int(value.p)) / iv.mpf(int(value.q))
    if isinstance(value, sp.Float):
        return iv.mpf(mpmath.mpf(value._mpf_))
    v = sp.N(value, 30)
    if not v.is_real:
        raise InvalidInputError(f"constant {value} is not real")
    # a constant expression (sqrt(2), ...): enclose by evaluating it as an expression
    return interval_function(value, ())([])


def _finite(x: Any) -> bool:
    return math.isfinite(_lo(x)) and math.isfinite(_hi(x))


class _NodeError(Exception):
    def __init__(self, node: sp.Expr, reason: str, args: Sequence[Any] = ()) -> None:
        super().__init__(reason)
        self.node, self.reason, self.arg_ranges = node, reason, tuple(args)


def interval_function(expr: sp.Expr, variables: Sequence[sp.Symbol]) -> IvFun:
    """Compile ``expr`` into a function of ``iv.mpf`` intervals (ordered as ``variables``).

    The function raises an internal error naming the smallest subexpression whose enclosure is
    unbounded or undefined on its inputs; [enclose][tstoolbox.model.interval.enclose] turns it
    into [UnboundedTermError][tstoolbox.model.interval.UnboundedTermError].

    Examples
    --------
    >>> import sympy as sp
    >>> from mpmath import iv
    >>> x = sp.Symbol("x")
    >>> f = interval_function(sp.sinc(x) * x**2, [x])
    >>> r = f([iv.mpf([-1, 1])])
    >>> float(r.a) <= 0.0 and float(r.b) >= 0.841
    True
    """
    index = {s: k for k, s in enumerate(variables)}

    def build(e: sp.Expr) -> IvFun:
        if e.is_Symbol:
            if e not in index:
                raise InvalidInputError(f"symbol {e} has no bounds")
            k = index[e]
            return lambda xs: xs[k]
        if e.is_Number or e.is_NumberSymbol or not e.free_symbols:
            c = _const(e)
            return lambda xs: c
        if e.is_Add:
            parts = [build(a) for a in e.args]

            def add(xs: Sequence[Any]) -> Any:
                out = parts[0](xs)
                for f in parts[1:]:
                    out = out + f(xs)
                return out

            return _guard(e, add)
        if e.is_Mul:
            parts = [build(a) for a in e.args]

            def mul(xs: Sequence[Any]) -> Any:
                out = parts[0](xs)
                for f in parts[1:]:
                    out = out * f(xs)
                return out

            return _guard(e, mul)
        if e.is_Pow:
            base, ex = e.args
            fb = build(base)
            if ex.is_Integer:
                k = int(ex)
                if k >= 0:
                    return _guard(e, lambda xs: fb(xs) ** k)

                def inv_pow(xs: Sequence[Any]) -> Any:
                    b = fb(xs)
                    if _lo(b) <= 0.0 <= _hi(b):
                        raise _NodeError(e, "its denominator can be 0", [b])
                    return 1 / (b ** (-k))

                return _guard(e, inv_pow)
            if ex == sp.Rational(1, 2):
                return _guard(e, lambda xs: _check_sqrt(fb(xs)))
            if not ex.free_symbols:
                c = _const(ex)

                def real_pow(xs: Sequence[Any]) -> Any:
                    b = fb(xs)
                    if _lo(b) < 0 or (_lo(b) == 0 and _lo(c) < 0):
                        raise _NodeError(e, "a non-integer power of a value that can be <= 0",
                                         [b])
                    return iv.exp(c * _check_log(b)) if _lo(b) > 0 else b ** c

                return _guard(e, real_pow)
            fe = build(ex)
            return _guard(e, lambda xs: iv.exp(fe(xs) * _check_log(fb(xs))))
        if isinstance(e, sp.Piecewise | sp.sign | sp.Heaviside | sp.Max | sp.Min) or (
                isinstance(e, sp.Abs) and e.args[0].has(sp.Piecewise)):
            return _guard(e, _piecewise_function(to_piecewise(e, keep_abs=True), build, index))
        if isinstance(e, sp.Function) and len(e.args) == 1:
            fn = _UNARY.get(e.func)
            if fn is None:
                raise InvalidInputError(
                    f"function {e.func.__name__} in {e} has no interval enclosure here; supported: "
                    f"{_SUPPORTED}, powers and rational "
                    "functions. Give the premise bounds yourself with a tstoolbox.Premise."
                )
            fa = build(e.args[0])
            return _guard(e, lambda xs: fn(fa(xs)))
        raise InvalidInputError(
            f"{e} ({type(e).__name__}) has no interval enclosure here; supported: "
            f"{_SUPPORTED}, powers and rational functions."
        )

    expr = sp.sympify(expr)
    if has_piecewise(expr):  # one Piecewise: each branch enclosed over the part of the box it leaves
        expr = to_piecewise(expr, keep_abs=True)
    return build(expr)


CondFun = Callable[[Sequence[Any]], tuple[list[Any] | None, bool]]


def _condition(c: Any, build: Callable[[sp.Expr], IvFun], index: Mapping[Any, int]) -> CondFun:
    """Compile a branch condition into ``xs -> (xs restricted to it or None if empty, certain)``.

    Sound over-approximation: the restricted box contains every point of ``xs`` where the
    condition holds (``None``: no point does); ``certain``: it holds at every point. A relation
    ``s ⋈ c`` of one variable and a number (the canonical form of `tstoolbox.model.piecewise`)
    restricts ``s`` to the closed interval it leaves; any other relation is decided by the
    enclosure of ``lhs - rhs`` (left as is when undecided).
    """
    if c is sp.true:
        return lambda xs: (list(xs), True)
    if c is sp.false:
        return lambda xs: (None, False)
    if isinstance(c, sp.And | sp.Or):
        parts = [_condition(a, build, index) for a in c.args]
        if isinstance(c, sp.And):
            def conj(xs: Sequence[Any]) -> tuple[list[Any] | None, bool]:
                cur: list[Any] | None = list(xs)
                certain = True
                for f in parts:
                    assert cur is not None
                    cur, ok = f(cur)
                    if cur is None:
                        return None, False
                    certain = certain and ok
                return cur, certain
            return conj

        def disj(xs: Sequence[Any]) -> tuple[list[Any] | None, bool]:
            hull: list[Any] | None = None
            for f in parts:
                r, ok = f(xs)
                if ok:
                    return list(xs), True
                if r is not None:
                    hull = r if hull is None else [
                        iv.mpf([min(_lo(a), _lo(b)), max(_hi(a), _hi(b))])
                        for a, b in zip(hull, r, strict=True)]
            return hull, False
        return disj
    if isinstance(c, sp.Not):
        inner = _condition(c.args[0], build, index)

        def neg(xs: Sequence[Any]) -> tuple[list[Any] | None, bool]:
            r, ok = inner(xs)
            if ok:
                return None, False
            return list(xs), r is None
        return neg
    if not isinstance(c, sp.core.relational.Relational):
        raise InvalidInputError(f"condition {c} has no interval test here (relations of "
                                "expressions, And, Or, Not are supported).")
    op = c.rel_op
    if c.lhs.is_Symbol and c.lhs in index and c.rhs.is_number:
        k, cv = index[c.lhs], _const(c.rhs)
        return _relation_on_symbol(k, op, cv)
    fd = build(c.lhs - c.rhs)

    def rel(xs: Sequence[Any]) -> tuple[list[Any] | None, bool]:
        try:
            d = fd(xs)
        except _NodeError:
            return list(xs), False
        a, b = _lo(d), _hi(d)
        holds = {"<": b < 0, "<=": b <= 0, ">": a > 0, ">=": a >= 0,
                 "==": a == b == 0, "!=": b < 0 or a > 0}[op]
        fails = {"<": a >= 0, "<=": a > 0, ">": b <= 0, ">=": b < 0,
                 "==": b < 0 or a > 0, "!=": a == b == 0}[op]
        return (None, False) if fails else (list(xs), holds)
    return rel


def _relation_on_symbol(k: int, op: str, cv: Any) -> CondFun:
    """``x_k ⋈ c``: the closed interval of ``x_k`` it leaves (outward: ``c`` as an interval)."""
    c_lo, c_hi = _lo(cv), _hi(cv)

    def f(xs: Sequence[Any]) -> tuple[list[Any] | None, bool]:
        a, b = _lo(xs[k]), _hi(xs[k])
        if op in ("<", "<="):
            if (a >= c_hi if op == "<" else a > c_hi):
                return None, False
            certain = b < c_lo if op == "<" else b <= c_lo
            new = (a, min(b, c_hi))
        elif op in (">", ">="):
            if (b <= c_lo if op == ">" else b < c_lo):
                return None, False
            certain = a > c_hi if op == ">" else a >= c_hi
            new = (max(a, c_lo), b)
        elif op == "==":
            if b < c_lo or a > c_hi:
                return None, False
            certain = a == b == c_lo == c_hi
            new = (max(a, c_lo), min(b, c_hi))
        else:  # !=
            if a == b == c_lo == c_hi:
                return None, False
            return list(xs), b < c_lo or a > c_hi
        out = list(xs)
        out[k] = iv.mpf([new[0], new[1]])
        return out, certain
    return f


def _piecewise_function(pw: Any, build: Callable[[sp.Expr], IvFun],
                        index: Mapping[Any, int]) -> IvFun:
    """Enclosure of a Piecewise: the hull, over the branches whose condition can hold on the
    box, of the branch's enclosure over the part of the box its condition leaves (first-match
    semantics: the branches after one that holds everywhere are not reached)."""
    if not isinstance(pw, sp.Piecewise):
        return build(pw)
    branches = [(build(p.expr), _condition(p.cond, build, index)) for p in pw.args]

    def f(xs: Sequence[Any]) -> Any:
        out: Any = None
        for fe, cond in branches:
            r, certain = cond(xs)
            if r is not None:
                v = fe(r)
                out = v if out is None else iv.mpf([min(_lo(out), _lo(v)),
                                                    max(_hi(out), _hi(v))])
            if certain:
                break
        if out is None:
            raise ValueError("no branch of the piecewise function holds")
        return out
    return f


def _guard(node: sp.Expr, f: IvFun) -> IvFun:
    def g(xs: Sequence[Any]) -> Any:
        try:
            out = f(xs)
        except _NodeError:
            raise
        except (ValueError, ZeroDivisionError) as exc:
            raise _NodeError(node, str(exc)) from None
        if not _finite(out):
            raise _NodeError(node, "its enclosure is unbounded")
        return out

    return g


@dataclass(frozen=True)
class RangeBound:
    """Proven and sampled range of an expression over a box.

    Attributes
    ----------
    lo, hi : float
        Proven bounds: ``lo <= f(x) <= hi`` for every ``x`` in the box (outward-rounded interval
        arithmetic, ``mpmath.iv``, over the leaves of a branch-and-bound subdivision).
    sampled_lo, sampled_hi : float
        Smallest and largest value at the sample points (random points and corners of the box,
        plus the sub-box centres visited): values the function takes, so the true range
        contains ``[sampled_lo, sampled_hi]``. They are float64 evaluations, which can overshoot
        a proven bound by a rounding error; they are reported clamped to ``[lo, hi]``.
    gap : float
        ``((sampled_lo - lo) + (hi - sampled_hi)) / (sampled_hi - sampled_lo)``: how much wider
        than the true range the proven bounds can be, relative to it.
    n_boxes : int
        Interval evaluations used.
    method : str
    exhausted : tuple of str
        The sides (``"lower"``, ``"upper"``) whose refinement stopped because the budget
        ``max_boxes`` ran out before the bound was within ``rtol`` of the sampled range: the
        bound is proven but may be loose by ``gap`` (reports say so, naming the premise).
    rtol, max_boxes : float, int
        The tightness target and the budget per side the bounds were computed with.
    """

    lo: float
    hi: float
    sampled_lo: float
    sampled_hi: float
    gap: float
    n_boxes: int
    method: str
    exhausted: tuple[str, ...] = ()
    rtol: float = math.nan
    max_boxes: int = 0

    def __repr__(self) -> str:
        return (
            f"RangeBound(proven=[{self.lo:.6g}, {self.hi:.6g}], sampled=[{self.sampled_lo:.6g}, "
            f"{self.sampled_hi:.6g}], gap={self.gap:.1e}, n_boxes={self.n_boxes}"
            + (f", budget exhausted: {'/'.join(self.exhausted)}" if self.exhausted else "") + ")"
        )

    def why_loose(self) -> str | None:
        """Why the proven bounds are further than ``rtol`` from the sampled range (None when
        they are not): the budget ran out on a side, or the sampled range is what is loose."""
        if not (self.gap > 2 * self.rtol):
            return None
        if self.exhausted:
            return (f"the branch-and-bound budget ({self.max_boxes} interval evaluations per "
                    f"side) ran out on the {' and '.join(self.exhausted)} side(s) before the "
                    f"bound came within rtol = {self.rtol:g} (the dependency effect of interval "
                    "arithmetic, slow to subdivide away in several variables); the bounds are "
                    "proven, only loose by the gap. Tighten: a smaller box, or a larger "
                    "max_boxes.")
        return (f"the bound came within rtol = {self.rtol:g} of the best value sampled, but "
                "the gap is measured to the random samples only (the refinement's own sample "
                "points are not in them)")


METHOD = ("interval arithmetic (mpmath.iv, outward rounding; sinc/atan/tanh/... from their "
          "monotone pieces) with branch-and-bound subdivision")


def _sample_points(lo: np.ndarray, hi: np.ndarray, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = lo.size
    pts = rng.uniform(lo, hi, size=(n, d))
    if d <= 10:
        idx = (np.arange(2**d)[:, None] >> np.arange(d)[::-1]) & 1
        pts = np.vstack([pts, np.where(idx == 1, hi, lo), 0.5 * (lo + hi)[None]])
    return pts


def enclose(
    expr: sp.Expr,
    box: Mapping[sp.Symbol, tuple[float, float]],
    *,
    rtol: float = 1e-3,
    max_boxes: int = 4000,
    n_samples: int = 4096,
    seed: int = 0,
) -> RangeBound:
    """Proven bounds of ``expr`` over ``box``, refined until they are tight, with a sampled check.

    Parameters
    ----------
    expr : sympy expression
        Real-valued on the box; its free symbols must all be keys of ``box``.
    box : mapping symbol -> (lo, hi)
        Finite bounds with ``lo <= hi``.
    rtol : float
        Stop refining a side when the proven bound is within ``rtol`` times the sampled width of
        the best sampled value.
    max_boxes : int
        Budget of interval evaluations per side; when it runs out the bounds are still proven,
        only less tight (``gap`` says by how much).
    n_samples : int
        Random sample points (seeded) for the inner estimate.

    Raises
    ------
    UnboundedTermError
        When some subexpression is unbounded or undefined near a point of the box (a zero of a
        denominator, a log or square root of a negative value), naming the subexpression and the
        point.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> r = enclose(sp.cos(x) / (1 - sp.Rational(1, 4) * sp.cos(x)**2), {x: (-1.0, 1.0)})
    >>> r.lo <= r.sampled_lo and r.sampled_hi <= r.hi and r.gap < 2e-3
    True
    >>> round(r.hi, 4)  # cos/(1 - cos²/4) at x = 0
    1.3333
    """
    expr = sp.sympify(expr)
    parts = _separable_parts(expr)
    if len(parts) > 1:
        return _sum_of_parts(parts, box, rtol=rtol, max_boxes=max_boxes, n_samples=n_samples,
                             seed=seed)
    expr = _fewest_occurrences(expr)
    variables, lo, hi = _variables_and_box(expr, box)
    f_iv = interval_function(expr, variables)
    f_np = sp.lambdify(variables, expr, modules="numpy")  # sinc -> numpy.sinc(t/pi)

    def np_eval(pts: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            vals = np.asarray(f_np(*pts.T), dtype=float)
        return np.broadcast_to(vals, pts.shape[:1]).astype(float)

    samples = np_eval(_sample_points(lo, hi, n_samples, seed))
    bad = ~np.isfinite(samples)
    if np.any(bad):
        pt = _sample_points(lo, hi, n_samples, seed)[int(np.argmax(bad))]
        raise UnboundedTermError(
            f"{expr} is not finite (or undefined) at {_fmt_point(variables, pt)}, a point of the "
            "box. Shrink the box so that it excludes that point, or rewrite the term."
        )
    s_lo, s_hi = float(samples.min()), float(samples.max())
    if not variables:
        c = f_iv([])
        return RangeBound(_lo(c), _hi(c), s_lo, s_hi, 0.0, 1, METHOD, (), rtol, max_boxes)
    width0 = hi - lo
    tol = rtol * max(s_hi - s_lo, 1e-300)
    n_boxes = 0

    grads = _gradient(expr, variables) if len(variables) <= _CENTERED_MAX_VARS else None
    exhausted: list[str] = []

    def evaluate(blo: np.ndarray, bhi: np.ndarray) -> Any:
        nonlocal n_boxes
        n_boxes += 1
        X = [iv.mpf([float(a), float(b)]) for a, b in zip(blo, bhi, strict=True)]
        try:
            natural = f_iv(X)
        except _NodeError as exc:
            return exc
        return natural if grads is None else _centered(f_iv, grads, X, natural, blo, bhi)

    def side(sign: float) -> float:
        """Refine the lower (sign=+1) or upper (sign=-1) bound; return it."""
        nonlocal s_lo, s_hi
        best = s_lo if sign > 0 else -s_hi
        heap: list[tuple[float, int, np.ndarray, np.ndarray, Any]] = []
        counter = 0

        def push(blo: np.ndarray, bhi: np.ndarray) -> None:
            nonlocal counter, best
            val = evaluate(blo, bhi)
            key = -math.inf if isinstance(val, _NodeError) else (
                _lo(val) if sign > 0 else -_hi(val))
            mid = 0.5 * (blo + bhi)
            fm = float(np_eval(mid[None])[0])
            if math.isfinite(fm):
                best = min(best, sign * fm)
            heapq.heappush(heap, (key, counter, blo, bhi, val))
            counter += 1

        push(lo.copy(), hi.copy())
        evals = 0
        while True:
            key, _, blo, bhi, val = heap[0]
            if key >= best - tol:
                break
            rel = (bhi - blo) / np.where(width0 > 0, width0, 1.0)
            k = int(np.argmax(rel))
            if evals >= max_boxes or rel[k] < 1e-12:
                if evals >= max_boxes:
                    exhausted.append("lower" if sign > 0 else "upper")
                if isinstance(val, _NodeError) or not math.isfinite(key):
                    node = val.node if isinstance(val, _NodeError) else expr
                    reason = val.reason if isinstance(val, _NodeError) else "unbounded"
                    raise UnboundedTermError(
                        f"{expr} is unbounded or undefined on the box: its term {node} "
                        f"({reason}) near {_fmt_point(variables, 0.5 * (blo + bhi))}. Shrink the "
                        "box so that it excludes that point, or rewrite the term."
                    )
                break
            heapq.heappop(heap)
            m = 0.5 * (blo[k] + bhi[k])
            left_hi, right_lo = bhi.copy(), blo.copy()
            left_hi[k] = m
            right_lo[k] = m
            push(blo, left_hi)
            push(right_lo, bhi)
            evals += 2
        if sign > 0:
            s_lo = min(s_lo, best)
        else:
            s_hi = max(s_hi, -best)
        return heap[0][0] * sign

    lo_b = side(1.0)
    hi_b = side(-1.0)
    s_lo, s_hi = min(max(s_lo, lo_b), hi_b), max(min(s_hi, hi_b), lo_b)  # float64 overshoot
    width = max(s_hi - s_lo, 1e-300)
    gap = ((s_lo - lo_b) + (hi_b - s_hi)) / width if s_hi > s_lo else 0.0
    return RangeBound(lo_b, hi_b, s_lo, s_hi, float(gap), n_boxes, METHOD, tuple(exhausted),
                      rtol, max_boxes)


#: the mean-value form costs one gradient (d interval evaluations) per box: used up to this
#: many variables, where it pays for itself
_CENTERED_MAX_VARS = 4


def _variables_and_box(expr: sp.Expr, box: Mapping[sp.Symbol, tuple[float, float]]
                       ) -> tuple[list[sp.Symbol], np.ndarray, np.ndarray]:
    """The variables of ``expr`` (sorted by name) and their finite bounds; refused otherwise."""
    variables = sorted(expr.free_symbols, key=lambda s: s.name)
    missing = [s for s in variables if s not in box]
    if missing:
        raise InvalidInputError(
            f"{expr} depends on {', '.join(map(str, missing))}, which the box does not bound."
        )
    lo = np.array([float(box[s][0]) for s in variables])
    hi = np.array([float(box[s][1]) for s in variables])
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        bad = [str(s) for s, a, b in zip(variables, lo, hi, strict=True)
               if not (math.isfinite(a) and math.isfinite(b))]
        raise UnboundedTermError(
            f"{expr} depends on {', '.join(bad)}, which the box leaves unbounded: give finite "
            "bounds for these symbols."
        )
    return variables, lo, hi


def _occurrences(e: sp.Expr) -> int:
    return sum(1 for node in sp.preorder_traversal(e) if node.is_Symbol)


def _fewest_occurrences(expr: sp.Expr) -> sp.Expr:
    """``expr`` or its ``factor_terms`` form, whichever has fewer occurrences of the variables:
    each occurrence is an independent copy for interval arithmetic (the dependency effect), so
    ``(x2 - x1) tanh(3 (x1 - x2))`` is enclosed far more tightly than its expansion
    ``-x1 tanh(..) + x2 tanh(..)`` (a maximum along the line x1 = x2 took the whole budget)."""
    if has_piecewise(expr) or not expr.is_Add:
        return expr
    alt = sp.factor_terms(expr)
    return alt if _occurrences(alt) < _occurrences(expr) else expr


def _separable_parts(expr: sp.Expr) -> list[sp.Expr]:
    """The terms of a sum grouped into parts with pairwise disjoint variables (constants with
    the first part). The range of a sum of functions of disjoint variables is the sum of their
    ranges, each attained independently: enclosing the parts separately removes the dependency
    effect between them and turns one d-dimensional branch and bound into small ones."""
    c, core = expr.as_coeff_Mul()
    if core.is_Add and c != 1:  # -(a + b): the parts of the sum, each times the number
        expr = sp.Add(*[c * t for t in core.args], evaluate=False)
    if not expr.is_Add:
        return [expr]
    groups: list[tuple[set[Any], list[sp.Expr]]] = []
    consts: list[sp.Expr] = []
    for t in expr.args:
        fs = set(t.free_symbols)
        if not fs:
            consts.append(t)
            continue
        hit = [g for g in groups if g[0] & fs]
        merged: tuple[set[Any], list[sp.Expr]] = (set(fs), [t])
        for g in hit:
            merged[0].update(g[0])
            merged[1].extend(g[1])
            groups.remove(g)
        groups.append(merged)
    if len(groups) < 2:
        return [expr]
    parts = [sp.Add(*g[1]) for g in groups]
    parts[0] = parts[0] + sp.Add(*consts)
    return parts


def _sum_of_parts(parts: Sequence[sp.Expr], box: Mapping[sp.Symbol, tuple[float, float]], *,
                  rtol: float, max_boxes: int, n_samples: int, seed: int) -> RangeBound:
    """``enclose`` of a separable sum: the parts' proven bounds added with outward rounding,
    their sampled extremes added (each is attained, at independent variables)."""
    rbs = [enclose(p, box, rtol=rtol, max_boxes=max_boxes, n_samples=n_samples, seed=seed + k)
           for k, p in enumerate(parts)]
    lo = hi = iv.mpf(0)
    for r in rbs:
        lo, hi = lo + iv.mpf(r.lo), hi + iv.mpf(r.hi)
    lo_b, hi_b = _lo(lo), _hi(hi)
    s_lo = min(max(sum(r.sampled_lo for r in rbs), lo_b), hi_b)
    s_hi = max(min(sum(r.sampled_hi for r in rbs), hi_b), lo_b)
    width = max(s_hi - s_lo, 1e-300)
    gap = ((s_lo - lo_b) + (hi_b - s_hi)) / width if s_hi > s_lo else 0.0
    exhausted = tuple(sorted({side for r in rbs for side in r.exhausted}))
    return RangeBound(lo_b, hi_b, s_lo, s_hi, float(gap), sum(r.n_boxes for r in rbs),
                      METHOD + "; separable sum enclosed part by part", exhausted, rtol,
                      max_boxes)


def _gradient(expr: sp.Expr, variables: Sequence[sp.Symbol]) -> list[IvFun] | None:
    """Interval functions of ``∂expr/∂x_j``, or None when the mean-value form does not apply
    (a piecewise or non-smooth term, a derivative sympy leaves unevaluated, or a function
    without an enclosure)."""
    if has_piecewise(expr) or expr.has(sp.Abs) or len(variables) < 2:
        return None
    try:
        ds = [sp.diff(expr, v) for v in variables]
        if any(d.has(sp.Derivative) or d.has(sp.Subs) for d in ds):
            return None
        return [interval_function(d, variables) for d in ds]
    except (ValueError, TypeError, InvalidInputError):
        return None


def _centered(f_iv: IvFun, grads: Sequence[IvFun], X: Sequence[Any], natural: Any,
              blo: np.ndarray, bhi: np.ndarray) -> Any:
    """The natural enclosure intersected with the mean-value (centered) form
    ``f(c) + Σ_j ∂f/∂x_j(X) (X_j − c_j)`` at the midpoint ``c`` (Moore, Kearfott & Cloud,
    *Introduction to Interval Analysis*, SIAM 2009, §6.4: its overestimation is quadratic in the
    width of the box, the natural one's linear — the cure of the dependency effect on the small
    boxes of branch and bound). Both contain the range, so their intersection does."""
    c = 0.5 * (blo + bhi)
    try:
        out = f_iv([iv.mpf(float(v)) for v in c])
        for g, Xj, cj in zip(grads, X, c, strict=True):
            out = out + g(X) * (Xj - iv.mpf(float(cj)))
    except _NodeError:
        return natural
    if not _finite(out):
        return natural
    lo, hi = max(_lo(natural), _lo(out)), min(_hi(natural), _hi(out))
    return natural if lo > hi else iv.mpf([lo, hi])


def _fmt_point(variables: Sequence[sp.Symbol], pt: np.ndarray) -> str:
    return ", ".join(f"{s} = {v:.6g}" for s, v in zip(variables, pt, strict=True))
