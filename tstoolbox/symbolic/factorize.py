"""Factorizations  f(x, u) = A(x) x + B(x) u  of sympy right-hand sides, and their premises.

The drift ``f(x, 0)`` of each equation is put over a common denominator and its numerator
expanded into monomial terms. A term can go into column ``j`` of ``A`` when it is ``x_j`` times
something bounded: it has a factor ``x_j**k`` (``k >= 1``), or a factor ``sin(c x_j)`` written as
``c sinc(c x_j) x_j``. A term without such a factor that is a nonlinearity ``g(v)`` of a linear
form ``v = Σ c_j x_j`` (``sin``, ``tanh``, ``atan``, ``exp(v) - 1``) is written ``φ(v) v`` with
``φ = sinc, tanhc, atanc, exprel`` and ``v`` distributed over its states (`split_linear_forms`). A term with several such states can go into any of their columns: that is
the (real) non-uniqueness of the factorization, and each choice may need a different number of
premises. The input part is ``B(x) = ∂f/∂u`` after checking that ``f`` is affine in ``u``.

The non-constant entries of ``A(x)``, ``B(x)`` (and ``C(x)``) become premises, except those that
are affine (more generally multi-affine) combinations of premises already chosen: ``-cos(x)/d``
and ``cos(x)/d`` share one premise, ``x2 + 3`` is not a new premise when ``x2`` is one. The test is
numerical (least squares on seeded sample points of the box, relative residual below 1e-9); the
model is then checked against the right-hand side at random points, so a false match cannot
survive.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from ..errors import InvalidInputError
from ..model.functions import QUOTIENTS, exprel
from ..model.interval import UnboundedTermError, enclose
from ..model.piecewise import has_piecewise, to_piecewise

__all__ = [
    "Factorization",
    "TermChoice",
    "drift_terms",
    "linear_form",
    "split_inputs",
    "split_linear_forms",
]

SPAN_RTOL = 1e-10


class NotFactorizableError(InvalidInputError):
    """A right-hand side cannot be written as A(x) x + B(x) u (the message names the term)."""


def sincify(expr: sp.Expr) -> sp.Expr:
    """Rewrite ``sin(a)/a`` (and ``sin(a)*a**-k``) as ``sinc(a)*a**(1-k)``: no 0/0 at ``a = 0``.

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> sincify(sp.sin(x) / x + sp.sin(2 * x) / (2 * x))
    sinc(x) + sinc(2*x)
    """

    def quotient(a: sp.Expr) -> tuple[Any, sp.Expr] | None:
        """(φ, v) when the factor ``a`` is g(v) with g(v) = φ(v) v (sin, tanh, atan, exp - 1)."""
        if isinstance(a, sp.sin | sp.tanh | sp.atan):
            return QUOTIENTS[a.func], a.args[0]
        if a.is_Add and len(a.args) == 2 and sp.Integer(-1) in a.args:
            other = a.args[1] if a.args[0] == -1 else a.args[0]
            if isinstance(other, sp.exp):
                return exprel, other.args[0]
        return None

    def fix(e: sp.Expr) -> sp.Expr:
        if not e.is_Mul:
            return e
        args = list(e.args)
        for k, a in enumerate(args):
            q = quotient(a)
            if q is None:
                continue
            phi, arg = q
            c, core = arg.as_coeff_Mul()
            for m, b in enumerate(args):
                if m == k or not b.is_Pow or b.exp >= 0 or not b.exp.is_Integer:
                    continue
                if b.base == arg or b.base == core:
                    scale = 1 if b.base == arg else c
                    new = list(args)
                    new[k] = scale * phi(arg)
                    new[m] = b.base ** (b.exp + 1)
                    return fix(sp.Mul(*new))
        return e

    return expr.replace(lambda e: e.is_Mul, fix)


def linear_form(v: sp.Expr, states: Sequence[sp.Symbol]) -> bool:
    """True when ``v = Σ_j c_j x_j`` with numeric ``c_j`` (not all 0) and no constant term.

    Examples
    --------
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> linear_form(x2 + x1 / 2, [x1, x2]), linear_form(x1 + 1, [x1, x2]), linear_form(x1**2, [x1])
    (True, False, False)
    """
    v = sp.sympify(v)
    if not v.free_symbols or not v.free_symbols <= set(states):
        return False
    if any(not sp.diff(v, s).is_number for s in states):
        return False
    return bool(v.subs({s: 0 for s in states}) == 0)


def split_linear_forms(expr: sp.Expr, states: Sequence[sp.Symbol]) -> sp.Expr:
    """Write every ``g(v)`` of a linear form ``v`` of the states as ``φ(v) v`` and expand.

    ``sin(v) = sinc(v) v``, ``tanh(v) = tanhc(v) v``, ``atan(v) = atanc(v) v`` and
    ``exp(v) = 1 + exprel(v) v`` (`tstoolbox.model.functions`); expanding ``v`` then gives
    terms with a factor ``x_j`` each (the sector factorization of a nonlinearity of a linear
    combination of states). Identities, so the result equals ``expr``.

    Examples
    --------
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> split_linear_forms(sp.sin(x2 + x1 / 2), [x1, x2])
    x1*sinc(x1/2 + x2)/2 + x2*sinc(x1/2 + x2)
    >>> split_linear_forms(sp.exp(2 * x1) - 1, [x1])
    2*x1*exprel(2*x1)
    """
    repl: dict[sp.Expr, sp.Expr] = {}
    for a in sp.sympify(expr).atoms(sp.Function):
        if not a.args:
            continue
        v = a.args[0]
        if a.func in QUOTIENTS and linear_form(v, states):
            repl[a] = QUOTIENTS[a.func](v) * v
        elif a.func == sp.exp and linear_form(v, states):
            repl[a] = 1 + exprel(v) * v
    if not repl:
        return expr
    return sp.expand(sp.sympify(expr).xreplace(repl), power_exp=False)


def _nonlinear_input_term(f: sp.Expr, inputs: Sequence[sp.Symbol]) -> sp.Expr | None:
    """The first additive term of ``f`` that is not affine in the inputs, if any."""
    for t in sp.Add.make_args(sp.expand(f)):
        for a in inputs:
            for b in inputs:
                if sp.simplify(sp.diff(t, a, b)) != 0:
                    return t
    return None


def split_inputs(
    rhs: Sequence[sp.Expr], inputs: Sequence[sp.Symbol]
) -> tuple[list[sp.Expr], sp.Matrix]:
    """``f(x, u) = f(x, 0) + B(x) u``: return the drifts and ``B``; refuse terms not affine in u.

    Examples
    --------
    >>> x, u = sp.symbols("x u")
    >>> split_inputs([sp.cos(x) * u - x], [u])
    ([-x], Matrix([[cos(x)]]))
    """
    zero = {a: 0 for a in inputs}
    drifts, rows = [], []
    for i, f in enumerate(rhs):
        Bi = [sp.diff(f, a) for a in inputs]
        for k, b in enumerate(Bi):
            if any(b.has(a) for a in inputs):
                # confirm (sympy may leave u in a derivative that simplifies away)
                if any(sp.simplify(sp.diff(b, a)) != 0 for a in inputs):
                    term = _nonlinear_input_term(f, inputs) or b
                    raise NotFactorizableError(
                        f"rhs[{i}] is not affine in the inputs: its term {term} is nonlinear in "
                        f"{', '.join(str(a) for a in inputs if term.has(a))}. A TS model needs "
                        "x' = A(x) x + B(x) u; introduce an input transformation (e.g. v = u**2 "
                        "as the new input) or a state for the actuator."
                    )
                Bi[k] = sp.simplify(b)
        rows.append([sp.sympify(b).subs(zero) for b in Bi])
        drifts.append(sp.sympify(f).subs(zero))
    return drifts, sp.Matrix(rows)


@dataclass(frozen=True)
class TermChoice:
    """One additive term of a drift numerator and the columns it can go into.

    ``options[k] = (j, q)``: the term equals ``q * x_j`` (``q`` bounded where the term is).
    """

    row: int
    term: sp.Expr
    options: tuple[tuple[int, sp.Expr], ...]


def _divisions(t: sp.Expr, states: Sequence[sp.Symbol]) -> list[tuple[int, sp.Expr]]:
    """Ways of writing the monomial term ``t`` as ``q * x_j`` (``x_j**k`` or ``sin(c x_j)**k``).

    Examples
    --------
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> _divisions(x2**2 * sp.sin(x1), [x1, x2])
    [(0, x2**2*sinc(x1)), (1, x2*sin(x1))]
    """
    out: list[tuple[int, sp.Expr]] = []
    factors = list(sp.Mul.make_args(t))
    for j, s in enumerate(states):
        for k, f in enumerate(factors):
            base, ex = (f.base, f.exp) if f.is_Pow else (f, sp.Integer(1))
            if not (ex.is_Integer and ex >= 1):
                continue
            rest = sp.Mul(*(factors[:k] + factors[k + 1:]))
            if base == s:
                out.append((j, rest * s ** (ex - 1)))
                break
            if isinstance(base, sp.sin):
                c, core = base.args[0].as_coeff_Mul()
                if core == s and c != 0:
                    out.append((j, rest * c * sp.sinc(base.args[0]) * base ** (ex - 1)))
                    break
    return out


def _branch_quotient(num: sp.Expr, s: sp.Symbol) -> sp.Expr:
    """``num / s`` without 0/0 where ``num`` allows it: ``s``-factors divided out, ``g(v)`` of a
    linear form as ``φ(v) v``, the rest cancelled (``(x + 1 - 1)/x = 1``)."""
    q = sp.Integer(0)
    left = []
    for t in sp.Add.make_args(split_linear_forms(sp.expand(num), [s])):
        opts = _divisions(t, [s])
        if opts:
            q += opts[0][1]
        else:
            left.append(t)
    if left:
        q += sp.cancel(sp.together(sp.Add(*left) / s))
    return sincify(q)


def piecewise_term(row: int, t: sp.Expr, states: Sequence[sp.Symbol],
                   box: Any) -> tuple[int, sp.Expr] | None:
    """Column option ``(j, q)`` of a piecewise term ``t(x_j)`` of one state: ``t - t(0) = q x_j``.

    ``q`` is the divided difference ``(t(x_j) − t(0)) / x_j`` branch by branch (`exclusive`
    conditions, `tstoolbox.model.piecewise`); its removable point ``x_j = 0`` is removed by
    `_branch_quotient` (the branch that holds at 0 must give a ``q`` without ``1/x_j`` there).
    The constants ``t(0)`` of the terms of one equation cancel (the drift vanishes at 0). Each
    branch's ``q`` is proven bounded over the part of the box its condition leaves
    (`tstoolbox.model.interval.enclose`); an unbounded one (a jump at 0, ``sign(x)``: Coulomb
    friction) is refused with `NotFactorizableError`. None when ``t`` is not such a term.
    """
    syms = t.free_symbols
    if not has_piecewise(t) or len(syms) != 1 or not syms <= set(states):
        return None
    (s,) = syms
    j = list(states).index(s)
    pw = to_piecewise(t)
    t0 = sp.sympify(pw.subs(s, 0))
    pairs: list[tuple[Any, Any]] = ([(p.expr, p.cond) for p in pw.args]
                                     if isinstance(pw, sp.Piecewise) else [(pw, sp.true)])
    out = []
    for expr, cond in pairs:
        q = _branch_quotient(expr - t0, s)
        lo, hi = box[s] if box is not None and s in box else (-math.inf, math.inf)
        if math.isfinite(lo) and math.isfinite(hi):
            probe = sp.Piecewise((q, cond), (0, True))
            try:
                enclose(probe, {s: (lo, hi)}, rtol=0.5, max_boxes=64, n_samples=64)
            except (UnboundedTermError, InvalidInputError):
                raise NotFactorizableError(
                    f"rhs[{row}]: the term {t} is {sp.sstr(expr)} where "
                    f"{sp.sstr(cond)}, and its divided difference (t({s}) - t(0))/{s} = "
                    f"{sp.sstr(q)} is unbounded there on the box ({s} in [{lo:g}, {hi:g}]): the "
                    "term is not A(x) x with A bounded (a jump at 0, as sign(v) in Coulomb "
                    "friction, cannot be). Smooth it (sign(v) -> tanh(v/eps), whose tanh(v/eps)/v "
                    f"is bounded), or take the box away from the jump (e.g. {s} > 0)."
                ) from None
        out.append((q, cond))
    return j, sp.Piecewise(*out, evaluate=False) if len(out) > 1 else out[0][0]


def drift_terms(
    drifts: Sequence[sp.Expr], states: Sequence[sp.Symbol], point_check: Any,
    box: Any = None,
) -> tuple[list[sp.Expr], list[TermChoice]]:
    """Denominators of the drifts and their numerator terms with the column options.

    ``point_check(expr)`` returns True when ``expr`` vanishes at ``x = 0`` (numerically, for
    every sampled exogenous value). A piecewise term of one state (``Abs(x + 1)``, a dead
    zone, ...) goes into that state's column through its divided difference
    (`piecewise_term`, bounded over ``box``).
    """
    dens: list[sp.Expr] = []
    choices: list[TermChoice] = []
    for i, f in enumerate(drifts):
        f = sincify(sp.sympify(f))
        if f == 0:
            dens.append(sp.Integer(1))
            continue
        num, den = sp.fraction(sp.together(f))
        num = sp.expand(num, power_exp=False)
        dens.append(den)
        leftovers = []
        for t in sp.Add.make_args(num):
            opts = _divisions(t, states)
            if opts:
                choices.append(TermChoice(i, t, tuple(opts)))
            else:
                leftovers.append(t)
        if leftovers:
            rest = sp.Add(*leftovers)
            if not point_check(rest / den):
                raise NotFactorizableError(
                    f"rhs[{i}] does not vanish at x = 0: its term {sp.simplify(rest / den)} is "
                    "not zero there, so the model has no equilibrium at the origin and cannot "
                    "be written x' = A(x) x + B(x) u. Shift the state to an equilibrium "
                    "(x = x_eq + dx, u = u_eq + du) first."
                )
            # nonlinearities of linear forms: g(v) = φ(v) v, v distributed over the states
            still = []
            for t in sp.Add.make_args(split_linear_forms(rest, states)):
                opts = _divisions(t, states)
                pw = None if opts else piecewise_term(i, t / den, states, box)
                if opts:
                    choices.append(TermChoice(i, t, tuple(opts)))
                elif pw is not None:  # q is already over the denominator: times den here
                    choices.append(TermChoice(i, t, ((pw[0], pw[1] * den),)))
                else:
                    still.append(t)
            if still:
                rest = sp.Add(*still)
                raise NotFactorizableError(
                    f"rhs[{i}]: the term {sp.simplify(rest / den)} vanishes at x = 0 but has no "
                    "factor x_j, nor the form g(v) with g in sin, tanh, atan, exp(.) - 1 and v a "
                    "linear combination of the states, so it cannot be split into A(x) x. "
                    "Rewrite the equation so that it has one (e.g. 1 - cos(x) = 2*sin(x/2)**2); "
                    "premises= cannot help, it chooses among "
                    "factorizations and there is none."
                )
    return dens, choices


@dataclass(frozen=True)
class Factorization:
    """One factorization ``f = A(x) x + B(x) u`` and the premises it needs.

    Attributes
    ----------
    assignment : tuple of (term, state)
        For every term that could go into more than one column, the column chosen (as text).
    premises : tuple of str
        The premise expressions.
    n_premises : int
    n_rules : int
        ``2**n_premises``.
    sign_changing : tuple of str
        Premises whose sampled range has both signs strictly inside (such a premise puts the
        same coupling with opposite signs into different vertices).
    """

    assignment: tuple[tuple[str, str], ...]
    premises: tuple[str, ...]
    n_premises: int
    n_rules: int
    sign_changing: tuple[str, ...]
    choice: tuple[int, ...] = field(repr=False, compare=False, default=())
    premise_exprs: tuple[Any, ...] = field(repr=False, compare=False, default=())

    def __repr__(self) -> str:
        where = ", ".join(f"{t} -> column {s}" for t, s in self.assignment) or "unique"
        return (f"Factorization({self.n_rules} rules, premises={list(self.premises)}, "
                f"{where})")


# Entries are shared when they are *affine* in premises already taken. Products of premises are
# not looked for: with smooth premises on a small box, a least-squares fit in many products can
# match an unrelated entry to 1e-10 and wrongly drop a premise (the exactness check would then
# refuse the model); an affine relation is what the sector model needs anyway.
MAX_DEGREE = 1


def monomial_subsets(p: int, max_degree: int = MAX_DEGREE) -> list[tuple[int, ...]]:
    """Subsets S (``|S| <= max_degree``) of the monomials ``z_S``, constant first.

    Examples
    --------
    >>> monomial_subsets(3, max_degree=2)
    [(), (0,), (1,), (2,), (0, 1), (0, 2), (1, 2)]
    """
    out: list[tuple[int, ...]] = [()]
    for size in range(1, min(p, max_degree) + 1):
        out.extend(itertools.combinations(range(p), size))
    return out


def monomial_matrix(Z: np.ndarray) -> np.ndarray:
    """Columns ``1, z_S = Π_{j∈S} z_j`` for the subsets of `monomial_subsets`, shape (N, k)."""
    N, p = Z.shape
    if p == 0:
        return np.ones((N, 1))
    cols = [np.prod(Z[:, list(S)], axis=1) if S else np.ones(N) for S in monomial_subsets(p)]
    return np.stack(cols, axis=1)


def in_span(v: np.ndarray, Z: np.ndarray) -> tuple[bool, np.ndarray]:
    """Whether ``v`` is a multi-affine function of the premise samples ``Z``; coefficients.

    Sound only with many more samples than monomials (least squares would fit anything
    otherwise): refused below 4 samples per monomial.
    """
    M = monomial_matrix(Z)
    if M.shape[0] < 4 * M.shape[1]:
        raise InvalidInputError(
            f"{Z.shape[1]} premises need at least {4 * M.shape[1]} sample points for the "
            f"premise-sharing test; {M.shape[0]} were drawn. A model with this many premises "
            "has too many rules for an LMI design anyway: choose fewer premises with premises=."
        )
    coef, *_ = np.linalg.lstsq(M, v, rcond=None)
    res = v - M @ coef
    scale = max(float(np.abs(v).max()), 1e-300)
    return bool(np.abs(res).max() <= SPAN_RTOL * scale), coef


def is_constant(v: np.ndarray) -> bool:
    scale = max(float(np.abs(v).max()), 1e-300)
    return bool(np.ptp(v) <= SPAN_RTOL * scale)


def choose_premises(
    values: Sequence[np.ndarray], order: Sequence[int]
) -> list[int]:
    """Greedy premise choice: entry indices (in ``order``) that are not in the span of earlier ones."""
    chosen: list[int] = []
    for k in order:
        v = values[k]
        if is_constant(v):
            continue
        Z = np.stack([values[c] for c in chosen], axis=1) if chosen else np.zeros((v.size, 0))
        ok, _ = in_span(v, Z)
        if not ok:
            chosen.append(k)
    return chosen


def sign_changes(v: np.ndarray) -> bool:
    lo, hi = float(v.min()), float(v.max())
    scale = max(abs(lo), abs(hi), 1e-300)
    return lo < -1e-9 * scale and hi > 1e-9 * scale


def enumerate_choices(choices: Sequence[TermChoice], limit: int, seed: int) -> list[tuple[int, ...]]:
    """Column choices to try: all of them up to ``limit``, else a seeded sample plus the extremes."""
    sizes = [len(c.options) for c in choices]
    total = math.prod(sizes) if sizes else 1
    if total <= limit:
        return list(itertools.product(*[range(s) for s in sizes]))
    rng = np.random.default_rng(seed)
    picks = {tuple(0 for _ in sizes), tuple(s - 1 for s in sizes)}
    while len(picks) < limit:
        picks.add(tuple(int(rng.integers(s)) for s in sizes))
    return sorted(picks)
