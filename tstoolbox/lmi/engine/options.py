"""Solve options: one validated object accepted by every LMI front end.

Every front end (``quadratic_stability``, ``verify_pdc``, ``pdc_synthesis``, ``lqr_then_verify``
and the theorems added later) takes ``options=SolveOptions(...)`` and, as keyword shorthands,
the same field names (``backend=``, ``solver=``, ``margin=``, ``scaling=``, ``verbose=``,
``solver_settings=``). A shorthand overrides the corresponding field of ``options``. Any other
keyword is refused at once, naming it, suggesting a close match and listing the valid names.

Examples
--------
>>> import numpy as np
>>> import tstoolbox as ts
>>> opts = ts.SolveOptions(solver="clarabel", margin=1e-6)
>>> opts
SolveOptions(backend='auto', solver='clarabel', margin=1e-06, scaling='auto', verbose=False, solver_settings=None)
>>> m = ts.TSModel.from_vertices([[[0.5, 0.2], [0.0, 0.4]]], np.zeros((2, 1)), dt=0.1)
>>> ts.quadratic_stability(m, options=opts).solver
'native/clarabel'
>>> ts.quadratic_stability(m, options=opts, solver="ipm").solver   # the shorthand wins
'native/ipm'
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...errors import InvalidInputError
from ..backends import resolve

__all__ = ["DEFAULT_MARGIN", "SolveOptions", "merge_options"]

#: Default required relative margin of the strict LMIs (seven decades above double rounding).
DEFAULT_MARGIN = 1e-7


@dataclass(frozen=True)
class SolveOptions:
    """How an LMI problem is solved and checked.

    Parameters
    ----------
    backend : {"auto", "native", "cvxpy", "picos"} or Backend
        Modelling back end (``"auto"``: chosen from the problem's size, see
        ``tstoolbox.lmi.backends.resolve``).
    solver : str
        ``"auto"`` or a solver the back end offers (``"ipm"``, ``"clarabel"``, ``"cvxopt"``,
        ``"scs"``, …).
    margin : float
        Required *relative* margin of the strict LMIs (default 1e-7); see
        [Certificate][tstoolbox.Certificate].
    scaling : "auto", None/False or array (n,)
        Diagonal state scaling ``x = T x̃`` used for the solve (``"auto"``: from a Lyapunov
        or Riccati matrix of one vertex, retried in the scaling of the answer's own Lyapunov
        matrix when marginal). With ``"auto"`` or an array, theorems that declare them also
        solve in canonical input and time units (powers of ten from the data norms, see
        docs/verdicts.md, "Units"); None/False solves the problem exactly as stated. The
        certificate is checked again in the original coordinates.
    verbose : bool
        Solver output.
    solver_settings : dict, optional
        Passed to the solver (checked against what the solver accepts where it can be known).

    Examples
    --------
    >>> from tstoolbox import SolveOptions
    >>> SolveOptions(margin=1e-6).margin
    1e-06
    >>> SolveOptions(margin=-1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tstoolbox.errors.InvalidInputError: margin must be a relative margin, ... < 1 ...; received -1.
    """

    backend: Any = "auto"
    solver: str = "auto"
    margin: float = DEFAULT_MARGIN
    scaling: Any = "auto"
    verbose: bool = False
    solver_settings: Mapping[str, Any] | None = field(default=None)

    def __post_init__(self) -> None:
        m = self.margin
        if isinstance(m, bool) or not isinstance(m, int | float | np.floating | np.integer) or not (
                math.isfinite(float(m)) and 0 < float(m) < 1):
            # λ_max(F) ≤ −μ s with s ≥ ‖F‖₂ ≥ |λ| forces every eigenvalue to −s at μ = 1 and is
            # impossible above: a relative margin is below 1 (docs/verdicts.md, the margin rule)
            raise InvalidInputError(
                f"margin must be a relative margin, a finite number with 0 < margin < 1 "
                f"(default {DEFAULT_MARGIN:g}); received {m!r}.")
        object.__setattr__(self, "margin", float(m))
        if not isinstance(self.verbose, bool | np.bool_):
            raise InvalidInputError(
                f"verbose must be True or False; received {self.verbose!r} "
                f"({type(self.verbose).__name__}).")
        object.__setattr__(self, "verbose", bool(self.verbose))
        if self.solver_settings is not None and not isinstance(self.solver_settings, Mapping):
            raise InvalidInputError(
                "solver_settings must be a dict of solver options (or None); received "
                f"{type(self.solver_settings).__name__}.")
        sc = self.scaling
        if not (sc is None or sc is False or (isinstance(sc, str) and sc == "auto")):
            if isinstance(sc, str):
                raise InvalidInputError(
                    f"scaling must be 'auto', None or an (n,) array of positive numbers; "
                    f"received {sc!r}.")
            arr = np.asarray(sc)
            if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr) \
                    or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
                raise InvalidInputError(
                    "scaling must be 'auto', None or an (n,) array of positive finite numbers; "
                    f"received {sc!r}.")

        # names checked before any build (the back end's own checks of settings included)
        be, solver = resolve(self.backend, self.solver, n_rows=1000, max_block=8)
        if self.solver_settings:
            be.check_settings(solver, dict(self.solver_settings))

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The option names, which are also the keyword shorthands of every front end."""
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes: Any) -> SolveOptions:
        """A copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)


def merge_options(func: Callable[..., Any], options: SolveOptions | None,
                  shorthands: Mapping[str, Any]) -> SolveOptions:
    """``options`` with the keyword ``shorthands`` applied; unknown keywords refused.

    ``func`` is the front end being called: its own parameter names and the option names are
    listed in the error for an unknown keyword, with a close-match suggestion.

    Examples
    --------
    >>> from tstoolbox.lmi.engine.options import merge_options
    >>> def front(model, region=None, *, options=None, **kw):
    ...     return merge_options(front, options, kw)
    >>> front(None, solver="ipm").solver
    'ipm'
    >>> front(None, solvr="ipm")
    Traceback (most recent call last):
    ...
    tstoolbox.errors.InvalidInputError: front() got unknown option(s) 'solvr' (did you mean 'solver'?); valid options: region, options, backend, solver, margin, scaling, verbose, solver_settings.
    """
    if options is not None and not isinstance(options, SolveOptions):
        raise InvalidInputError(
            f"options must be a tstoolbox.SolveOptions (or None); received "
            f"{type(options).__name__}.")
    names = SolveOptions.field_names()
    unknown = [k for k in shorthands if k not in names]
    if unknown:
        valid = [
            p.name for p in inspect.signature(func).parameters.values()
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name != "model"
        ] + [n for n in names]
        hints = []
        for name in sorted(unknown):
            # a name that begins exactly one option is that option cut short ('decay' is
            # decay_rate, not the nearer 'delay'); else the closest spelling
            close = [v for v in valid if v.startswith(name)]
            close = close if len(close) == 1 else difflib.get_close_matches(name, valid, n=1)
            hints.append(f"{name!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        raise InvalidInputError(
            f"{func.__name__}() got unknown option(s) {', '.join(hints)}; valid options: "
            f"{', '.join(valid)}."
        )
    base = options if options is not None else SolveOptions()
    return base.replace(**shorthands) if shorthands else base
