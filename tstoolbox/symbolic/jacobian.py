"""``jacobian_model``: the polytope of the Jacobian ``∂f/∂x`` over a box, for mean-value observers.

**The mean value theorem in matrix form** (Zemouche, Boutayeb & Bara, "Observers for a class
of Lipschitz systems with extension to H∞ performance analysis", Systems & Control Letters
57(1), 2008; the "differential mean value theorem" route of Ichalal et al. 2010). For ``f``
continuously differentiable on a convex box ``X`` and any two points ``x, x̂ ∈ X``,

    f(x, u) − f(x̂, u) = M (x − x̂),      M = ∫₀¹ ∂f/∂x(x̂ + s (x − x̂), u) ds

(the fundamental theorem of calculus along the segment, which stays in ``X``). Write every
non-constant entry of the Jacobian as ``J_kl(x) = α_kl z_j(x) + β_kl`` with premises ``z_j``
(affinely related entries share one premise) and proven bounds ``lo_j ≤ z_j ≤ hi_j`` over
``X`` (`tstoolbox.model.interval.enclose`, interval arithmetic with outward rounding), so that
``J(x) = D + Σ_j z_j(x) M_j``. Then ``M = D + Σ_j ζ_j M_j`` with ``ζ_j = ∫₀¹ z_j ds ∈
[lo_j, hi_j]``: ``M`` is in the image of the premise box, the convex hull of the ``2^p``
vertex matrices ``A_i = D + Σ_j (lo_j or hi_j) M_j`` (vertex order of [TSModel][tstoolbox.TSModel]).
The observer ``x̂' = f(x̂, u) + L (y − C x̂)`` of ``x' = f(x, u)``, ``y = C x`` therefore has
the error dynamics ``e' = (Σ_i μ_i(t) A_i − L C) e`` with *some* time-varying ``μ(t)`` in the
simplex — unknown, never evaluated: no premise has to be measured. A common ``P ≻ 0`` with
``(A_i − L C)ᵀ P + P (A_i − L C) ≺ −2αP`` at every vertex (one gain ``L``,
[observer_synthesis][tstoolbox.observer_synthesis] with ``common_gain=True``) gives
``‖e(t)‖ ≤ √κ(P) e^{−αt} ‖e(0)‖`` while ``x`` and ``x̂`` stay in ``X``.

The model's vertices describe ``∂f/∂x``, not ``f``: ``Σ h_i(z(x)) A_i = J(x)`` at every point
(checked at random points), so the model is *not* a model of the plant (``Σ h_i A_i x ≠ f``);
the plant and the observer use ``f`` itself (``model.jacobian.f``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from ..errors import InvalidInputError, TSToolboxError
from ..model.piecewise import has_piecewise, to_piecewise
from ..model.tsmodel import TSModel, vertex_bits
from .model import (
    SymbolicPremise,
    _bounded_premises,
    _Box,
    _exprs,
    _finite_box,
    _fold_entry,
    _normalize,
    _sampler,
    _symbols,
    _validity,
)
from .naming import expression_text, premise_identifier, unique_names

__all__ = ["JacobianInfo", "JacobianTSModel", "jacobian_model"]

_N_FIT = 64  # sample points of the affine-relation test (then proven symbolically)


class _Lambdified:
    """Picklable numpy function of sympy expressions, lambdified on first use."""

    def __init__(self, exprs: Any, symbols: Sequence[sp.Symbol]) -> None:
        self.exprs, self.symbols = exprs, tuple(symbols)
        self._f: Any = None

    def __getstate__(self) -> dict[str, Any]:
        return {"exprs": self.exprs, "symbols": self.symbols}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["exprs"], state["symbols"])  # type: ignore[misc]

    def __call__(self, *args: Any) -> Any:
        if self._f is None:
            self._f = sp.lambdify(list(self.symbols), self.exprs, modules="numpy")
        return self._f(*args)


@dataclass(frozen=True, eq=False)
class JacobianInfo:
    """How a [JacobianTSModel][tstoolbox.symbolic.jacobian.JacobianTSModel] was obtained.

    Attributes
    ----------
    rhs : tuple of sympy expressions
        ``x' = f(x, u)`` as given.
    states, inputs : tuples of sympy symbols
    box : mapping symbol -> (lo, hi)
        The convex set where the mean-value argument holds (both ``x`` and ``x̂`` in it).
    jacobian : sympy Matrix
        ``∂f/∂x``.
    D : array (n, n)
        The constant part: ``J(x) = D + Σ_j z_j(x) M_j``.
    M : array (p, n, n)
        The coefficient of each premise.
    premises : tuple of SymbolicPremise
    C : array (q, n) or None
        The output matrix of ``outputs`` (linear in the states).
    reconstruction_error : float
        Largest ``|Σ h_i A_i − J(x)|`` relative to ``|D| + Σ |z_j M_j|`` at ``n_checks`` random
        points of the box.
    n_checks : int
    """

    rhs: tuple[Any, ...]
    states: tuple[Any, ...]
    inputs: tuple[Any, ...]
    box: Mapping[Any, tuple[float, float]]
    jacobian: Any
    D: np.ndarray
    M: np.ndarray
    premises: tuple[SymbolicPremise, ...]
    C: np.ndarray | None
    reconstruction_error: float
    n_checks: int
    _f: Any = field(default=None, repr=False)
    _J: Any = field(default=None, repr=False)

    def __repr__(self) -> str:
        return (f"JacobianInfo(premises={[p.name for p in self.premises]}, "
                f"rules={2 ** len(self.premises)}, "
                f"reconstruction_error={self.reconstruction_error:.1e})")

    def _args(self, x: Any, u: Any) -> tuple[list[np.ndarray], tuple[int, ...]]:
        x = np.asarray(x, dtype=float)
        n = len(self.states)
        if x.shape[-1:] != (n,):
            raise InvalidInputError(f"x must have shape (..., {n}); received {x.shape}.")
        args = [x[..., k] for k in range(n)]
        if self.inputs:
            if u is None:
                raise InvalidInputError(
                    f"f depends on the inputs {', '.join(map(str, self.inputs))}: pass u "
                    f"(shape (..., {len(self.inputs)})).")
            u = np.broadcast_to(np.asarray(u, dtype=float), (*x.shape[:-1], len(self.inputs)))
            args += [u[..., k] for k in range(len(self.inputs))]
        return args, x.shape[:-1]

    def f(self, x: Any, u: Any = None) -> np.ndarray:
        """``f(x, u)``, shape ``(..., n)`` (broadcast over leading axes).

        Examples
        --------
        >>> import sympy as sp
        >>> import tstoolbox as ts
        >>> v, w = sp.symbols("v w")
        >>> m = ts.jacobian_model([v - v**3 / 3 - w, 0.08 * (v + 0.7 - 0.8 * w)], [v, w], [],
        ...                       {v: (-2.5, 2.5), w: (-1.5, 2.5)})
        >>> m.jacobian.f([1.0, 0.0]).round(4).tolist()
        [0.6667, 0.136]
        """
        args, lead = self._args(x, u)
        with np.errstate(all="ignore"):
            vals = self._f(*args)
        return np.stack([np.broadcast_to(np.asarray(v, dtype=float), lead) for v in vals],
                        axis=-1)

    def jacobian_at(self, x: Any, u: Any = None) -> np.ndarray:
        """``∂f/∂x`` at ``x`` (and ``u``), shape ``(..., n, n)``."""
        args, lead = self._args(x, u)
        n = len(self.states)
        with np.errstate(all="ignore"):
            vals = self._J(*args)
        flat = [np.broadcast_to(np.asarray(v, dtype=float), lead) for v in vals]
        return np.stack(flat, axis=-1).reshape(*lead, n, n)

    def report(self) -> str:
        """Premises with proven and sampled bounds, and the reconstruction check."""
        p = len(self.premises)
        lines = [f"Jacobian polytope of f over the box: {p} premise(s), {2 ** p} vertices, "
                 f"{len(self.states)} states (mean value theorem: valid for every pair of "
                 "points of the box)."]
        lines.append("Premises (proven bounds | sampled range | gap):")
        for j, q in enumerate(self.premises):
            r = q.range
            assert r is not None
            lines.append(f"  z{j} {q.name} = {expression_text(q.expr)}: [{r.lo:.6g}, {r.hi:.6g}]"
                         f" | [{r.sampled_lo:.6g}, {r.sampled_hi:.6g}] | {r.gap:.1e}")
        lines.append(f"Exact: max relative error of Σ h_i A_i against ∂f/∂x "
                     f"{self.reconstruction_error:.1e} at {self.n_checks} random points.")
        return "\n".join(lines)


@dataclass(frozen=True, eq=False, repr=False)
class JacobianTSModel(TSModel):
    """A [TSModel][tstoolbox.TSModel] whose vertices span ``∂f/∂x`` over a box
    ([jacobian_model][tstoolbox.jacobian_model]).

    ``is_jacobian_model`` is True: its observers need no measured premise (module docstring),
    so [observer_synthesis][tstoolbox.observer_synthesis] with ``common_gain=True`` and
    [verify_observer][tstoolbox.verify_observer] with a common gain do not ask for one.
    ``jacobian`` (a [JacobianInfo][tstoolbox.symbolic.jacobian.JacobianInfo]) holds ``f``.
    The vertices describe the Jacobian, not the plant: simulate the plant with
    ``model.jacobian.f``.
    """

    jacobian: JacobianInfo | None = field(default=None, compare=False)

    @property
    def is_jacobian_model(self) -> bool:
        """True: the vertices span the Jacobian (the mean-value observers apply)."""
        return self.jacobian is not None

    def report(self) -> str:
        """See [JacobianInfo.report][tstoolbox.symbolic.jacobian.JacobianInfo.report]."""
        return repr(self) if self.jacobian is None else self.jacobian.report()


def _input_box(box: Any, states: tuple[sp.Symbol, ...], inputs: tuple[sp.Symbol, ...]
               ) -> dict[sp.Symbol, tuple[float, float]]:
    """The box over the states and the inputs it names (inputs that ∂f/∂x depends on need it)."""
    if not isinstance(box, Mapping):
        raise InvalidInputError(
            "box must map every state to (lo, hi), e.g. {x1: (-1, 1)}; received "
            f"{type(box).__name__}.")
    by_name = {s.name: s for s in (*states, *inputs)}
    out: dict[sp.Symbol, tuple[float, float]] = {}
    for key, val in box.items():
        sym = key if isinstance(key, sp.Symbol) else by_name.get(str(key))
        if sym is None or sym not in by_name.values():
            raise InvalidInputError(
                f"box key {key!r} is neither a state nor an input "
                f"({', '.join(by_name)}).")
        try:
            lo, hi = (float(v) for v in val)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"box[{sym}] must be a pair (lo, hi) of numbers; received {val!r}.") from None
        if np.isnan(lo) or np.isnan(hi) or not lo < hi:
            raise InvalidInputError(f"box[{sym}] must satisfy lo < hi; received ({lo}, {hi}).")
        out[sym] = (lo, hi)
    missing = [s for s in states if s not in out]
    if missing:
        raise InvalidInputError(
            f"box does not bound {', '.join(map(str, missing))}: every state needs (lo, hi) "
            "bounds (the Jacobian polytope holds for pairs of points of the box; (-oo, oo) for "
            "a state the Jacobian does not depend on).")
    return out


def _output_matrix(outputs: Any, states: tuple[sp.Symbol, ...],
                   inputs: tuple[sp.Symbol, ...]) -> np.ndarray | None:
    """``C`` of outputs ``y = C x`` (refused unless linear in the states)."""
    if outputs is None:
        return None
    outs = _exprs(outputs, "outputs")
    rows = []
    for k, h in enumerate(outs):
        grad = [sp.diff(h, s) for s in states]
        bad = [g for g in grad if g.free_symbols & set(states) or g.free_symbols & set(inputs)]
        rest = sp.simplify(h - sum(g * s for g, s in zip(grad, states, strict=True)))
        if bad or rest != 0 or (h.free_symbols - set(states)):
            raise InvalidInputError(
                f"outputs[{k}] = {h} must be linear in the states, y = C x (the mean-value "
                "observer compares y with C x̂); received an expression with "
                + ("a varying derivative" if bad else "a constant or a non-state symbol")
                + ". Measure a linear combination of the states.")
        rows.append([float(g) for g in grad])
    return np.array(rows, dtype=float)


def _affine_in(z: sp.Expr, zj: sp.Expr, symbols: Sequence[sp.Symbol],
               pts: np.ndarray) -> tuple[sp.Expr, sp.Expr] | None:
    """``(a, b)`` with ``z = a zj + b`` identically (proven symbolically), or None.

    The candidate comes from a least-squares fit at sample points, rationalized; only an
    identity that sympy proves (``z − a zj − b`` simplifies to 0) is accepted."""
    fz = sp.lambdify(list(symbols), z, modules="numpy")
    fj = sp.lambdify(list(symbols), zj, modules="numpy")
    with np.errstate(all="ignore"):
        vz = np.broadcast_to(np.asarray(fz(*pts.T), dtype=float), pts.shape[:1])
        vj = np.broadcast_to(np.asarray(fj(*pts.T), dtype=float), pts.shape[:1])
    if not (np.all(np.isfinite(vz)) and np.all(np.isfinite(vj))):
        return None
    G = np.stack([vj, np.ones_like(vj)], axis=1)
    coef, *_ = np.linalg.lstsq(G, vz, rcond=None)
    res = float(np.max(np.abs(G @ coef - vz)))
    if not res <= 1e-8 * max(float(np.max(np.abs(vz))), 1e-300) or abs(coef[0]) < 1e-12:
        return None
    a = sp.nsimplify(float(coef[0]), rational=True, tolerance=1e-10)
    b = sp.nsimplify(float(coef[1]), rational=True, tolerance=1e-10)
    if sp.simplify(z - a * zj - b) == 0:
        return a, b
    return None


def _jacobian(f: list[sp.Expr], states: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """``∂f/∂x``; a piecewise term (``Abs``, ``Max``, ``Piecewise``, ...) differentiated
    branch by branch (`tstoolbox.model.piecewise.to_piecewise`: exclusive conditions), each
    entry one Piecewise (``_fold_entry``). The derivative on a branch boundary is the branch's
    own (one-sided): for a piecewise-smooth Lipschitz ``f`` the mean value integral
    ``∫₀¹ ∂f/∂x(x̂ + s e) ds`` only sees ``∂f/∂x`` almost everywhere on the segment — or,
    where the segment runs along a boundary, multiplies it by a zero component of ``e`` — so
    the polytope of the branch derivatives still contains it (Clarke's generalized Jacobian).
    A jump of ``f`` itself (``sign``) has no bounded Jacobian and is refused by the bounds."""
    rows = [to_piecewise(e) if has_piecewise(e) else e for e in f]
    J = sp.Matrix(rows).jacobian(list(states))
    for k in range(J.shape[0]):
        for col in range(J.shape[1]):
            if has_piecewise(J[k, col]):
                J[k, col] = _fold_entry(to_piecewise(J[k, col]))
    return J


def _premise_split(J: sp.Matrix, symbols: tuple[sp.Symbol, ...], bx: dict, seed: int
                   ) -> tuple[np.ndarray, list[sp.Expr], list[list[tuple[int, int, Any]]]]:
    """``J = D + Σ_j z_j M_j``: the constant part, the premises and, per premise, its entries
    ``(k, l, α)``; affinely related entries share a premise (`_affine_in`)."""
    n = J.shape[0]
    D = np.zeros((n, n))
    z_exprs: list[sp.Expr] = []
    uses: list[list[tuple[int, int, Any]]] = []
    centre = {s: float(np.mean(_finite_box(bx[s]))) for s in symbols}
    pts = _sampler({s: _finite_box(bx[s]) for s in symbols}, symbols, _N_FIT, seed + 5)
    for k in range(n):
        for col in range(n):
            e = sp.sympify(J[k, col])
            if not (e.free_symbols & set(symbols)):
                D[k, col] = float(e)
                continue
            c, z, d = _normalize(e, centre)
            for j, zj in enumerate(z_exprs):
                ab = (sp.Integer(1), sp.Integer(0)) if sp.simplify(z - zj) == 0 else \
                    _affine_in(z, zj, symbols, pts)
                if ab is not None:
                    a, b = ab
                    uses[j].append((k, col, c * a))
                    D[k, col] = float(d + c * b)
                    break
            else:
                z_exprs.append(z)
                uses.append([(k, col, c)])
                D[k, col] = float(d)
    return D, z_exprs, uses


def jacobian_model(
    rhs: Sequence[Any],
    states: Sequence[sp.Symbol],
    inputs: Sequence[sp.Symbol] | None,
    box: Mapping[Any, tuple[float, float]],
    *,
    outputs: Sequence[Any] | None = None,
    rtol: float = 1e-3,
    n_checks: int = 2000,
    seed: int = 0,
) -> JacobianTSModel:
    """The TS model whose vertices span the Jacobian ``∂f/∂x`` of ``x' = f(x, u)`` over ``box``.

    Every non-constant entry of ``∂f/∂x`` is a premise (``c z + d`` normalized as in
    [from_sympy][tstoolbox.from_sympy]) with bounds proven over the box by interval arithmetic
    (`tstoolbox.model.interval.enclose`); entries that are affine in a premise already taken
    share it (the identity is proven symbolically). Valid for *every pair* of points of the
    box by the mean value theorem (module docstring; Zemouche, Boutayeb & Bara 2008), so the
    observer ``x̂' = f(x̂, u) + L (y − C x̂)`` designed on it
    ([observer_synthesis][tstoolbox.observer_synthesis] with ``common_gain=True``) needs no
    measured premise.

    Parameters
    ----------
    rhs : sequence of sympy expressions
        ``x_i' = rhs[i]`` in the states and inputs (numeric parameters substituted). A
        constant term (an input current, an offset) is allowed: it cancels in ``f(x) − f(x̂)``.
    states : sequence of sympy Symbols
    inputs : sequence of sympy Symbols, or None / empty
        Known inputs. An input that ``∂f/∂x`` depends on needs bounds in ``box``.
    box : mapping symbol -> (lo, hi)
        A box of the states (and of the inputs the Jacobian depends on); keys may be names.
    outputs : sequence of sympy expressions, optional
        ``y = C x``, linear in the states (refused otherwise); ``model.C``.
    rtol : float
        Tightness target of the proven bounds.
    n_checks : int
        Random points of the check ``Σ h_i(z(x)) A_i = ∂f/∂x(x)``.
    seed : int

    Returns
    -------
    JacobianTSModel
        ``2**p`` vertices; ``B`` is ``∂f/∂u`` where it is constant, zero otherwise (the error
        dynamics do not contain it; a model without inputs gets one zero column);
        ``is_jacobian_model`` True.

    Raises
    ------
    InvalidInputError
        Naming the argument: unknown symbols, a state missing from the box, an input the
        Jacobian depends on without bounds, outputs not linear, a Jacobian that is constant
        (the plant is linear: use ``TSModel.from_vertices``).
    UnboundedTermError
        A Jacobian entry unbounded on the box.

    Examples
    --------
    >>> import sympy as sp
    >>> import tstoolbox as ts
    >>> v, w, I = sp.symbols("v w I")   # FitzHugh–Nagumo, input current I
    >>> m = ts.jacobian_model([v - v**3 / 3 - w + I, 0.08 * (v + 0.7 - 0.8 * w)], [v, w], [I],
    ...                       {v: (-2.5, 2.5), w: (-1.5, 2.5)}, outputs=[v])
    >>> m, m.is_jacobian_model
    (TSModel(r=2, n=2, m=1, continuous, premises=['vsq'], common B), True)
    >>> [round(b, 4) for b in m.premises[0].bounds], m.A[:, 0, 0].round(4).tolist()
    ([0.0, 6.25], [1.0, -5.25])
    """
    states_t = _symbols(states, "states")
    inputs_t = _symbols(inputs, "inputs")
    if not states_t:
        raise InvalidInputError("states must contain at least one sympy Symbol.")
    if set(states_t) & set(inputs_t):
        raise InvalidInputError("states and inputs must be disjoint symbol sets.")
    f = _exprs(rhs, "rhs")
    if len(f) != len(states_t):
        raise InvalidInputError(
            f"rhs must have one expression per state ({len(states_t)}); received {len(f)}.")
    known = set(states_t) | set(inputs_t)
    for k, e in enumerate(f):
        extra = e.free_symbols - known
        if extra:
            raise InvalidInputError(
                f"rhs[{k}] = {e} contains {', '.join(sorted(map(str, extra)))}, neither a state "
                "nor an input: substitute numeric parameter values first.")
    bx = _input_box(box, states_t, inputs_t)
    C = _output_matrix(outputs, states_t, inputs_t)
    J = _jacobian(f, states_t)
    exo = tuple(u for u in inputs_t if any(J[i].has(u) for i in range(len(J))))
    unb = [u for u in exo if u not in bx]
    if unb:
        raise InvalidInputError(
            f"∂f/∂x depends on the input(s) {', '.join(map(str, unb))}: give their bounds in "
            "box (the polytope must hold for every input the plant receives).")
    symbols = (*states_t, *exo)
    seed = int(seed)
    D, z_exprs, uses = _premise_split(J, symbols, bx, seed)
    if not z_exprs:
        raise InvalidInputError(
            f"∂f/∂x = {D.tolist()} is constant on the box: the plant is linear and needs no "
            "polytope; use TSModel.from_vertices([A], [B]) with that A.")
    names = unique_names([premise_identifier(z) for z in z_exprs])
    prem = _bounded_premises(z_exprs, names, bx, _Box(bx), states_t, exo, rtol, seed)
    n, p = len(states_t), len(z_exprs)
    M = np.zeros((p, n, n))
    for j, entries in enumerate(uses):
        for k, col, alpha in entries:
            M[j, k, col] = float(alpha)
    bits = vertex_bits(p)
    ends = np.array([[q.lo, q.hi] for q in prem])  # (p, 2)
    A = np.stack([D + np.tensordot(ends[np.arange(p), b], M, axes=(0, 0)) for b in bits])
    B = _input_matrix(f, states_t, inputs_t, A.shape[0])
    info = JacobianInfo(
        rhs=tuple(f), states=states_t, inputs=inputs_t, box=_Box(bx), jacobian=J, D=D, M=M,
        premises=tuple(prem), C=C, reconstruction_error=0.0, n_checks=int(n_checks),
        _f=_Lambdified(list(f), (*states_t, *inputs_t)),
        _J=_Lambdified(list(J), (*states_t, *inputs_t)))
    model = JacobianTSModel(
        A, B, C, premises=tuple(prem), state_names=tuple(str(s) for s in states_t),
        input_names=tuple(str(u) for u in inputs_t) or None, jacobian=info,
        validity=_validity(bx, states_t, exo))
    err = _check(model, info, bx, exo, n_checks, seed)
    object.__setattr__(info, "reconstruction_error", err)
    return model


def _input_matrix(f: list[sp.Expr], states: tuple[sp.Symbol, ...],
                  inputs: tuple[sp.Symbol, ...], r: int) -> np.ndarray:
    """``∂f/∂u`` when it is constant, else zeros (one zero column without inputs)."""
    n = len(states)
    if not inputs:
        return np.zeros((r, n, 1))
    Bs = sp.Matrix(f).jacobian(list(inputs))
    if any(e.free_symbols for e in Bs):
        return np.zeros((r, n, len(inputs)))
    return np.broadcast_to(np.array(Bs.tolist(), dtype=float), (r, n, len(inputs))).copy()


def _check(model: JacobianTSModel, info: JacobianInfo, bx: dict, exo: tuple[sp.Symbol, ...],
           n_checks: int, seed: int) -> float:
    """Independent check: ``Σ h_i(z(x)) A_i`` against ``∂f/∂x`` (lambdified) at random points."""
    states = info.states
    X = _sampler({s: _finite_box(bx[s]) for s in states}, states, n_checks, seed + 11)
    rng = np.random.default_rng(seed + 7)
    U = np.zeros((n_checks, len(info.inputs)))
    for k, u in enumerate(info.inputs):
        if u in bx:
            lo, hi = _finite_box(bx[u])
            U[:, k] = rng.uniform(lo, hi, n_checks)
        else:
            U[:, k] = rng.normal(size=n_checks)
    E = np.stack([U[:, info.inputs.index(u)] for u in exo], axis=1) if exo else None
    z = np.stack([q.evaluate(X, E) for q in info.premises], axis=-1)
    blend = np.tensordot(model.memberships(z), model.A, axes=(1, 0))
    Jx = info.jacobian_at(X, U if info.inputs else None)
    scale = np.abs(info.D) + np.einsum("nj,jkl->nkl", np.abs(z), np.abs(info.M)) + 1e-300
    err = float(np.max(np.abs(blend - Jx) / scale))
    if not err <= 1e-9:
        raise TSToolboxError(
            f"jacobian_model: the vertices reproduce ∂f/∂x only to {err:.2e} (relative) at a "
            "random point of the box; this is a bug, please report it with the equations.")
    return err
