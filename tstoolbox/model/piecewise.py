"""Piecewise terms (``Piecewise``, ``Abs``, ``sign``, ``Heaviside``, ``Max``, ``Min``) in one form.

Every piecewise function is rewritten as a ``sympy.Piecewise`` whose conditions are

* **exclusive**: branch ``k`` holds where its own condition holds and none of the earlier ones
  (``c_k & ~c_1 & ... & ~c_{k-1}``), so a branch can be judged alone — the divided difference
  ``(e_k(x) − f(0)) / x_j`` of a branch and its enclosure over the part of the box its condition
  leaves (`tstoolbox.model.interval`) need no knowledge of the other branches;
* **canonical** where possible: a relation that is affine in one symbol, ``a s + b ⋈ 0``, is
  written ``s ⋈' c`` with a number ``c`` (the relation flipped when ``a < 0``), and a conjunction
  of such relations on one symbol is reduced to its tightest lower and upper bound (an empty one
  drops the branch). The interval evaluator then restricts ``s`` to ``[lo, c]``, and the C
  printer compares the float32 state with a float32 constant chosen so that the test agrees
  with the float64 one for every float32 input (`tstoolbox.codegen.premises_c`).

Conventions at the boundary are sympy's, kept exactly: ``Abs(a)`` is ``a`` where ``a >= 0``,
``sign(0) = 0``, ``Heaviside(0) = H0`` (sympy's default ½), ``Max(a, b)`` is ``a`` where
``a >= b``, ``Min(a, b)`` is ``a`` where ``a <= b``.

Examples
--------
>>> import sympy as sp
>>> x = sp.Symbol("x")
>>> to_piecewise(sp.Abs(x + 1))
Piecewise((x + 1, x >= -1), (-x - 1, x < -1))
>>> to_piecewise(sp.sign(2 - x))
Piecewise((1, x < 2), (-1, x > 2), (0, Eq(x, 2)))
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import sympy as sp

from ..errors import InvalidInputError

__all__ = ["PIECEWISE_FUNCTIONS", "canonical_relation", "check_defined", "exclusive", "has_piecewise", "to_piecewise"]

#: the functions rewritten as Piecewise (Abs only when it is not enclosed directly)
PIECEWISE_FUNCTIONS: tuple[Any, ...] = (sp.Piecewise, sp.Abs, sp.sign, sp.Heaviside, sp.Max,
                                        sp.Min)

_FLIP = {"<": ">", "<=": ">=", ">": "<", ">=": "<=", "==": "==", "!=": "!="}


def check_defined(expr: Any, name: str) -> None:
    """Refuse a Piecewise of ``expr`` that is not defined everywhere (last condition not True).

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> check_defined(sp.Piecewise((x, x > 0)), "rhs[0]")
    Traceback (most recent call last):
    ...
    tstoolbox.errors.InvalidInputError: rhs[0]: Piecewise((x, x > 0)) is not defined everywhere (its last condition is x > 0, not True): add a last branch (expr, True), so that every point of the box has a value.
    """
    for pw in sp.sympify(expr).atoms(sp.Piecewise):
        last = pw.args[-1].cond
        if last is not sp.true:
            raise InvalidInputError(
                f"{name}: {pw} is not defined everywhere (its last condition is {last}, not "
                "True): add a last branch (expr, True), so that every point of the box has a "
                "value.")


def has_piecewise(expr: Any) -> bool:
    """True when ``expr`` contains one of `PIECEWISE_FUNCTIONS`.

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> has_piecewise(x * sp.Abs(x)), has_piecewise(sp.sin(x))
    (True, False)
    """
    e = sp.sympify(expr)
    return any(e.has(f) for f in PIECEWISE_FUNCTIONS)


def canonical_relation(rel: Any) -> Any:
    """``a s + b ⋈ 0`` (one symbol, affine, numeric ``a != 0``) as ``s ⋈' -b/a``; else unchanged.

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> canonical_relation(x >= 1 - x), canonical_relation(-2 * x + 1 < 0)
    (x >= 1/2, x > 1/2)
    """
    if not isinstance(rel, sp.core.relational.Relational):
        return rel
    d = sp.expand(rel.lhs - rel.rhs)
    syms = d.free_symbols
    if len(syms) != 1:
        return rel
    (s,) = syms
    a = sp.diff(d, s)
    if not (a.is_number and a != 0 and sp.diff(a, s) == 0):
        return rel
    b = d.subs(s, 0)
    if not b.is_number:
        return rel
    c = sp.nsimplify(-b / a) if isinstance(-b / a, sp.Rational) else -b / a
    op = rel.rel_op if a > 0 else _FLIP[rel.rel_op]
    return sp.Rel(s, c, op)


def _interval_of(rel: Any) -> tuple[Any, Any, Any, bool, bool] | None:
    """``(s, lo, hi, lo_closed, hi_closed)`` of a canonical relation ``s ⋈ c`` (not ``!=``)."""
    if not isinstance(rel, sp.core.relational.Relational):
        return None
    s, c = rel.lhs, rel.rhs
    if not (s.is_Symbol and c.is_number) or rel.rel_op == "!=":
        return None
    inf = sp.oo
    return {
        "<": (s, -inf, c, False, False), "<=": (s, -inf, c, False, True),
        ">": (s, c, inf, False, False), ">=": (s, c, inf, True, False),
        "==": (s, c, c, True, True),
    }[rel.rel_op]


def _reduce_and(conds: Sequence[Any]) -> Any:
    """A conjunction with its relations on one symbol merged into (at most) two; False if empty."""
    rest: list[Any] = []
    bounds: dict[Any, list[Any]] = {}
    for c in conds:
        c = canonical_relation(c)
        iv = _interval_of(c)
        if iv is None:
            if c is sp.true:
                continue
            if c is sp.false:
                return sp.false
            rest.append(c)
            continue
        s, lo, hi, lc, hc = iv
        cur = bounds.setdefault(s, [-sp.oo, sp.oo, False, False])
        if lo > cur[0] or (lo == cur[0] and not lc):
            cur[0], cur[2] = lo, lc
        if hi < cur[1] or (hi == cur[1] and not hc):
            cur[1], cur[3] = hi, hc
    out = list(rest)
    for s, (lo, hi, lc, hc) in bounds.items():
        if lo > hi or (lo == hi and not (lc and hc)):
            return sp.false
        if lo == hi:
            out.append(sp.Eq(s, lo))
            continue
        if lo != -sp.oo:
            out.append(s >= lo if lc else s > lo)
        if hi != sp.oo:
            out.append(s <= hi if hc else s < hi)
    return sp.And(*out) if out else sp.true


def _flatten_and(c: Any) -> list[Any]:
    return list(c.args) if isinstance(c, sp.And) else [c]


def _negate(c: Any) -> Any:
    """``~c`` with relations negated in place (``x >= 1`` -> ``x < 1``)."""
    if isinstance(c, sp.core.relational.Relational):
        return canonical_relation(c).negated
    return sp.Not(c)


def _conjunctions(c: Any) -> list[list[Any]]:
    """The condition in disjunctive normal form: a list of conjunctions (lists of literals)."""
    d = sp.to_dnf(c, simplify=False) if not isinstance(c, sp.core.relational.Relational) else c
    terms = list(d.args) if isinstance(d, sp.Or) else [d]
    return [_flatten_and(t) for t in terms]


def exclusive(pw: Any) -> sp.Piecewise:
    """The same function with exclusive, canonical conditions (see the module), under sympy's
    first-match semantics (idempotent: an exclusive Piecewise is returned equal). A branch whose
    exclusive condition is a disjunction is split into one branch per conjunction (same
    expression, so the function is unchanged).

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> exclusive(sp.Piecewise((x - 1, x > 1), (x + 1, x < -1), (0, True)))
    Piecewise((x - 1, x > 1), (x + 1, x < -1), (0, (x >= -1) & (x <= 1)))
    """
    pairs = list(pw.args)
    out: list[tuple[Any, Any]] = []
    before: list[Any] = []
    for pair in pairs:
        if pair.cond.has(sp.Piecewise):
            raise InvalidInputError(
                f"the condition {pair.cond} of {pw} contains a piecewise function: write the "
                "condition with the plain expressions (one Piecewise branch per case).")
        cond = sp.And(pair.cond, *(sp.Not(b) for b in before))
        if pair.cond is not sp.true:
            before.append(pair.cond)
        for conj in _conjunctions(cond):
            parts: list[Any] = []
            for c in conj:
                parts.extend(_flatten_and(c))
            red = _reduce_and(parts)
            if red is not sp.false:
                out.append((pair.expr, red))
    if not out:
        raise InvalidInputError(f"{pw}: no branch of it can hold.")
    return _piecewise(out)


def _piecewise(pairs: Sequence[tuple[Any, Any]]) -> sp.Piecewise:
    """A Piecewise of the pairs, repeated (expression, condition) pairs once."""
    out: list[tuple[Any, Any]] = []
    for pair in pairs:
        if pair not in out:
            out.append(pair)
    return sp.Piecewise(*out, evaluate=False)


def _fold(e: Any) -> Any:
    """``e`` as one Piecewise of exclusive conditions (or unchanged without Piecewise)."""
    if not e.has(sp.Piecewise):
        return e
    if isinstance(e, sp.Piecewise):
        out: list[tuple[Any, Any]] = []
        for pair in exclusive(e).args:
            fe = _fold(pair.expr)
            inner = fe.args if isinstance(fe, sp.Piecewise) else ((fe, sp.true),)
            for sub in inner:
                red = _reduce_and([*_flatten_and(pair.cond), *_flatten_and(sub[1])])
                if red is not sp.false:
                    out.append((sub[0], red))
        return _piecewise(out)
    tops = [p for p in e.atoms(sp.Piecewise)
            if not any(q != p and q.has(p) for q in e.atoms(sp.Piecewise))]
    folded = [_fold(p) for p in tops]
    out = []
    for combo in _product([f.args for f in folded]):
        parts: list[Any] = []
        for pair in combo:
            parts.extend(_flatten_and(pair[1]))
        red = _reduce_and(parts)
        if red is sp.false:
            continue
        expr = e.xreplace({p: pair[0] for p, pair in zip(tops, combo, strict=True)})
        out.append((expr, red))
    return _piecewise(out)


def _product(lists: Sequence[Sequence[Any]]) -> list[tuple[Any, ...]]:
    return list(itertools.product(*lists))


def _heaviside(e: Any) -> Any:
    a = e.args[0]
    h0 = e.args[1] if len(e.args) > 1 else sp.Rational(1, 2)
    if h0 is None or h0 is sp.nan:
        raise InvalidInputError(f"{e}: Heaviside with an undefined value at 0; give H0.")
    return sp.Piecewise((0, a < 0), (1, a > 0), (h0, True))


def _max_min(e: Any, op: str) -> Any:
    args = list(e.args)
    out = args[0]
    for b in args[1:]:
        out = sp.Piecewise((out, sp.Rel(out, b, op)), (b, True))
    return out


def to_piecewise(expr: Any, *, keep_abs: bool = False) -> Any:
    """``expr`` with every piecewise function a Piecewise of exclusive, canonical conditions,
    folded so that no Piecewise is an argument of an arithmetic operation (``piecewise_fold``).

    ``keep_abs`` leaves ``Abs(a)`` alone unless ``a`` is affine in one symbol (the interval
    evaluator encloses ``Abs`` of anything else more tightly than the hull of ``±a``).
    """
    e = sp.sympify(expr)
    if not has_piecewise(e):
        return e

    def conv(node: Any) -> Any:
        if isinstance(node, sp.Abs):
            a = node.args[0]
            if keep_abs and not has_piecewise(a) and _interval_of(canonical_relation(a >= 0)) is None:
                return node
            return sp.Piecewise((a, a >= 0), (-a, True))
        if isinstance(node, sp.sign):
            a = node.args[0]
            return sp.Piecewise((1, a > 0), (-1, a < 0), (0, True))
        if isinstance(node, sp.Heaviside):
            return _heaviside(node)
        if isinstance(node, sp.Max):
            return _max_min(node, ">=")
        if isinstance(node, sp.Min):
            return _max_min(node, "<=")
        return node

    def walk(node: Any) -> Any:
        if not node.args or node.is_Atom:
            return node
        if isinstance(node, sp.Piecewise):
            return sp.Piecewise(*[(walk(p.expr), p.cond) for p in node.args], evaluate=False)
        return conv(node.func(*[walk(a) for a in node.args]))

    return _fold(walk(e))
