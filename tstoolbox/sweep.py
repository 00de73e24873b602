"""Feasibility sweeps: which design method is feasible where, over a grid of model parameters.

The picture every paper on TS relaxations draws — a grid of two model parameters, one marker per
method at each point where that method's LMIs are feasible — is one call here:

    fmap = feasibility_map(make_model, {"a": np.linspace(0, 10, 21), "b": np.linspace(0, 1000, 21)},
                           ["tanaka-wang", "tuan"])
    fmap.plot()

Grid points run in parallel through any ``concurrent.futures``-style executor (anything with a
``submit(fn, *args)`` method returning a future): a `ProcessPoolExecutor`
by default, a `ThreadPoolExecutor`, or a ``dask.distributed`` client's
``client.get_executor()`` to spread a large grid over a cluster. ``executor="serial"`` runs
everything in the calling process (no pickling; handy for debugging).

Picklability. A process pool sends ``make_model`` and every method to the workers with
`pickle`, which stores functions *by name*: they must be defined at the top level of an
importable module (or of your script, under ``if __name__ == "__main__":`` when the pool uses the
"spawn" or "forkserver" start method). Lambdas and functions defined inside other functions
cannot be pickled; bind extra parameters with `functools.partial` instead. This is checked
before anything is submitted, and the error says which argument failed. (dask serializes with
cloudpickle, which also accepts lambdas, so no check is made for executors other than the
default process pool.)
"""

from __future__ import annotations

import functools
import inspect
import math
import pickle
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InvalidInputError
from .tsmodel import TSModel

__all__ = ["FeasibilityMap", "PointError", "feasibility_map", "plot_feasibility_map"]

#: Statuses a method may return; the sweep adds ``"error"`` for a point whose evaluation raised
#: (only with ``on_error="record"``).
RESULT_STATUSES = ("feasible", "infeasible", "inaccurate")
STATUSES = (*RESULT_STATUSES, "error")
_STATUS_DTYPE = "<U10"


