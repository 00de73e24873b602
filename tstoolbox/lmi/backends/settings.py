"""Solver settings: checked, before any solve, against what each solver accepts.

``solver_settings={...}`` is passed to the solver as given, so a misspelt key or a value of the
wrong type used to surface as a raw ``TypeError``/``AttributeError`` from deep inside the solver
(or, worse, was silently ignored). Here every key and value is checked first:

* ``ipm`` (the built-in interior-point method): the keyword parameters of
  `tstoolbox.lmi.backends.ipm.ipm_solve`, read from its signature, with the type of each default;
* ``clarabel`` (native or through cvxpy): the fields of ``clarabel.DefaultSettings()``, each value
  tried on a fresh settings object (Clarabel's own type conversion decides);
* ``cvxopt`` (native, through cvxpy or picos): the documented keys of ``cvxopt.solvers.options``;
* ``scs`` (through cvxpy): the documented SCS 3 settings;
* picos: its own option names (``picos.Options``) are also accepted for ``backend="picos"``.

Examples
--------
>>> validate_settings("native", "ipm", {"max_iter": 50})
{'max_iter': 50}
>>> validate_settings("native", "ipm", {"maxiter": 5})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
tstoolbox.errors.InvalidInputError: solver_settings: 'maxiter' is not a setting of the ipm solver (did you mean 'max_iter'?); valid keys: ...
"""

from __future__ import annotations

import difflib
import importlib
import inspect
import math
from typing import Any

from ...errors import InvalidInputError, SolverError
from .ipm import ipm_solve

__all__ = ["SOLVER_MODULES", "require", "solver_keys", "validate_settings"]

#: The Python package each solver needs.
SOLVER_MODULES = {"clarabel": "clarabel", "cvxopt": "cvxopt", "scs": "scs", "ipm": None}

# cvxopt.solvers.options keys used by solvers.sdp / conelp (CVXOPT user's guide, "Algorithm
# parameters"), and their types
_CVXOPT = {"show_progress": bool, "maxiters": int, "abstol": float, "reltol": float,
           "feastol": float, "refinement": int}
# SCS 3 settings (https://www.cvxgrp.org/scs/api/settings.html); cvxpy passes them through
_SCS = {"max_iters": int, "eps_abs": float, "eps_rel": float, "eps_infeas": float,
        "alpha": float, "rho_x": float, "scale": float, "adaptive_scale": bool,
        "normalize": bool, "acceleration_lookback": int, "acceleration_interval": int,
        "time_limit_secs": float, "warm_start": bool, "verbose": bool,
        "write_data_filename": str, "log_csv_filename": str, "use_indirect": bool}


def require(module: str, solver: str) -> Any:
    """Import ``module`` for ``solver``, or raise SolverError saying how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise SolverError(
            f"solver {solver!r} needs the Python package {module!r}, which cannot be imported "
            f"here ({exc}). Install it (pip install {module}) or choose another solver, e.g. "
            "solver='ipm' (built in)."
        ) from None


def _ipm_types() -> dict[str, type]:
    out: dict[str, type] = {}
    for p in inspect.signature(ipm_solve).parameters.values():
        if p.kind != p.KEYWORD_ONLY or p.name in ("y0", "verbose"):
            continue
        out[p.name] = float if p.default is None else type(p.default)
    return out


def _clarabel_types() -> dict[str, type]:
    clarabel = require("clarabel", "clarabel")
    st = clarabel.DefaultSettings()
    return {a: type(getattr(st, a)) for a in dir(st)
            if not a.startswith("_") and not callable(getattr(st, a))}


def solver_keys(backend: str, solver: str) -> dict[str, type]:
    """The settings ``solver`` accepts through ``backend``, with their types.

    Examples
    --------
    >>> sorted(solver_keys("native", "cvxopt"))[:3]
    ['abstol', 'feastol', 'maxiters']
    """
    if solver == "ipm":
        return _ipm_types()
    if solver == "clarabel":
        return _clarabel_types()
    if solver == "cvxopt":
        keys = dict(_CVXOPT)
        if backend == "cvxpy":
            keys["kktsolver"] = str
        return keys
    if solver == "scs":
        return dict(_SCS)
    return {}


def _check_value(solver: str, key: str, value: Any, want: type) -> None:
    def bad(expected: str) -> InvalidInputError:
        return InvalidInputError(
            f"solver_settings[{key!r}] for the {solver} solver must be {expected}; received "
            f"{value!r} ({type(value).__name__})."
        )

    if want is bool:
        if not isinstance(value, bool):
            raise bad("True or False")
    elif want is int:
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise bad("a non-negative integer")
    elif want is float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise bad("a finite real number")
    elif want is str:
        if not isinstance(value, str):
            raise bad("a string")


def validate_settings(backend: str, solver: str, settings: Any) -> dict[str, Any]:
    """Check ``settings`` for ``solver`` through ``backend``; return them as a new dict.

    Raises InvalidInputError naming the key, the valid keys (with a close match) or the
    expected type, before anything is solved.
    """
    if settings is None:
        return {}
    if not isinstance(settings, dict):
        raise InvalidInputError(
            f"solver_settings must be a dict of solver options; received "
            f"{type(settings).__name__}."
        )
    keys = solver_keys(backend, solver)
    out = dict(settings)
    for key, value in out.items():
        if not isinstance(key, str):
            raise InvalidInputError(f"solver_settings keys must be strings; received {key!r}.")
        if key not in keys:
            if backend == "picos" and _picos_accepts(key, value):
                continue
            close = difflib.get_close_matches(key, list(keys), n=1)
            raise InvalidInputError(
                f"solver_settings: {key!r} is not a setting of the {solver} solver"
                + (f" (did you mean {close[0]!r}?)" if close else "")
                + f"; valid keys: {', '.join(sorted(keys))}."
            )
        _check_value(solver, key, value, keys[key])
        if solver == "clarabel":
            st = require("clarabel", "clarabel").DefaultSettings()
            try:
                setattr(st, key, value)
            except (TypeError, ValueError, AttributeError) as exc:
                raise InvalidInputError(
                    f"solver_settings[{key!r}] = {value!r} is not accepted by Clarabel ({exc})."
                ) from None
    return out


def _picos_accepts(key: str, value: Any) -> bool:
    picos = require("picos", "picos")
    try:
        opts = picos.Options()
        opts[key] = value
    except (LookupError, TypeError, ValueError):
        return False
    return True
