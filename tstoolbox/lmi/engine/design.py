"""One result type (issue 21 item 3): the [Design][tstoolbox.lmi.engine.design.Design] base of every
front end's result, and the fragility checks that are part of its verdict (issue 27 item 1).

Every result of a front end (a [PDCDesign][tstoolbox.PDCDesign], an
[HinfDesign][tstoolbox.HinfDesign], a [Certificate][tstoolbox.Certificate] of
[quadratic_stability][tstoolbox.quadratic_stability], …) is a frozen dataclass deriving from
``Design``, and so has

- ``summary()``: its own lines, then the fragility warnings under their own heading;
- a readable ``repr`` (the class name and its headline fields);
- ``to_dict()`` / ``from_dict()``: the fields as a tree of plain values and arrays (the tree of
  the file format of docs/saving.md, with the arrays in place), and back;
- ``save(path)`` (read back with [tstoolbox.load][tstoolbox.load]) and pickling;
- ``warnings``: why the result, although certified, may be unusable — see
  [fragility][tstoolbox.lmi.engine.design.fragility] and docs/verdicts.md, "Fragile results".
  A front end issues them once, as a [FragileDesignWarning][tstoolbox.FragileDesignWarning].
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import functools
import inspect
import math
import os
import warnings as _warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, TypeVar, overload

import numpy as np

from ..._display import html_card
from ..._pickling import ResultPickling
from ...errors import FragileDesignWarning, InvalidInputError
from ...saving import decode_tree, encode_field
from ...saving import save as save_result
from .threads import blas_single_thread

__all__ = [
    "FRAGILE_CONDITION", "FRAGILE_GAIN", "FRAGILE_MARGIN", "RECORDED_OPTIONS", "Design",
    "condition_number", "fragility", "front_end", "gain_scale", "quiet", "state_balance"
]

#: ``max_i ‖B_i K_i‖₂ / ‖A_i‖₂`` above this: the gains are large against the model's scale
FRAGILE_GAIN = 1e4
#: how `fragility` names the state units it judges gains in (`state_balance`)
BALANCED = "state units giving the Lyapunov matrix a unit diagonal: in any state units"
#: a relative certificate margin below this: the certificate holds by a hair
FRAGILE_MARGIN = 1e-5
#: ``κ(X)`` (= ``κ(P)``) above this: the Lyapunov matrix is nearly singular
FRAGILE_CONDITION = 1e8

_T = TypeVar("_T", bound=Callable[..., Any])
_DEPTH: contextvars.ContextVar[int] = contextvars.ContextVar("tstoolbox_front_end_depth",
                                                             default=0)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, np.ndarray):
        return f"array{value.shape}"
    return repr(value)


@dataclass(frozen=True, repr=False)
class Design(ResultPickling):
    """Base of every front end's result (a frozen dataclass).

    Attributes
    ----------
    warnings : tuple of str
        Why this result, although its verdict is checked, may be unusable (gains far larger
        than the model's own scale, a certificate that holds by a hair, a nearly singular
        Lyapunov matrix, a bracket end not proved, a certificate without a known state region);
        each names the option that addresses it. Empty when nothing is fragile. Shown by
        ``summary()`` under "Warnings" and issued once as
        [FragileDesignWarning][tstoolbox.FragileDesignWarning] by the front end.
    """

    warnings: tuple[str, ...] = field(default=(), kw_only=True)
    #: the model the front end was called on (set by ``front_end``): the steps that follow
    #: (``domain_of_attraction``, ``diagnose``, ``export_c_header``, ``simulate``) take the
    #: design alone. Saved and pickled when it can be (a premise ``func`` that pickle or the
    #: file format cannot write drops it: those steps then ask for ``model=``).
    model: Any = field(default=None, kw_only=True, compare=False,
                       metadata={"optional_state": True})
    #: the performance options of the call, as given (``input_bound``, ``x0``, ``max_gain``,
    #: ``decay_rate``, …; set by ``front_end``): what a header's "Bounds" line reports
    call_options: Any = field(default=None, kw_only=True, compare=False,
                              metadata={"optional_state": True})

    #: the fields shown by the default ``repr``
    _repr_fields: ClassVar[tuple[str, ...]] = ("status",)

    # ------------------------------------------------------------------ text
    def _summary_lines(self) -> list[str]:
        """The result's own lines of ``summary()`` (default: its certificate's)."""
        cert = getattr(self, "certificate", None)
        return [] if cert is None else [cert.summary()]

    def summary(self) -> str:
        """Human-readable summary: the verdict and its numbers (the certificate's summary among
        them), then the warnings under their own heading, if any."""
        lines = self._summary_lines()
        if self.warnings:
            lines.append("Warnings (fragile result; docs/verdicts.md, \"Fragile results\"):")
            lines.extend(f"  - {w}" for w in self.warnings)
        return "\n".join(lines)

    def _repr_body(self) -> str:
        return ", ".join(f"{k}={_fmt(getattr(self, k))}" for k in self._repr_fields)

    def __repr__(self) -> str:
        more = f", warnings={len(self.warnings)}" if self.warnings else ""
        return f"{type(self).__name__}({self._repr_body()}{more})"

    def _repr_html_(self) -> str:
        """Jupyter's rich display: the verdict, the headline fields of ``repr``, the warnings
        and ``summary()`` (all text escaped).

        Examples
        --------
        >>> import tstoolbox as ts
        >>> d = ts.pdc_synthesis(ts.TSModel.from_vertices([[[1.0]], [[1.2]]], [[1.0]], dt=0.1))
        >>> page = d._repr_html_()
        >>> page.startswith('<div class="tstoolbox-repr"><p><strong>PDCDesign</strong> <em>feasible')
        True
        """
        status = getattr(self, "status", None)
        rows: list[tuple[str, object]] = [("result", repr(self))]
        for k in self._repr_fields:
            if k != "status":
                rows.append((k, _fmt(getattr(self, k))))
        return html_card(type(self).__name__, rows, subtitle=None if status is None else str(status),
                         text=self._summary_text(), warnings=self.warnings)

    def _summary_text(self) -> str:
        """``summary()`` without the warnings (the rich display lists them itself)."""
        return "\n".join(self._summary_lines())

    # ------------------------------------------------------------------ data
    def to_dict(self) -> dict[str, Any]:
        """The fields as a tree of plain values: JSON types, numpy arrays (as they are) and the
        tagged nodes of docs/saving.md for tuples, mappings and tstoolbox objects.

        ``type(self).from_dict(d)`` gives the result back (equal arrays, ``repr``, ``summary()``).

        Examples
        --------
        >>> import tstoolbox as ts
        >>> d = ts.pdc_synthesis(ts.TSModel.from_vertices([[[1.0]], [[1.2]]], [[1.0]], dt=0.1))
        >>> tree = d.to_dict()
        >>> tree["status"], type(tree["K"]).__name__
        ('feasible', 'ndarray')
        >>> ts.PDCDesign.from_dict(tree).summary() == d.summary()
        True
        """
        return {f.name: encode_field(self, f, None, type(self).__name__)
                for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Any:
        """The result of ``to_dict()`` back (no re-validation, no re-solve).

        Raises
        ------
        InvalidInputError
            ``data`` is not a mapping, misses a field without a default, or has unknown keys.
        """
        if not isinstance(data, dict):
            raise InvalidInputError(
                f"data must be a dict (from {cls.__name__}.to_dict()); received "
                f"{type(data).__name__}.")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - set(fields))
        if unknown:
            raise InvalidInputError(
                f"data has keys that are no field of {cls.__name__}: {unknown}.")
        obj: Any = object.__new__(cls)
        for name, f in fields.items():
            if name in data:
                value = decode_tree(data[name], None)
            elif f.default is not dataclasses.MISSING:
                value = f.default
            elif f.default_factory is not dataclasses.MISSING:
                value = f.default_factory()
            else:
                raise InvalidInputError(f"data misses the field {name!r} of {cls.__name__}.")
            object.__setattr__(obj, name, value)
        return obj

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write this result to one ``.npz`` file (see [tstoolbox.save][tstoolbox.save]; read
        it back with [tstoolbox.load][tstoolbox.load])."""
        return save_result(self, path)

    # ------------------------------------------------------------------ fragility hooks
    def _gain_terms(self) -> list[tuple[str, np.ndarray, np.ndarray | None]]:
        """``(name, vertex gains (r, a, b), C or None)``: the gains and the matrix they multiply
        (``L_i C_i`` with the given ``C``; None: the model's ``B``, ``B_i K_i``)."""
        K = getattr(self, "K", None)
        return [("K", np.asarray(K), None)] if isinstance(K, np.ndarray) and K.ndim == 3 else []

    def _lyapunov_terms(self) -> list[tuple[str, np.ndarray]]:
        """``(name, matrix (n, n) or vertex matrices (r, n, n))`` whose condition numbers matter."""
        for name in ("X", "P"):
            v = getattr(self, name, None)
            if isinstance(v, np.ndarray) and v.ndim in (2, 3):
                return [(name, v)]
        return []

    def _unproved(self) -> list[str]:
        """Warnings about bracket ends that are not proved (bisecting results)."""
        return []

    def _unchecked(self) -> list[str]:
        """Warnings about an assumption of the result's claim that holds for the TS model but is
        not shown for the plant (e.g. a trajectory that may leave the validity region); the
        result's ``model`` and ``call_options`` are set when it is called."""
        return []

    def _margin_applies(self) -> bool:
        """Whether the certificate's margin measures robustness. False for a certificate
        tightened to the end of an objective's bracket (γ, a decay rate, a domain size): its
        margin is, by construction, about the required margin (the value is pushed until it
        just holds), and says how close the value is to this X's limit, not how robust the
        loop is."""
        return True

    def checked(self, model: Any = None, inputs: Any = None) -> Any:
        """This result with its ``warnings`` set by
        [fragility][tstoolbox.lmi.engine.design.fragility], and the ``model`` and ``call_options``
        of the call recorded when it has none."""
        out = dataclasses.replace(self)
        if model is not None and getattr(out, "model", None) is None and hasattr(model, "A"):
            object.__setattr__(out, "model", model)
        if inputs is not None and getattr(out, "call_options", None) is None:
            object.__setattr__(out, "call_options", inputs)
        object.__setattr__(out, "warnings", fragility(out, model))
        return out