# ----------------------------------------------------------------------------- result types
@dataclass(frozen=True)
class PointError:
    """An exception raised while evaluating one method at one grid point.

    Attributes
    ----------
    method : str or None
        Label of the method, or ``None`` when building the model itself failed.
    point : dict
        The grid point, ``{name: value}``.
    index : tuple of int
        Its index in the grid.
    message : str
        ``"ExceptionType: message"``.
    """

    method: str | None
    point: dict[str, float]
    index: tuple[int, ...]
    message: str

    def __repr__(self) -> str:
        where = ", ".join(f"{k}={v:g}" for k, v in self.point.items())
        who = "make_model" if self.method is None else repr(self.method)
        return f"PointError({who} at {where}: {self.message})"


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class FeasibilityMap:
    """Result of [`feasibility_map`][tstoolbox.feasibility_map]: one verdict per method and grid
    point.

    Attributes
    ----------
    names : tuple of str
        Grid parameter names, in axis order (the keyword arguments given to ``make_model``).
    axes : tuple of ndarray
        The 1-D grid values along each axis (integer axes stay integer, others are float).
    methods : tuple of str
        Method labels, in the order given.
    status : ndarray of str, shape (n_methods, *shape)
        ``"feasible"``, ``"infeasible"``, ``"inaccurate"`` (the method's own verdict: feasible
        only when its certificate was verified) or ``"error"`` (the evaluation raised and
        ``on_error="record"`` was used; see [`errors`][tstoolbox.errors]).
    solver_time : ndarray of float, shape (n_methods, *shape)
        The solver's own time reported by each result (``result.solver_time``), NaN if absent.
    total_time : ndarray of float, shape (n_methods, *shape)
        Wall time of each method call in its worker: build + solve + verification, seconds.
    model_time : ndarray of float, shape (*shape)
        Wall time of ``make_model`` at each point, seconds.
    wall_time : float
        Wall time of the whole sweep in the calling process, seconds.
    executor : str
        Which executor ran it.
    errors : tuple of PointError
        Every recorded failure (empty unless ``on_error="record"``).
    """

    names: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    methods: tuple[str, ...]
    status: np.ndarray
    solver_time: np.ndarray
    total_time: np.ndarray
    model_time: np.ndarray
    wall_time: float
    executor: str
    errors: tuple[PointError, ...] = ()

    # ------------------------------------------------------------------ views
    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape (one entry per parameter)."""
        return tuple(len(a) for a in self.axes)

    @property
    def n_points(self) -> int:
        """Number of grid points."""
        return math.prod(self.shape)

    @property
    def grid(self) -> dict[str, np.ndarray]:
        """The grid as ``{name: values}``."""
        return dict(zip(self.names, self.axes, strict=True))

    @property
    def feasible(self) -> np.ndarray:
        """Boolean array (n_methods, *shape): verified feasible."""
        return self.status == "feasible"

    def _method_index(self, method: str | int) -> int:
        if isinstance(method, int | np.integer) and not isinstance(method, bool):
            if not 0 <= method < len(self.methods):
                raise InvalidInputError(
                    f"method index must be in [0, {len(self.methods)}); received {method}."
                )
            return int(method)
        if method not in self.methods:
            raise InvalidInputError(
                f"method must be one of {list(self.methods)} (or its index); received {method!r}."
            )
        return self.methods.index(method)

    def feasible_mask(self, method: str | int) -> np.ndarray:
        """Boolean array of grid shape: where ``method`` (label or index) is verified feasible."""
        return self.feasible[self._method_index(method)]

    def counts(self, status: str = "feasible") -> dict[str, int]:
        """Number of grid points with the given status, per method."""
        if status not in STATUSES:
            raise InvalidInputError(f"status must be one of {list(STATUSES)}; received {status!r}.")
        return {m: int(np.sum(self.status[k] == status)) for k, m in enumerate(self.methods)}

    def point(self, index: Sequence[int]) -> dict[str, float]:
        """The grid point at ``index`` as ``{name: value}``."""
        index = tuple(int(i) for i in index)
        if len(index) != len(self.axes) or not all(
            0 <= i < n for i, n in zip(index, self.shape, strict=True)
        ):
            raise InvalidInputError(
                f"index must have {len(self.axes)} entries within the grid shape {self.shape}; "
                f"received {index}."
            )
        return {k: a[i].item() for k, a, i in zip(self.names, self.axes, index, strict=True)}

    def __repr__(self) -> str:
        axes = ", ".join(
            f"{k}: {len(a)} values in [{a.min():g}, {a.max():g}]"
            for k, a in zip(self.names, self.axes, strict=True)
        )
        feas = self.counts("feasible")
        inacc = self.counts("inaccurate")
        err = self.counts("error")
        parts = []
        for m in self.methods:
            extra = []
            if inacc[m]:
                extra.append(f"{inacc[m]} inaccurate")
            if err[m]:
                extra.append(f"{err[m]} errors")
            parts.append(
                f"{m} {feas[m]}/{self.n_points}" + (f" ({', '.join(extra)})" if extra else "")
            )
        return (
            f"FeasibilityMap({axes}; feasible: {', '.join(parts)}; "
            f"{self.wall_time:.3g} s on {self.executor})"
        )

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Plot the map with matplotlib; see
        [`plot_feasibility_map`][tstoolbox.plot_feasibility_map]. Returns the Axes."""
        return plot_feasibility_map(self, ax=ax, **kwargs)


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


def _synthesis_function() -> Callable[..., Any]:
    from . import lmi  # the LMI engine, imported when first needed

    return lmi.pdc_synthesis


def _relaxation_class() -> type:
    from .lmi.relaxations import Relaxation

    return Relaxation


def _check_relaxation(name: str, k: int) -> None:
    from .lmi.relaxations import get_relaxation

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
    # Relaxation instances are not callable; the LMI engine is imported only when one may be given
    relaxation_cls = (_relaxation_class(),) if any(not callable(m) for _, m in items) else ()
    uses_names = any(isinstance(m, (str, *relaxation_cls)) for _, m in items)
    if options and not uses_names:
        raise InvalidInputError(
            f"options {sorted(options)} are passed to pdc_synthesis for methods given by "
            "relaxation name, but no method is given by name; bind options into your callables "
            "with functools.partial instead."
        )
    labels: list[str] = []
    fns: list[Callable[[TSModel], Any]] = []
    synth = _synthesis_function() if uses_names else None
    if synth is not None and options:
        from .lmi.options import merge_options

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
        elif isinstance(m, relaxation_cls):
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


