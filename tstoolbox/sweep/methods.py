"""Feasibility maps: checking the grid and turning ``methods`` into callables."""

from __future__ import annotations

import functools
import inspect
import pickle
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..lmi import pdc_synthesis
from ..lmi.blocks.relaxations import Relaxation, get_relaxation
from ..lmi.engine.options import merge_options
from ..tsmodel import TSModel
from .result import _readonly

__all__: list[str] = []

# ----------------------------------------------------------------------------- validation
def _check_grid(grid: Any) -> tuple[tuple[str, ...], tuple[np.ndarray, ...]]:
    if not isinstance(grid, Mapping):
        raise InvalidInputError(
            "grid must be a mapping {parameter name: 1-D array of values}, e.g. "
            f"{{'a': np.linspace(0, 10, 11)}}; received {type(grid).__name__}."
        )
    if len(grid) == 0:
        raise InvalidInputError("grid must name at least one parameter; received an empty mapping.")
    names, axes = [], []
    for name, values in grid.items():
        if not isinstance(name, str) or not name.isidentifier():
            raise InvalidInputError(
                "grid keys must be valid Python identifiers (they are passed to make_model as "
                f"keyword arguments); received {name!r}."
            )
        try:
            raw = np.asarray(values)
            # integer axes stay integer (e.g. a Pólya degree); everything else becomes float
            arr = raw.astype(np.int64) if raw.dtype.kind in "iu" else np.asarray(values, float)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"grid[{name!r}] must be a 1-D array of numbers; received {values!r}."
            ) from None
        if arr.ndim != 1 or arr.size == 0:
            raise InvalidInputError(
                f"grid[{name!r}] must be a non-empty 1-D array of values; received shape {arr.shape}."
            )
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(
                f"grid[{name!r}] must contain only finite numbers; received {arr.tolist()}."
            )
        names.append(name)
        axes.append(_readonly(arr))
    return tuple(names), tuple(axes)


def _label(fn: Callable[..., Any]) -> str:
    if isinstance(fn, functools.partial):
        inner = _label(fn.func)
        kw = ", ".join(f"{k}={v!r}" for k, v in fn.keywords.items())
        return f"{inner}({kw})" if kw else inner
    return getattr(fn, "__name__", type(fn).__name__)


def _check_relaxation(name: str, k: int) -> None:
    try:
        get_relaxation(name)
    except InvalidInputError as exc:
        raise InvalidInputError(
            f"methods[{k}] = {name!r} is not a known relaxation ({exc}); give a relaxation "
            "name, a Relaxation instance or a callable model -> result."
        ) from None


def _resolve_methods(
    methods: Any, options: Mapping[str, Any]
) -> tuple[tuple[str, ...], tuple[Callable[[TSModel], Any], ...]]:
    """Turn the user's ``methods`` into (labels, callables model -> result)."""
    if isinstance(methods, str) or callable(methods) or not isinstance(methods, Iterable):
        methods = [methods]  # a single method
    if isinstance(methods, Mapping):
        items = list(methods.items())
    else:
        items = [(None, m) for m in methods]
    if not items:
        raise InvalidInputError("methods must contain at least one method; received none.")
    uses_names = any(isinstance(m, str | Relaxation) for _, m in items)
    if options and not uses_names:
        raise InvalidInputError(
            f"options {sorted(options)} are passed to pdc_synthesis for methods given by "
            "relaxation name, but no method is given by name; bind options into your callables "
            "with functools.partial instead."
        )
    labels: list[str] = []
    fns: list[Callable[[TSModel], Any]] = []
    synth = pdc_synthesis if uses_names else None
    if synth is not None and options:
        params = inspect.signature(synth).parameters
        bad = sorted(set(options) & {"model", "relaxation"})
        if bad:
            raise InvalidInputError(
                f"options {bad} are not accepted here: 'model' and 'relaxation' are set by the "
                "sweep.")
        # everything that is neither a pdc_synthesis parameter nor a SolveOptions field is
        # refused here, before any point runs (with a close-match suggestion)
        merge_options(synth, None, {k: v for k, v in options.items() if k not in params})
    for k, (label, m) in enumerate(items):
        if isinstance(m, str):
            assert synth is not None
            _check_relaxation(m, k)
            fn = functools.partial(synth, relaxation=m, **options)
            default_label = m
        elif isinstance(m, Relaxation):
            assert synth is not None
            fn = functools.partial(synth, relaxation=m, **options)
            default_label = str(getattr(m, "label", getattr(m, "name", repr(m))))
        elif callable(m):
            fn = m
            default_label = _label(m)
        else:
            raise InvalidInputError(
                f"methods[{k}] must be a relaxation name, a Relaxation or a callable "
                f"model -> result; received {type(m).__name__}."
            )
        if label is not None and not isinstance(label, str):
            raise InvalidInputError(f"method labels must be strings; received {label!r}.")
        labels.append(default_label if label is None else label)
        fns.append(fn)
    if len(set(labels)) != len(labels):
        raise InvalidInputError(
            f"method labels must be unique; received {labels}. Pass a mapping "
            "{label: method} to name them."
        )
    return tuple(labels), tuple(fns)


def _check_picklable(obj: Any, what: str) -> None:
    try:
        pickle.dumps(obj)
    except Exception as exc:
        raise InvalidInputError(
            f"{what} cannot be pickled ({type(exc).__name__}: {exc}), so it cannot be sent to "
            "worker processes. Define it as a function at the top level of a module (not a lambda "
            "or a function nested in another), bind extra parameters with functools.partial, make "
            "sure everything it captures can be pickled, or pass executor='serial'."
        ) from None
