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
from ..model.tsmodel import TSModel
from .result import _readonly

__all__: list[str] = []

#: a map records verdicts, which pdc_synthesis's gain phase never changes (it returns phase
#: one's design when it certifies nothing): named methods run the margin phase alone unless
#: ``objective=`` is given
VERDICT_ONLY = {"objective": "margin"}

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
            fn = functools.partial(synth, relaxation=m, **{**VERDICT_ONLY, **options})
            default_label = m
        elif isinstance(m, Relaxation):
            assert synth is not None
            fn = functools.partial(synth, relaxation=m, **{**VERDICT_ONLY, **options})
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


def _keywords(fn: Callable[..., Any], skip_first: bool) -> tuple[set[str], bool]:
    """The keyword parameters ``fn`` takes (without its first positional one when
    ``skip_first``), and whether it takes ``**kwargs``."""
    try:
        params = list(inspect.signature(fn).parameters.values())
    except (TypeError, ValueError):  # a builtin without a signature: assume nothing
        return set(), False
    var_kw = any(p.kind is p.VAR_KEYWORD for p in params)
    named = [p for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    if skip_first and named and named[0].kind is named[0].POSITIONAL_OR_KEYWORD:
        named = named[1:]
    return {p.name for p in named}, var_kw


def _method_takes(fn: Callable[..., Any], name: str) -> bool:
    """Whether the method ``fn(model, ...)`` takes the keyword ``name``."""
    inner = fn.func if isinstance(fn, functools.partial) else fn
    if inner is pdc_synthesis:  # named relaxations: its parameters and the SolveOptions fields
        if name in ("model", "relaxation"):
            return False
        if name in inspect.signature(pdc_synthesis).parameters:
            return True
        try:
            merge_options(pdc_synthesis, None, {name: None})
        except InvalidInputError:
            return False
        return True
    kws, var_kw = _keywords(fn, skip_first=True)
    return name in kws or var_kw


def _split_axes(
    make_model: Callable[..., Any],
    names: tuple[str, ...],
    labels: tuple[str, ...],
    fns: tuple[Callable[..., Any], ...],
) -> tuple[bool, ...]:
    """Per grid axis: True when it goes to ``make_model``, False when it goes to every method
    as a keyword; an axis neither takes is refused by name (before anything runs)."""
    model_kws, model_var = _keywords(make_model, skip_first=False)
    to_model: list[bool] = []
    for name in names:
        if name in model_kws:
            to_model.append(True)
            continue
        takes = [_method_takes(fn, name) for fn in fns]
        bound = [lab for lab, fn in zip(labels, fns, strict=True)
                 if isinstance(fn, functools.partial) and name in fn.keywords]
        if all(takes) and not bound:
            to_model.append(False)
            continue
        if model_var:
            to_model.append(True)  # make_model(**kwargs) takes it
            continue
        if bound:
            raise InvalidInputError(
                f"grid axis {name!r} is already fixed for method(s) {bound} (an option or a "
                "functools.partial keyword); drop one of the two.")
        refuse = [lab for lab, ok in zip(labels, takes, strict=True) if not ok]
        raise InvalidInputError(
            f"grid axis {name!r} is neither a parameter of make_model ({sorted(model_kws)}) nor "
            f"a keyword of every method (not taken by {refuse}); rename the axis, or wrap the "
            "method so that it takes it (e.g. def method(model, *, " + name + "): ...).")
    return tuple(to_model)