def _norms(M: np.ndarray) -> np.ndarray:
    return np.linalg.norm(M, 2, axis=(-2, -1))


def gain_scale(gains: np.ndarray, A: np.ndarray, other: np.ndarray, *,
               observer: bool = False) -> float:
    """``max_i ‖B_i K_i‖₂ / ‖A_i‖₂`` (``other = B``, state feedback) or ``‖L_i C_i‖₂ / ‖A_i‖₂``
    (``other = C``, ``observer=True``): how far the feedback moves the loop against the
    model's own scale — dimensionless, the same in every time unit and in any units of the
    inputs (outputs): ``B S · S⁻¹ K = B K``. (Until the eighth session of issue 25 it was
    ``‖K_i‖ ‖B_i‖``, the same for one input, but 10²⁰ apart for two inputs in units 10¹⁰ and
    10⁻¹⁰ of each other.)

    ``nan`` when every ``A_i`` is zero (no own scale). Vertices are paired when the counts
    agree, else the largest norms are used (``max ‖K‖ · max ‖B‖``, a bound).

    Examples
    --------
    >>> import numpy as np
    >>> gain_scale(np.array([[[10.0]]]), np.array([[[-2.0]]]), np.array([[[0.5]]]))
    2.5
    """
    G, A, O = np.asarray(gains), np.asarray(A), np.asarray(other)
    a = _norms(A)
    if not np.any(a > 0):
        return float("nan")
    if G.shape[0] == A.shape[0] == O.shape[0]:
        go = _norms(G @ O if observer else O @ G)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(a > 0, go / np.where(a > 0, a, 1.0), np.inf * (go > 0))
        return float(np.nanmax(ratio))
    return float(_norms(G).max() * _norms(O).max() / a.max())


