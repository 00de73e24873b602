"""Which premises an output-feedback design may use: measured ones only (issue 22, item 2).

A PDC observer ``x̂' = Σ h_i(z) (A_i x̂ + B_i u + L_i (y − C x̂))`` and the observer-based output
feedback (`tstoolbox.lmi.problems.observer`, `…output_feedback`) evaluate the memberships at the
*plant's* premises ``z``; the theorems cancel ``Σ h_i(z) A_i x`` between plant and observer, so
they hold only when ``z`` is available to the observer — a function of the measured output
``y = C x`` (and of exogenous signals). A premise ``z(x)`` is a function of ``C x`` on a convex
region iff it does not change along the null space of ``C`` (``z(x + v) = z(x)`` for ``C v = 0``),
i.e. iff its gradient lies in the row space of ``C``.

[unmeasured_premises][tstoolbox.lmi.blocks.premises.unmeasured_premises] decides it

* **symbolically** for a premise with a sympy expression (``premise.expr`` over
  ``premise.states``, as built by [from_sympy][tstoolbox.from_sympy]): when no state the
  expression contains has a component along ``null(C)`` the premise is measured (exact); otherwise
  the directional derivative ``∇z · v`` along each basis vector ``v`` of ``null(C)`` is formed
  with sympy and evaluated at seeded points of the box: non-zero at a point ⇒ unmeasured;
* **numerically** from ``premise.func`` otherwise: at seeded states of the validity region (a
  unit normal cloud without one), ``z(x ± t v) − z(x)`` for the null-space basis vectors ``v``
  and two step lengths ``t`` (10⁻³ and 10⁻¹ of the region's size); a change larger than
  ``10⁻⁹ (hi − lo)`` (relative to the premise's sector width) ⇒ unmeasured. Sampling can miss a
  dependence on a set of small measure; it cannot claim one that is not there.

A premise with neither (``Premise(name, bounds)`` only) cannot be checked: the designs refuse it
unless the caller states ``premises="measured"``. With C per vertex, ``null(C)`` is the common
null space of the ``C_i`` (directions no output ever sees).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg as sla

from ..._lazy import LazyModule
from ...errors import InvalidInputError
from ...model.tsmodel import TSModel

if TYPE_CHECKING:
    import scipy.optimize as optimize
    import sympy as sp
else:  # imported on first use (tstoolbox._lazy): only premises from sympy need sympy, and
    # only a validity region that is not a box needs the linear programs of scipy.optimize
    sp = LazyModule("sympy")
    optimize = LazyModule("scipy.optimize")

__all__ = ["PremiseDependence", "require_measured_premises", "unmeasured_premises",
           "validity_box"]

_TOL = 1e-9       # a change of the premise relative to its sector width
_N_POINTS = 64


@dataclass(frozen=True)
class PremiseDependence:
    """The verdict on one premise: ``measured`` True/False, or None when it cannot be decided.

    ``states`` names the unmeasured states it depends on (a state ``x_k`` whose unit vector is
    not in the row space of ``C``), or the unmeasured direction when no single state is;
    ``method`` is ``"symbolic"``, ``"numeric"`` or ``"none"``; ``detail`` says what was found.
    """

    premise: str
    measured: bool | None
    states: tuple[str, ...]
    method: str
    detail: str


def _null_space(Cs: np.ndarray) -> np.ndarray:
    """Orthonormal basis (n, k) of the common null space of the stacked ``C_i``."""
    stack = np.concatenate(list(Cs), axis=0) if Cs.ndim == 3 else np.asarray(Cs)
    scale = max(float(np.abs(stack).max()), 1e-300)
    return np.asarray(sla.null_space(stack / scale, rcond=1e-10))


def _state_names(model: TSModel) -> tuple[str, ...]:
    return model.state_names or tuple(f"x{k + 1}" for k in range(model.n_states))


def _unmeasured_states(N: np.ndarray) -> np.ndarray:
    """Indices k with ``e_k`` not in ``row(C)`` (``‖Nᵀ e_k‖`` not negligible)."""
    return np.flatnonzero(np.linalg.norm(N, axis=1) > 1e-8)


def _direction_text(v: np.ndarray, names: Sequence[str]) -> str:
    v = v / v[int(np.argmax(np.abs(v)))]
    return " + ".join(f"{c:.3g}·{names[k]}" for k, c in enumerate(v) if abs(c) > 1e-8)


def validity_box(model: TSModel) -> tuple[np.ndarray, np.ndarray] | None:
    """The bounding box ``(lo, hi)`` of the model's validity region
    ([ValidityRegion.bounding_box][tstoolbox.ValidityRegion.bounding_box]), or None when the
    model has none or it is unbounded.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, ValidityRegion
    >>> m = TSModel.from_vertices([-np.eye(2)], np.zeros((2, 1)),
    ...                           validity=ValidityRegion.box([(-1.0, 2.0), (-3.0, 3.0)]))
    >>> [v.tolist() for v in validity_box(m)]
    [[-1.0, -3.0], [2.0, 3.0]]
    """
    if model.validity is None:
        return None
    bb = model.validity.bounding_box()  # the one LP rule (ValidityRegion.bounding_box)
    if not np.all(np.isfinite(bb)):
        return None
    return bb[:, 0].copy(), bb[:, 1].copy()


def _sample_states(model: TSModel, n: int, rng: np.random.Generator) -> tuple[np.ndarray, float,
                                                                            str]:
    """Seeded states of the validity region (rejection in its bounding box), its size, a note."""
    nx = model.n_states
    vb = validity_box(model)
    if vb is not None and model.validity is not None:
        lo, hi = vb
        cand = rng.uniform(lo, hi, size=(20 * n, nx))
        pts = cand[model.validity.contains(cand)][:n]
        if len(pts):
            return pts, float(np.max(hi - lo)), "states sampled in the validity region"
    return (rng.standard_normal((n, nx)), 1.0,
            "no bounded validity region: states sampled from a unit normal cloud")


def _symbolic(q: Any, k_names: Sequence[str], N: np.ndarray, model: TSModel,
              rng: np.random.Generator) -> PremiseDependence | None:
    expr = getattr(q, "expr", None)
    states = tuple(getattr(q, "states", ()) or ())
    if expr is None or len(states) != model.n_states:
        return None
    expr = sp.sympify(expr)
    used = [k for k, s in enumerate(states) if s in expr.free_symbols]
    bad = [k for k in used if k in set(_unmeasured_states(N))]
    if not bad:
        return PremiseDependence(q.name, True, (), "symbolic",
                                 f"{q.name} = {expr} depends only on measured coordinates")
    # a state with a null-space component occurs: is ∇z · v zero along every v ∈ null(C)?
    box = getattr(q, "box", None) or {}
    others = sorted((s for s in expr.free_symbols if s not in states), key=str)
    syms = [*states, *others]
    pts = np.empty((_N_POINTS, len(syms)))
    for j, s in enumerate(syms):
        lo, hi = box.get(s, (-1.0, 1.0)) if hasattr(box, "get") else (-1.0, 1.0)
        lo = lo if np.isfinite(lo) else -1.0
        hi = hi if np.isfinite(hi) else 1.0
        pts[:, j] = rng.uniform(lo, hi, _N_POINTS)
    grad = [sp.diff(expr, s) for s in states]
    for col in N.T:
        dz = sp.Add(*[float(c) * g for c, g in zip(col, grad, strict=True) if abs(c) > 1e-12])
        if dz == 0:
            continue
        f = sp.lambdify(syms, dz, modules="numpy")
        with np.errstate(all="ignore"):
            vals = np.broadcast_to(np.asarray(f(*pts.T), dtype=float), (_N_POINTS,))
        width = q.hi - q.lo
        worst = float(np.nanmax(np.abs(vals))) if np.any(np.isfinite(vals)) else 0.0
        if worst > _TOL * width:
            names = tuple(k_names[k] for k in bad)
            return PremiseDependence(
                q.name, False, names, "symbolic",
                f"{q.name} = {expr} changes along the unmeasured direction "
                f"{_direction_text(col, k_names)} (|∂z/∂v| up to {worst:.3g})")
    return PremiseDependence(q.name, True, (), "symbolic",
                             f"{q.name} = {expr}: ∇z · v = 0 along null(C) at the sampled points")


def _numeric(q: Any, k_names: Sequence[str], N: np.ndarray, pts: np.ndarray, size: float,
             note: str) -> PremiseDependence:
    width = q.hi - q.lo
    try:
        z0 = np.asarray(q.func(pts, None), dtype=float)
        z0 = np.broadcast_to(z0, pts.shape[:1])
    except Exception as exc:  # a func needing exogenous signals, or failing on the points
        return PremiseDependence(q.name, None, (), "none",
                                 f"{q.name}: func(x, None) could not be evaluated ({exc!r})")
    worst, where = 0.0, None
    for col in N.T:
        for t in (1e-3 * size, 1e-1 * size):
            for sgn in (1.0, -1.0):
                try:
                    z1 = np.asarray(q.func(pts + sgn * t * col, None), dtype=float)
                except Exception:  # off the premise's domain: no evidence either way
                    continue
                with np.errstate(invalid="ignore"):
                    dz = np.abs(np.broadcast_to(z1, z0.shape) - z0)
                if np.any(np.isfinite(dz)) and float(np.nanmax(dz)) > worst:
                    worst, where = float(np.nanmax(dz)), col
    if where is not None and worst > _TOL * width:
        bad = list(_unmeasured_states(where[:, None]))
        names = tuple(k_names[k] for k in bad) or (_direction_text(where, k_names),)
        return PremiseDependence(
            q.name, False, names, "numeric",
            f"{q.name}: func changes by up to {worst:.3g} (sector width {width:.3g}) when the state "
            f"moves along the unmeasured direction {_direction_text(where, k_names)} ({note})")
    return PremiseDependence(q.name, True, (), "numeric",
                             f"{q.name}: no change along null(C) at {len(pts)} states ({note})")


def unmeasured_premises(model: TSModel, C: np.ndarray, *, seed: int = 0
                        ) -> list[PremiseDependence]:
    """Decide, premise by premise, whether it is a function of the measured ``y = C x``.

    Parameters
    ----------
    model : TSModel
    C : array (p, n) or (r, p, n)
    seed : int
        Seed of the sampled points.

    Returns
    -------
    list of PremiseDependence
        One per premise (empty when the model has none).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise, TSModel
    >>> z = Premise("cos_x1", (-1.0, 1.0), func=lambda x, e: np.cos(x[..., 0]))
    >>> m = TSModel.from_vertices([-np.eye(2), -2 * np.eye(2)], [[0.0], [1.0]], premises=[z])
    >>> [d.measured for d in unmeasured_premises(m, np.array([[1.0, 0.0]]))]
    [True]
    >>> d, = unmeasured_premises(m, np.array([[0.0, 1.0]]))
    >>> d.measured, d.states
    (False, ('x1',))
    """
    if model.premises is None:
        return []
    Cs = np.asarray(C, dtype=float)
    N = _null_space(Cs)
    names = _state_names(model)
    rng = np.random.default_rng(seed)
    if N.shape[1] == 0:  # C has full column rank: every state is measured
        return [PremiseDependence(q.name, True, (), "symbolic", "C x determines x")
                for q in model.premises]
    pts, size, note = _sample_states(model, _N_POINTS, rng)
    out = []
    for q in model.premises:
        verdict = _symbolic(q, names, N, model, rng)
        if verdict is None:
            if q.func is None:
                verdict = PremiseDependence(q.name, None, (), "none",
                                            f"{q.name} has neither a sympy expression nor a func")
            else:
                verdict = _numeric(q, names, N, pts, size, note)
        out.append(verdict)
    return out


def require_measured_premises(model: TSModel, C: np.ndarray, premises: str, who: str) -> str:
    """Refuse a premise that depends on unmeasured states (the theorem of ``who`` needs them
    measured); return a note of what was checked.

    ``premises="auto"`` also refuses a premise that cannot be checked (no expression, no func);
    ``premises="measured"`` accepts those on the caller's word (the note says so).
    """
    if premises not in ("auto", "measured"):
        raise InvalidInputError(f"premises must be 'auto', 'measured' or 'estimated'; "
                                f"received {premises!r}.")
    verdicts = unmeasured_premises(model, C)
    for d in verdicts:
        if d.measured is False:
            states = ", ".join(d.states)
            raise InvalidInputError(
                f"{who}: premise {d.premise!r} depends on the unmeasured state(s) {states} "
                f"({d.detail}). The measured-premise theorem uses the plant's memberships in "
                "the observer, so its certificate would not hold on the plant. Measure "
                f"{states} (add it to C), or use the observer with estimated premises: "
                f"observer_synthesis(model, C, premises=\"estimated\") "
                "(tstoolbox.lmi.problems.observer_estimated).")
    unknown = [d for d in verdicts if d.measured is None]
    if unknown and premises != "measured":
        d = unknown[0]
        raise InvalidInputError(
            f"{who}: premise {d.premise!r} cannot be checked to be measured ({d.detail}); the "
            "theorem needs premises that are functions of y = C x. Give the premise a func (or "
            "build the model with from_sympy), or state premises=\"measured\" if it is measured.")
    if not verdicts:
        return ("premises must be measured (the model has no premise objects: not checked)")
    if unknown:
        return ("premises must be measured: " + ", ".join(repr(d.premise) for d in unknown)
                + " stated measured by the caller (premises=\"measured\", not checked); the "
                "others checked")
    return "premises checked to be functions of y = C x (" + ", ".join(
        f"{d.premise}: {d.method}" for d in verdicts) + ")"
