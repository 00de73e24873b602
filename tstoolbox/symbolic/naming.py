"""Readable premise names: short, stable, valid identifiers built from a premise's expression.

The name says what a premise is made of; the expression itself is kept beside it
(``SymbolicPremise.expr``; reports, summaries and C headers print ``name = expr``):

* a symbol, a power, a function of one linear form, or a product of those is named exactly:
  ``x2``, ``x1sq``, ``sinc_x1``, ``sinc_x1_x2`` (``sinc(x1/2 + x2)``), ``x4_sin_x3``;
* divided by a non-constant denominator, ``_d`` is appended (``inv_d`` for ``1/d``):
  ``cos(x1)/(0.67 - 0.1 cos(x1)**2)`` is ``cos_x1_d``;
* a numerator that is not such a product (a sum) is ``f_`` followed by what it is a function
  of: ``(9.8 - x2**2 cos(x1)) sinc(x1)`` is ``f_x2_cos_x1_sinc_x1``;
* at most ``MAX_LENGTH`` characters (whole tokens kept), repeated names get ``_2``, ``_3``, ...
  in premise order. The same expression always gets the same name.

Examples
--------
>>> import sympy as sp
>>> x1, x2 = sp.symbols("x1 x2")
>>> [premise_identifier(e) for e in (sp.sinc(x1), x1**2, sp.sinc(x1 / 2 + x2),
...                                  sp.cos(x1) / (2 - sp.cos(x1) ** 2), x2 * sp.sin(x1))]
['sinc_x1', 'x1sq', 'sinc_x1_x2', 'cos_x1_d', 'x2_sin_x1']
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import sympy as sp

__all__ = ["MAX_LENGTH", "expression_text", "premise_identifier", "unique_names"]

MAX_LENGTH = 32
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def expression_text(expr: Any) -> str:
    """The expression as printed beside the name (4 significant digits).

    Examples
    --------
    >>> expression_text(sp.Rational(2, 3) * sp.Symbol("x"))
    '0.6667*x'
    """
    return sp.sstr(sp.N(expr, 4))


def _sym(s: sp.Symbol) -> str:
    name = re.sub(r"\W", "_", s.name)
    return name if _IDENT.match(name) else f"s_{name}"


def _symbols(e: sp.Expr) -> list[str]:
    return [_sym(s) for s in sorted(e.free_symbols, key=lambda s: s.name)]


def _power(base: str, k: int) -> str:
    if k == 1:
        return base
    if k == 2:
        return f"{base}sq"
    if k > 0:
        return f"{base}pow{k}"
    return f"inv_{_power(base, -k)}"


def _factor(e: sp.Expr) -> str | None:
    """Exact token of a factor: symbol, power, function of one argument; None otherwise."""
    if e.is_Symbol:
        return _sym(e)
    if e.is_Pow and e.exp.is_Integer:
        inner = _factor(e.base)
        if inner is not None and (e.base.is_Symbol or isinstance(e.base, sp.Function)):
            return _power(inner, int(e.exp))
        return None
    if isinstance(e, sp.Function) and len(e.args) == 1:
        syms = _symbols(e.args[0])
        return "_".join([type(e).__name__, *syms]) if syms else None
    return None


def _tokens(e: sp.Expr) -> list[str]:
    """What ``e`` is a function of: function applications and bare symbols, first seen first."""
    out: list[str] = []
    inside: set[sp.Symbol] = set()
    for node in sp.preorder_traversal(e):
        if isinstance(node, sp.Function) and len(node.args) == 1:
            tok = _factor(node)
            if tok is not None and tok not in out:
                out.append(tok)
            inside |= node.free_symbols
    for s in sorted(e.free_symbols - inside, key=lambda s: s.name):
        out.append(_sym(s))
    return out


def _clip(tokens: Sequence[str], prefix: str = "") -> str:
    name = prefix
    for k, t in enumerate(tokens):
        piece = t if k == 0 else "_" + t
        if k > 0 and len(name) + len(piece) > MAX_LENGTH:
            break
        name += piece
    return name[:MAX_LENGTH] if name else "z"


def premise_identifier(expr: Any) -> str:
    """A short identifier naming what the premise expression is made of (see the module).

    Examples
    --------
    >>> x3, x4 = sp.symbols("x3 x4")
    >>> premise_identifier(x4**2 * sp.sinc(x3) / (25 - sp.cos(x3) ** 2))
    'x4sq_sinc_x3_d'
    >>> premise_identifier((sp.Rational(49, 5) - x4**2 * sp.cos(x3)) * sp.sinc(x3))
    'f_cos_x3_sinc_x3_x4'
    """
    e = sp.sympify(expr)
    _, core = e.as_coeff_Mul()
    num, den = sp.fraction(sp.together(core))
    suffix = ["d"] if den.free_symbols else []
    factors = [f for f in sp.Mul.make_args(num) if f.free_symbols]
    toks = [_factor(f) for f in factors]
    if not factors and suffix:
        return _clip(["inv", *suffix])
    if toks and all(t is not None for t in toks):
        return _clip([*(t for t in toks if t is not None), *suffix])
    return _clip([*_tokens(num), *suffix], "f_")


def unique_names(names: Sequence[str]) -> list[str]:
    """``names`` with repeats suffixed ``_2``, ``_3``, ... (first one kept), in order.

    Examples
    --------
    >>> unique_names(["cos_x1_d", "sinc_x1", "cos_x1_d"])
    ['cos_x1_d', 'sinc_x1', 'cos_x1_d_2']
    """
    out: list[str] = []
    for n in names:
        cand, k = n, 2
        while cand in out:
            cand, k = f"{n}_{k}", k + 1
        out.append(cand)
    return out