def condition_number(P: np.ndarray | None) -> float:
    """``κ(P) = λ_max / λ_min`` of a result's Lyapunov matrix (an observer's transient factor
    is ``√κ(P)``); nan when the result has none.

    Examples
    --------
    >>> condition_number(np.diag([1.0, 4.0])), condition_number(None)
    (4.0, nan)
    """
    if P is None:
        return float("nan")
    ev = np.linalg.eigvalsh(P)
    return float(ev[-1] / ev[0])


def _condition(M: np.ndarray) -> float:
    """The largest ``κ`` of the matrix (or vertex matrices) ``M``, each balanced to a unit
    diagonal first (``D⁻¹ M D⁻¹``, ``D = diag(√M_kk)``): the number the state units do not
    change (``M → S M S`` for diagonal ``S``), within a factor n of the best diagonal scaling
    (van der Sluis 1969). A matrix with a non-positive diagonal entry is not definite: ∞."""
    M = np.asarray(M, dtype=float)
    mats = M if M.ndim == 3 else M[None]
    worst = 1.0
    for S in mats:
        dg = np.diagonal(S)
        if not np.all(dg > 0):
            return float("inf")
        d = 1.0 / np.sqrt(dg)
        ev = np.linalg.eigvalsh(0.5 * (S + S.T) * d[:, None] * d[None, :])
        if ev[0] <= 0:
            return float("inf")
        worst = max(worst, float(ev[-1] / ev[0]))
    return worst