# ----------------------------------------------------------------------------- worker side
def _solver_time(res: Any) -> float:
    """``res.solver_time``, else ``res.certificate.solver_time`` (a PDCDesign), else NaN."""
    for obj in (res, getattr(res, "certificate", None)):
        st = getattr(obj, "solver_time", None)
        if st is not None:
            return float(st)
    return math.nan


def _evaluate_chunk(
    make_model: Callable[..., Any],
    labels: tuple[str, ...],
    fns: tuple[Callable[[TSModel], Any], ...],
    names: tuple[str, ...],
    points: list[tuple[int, tuple[float, ...]]],
    record_errors: bool,
) -> list[tuple[int, list[str], list[float], list[float], float, list[tuple[str | None, str]]]]:
    """Evaluate every method at each point of one chunk (runs in the worker)."""
    out: list[tuple[int, list[str], list[float], list[float], float,
                    list[tuple[str | None, str]]]] = []
    for flat, values in points:
        kwargs = dict(zip(names, values, strict=True))
        where = ", ".join(f"{k}={v:g}" for k, v in kwargs.items())
        errs: list[tuple[str | None, str]] = []
        t0 = time.perf_counter()
        try:
            model = make_model(**kwargs)
            if not isinstance(model, TSModel):
                raise InvalidInputError(
                    f"make_model must return a tstoolbox.TSModel; at {where} it returned "
                    f"{type(model).__name__}."
                )
        except Exception as exc:
            if not record_errors:
                exc.add_note(f"raised by make_model({where}) in feasibility_map")
                raise
            n = len(fns)
            out.append(
                (
                    flat,
                    ["error"] * n,
                    [math.nan] * n,
                    [math.nan] * n,
                    time.perf_counter() - t0,
                    [(None, f"{type(exc).__name__}: {exc}")],
                )
            )
            continue
        model_time = time.perf_counter() - t0
        statuses: list[str] = []
        solver_times: list[float] = []
        total_times: list[float] = []
        for label, fn in zip(labels, fns, strict=True):
            t1 = time.perf_counter()
            try:
                res = fn(model)
                status = getattr(res, "status", None)
                if status not in RESULT_STATUSES:
                    raise InvalidInputError(
                        f"method {label!r} must return a result whose .status is one of "
                        f"{list(RESULT_STATUSES)}; at {where} it returned {type(res).__name__} "
                        f"with status {status!r}."
                    )
                solver_time = _solver_time(res)
            except Exception as exc:
                if not record_errors:
                    exc.add_note(f"raised by method {label!r} at {where} in feasibility_map")
                    raise
                status, solver_time = "error", math.nan
                errs.append((label, f"{type(exc).__name__}: {exc}"))
            statuses.append(status)
            solver_times.append(solver_time)
            total_times.append(time.perf_counter() - t1)
        out.append((flat, statuses, solver_times, total_times, model_time, errs))
    return out


