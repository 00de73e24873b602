"""Operating points: ``find_equilibrium`` and the shift of equations to deviation variables.

A model written as in its paper rarely has its equilibrium at the origin (a constant input
current, gravity, a set point). ``from_sympy(..., operating_point={x: x*, u: u*})`` writes it in
the deviations ``dx = x − x*``, ``du = u − u*``:

    dx' = f(x* + dx, u* + du) = f(x* + dx, u* + du) − f(x*, u*),

the last step because ``f(x*, u*) = 0`` at an equilibrium (checked, relative to the size of the
terms of ``f`` there). The shifted equations vanish at ``dx = 0, du = 0`` and are factorized as
usual; the designs' controllers then apply ``u = u* + K(h)(x − x*)`` in the original units.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sp

from ..errors import InvalidInputError
from ..model.tsmodel import OperatingPoint

__all__ = ["find_equilibrium"]

#: an operating point is an equilibrium when |f_i(x*, u*)| <= this times the size of f_i's terms
EQUILIBRIUM_RTOL = 1e-9


def _point_values(point: Mapping[Any, Any], symbols: Sequence[sp.Symbol], what: str,
                  arg: str) -> dict[sp.Symbol, float]:
    by_name = {s.name: s for s in symbols}
    out: dict[sp.Symbol, float] = {}
    for key, val in point.items():
        sym = key if isinstance(key, sp.Symbol) else by_name.get(str(key))
        if sym is None or sym not in symbols:
            raise InvalidInputError(
                f"{arg}: key {key!r} is not one of the {what} "
                f"({', '.join(s.name for s in symbols) or 'none'}).")
        try:
            v = float(val)
        except (TypeError, ValueError):
            raise InvalidInputError(f"{arg}[{sym}] must be a number; received {val!r}.") from None
        if not np.isfinite(v):
            raise InvalidInputError(f"{arg}[{sym}] must be finite; received {v}.")
        out[sym] = v
    return out


def residuals(f: Sequence[sp.Expr], at: Mapping[sp.Symbol, float],
              widths: Mapping[sp.Symbol, float]) -> tuple[np.ndarray, np.ndarray]:
    """``f_i`` at the point and the scale its residual is judged against: the size of its terms
    there (``Σ |t|`` over the terms of the expanded ``f_i``) plus how much it changes over the
    box (``Σ_j |∂f_i/∂x_j| × width_j``, finite widths only) — ``x2' = x2`` has terms of size
    ``|x2|`` at ``x2 ≈ 0``, and its residual is judged against the box instead. Both scale with
    ``f``, so the verdict does not depend on the units."""
    vals, sizes = [], []
    for e in f:
        v = complex(sp.N(e.subs(at, simultaneous=True)))
        terms = sp.Add.make_args(sp.expand(e, power_exp=False))
        size = sum(abs(complex(sp.N(t.subs(at, simultaneous=True)))) for t in terms)
        for s, w in widths.items():
            if e.has(s) and np.isfinite(w):
                size += abs(complex(sp.N(sp.diff(e, s).subs(at, simultaneous=True)))) * w
        sizes.append(size)
        vals.append(v.real if abs(v.imag) <= 1e-300 else np.nan)
    return np.array(vals, dtype=float), np.array(sizes, dtype=float)


def shift_to(operating_point: Any, f: list[sp.Expr], outs: list[sp.Expr] | None, bx: dict,
             states: tuple[sp.Symbol, ...], inputs: tuple[sp.Symbol, ...],
             exo: tuple[sp.Symbol, ...]) -> tuple[list[sp.Expr], list[sp.Expr] | None, dict,
                                                  OperatingPoint]:
    """The equations, outputs and box in deviation variables (the same symbols now stand for
    ``x − x*``, ``u − u*``) and the OperatingPoint; refused when the point is not an
    equilibrium or lies outside the box."""
    if not isinstance(operating_point, Mapping):
        raise InvalidInputError(
            "operating_point must map every state and input to its value, e.g. {x1: 0.5, u: 1.2} "
            f"(ts.find_equilibrium finds one); received {type(operating_point).__name__}.")
    pt = _point_values(operating_point, (*states, *inputs), "states and inputs",
                       "operating_point")
    missing = [s.name for s in (*states, *inputs) if s not in pt]
    if missing:
        raise InvalidInputError(
            f"operating_point does not give {', '.join(missing)}: give every state and input "
            "(ts.find_equilibrium(rhs, states, inputs, box) finds an equilibrium).")
    if exo and any(e.has(s) for e in f for s in exo):
        raise InvalidInputError(
            "operating_point with exogenous signals in the equations: an equilibrium would "
            "depend on them; make them inputs or substitute their values.")
    for s in states:
        lo, hi = bx[s]
        if not lo <= pt[s] <= hi:
            raise InvalidInputError(
                f"operating_point[{s}] = {pt[s]:g} is outside the box [{lo:g}, {hi:g}]: the "
                "model would not hold at its own operating point.")
    val, size = residuals(f, pt, {s: bx[s][1] - bx[s][0] for s in states})
    bad = [i for i in range(len(f)) if not abs(val[i]) <= EQUILIBRIUM_RTOL * size[i]]
    if bad:
        i = bad[0]
        raise InvalidInputError(
            f"operating_point is not an equilibrium: rhs[{i}] = {val[i]:.3g} there (its terms "
            f"are of size {size[i]:.3g}; at most {EQUILIBRIUM_RTOL:g} of it is taken for "
            "rounding). Find one with ts.find_equilibrium(rhs, states, inputs, box), or leave "
            "operating_point out (the constant part is then kept as model.offset).")
    shift = {s: s + pt[s] for s in (*states, *inputs) if pt[s] != 0.0}
    zero = {s: 0 for s in (*states, *inputs)}

    def deviation(e: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        """``e(x* + dx) − e(x*)`` (expanded so that the numeric constants combine and cancel
        exactly) and ``e(x*)``."""
        d = sp.sympify(e.subs(shift, simultaneous=True))
        if d.has(sp.sin, sp.cos) and any(pt[s] != 0 for s in states):
            # sin(dx + c) = cos(c) sin(dx) + sin(c) cos(dx), cos(dx) = 1 - 2 sin(dx/2)**2: the
            # constants then cancel and the rest factors (sin(dx) = sinc(dx) dx)
            d = sp.expand(d, trig=True).subs(
                {sp.cos(s): 1 - 2 * sp.sin(s / 2) ** 2 for s in states})
        d = sp.expand(d, power_exp=False, log=False)
        c = sp.sympify(d.subs(zero, simultaneous=True))
        return (d - c if c != 0 else d), c

    # f(x*, u*) is rounding (checked above): taken out so the origin is an exact equilibrium
    f_dev = [deviation(e)[0] for e in f]
    y_star = None
    outs_dev = None
    if outs is not None:
        pairs = [deviation(e) for e in outs]
        outs_dev = [p[0] for p in pairs]
        y_star = np.array([float(p[1]) for p in pairs])
    bx_dev = {s: ((lo - pt[s], hi - pt[s]) if s in pt else (lo, hi)) for s, (lo, hi) in bx.items()}
    op = OperatingPoint(np.array([pt[s] for s in states]), np.array([pt[s] for s in inputs]),
                        y_star)
    return f_dev, outs_dev, bx_dev, op


def _polish(z: np.ndarray, fun: Any, jac: Any, n_eq: int, lo: np.ndarray,
            hi: np.ndarray) -> np.ndarray:
    """A few Gauss–Newton steps (least-norm, ``lstsq``) from the bounded solver's point: the
    trust region converges slowly at a bound (an equilibrium on the box's face); a step that
    leaves the box or does not reduce the residual is not taken."""
    with np.errstate(all="ignore"):
        r = np.asarray(fun(z), dtype=float).ravel()
        for _ in range(8):
            J = np.asarray(jac(z), dtype=float).reshape(n_eq, -1)
            if not (np.all(np.isfinite(J)) and np.all(np.isfinite(r))):
                break
            step = np.linalg.lstsq(J, -r, rcond=None)[0]
            z2 = z + step
            if np.any(z2 < lo) or np.any(z2 > hi):
                break
            r2 = np.asarray(fun(z2), dtype=float).ravel()
            if not np.linalg.norm(r2) < np.linalg.norm(r):
                break
            z, r = z2, r2
    return z


def find_equilibrium(
    rhs: Sequence[Any],
    states: Sequence[sp.Symbol],
    inputs: Sequence[sp.Symbol],
    box: Mapping[Any, tuple[float, float]],
    *,
    fixed: Mapping[Any, float] | None = None,
    n_starts: int = 16,
    seed: int = 0,
) -> dict[sp.Symbol, float]:
    """An equilibrium ``f(x*, u*) = 0`` with ``x*`` in the box, for ``from_sympy(...,
    operating_point=...)``.

    ``scipy.optimize.least_squares`` (trust-region reflective, the states bounded by the box)
    from ``n_starts`` seeded starts: the box centre, then uniform points of the box (inputs
    start at 0). With more unknowns than equations (inputs free), the values in ``fixed``
    (states or inputs) are held and the rest solved for; an underdetermined system returns the
    solution the first converging start reaches. The point returned is verified by
    evaluating the equations: ``|f_i| <= 1e-9 × Σ|terms of f_i|`` there, the test
    ``from_sympy`` applies.

    Parameters
    ----------
    rhs, states, inputs, box
        As for [from_sympy][tstoolbox.from_sympy] (the box in the original units; states
        without finite bounds are searched in a unit-scale range).
    fixed : mapping symbol -> value, optional
        States or inputs held at the given values (e.g. the input ``{u: 0}``, or a set point
        ``{x1: 0.5}``).
    n_starts : int
        Seeded starts (>= 1).
    seed : int

    Returns
    -------
    dict
        ``{symbol: value}`` for every state and input (ready for ``operating_point=``).

    Raises
    ------
    InvalidInputError
        No start reached an equilibrium in the box (the smallest residual found is named).

    Examples
    --------
    >>> import sympy as sp
    >>> v, w = sp.symbols("v w")
    >>> rhs = [v - v**3 / 3 - w + 0.5, 0.08 * (v + 0.7 - 0.8 * w)]  # FitzHugh-Nagumo, I = 0.5
    >>> eq = find_equilibrium(rhs, [v, w], [], {v: (-3, 3), w: (-3, 3)})
    >>> [round(eq[s], 6) for s in (v, w)]
    [-0.804848, -0.13106]
    """
    from scipy.optimize import least_squares

    from .model import _box, _equations

    states_t, inputs_t, _, f, _ = _equations(rhs, states, inputs, None, None)
    bx = _box(box, states_t, inputs_t)
    if not (isinstance(n_starts, int | np.integer) and n_starts >= 1):
        raise InvalidInputError(f"n_starts must be an integer >= 1; received {n_starts!r}.")
    held = _point_values(fixed or {}, (*states_t, *inputs_t), "states and inputs", "fixed")
    free = [s for s in (*states_t, *inputs_t) if s not in held]
    if not free:
        raise InvalidInputError("fixed holds every state and input: nothing to solve for.")
    fh = [e.subs(held, simultaneous=True) for e in f]
    fun = sp.lambdify([free], fh, modules="numpy")
    jac = sp.lambdify([free], sp.Matrix(fh).jacobian(free), modules="numpy")
    lo = np.array([bx[s][0] if s in bx else -np.inf for s in free])
    hi = np.array([bx[s][1] if s in bx else np.inf for s in free])
    rng = np.random.default_rng(seed)
    slo = np.where(np.isfinite(lo), lo, np.where(np.isfinite(hi), hi - 10.0, -1.0))
    shi = np.where(np.isfinite(hi), hi, np.where(np.isfinite(lo), lo + 10.0, 1.0))
    is_input = np.array([s in inputs_t for s in free])
    widths = {s: bx[s][1] - bx[s][0] for s in states_t}
    best: tuple[float, dict[sp.Symbol, float] | None] = (np.inf, None)
    for k in range(int(n_starts)):
        z0 = 0.5 * (slo + shi) if k == 0 else rng.uniform(slo, shi)
        z0 = np.where(is_input, 0.0, z0)
        with np.errstate(all="ignore"):
            sol = least_squares(lambda z: np.asarray(fun(z), dtype=float).ravel(), z0,
                                jac=lambda z: np.asarray(jac(z), dtype=float).reshape(len(f), -1),
                                bounds=(lo, hi), xtol=1e-15, ftol=1e-15, gtol=1e-15, method="trf")
        zs = _polish(sol.x, fun, jac, len(f), lo, hi)
        pt = {**held, **{s: float(v) for s, v in zip(free, zs, strict=True)}}
        val, size = residuals(f, pt, widths)
        rel = float(np.max(np.abs(val) / np.maximum(size, 1e-300)))
        if rel <= EQUILIBRIUM_RTOL:
            return {s: pt[s] for s in (*states_t, *inputs_t)}
        if rel < best[0]:
            best = (rel, pt)
    where = ("" if best[1] is None else ", at " + ", ".join(
        f"{s} = {v:.4g}" for s, v in best[1].items()))
    raise InvalidInputError(
        f"find_equilibrium: no equilibrium found in the box from {n_starts} starts (smallest "
        f"relative residual {best[0]:.2g}{where}). Widen the box, free an input (fixed=), or "
        "add starts (n_starts=).")