def state_balance(design: Design) -> np.ndarray | None:
    """The state units ``t`` (``x = diag(t) x̃``) in which a result's Lyapunov matrix has a unit
    diagonal — ``t = √diag X`` for an ``X`` (the vertex mean of the diagonals for vertex
    matrices), ``t = 1/√diag P`` for a ``P`` — or None (no such matrix, or not definite). A
    diagonal change of the state units scales ``t`` by the same factors, so what `fragility`
    judges in ``x̃`` does not depend on them.

    Examples
    --------
    >>> import numpy as np
    >>> class R(Design):
    ...     X = np.diag([4.0, 1e-6])
    >>> state_balance(R()).tolist()
    [2.0, 0.001]
    """
    for name, M in design._lyapunov_terms():
        M = np.asarray(M, dtype=float)
        dg = np.diagonal(M, axis1=-2, axis2=-1)
        dg = dg.mean(axis=0) if dg.ndim == 2 else dg
        if not (np.all(np.isfinite(dg)) and np.all(dg > 0)):
            return None
        return np.sqrt(dg) if name.startswith("X") else 1.0 / np.sqrt(dg)
    return None


def _balanced_gain_scale(G: np.ndarray, A: np.ndarray, other: np.ndarray, observer: bool,
                         t: np.ndarray | None) -> float:
    """`gain_scale` in the balanced states ``x̃ = diag(t)⁻¹ x``: ``K T``, ``T⁻¹ B`` (state
    feedback) or ``T⁻¹ L``, ``C T`` (``observer``) against ``T⁻¹ A T``; in the model's own
    units when ``t`` is None or does not fit."""
    if t is None or A.shape[-1] != t.size:
        return gain_scale(G, A, other, observer=observer)
    A_t = A / t[:, None] * t[None, :]
    if observer:
        return gain_scale(G / t[:, None], A_t, other * t, observer=True)
    return gain_scale(G * t, A_t, other / t[:, None])