# ----------------------------------------------------------------------------- progress
class _LogLines:
    """File wrapper for tqdm when stderr is not a terminal: one line per update, no ``\\r``."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream

    def write(self, text: str) -> None:
        text = text.replace("\r", "").strip()
        if text:
            self.stream.write(text + "\n")

    def flush(self) -> None:
        self.stream.flush()


class _Progress:
    """A tqdm bar on stderr; in a log file (stderr not a terminal) one line every few seconds."""

    def __init__(self, total: int, enabled: bool, desc: str = "feasibility_map") -> None:
        self.enabled = enabled
        self._bar: Any = None
        if enabled:
            from tqdm import tqdm

            tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
            self._bar = tqdm(total=total, desc=desc, unit="pt",
                             file=sys.stderr if tty else _LogLines(sys.stderr),
                             mininterval=0.1 if tty else 5.0, ascii=not tty)

    def update(self, k: int) -> None:
        if self._bar is not None:
            self._bar.update(k)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


# ----------------------------------------------------------------------------- the sweep
def _worker_lost(exc: BaseException) -> bool:
    """Whether ``exc`` says the worker process died, rather than that the code raised."""
    from concurrent.futures import BrokenExecutor

    return isinstance(exc, BrokenExecutor) or type(exc).__name__ in ("KilledWorker",
                                                                     "WorkerLostError")


def _rerun_lost(
    task: Callable[[Any], tuple],
    points: list[tuple[int, tuple[float, ...]]],
    max_workers: int | None,
    store: Callable[[list[Any]], None],
    bar: Any,
) -> list[tuple[tuple[int, tuple[float, ...]], str]]:
    """Rerun points whose worker died, each once, in fresh process pools; return those that die.

    At most ``max_workers`` points are in flight. When the pool breaks, the points in flight are
    the suspects: a single one is the culprit; several are run again one at a time (each alone
    in a pool), so that an innocent point that shared the broken pool is not reported.
    """
    from concurrent.futures import FIRST_COMPLETED, wait

    width = max_workers or _cpu_count()
    queue = list(points)
    solo: list[tuple[int, tuple[float, ...]]] = []
    died: list[tuple[tuple[int, tuple[float, ...]], str]] = []
    while queue or solo:
        alone = not queue
        pool = ProcessPoolExecutor(max_workers=1 if alone else width)
        in_flight: dict[Any, tuple[int, tuple[float, ...]]] = {}
        broken: list[tuple[tuple[int, tuple[float, ...]], str]] = []
        try:
            source = solo if alone else queue
            while (source or in_flight) and not broken:
                while source and len(in_flight) < (1 if alone else width):
                    pt = source.pop(0)
                    fn, *args = task(pt)
                    in_flight[pool.submit(fn, *args)] = pt
                done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                for fut in done:
                    pt = in_flight.pop(fut)
                    try:
                        store(fut.result())
                        bar.update(1)
                    except Exception as exc:
                        if not _worker_lost(exc):
                            raise
                        broken.append((pt, f"{type(exc).__name__}: {exc}"))
            for fut, pt in in_flight.items():  # the pool broke: what else was running
                try:
                    store(fut.result())
                    bar.update(1)
                except Exception as exc:
                    if not _worker_lost(exc):
                        raise
                    broken.append((pt, f"{type(exc).__name__}: {exc}"))
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        if len(broken) == 1 or alone:
            died.extend(
                (pt, f"the worker process died while evaluating this point, also when it was "
                     f"rerun {'alone ' if alone else ''}in a fresh process pool ({why})")
                for pt, why in broken)
        else:
            solo.extend(pt for pt, _ in broken)
    return sorted(died)


def _cpu_count() -> int:
    import os

    return os.cpu_count() or 1


def feasibility_map(
    make_model: Callable[..., TSModel],
    grid: Mapping[str, Any],
    methods: Any,
    *,
    executor: Any = None,
    progress: bool = True,
    max_workers: int | None = None,
    chunksize: int = 1,
    on_error: str = "raise",
    **options: Any,
) -> FeasibilityMap:
    """Feasibility of several design methods over a grid of model parameters.

    For every point of the Cartesian grid, ``make_model(**point)`` builds a TS model and every
    method is run on it; the map records each method's verdict (feasible only with a verified
    certificate), the solver's own time and the total time.

    Parameters
    ----------
    make_model : callable
        ``make_model(**{name: value}) -> TSModel``. Must be picklable for a process pool (a
        top-level function, or a `functools.partial` of one).
    grid : mapping
        ``{name: 1-D array of values}``; axis order is the mapping's order.
    methods : str, callable, sequence of those, or mapping {label: method}
        A string is a relaxation name, run as
        ``pdc_synthesis(model, relaxation=name, **options)``; a callable is run as
        ``method(model)`` and must return a result with ``.status`` in
        {"feasible", "infeasible", "inaccurate"} (and optionally ``.solver_time``), such as
        ``functools.partial(pdc_synthesis, relaxation="polya", ...)`` or
        [`tstoolbox.quadratic_stability`][tstoolbox.quadratic_stability].
    executor : None, "serial", or an object with ``submit(fn, *args)``
        ``None`` (default) runs a `ProcessPoolExecutor` with
        ``max_workers`` processes, shut down afterwards; ``"serial"`` runs in this process. Any
        other ``concurrent.futures``-style executor is used as given and left running (e.g. a
        ``ThreadPoolExecutor`` or ``dask.distributed.Client(...).get_executor()``).
    progress : bool
        Show a progress bar on stderr (tqdm; in a log file, one plain line every 5 s).
    max_workers : int, optional
        Processes of the default pool (default: ``os.cpu_count()``); only with ``executor=None``.
    chunksize : int
        Grid points per submitted task (raise it when one point takes milliseconds).
    on_error : {"raise", "record"}
        ``"raise"`` (default) re-raises the first exception from ``make_model`` or a method, with
        a note naming the grid point and method; ``"record"`` marks that entry ``"error"`` and
        keeps the message in `FeasibilityMap.errors`. A worker *process* that dies (killed,
        out of memory, a crash in native code) raises nothing to re-raise: with either setting
        the points it was running are rerun once in a fresh pool, and those that kill it again
        become ``"error"`` entries with the cause; every completed point is kept.
    **options
        Keyword arguments of ``pdc_synthesis`` (``region=...``, ``solver=...``) for the methods
        given by name.

    Returns
    -------
    FeasibilityMap

    Examples
    --------
    A scalar plant ``x' = a x + u`` at two vertices; quadratic stability (no control) holds only
    where every vertex is stable:

    >>> import numpy as np
    >>> import tstoolbox as ts
    >>> def plant(a):
    ...     return ts.TSModel.from_vertices([[[a]], [[a - 1.0]]], [[1.0]])
    >>> fmap = ts.feasibility_map(plant, {"a": [-1.0, 0.5]},
    ...                           {"open loop": ts.quadratic_stability, "PDC": "tanaka-wang"},
    ...                           executor="serial", progress=False)
    >>> fmap.status.tolist()
    [['feasible', 'infeasible'], ['feasible', 'feasible']]
    """
    if not callable(make_model):
        raise InvalidInputError(
            f"make_model must be a callable make_model(**point) -> TSModel; received "
            f"{type(make_model).__name__}."
        )
    names, axes = _check_grid(grid)
    labels, fns = _resolve_methods(methods, options)
    if on_error not in ("raise", "record"):
        raise InvalidInputError(f"on_error must be 'raise' or 'record'; received {on_error!r}.")
    if not isinstance(progress, bool):
        raise InvalidInputError(f"progress must be True or False; received {progress!r}.")
    if isinstance(chunksize, bool) or not isinstance(chunksize, int | np.integer) or chunksize < 1:
        raise InvalidInputError(f"chunksize must be an integer >= 1; received {chunksize!r}.")
    if max_workers is not None:
        if executor is not None:
            raise InvalidInputError(
                "max_workers only sets the size of the default process pool; it cannot be "
                f"combined with executor={executor!r}."
            )
        if (
            isinstance(max_workers, bool)
            or not isinstance(max_workers, int | np.integer)
            or max_workers < 1
        ):
            raise InvalidInputError(
                f"max_workers must be an integer >= 1; received {max_workers!r}."
            )

    shape = tuple(len(a) for a in axes)
    n_points = math.prod(shape)
    points = [
        (flat, tuple(a[i].item() for a, i in zip(axes, np.unravel_index(flat, shape), strict=True)))
        for flat in range(n_points)
    ]
    chunks = [points[k : k + chunksize] for k in range(0, n_points, chunksize)]
    record = on_error == "record"

    serial = isinstance(executor, str) and executor == "serial"
    if isinstance(executor, str) and not serial:
        raise InvalidInputError(
            f"executor must be None, 'serial' or an object with a submit() method; received {executor!r}."
        )
    if not serial and executor is not None and not callable(getattr(executor, "submit", None)):
        raise InvalidInputError(
            "executor must be None, 'serial' or a concurrent.futures-style object with a "
            f"submit(fn, *args) method; received {type(executor).__name__}."
        )
    if executor is None or isinstance(executor, ProcessPoolExecutor):
        _check_picklable(make_model, "make_model")
        for label, fn in zip(labels, fns, strict=True):
            _check_picklable(fn, f"method {label!r}")

    n_m = len(labels)
    status = np.full((n_m, n_points), "", dtype=_STATUS_DTYPE)
    solver_time = np.full((n_m, n_points), math.nan)
    total_time = np.full((n_m, n_points), math.nan)
    model_time = np.full(n_points, math.nan)
    errors: list[PointError] = []

    def store(rows: list[Any]) -> None:
        for flat, sts, sts_t, tot_t, m_t, errs in rows:
            status[:, flat] = sts
            solver_time[:, flat] = sts_t
            total_time[:, flat] = tot_t
            model_time[flat] = m_t
            idx = tuple(int(i) for i in np.unravel_index(flat, shape))
            pt = {k: a[i].item() for k, a, i in zip(names, axes, idx, strict=True)}
            errors.extend(PointError(m, pt, idx, msg) for m, msg in errs)

    bar = _Progress(n_points, progress)
    t0 = time.perf_counter()
    try:
        if serial:
            desc = "serial"
            for chunk in chunks:
                store(_evaluate_chunk(make_model, labels, fns, names, chunk, record))
                bar.update(len(chunk))
        else:
            own = executor is None
            pool = ProcessPoolExecutor(max_workers=max_workers) if own else executor
            workers = getattr(pool, "_max_workers", None)
            desc = type(pool).__name__ + (f"({workers})" if workers else "")
            futures: dict[Any, list[tuple[int, tuple[float, ...]]]] = {}
            lost: list[tuple[int, tuple[float, ...]]] = []
            cause = ""
            try:
                for chunk in chunks:
                    fut = pool.submit(
                        _evaluate_chunk, make_model, labels, fns, names, chunk, record
                    )
                    futures[fut] = chunk
                if all(isinstance(f, Future) for f in futures):
                    done_iter: Iterable[Any] = as_completed(futures)
                else:  # a future type that as_completed does not know: collect in order
                    done_iter = iter(futures)
                for fut in done_iter:
                    try:
                        rows = fut.result()
                    except Exception as exc:
                        if not _worker_lost(exc):
                            raise
                        # the process died (killed, out of memory, a crash in native code):
                        # keep everything else, rerun these points below
                        lost.extend(futures[fut])
                        cause = cause or f"{type(exc).__name__}: {exc}"
                        continue
                    store(rows)
                    bar.update(len(futures[fut]))
            except BaseException:
                for fut in futures:
                    cancel = getattr(fut, "cancel", None)
                    if callable(cancel):
                        cancel()
                raise
            finally:
                if own:
                    pool.shutdown(wait=True, cancel_futures=True)
            if lost:
                lost.sort()
                if own:  # rerun once in a fresh pool; points that kill it again are isolated
                    died = _rerun_lost(
                        lambda pt: (_evaluate_chunk, make_model, labels, fns, names, [pt], record),
                        lost, max_workers, store, bar,
                    )
                else:  # not our executor: we cannot replace it
                    died = [(pt, f"the worker running this point died ({cause}); the executor "
                             "was given by the caller, so the point was not rerun") for pt in lost]
                for (flat, _), why in died:
                    store([(flat, ["error"] * n_m, [math.nan] * n_m, [math.nan] * n_m, math.nan,
                            [(label, why) for label in labels])])
                    bar.update(1)
    finally:
        bar.close()
    wall = time.perf_counter() - t0

    return FeasibilityMap(
        names=names,
        axes=axes,
        methods=labels,
        status=_readonly(status.reshape(n_m, *shape)),
        solver_time=_readonly(solver_time.reshape(n_m, *shape)),
        total_time=_readonly(total_time.reshape(n_m, *shape)),
        model_time=_readonly(model_time.reshape(shape)),
        wall_time=wall,
        executor=desc,
        errors=tuple(sorted(errors, key=lambda e: (e.index, e.method or ""))),
    )


# ----------------------------------------------------------------------------- plotting
_MARKERS = ("o", "s", "D", "^", "v", "p", "h", "8")


def plot_feasibility_map(
    fmap: FeasibilityMap,
    ax: Any = None,
    *,
    methods: Sequence[str] | None = None,
    show_inaccurate: bool = True,
    title: str | None = None,
) -> Any:
    """Plot a [`FeasibilityMap`][tstoolbox.FeasibilityMap]: one marker and colour per method at its
    feasible points.

    A 2-D grid gives the classic picture (first parameter on the x axis, second on y); a 1-D grid
    puts one row per method. Markers shrink from the first method to the last so nested feasible
    sets stay visible as concentric hollow markers; points where a method was ``"inaccurate"``
    get a "?" of its colour, and ``"error"`` points a black dot. The legend (outside, right) gives
    each method's count.

    Parameters
    ----------
    fmap : FeasibilityMap
    ax : matplotlib Axes, optional
        Drawn into a new figure when omitted.
    methods : sequence of str, optional
        Subset (and order) of methods to draw; default all.
    show_inaccurate : bool
        Mark ``"inaccurate"`` and ``"error"`` points.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import numpy as np
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from tstoolbox.sweep import FeasibilityMap
    >>> status = np.array([[["feasible", "infeasible"], ["feasible", "feasible"]]])
    >>> t = np.zeros((1, 2, 2))
    >>> fmap = FeasibilityMap(("a", "b"), (np.array([0.0, 1.0]), np.array([0.0, 1.0])), ("m",),
    ...                       status, t, t, np.zeros((2, 2)), 0.0, "serial")
    >>> ax = fmap.plot()
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('a', 'b')
    """
    import matplotlib.pyplot as plt

    if not isinstance(fmap, FeasibilityMap):
        raise InvalidInputError(
            f"fmap must be a FeasibilityMap (from feasibility_map); received {type(fmap).__name__}."
        )
    ndim = len(fmap.axes)
    if ndim > 2:
        raise InvalidInputError(
            f"plot_feasibility_map draws 1-D or 2-D grids; this map has {ndim} parameters "
            f"{list(fmap.names)}. Plot a slice, e.g. by building a map over two of them."
        )
    chosen = list(fmap.methods) if methods is None else list(methods)
    idx = [fmap._method_index(m) for m in chosen]
    if ax is None:
        _, ax = plt.subplots(figsize=(8.4, 4.8) if ndim == 2 else (8.4, 1.4 + 0.5 * len(idx)))
    colors = plt.rcParams["axes.prop_cycle"].by_key().get("color", ["C0", "C1", "C2", "C3"])
    n_pts = fmap.n_points
    base = 90.0 if n_pts <= 400 else 40.0
    for rank, k in enumerate(idx):
        st = fmap.status[k]
        if ndim == 2:
            X, Y = np.meshgrid(fmap.axes[0], fmap.axes[1], indexing="ij")
        else:
            X = fmap.axes[0]
            Y = np.full(X.shape, float(rank))
        marker = _MARKERS[rank % len(_MARKERS)]
        color = colors[rank % len(colors)]
        size = base * 1.6 * 0.6**rank
        feas = st == "feasible"
        ax.scatter(
            X[feas],
            Y[feas],
            s=size,
            marker=marker,
            facecolors="none",
            edgecolors=color,
            linewidths=1.6,
            label=f"{fmap.methods[k]} ({int(feas.sum())}/{n_pts} feasible)",
            zorder=2 + rank,
        )
        if show_inaccurate:
            inacc = st == "inaccurate"
            if inacc.any():
                ax.scatter(
                    X[inacc],
                    Y[inacc],
                    s=40,
                    marker="$?$",
                    color=color,
                    linewidths=0.5,
                    label=f"{fmap.methods[k]}: inaccurate ({int(inacc.sum())})",
                    zorder=2 + rank,
                )
            err = st == "error"
            if err.any():
                ax.scatter(
                    X[err],
                    Y[err],
                    s=12,
                    marker=".",
                    color="k",
                    label=f"{fmap.methods[k]}: error ({int(err.sum())})",
                    zorder=10,
                )
    ax.set_xlabel(fmap.names[0])
    if ndim == 2:
        ax.set_ylabel(fmap.names[1])
        pad = [0.04 * (a.max() - a.min() or 1.0) for a in fmap.axes]
        ax.set_xlim(fmap.axes[0].min() - pad[0], fmap.axes[0].max() + pad[0])
        ax.set_ylim(fmap.axes[1].min() - pad[1], fmap.axes[1].max() + pad[1])
    else:
        ax.set_yticks(range(len(idx)), [fmap.methods[k] for k in idx])
        ax.set_ylim(-0.6, len(idx) - 0.4)
    ax.set_title(title if title is not None else f"Feasibility over {n_pts} grid points")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small", frameon=False)
    ax.grid(True, alpha=0.3)
    return ax