def fragility(design: Design, model: Any = None) -> tuple[str, ...]:
    """Why a result, although its verdict is checked, may be unusable (docs/verdicts.md,
    "Fragile results"). Each message names the option that addresses it.

    For a *feasible* result:

    - gains large against the model's own scale: ``max_i ‖B_i K_i‖₂ / ‖A_i‖₂`` (observer
      gains: ``‖L_i C_i‖₂ / ‖A_i‖₂``) above ``FRAGILE_GAIN`` = 10⁴ → ``max_gain=``, in the
      states `state_balance` gives (so in any state and input units);
    - a relative certificate margin (the solve's or the final check's, the smaller) below
      ``FRAGILE_MARGIN`` = 10⁻⁵ → ``max_gain=`` or a region with room (e.g. ``HalfPlane(α)``);
    - ``κ(X)`` (= ``κ(P)``) of the matrix balanced to a unit diagonal above
      ``FRAGILE_CONDITION`` = 10⁸ → ``x_bound=`` or a region;
    - premises but no validity region on ``model`` (where the certificate holds in the state
      space is not known) → a validity box (``TSModel(validity=...)``).

    For any result: a bracket end that is not proved (the result's own rule, e.g. an
    "inaccurate" solve moved it).

    Parameters
    ----------
    design : Design
    model : TSModel or None
        The model the result was made on (its ``A``, ``B`` give the scale of the gains, its
        ``validity`` says where the certificate holds); None skips those two checks.

    Returns
    -------
    tuple of str
    """
    out: list[str] = []
    status = getattr(design, "status", None)
    if status == "feasible":
        t = state_balance(design)
        units = "" if t is None else f" in the balanced states ({BALANCED})"
        if model is not None:
            for name, G, C in design._gain_terms():
                other = np.asarray(model.B if C is None else C)
                if other.ndim != 3:
                    continue
                s = _balanced_gain_scale(np.asarray(G), np.asarray(model.A), other,
                                         C is not None, t)
                if s > FRAGILE_GAIN:
                    prod = f"‖B_i {name}_i‖" if C is None else f"‖{name}_i C_i‖"
                    out.append(
                        f"gains large against the model's own scale: max {prod}/‖A_i‖ = "
                        f"{s:.3g}{units} > {FRAGILE_GAIN:.0e} (largest ‖{name}_i‖₂ = "
                        f"{_norms(G).max():.3g}); such a controller amplifies noise and model "
                        "error by as much — bound the gains with max_gain=.")
        cert = getattr(design, "certificate", design)
        margins = [float(getattr(cert, k, float("nan"))) for k in ("margin", "original_margin")]
        margins = [m for m in margins if math.isfinite(m)]
        if margins and min(margins) < FRAGILE_MARGIN and design._margin_applies():
            out.append(
                f"the certificate holds by a hair: relative margin {min(margins):.3g} < "
                f"{FRAGILE_MARGIN:.0e} (the smaller of the certified margin and that of the "
                "solver's point; a perturbation of the model of that relative size may "
                "void it) — bound the gains with max_gain= or ask for a region with room "
                "(e.g. region=HalfPlane(alpha)).")
        for name, M in design._lyapunov_terms():
            kappa = _condition(M)
            if kappa > FRAGILE_CONDITION:
                out.append(
                    f"the Lyapunov matrix is nearly singular: κ({name}) = {kappa:.3g} "
                    f"(balanced to a unit diagonal: in any state units) > "
                    f"{FRAGILE_CONDITION:.0e} (its level sets are needles: the guarantee is "
                    "empty in some directions) — bound X with x_bound= or ask for a region.")
        if model is not None and getattr(model, "premises", None) and \
                getattr(model, "validity", None) is None and _premises_follow_state(model):
            out.append(
                "the validity region is not known: the model has premises but no validity "
                "region, so where the certificate holds in the state space is not known — "
                "give the model a validity box (TSModel(validity=[(lo, hi), ...]) or "
                "model.replace(validity=...)).")
    out.extend(design._unproved())
    if status == "feasible":
        out.extend(design._unchecked())
    return tuple(out)


def _premises_follow_state(model: Any) -> bool:
    """Whether some premise of ``model`` depends on the state (then where the model holds is a
    set of states, its validity region). False only when every premise has a ``func`` whose
    values at a few random states (the exogenous signals fixed at 0) are identical — premises
    of exogenous signals only (a heading, a measured parameter): the model holds for every
    state."""
    rng = np.random.default_rng(0)
    x = 0.3 * rng.standard_normal((5, model.n_states))
    for e in (None, np.zeros((5, 8))):
        try:
            with np.errstate(all="ignore"):
                z = np.asarray(model.premise_values(x, e), dtype=float)
        except Exception:
            continue
        return not (np.all(np.isfinite(z)) and np.all(z == z[:1]))
    return True


#: the front ends that take a model without inputs (declared @front_end(autonomous=True))
AUTONOMOUS_FRONT_ENDS: list[str] = []


def _refuse_autonomous(name: str, bound: inspect.BoundArguments | None) -> None:
    """InvalidInputError when the call's ``model`` has no inputs (m = 0); ``bound``: the call's
    arguments (None: they do not bind, and the call itself reports that)."""
    if bound is None:
        return
    model = bound.arguments.get("model")
    if getattr(model, "n_inputs", None) == 0:
        raise InvalidInputError(
            f"{name}: the model has no inputs (m = 0: an autonomous model, from "
            "from_sympy(rhs, states, [], box) or TSModel.from_vertices(A)); a synthesis needs "
            "B. Give the model its inputs (the B matrices, or the input symbols), or use a front "
            f"end that takes an autonomous model: {', '.join(sorted(AUTONOMOUS_FRONT_ENDS))}.")


#: the front ends that take a model with a constant term (declared @front_end(offset=True))
OFFSET_FRONT_ENDS: list[str] = []


def _refuse_offset(name: str, bound: inspect.BoundArguments | None) -> None:
    """InvalidInputError when the call's model has a constant term (``model.offset``): its
    origin is not an equilibrium, and a theorem that certifies convergence to 0 (stability,
    a synthesis, a bound around 0) would certify the wrong system. ``bound`` as in
    `_refuse_autonomous`."""
    if bound is None:
        return
    model = _model_of(bound)
    if getattr(model, "offset", None) is not None:
        a = ", ".join(f"{v:.4g}" for v in model.offset)
        raise InvalidInputError(
            f"{name}: the model has a constant term (model.offset = [{a}]: x' = Σ h_i (A_i x + "
            "B_i u) + a), so x = 0 is not an equilibrium and this theorem, which needs one at "
            "the origin, does not apply. Build the model around an equilibrium: "
            "from_sympy(rhs, states, inputs, box, operating_point=ts.find_equilibrium(rhs, "
            "states, inputs, box)) (the controller then works in the original units, u = u* + "
            f"K(x - x*)). The front ends that take a constant term: "
            f"{', '.join(sorted(OFFSET_FRONT_ENDS))}.")


def _model_of(bound: inspect.BoundArguments) -> Any:
    model = bound.arguments.get("model")
    if model is not None and not hasattr(model, "A"):
        model = getattr(model, "model", None)  # a design alone (``verify_sampled(design, Ts)``)
    if model is None:
        for v in bound.arguments.values():
            m = getattr(v, "model", None)
            if m is not None and hasattr(m, "A"):
                return m
    return model


#: call arguments recorded in ``Design.call_options`` (the user's performance options and bounds)
RECORDED_OPTIONS = ("decay_rate", "input_bound", "output_bound", "max_gain", "x0", "m_bound",
                   "x_bound", "hdot_bound", "gamma", "e_bound", "invariant_ellipsoid")


def _plain(value: Any) -> bool:
    if value is None or isinstance(value, bool | int | float | str | np.generic):
        return True
    if isinstance(value, np.ndarray):
        return not value.dtype.hasobject
    if isinstance(value, tuple | list):
        return all(_plain(v) for v in value)
    return False


def _inputs_of(bound: inspect.BoundArguments) -> dict[str, Any]:
    """The recorded performance options the call gave (not None), plain values only."""
    return {k: bound.arguments[k] for k in RECORDED_OPTIONS
            if bound.arguments.get(k) is not None and _plain(bound.arguments[k])}


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Inside it, front ends set their results' ``warnings`` but issue no
    [FragileDesignWarning][tstoolbox.FragileDesignWarning] (for tools that call front ends as
    probes, such as [diagnose][tstoolbox.diagnose])."""
    token = _DEPTH.set(_DEPTH.get() + 1)
    try:
        yield
    finally:
        _DEPTH.reset(token)


@overload
def front_end(func: _T) -> _T: ...


@overload
def front_end(*, autonomous: bool = False, offset: bool = False) -> Callable[[_T], _T]: ...


def front_end(func: _T | None = None, *, autonomous: bool = False, offset: bool = False) -> Any:
    """Decorator of a front end that returns a [Design][tstoolbox.lmi.engine.design.Design]: sets
    its ``warnings`` (``fragility(result, model)``, ``model`` the call's ``model`` argument)
    and issues them once as a [FragileDesignWarning][tstoolbox.FragileDesignWarning] — only at the
    outermost front end (a front end that calls another issues only its own). The wrapper's
    ``front_end`` attribute is True: a theorem's front ends are the names it registers for the
    top level (tstoolbox/lmi/problems/__init__.py).

    A model without inputs (``m = 0``: ``from_sympy(rhs, states, [], box)``,
    ``TSModel.from_vertices(A)``) is refused, naming the front ends that take it, unless the
    front end is declared ``@front_end(autonomous=True)`` (an analysis or an observer: it never
    uses ``B``).

    A model with a constant term (``model.offset``, ``x' = Σ h_i (A_i x + B_i u) + a``) is
    refused with the fix (``from_sympy(..., operating_point=...)``) unless the front end is
    declared ``@front_end(offset=True)``: an observer, whose error dynamics the known offset
    leaves out (``e = x − x̂``: ``a − a = 0``)."""
    if func is None:
        return functools.partial(front_end, autonomous=autonomous, offset=offset)
    sig = inspect.signature(func)
    name = func.__name__
    if autonomous:
        AUTONOMOUS_FRONT_ENDS.append(name)
    if offset:
        OFFSET_FRONT_ENDS.append(name)

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:  # bound once for the refusals and the checks after the call (issue 25)
            bound: inspect.BoundArguments | None = sig.bind(*args, **kwargs)
        except TypeError:
            bound = None  # the call itself reports the wrong arguments
        if not autonomous:
            _refuse_autonomous(name, bound)
        if not offset:
            _refuse_offset(name, bound)
        token = _DEPTH.set(_DEPTH.get() + 1)
        # one BLAS thread for the whole call (issue 25): the solves, and the dense numpy
        # around them (design construction, fragility checks, a gain phase's glue)
        with blas_single_thread():
            try:
                out = func(*args, **kwargs)
            finally:
                _DEPTH.reset(token)
            if not isinstance(out, Design):
                return out
            if bound is None:  # pragma: no cover - the call itself succeeded
                model, inputs = None, None
            else:
                model, inputs = _model_of(bound), _inputs_of(bound)
            out = out.checked(model, inputs)
        if out.warnings and _DEPTH.get() == 0:
            _warnings.warn(FragileDesignWarning(
                f"{func.__name__}: the result is fragile:\n" + "\n".join(
                    f"  - {w}" for w in out.warnings)), stacklevel=2)
        return out

    wrapper.front_end = True  # type: ignore[attr-defined]  # (tests/test_exports.py)
    return wrapper
