"""Feasibility maps: [feasibility_map][tstoolbox.feasibility_map], the orchestration over an executor."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..model.tsmodel import TSModel
from .methods import _check_grid, _check_picklable, _resolve_methods, _split_axes
from .progress import _Progress
from .result import _STATUS_DTYPE, FeasibilityMap, PointError, _readonly
from .worker import _evaluate_chunk

__all__ = ["feasibility_map"]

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
    batch: bool = True,
    **options: Any,
) -> FeasibilityMap:
    """Feasibility of several design methods over a grid of model and design parameters.

    For every point of the Cartesian grid, ``make_model(**model_point)`` builds a TS model and
    every method is run on it as ``method(model, **design_point)``: an axis that is a parameter
    of ``make_model`` goes to the model, any other to the methods as a keyword
    (``{"a": …, "decay_rate": …}`` → ``make_model(a=…)``, ``pdc_synthesis(model,
    decay_rate=…)``), and an axis that neither takes is refused by name before anything runs
    (a ``make_model(**kwargs)`` takes every axis no method takes). The map records each method's verdict (feasible only with a verified
    certificate), the solver's own time and the total time.

    Parameters
    ----------
    make_model : callable
        ``make_model(**{name: value}) -> TSModel``. Must be picklable for a process pool (a
        top-level function, or a `functools.partial` of one).
    grid : mapping
        ``{name: 1-D array of values}``; axis order is the mapping's order. Model parameters
        and design parameters (``decay_rate``, ``max_gain``, ``input_bound`` …) may be mixed.
    methods : str, callable, sequence of those, or mapping {label: method}
        A string is a relaxation name, run as
        ``pdc_synthesis(model, relaxation=name, objective="margin", **options)`` (a verdict,
        which the default gain phase never changes; ``objective=`` in ``options`` overrides); a callable is run as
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
    batch : bool
        ``True`` (default): the points of a task are evaluated together, each method's calls
        with their solves stacked (`tstoolbox.lmi.engine.batch.run_batched`: the built-in
        IPM solves the same-structure programs of a task as one stack, each answer certified
        on its own; the same verdicts as one call at a time) — every solve of a call, so a
        method that bisects (``max_decay_rate``, an H∞ γ, the default gain phase) advances
        the bisections of all the task's points in lockstep, one stack per step, each bracket
        the one of a call alone up to the stack's rounding —, and a task holds at least
        the grid shared out in `BATCH_TASKS_PER_WORKER` tasks per worker (``chunksize`` is then a
        minimum). Every model of a task is made first, then each method runs on all of them,
        so with ``on_error="raise"`` the first exception in that order is raised.
        ``False``: one call at a time, ``chunksize`` points per task.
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
    names, axes = _check_grid(grid)
    labels, fns = _resolve_methods(methods, options)
    _check_run_options(make_model, on_error, progress, chunksize, max_workers, executor)
    to_model = _split_axes(make_model, names, labels, fns)
    if executor is None or isinstance(executor, ProcessPoolExecutor):
        _check_picklable(make_model, "make_model")
        for label, fn in zip(labels, fns, strict=True):
            _check_picklable(fn, f"method {label!r}")

    shape = tuple(len(a) for a in axes)
    n_points = math.prod(shape)
    points = [
        (flat, tuple(a[i].item() for a, i in zip(axes, np.unravel_index(flat, shape), strict=True)))
        for flat in range(n_points)
    ]
    if not isinstance(batch, bool):
        raise InvalidInputError(f"batch must be True or False; received {batch!r}.")
    size = _task_size(n_points, chunksize, batch, executor, max_workers)
    chunks = [points[k : k + size] for k in range(0, n_points, size)]
    record = on_error == "record"

    def task(chunk: list[tuple[int, tuple[float, ...]]]) -> tuple[Any, ...]:
        return (_evaluate_chunk, make_model, labels, fns, names, chunk, record, to_model,
                batch)

    table = _Table(names, axes, labels)
    bar = _Progress(n_points, progress)
    t0 = time.perf_counter()
    try:
        if isinstance(executor, str):  # "serial"
            desc = "serial"
            for chunk in chunks:
                fn, *args = task(chunk)
                table.store(fn(*args))
                bar.update(len(chunk))
        else:
            desc = _run_on_executor(executor, max_workers, chunks, task, table, bar)
    finally:
        bar.close()
    return table.result(wall_time=time.perf_counter() - t0, executor=desc)


#: With ``batch=True``, the grid is dealt out in about this many tasks per worker (several,
#: so that a slow task does not leave the other workers idle; few, so that each stack is large).
BATCH_TASKS_PER_WORKER = 4
#: … and a task holds at most this many points (one round of `run_batched`).
BATCH_MAX_POINTS = 256


def _task_size(n_points: int, chunksize: int, batch: bool, executor: Any,
               max_workers: int | None) -> int:
    """Points per submitted task: ``chunksize``, or with ``batch`` at least the grid shared out
    in `BATCH_TASKS_PER_WORKER` tasks per worker (one task in this process for "serial")."""
    if not batch:
        return int(chunksize)
    if isinstance(executor, str):  # "serial": one process, no load to balance
        share = n_points
    else:
        workers = max_workers or getattr(executor, "_max_workers", None) or _cpu_count()
        share = math.ceil(n_points / (BATCH_TASKS_PER_WORKER * int(workers)))
    return max(int(chunksize), min(max(share, 1), BATCH_MAX_POINTS))


def _check_run_options(
    make_model: Any, on_error: Any, progress: Any, chunksize: Any, max_workers: Any, executor: Any
) -> None:
    """Refuse bad arguments of `feasibility_map` before anything runs."""
    if not callable(make_model):
        raise InvalidInputError(
            f"make_model must be a callable make_model(**point) -> TSModel; received "
            f"{type(make_model).__name__}."
        )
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
    if isinstance(executor, str) and executor != "serial":
        raise InvalidInputError(
            f"executor must be None, 'serial' or an object with a submit() method; received {executor!r}."
        )
    if executor is not None and not isinstance(executor, str) and not callable(
        getattr(executor, "submit", None)
    ):
        raise InvalidInputError(
            "executor must be None, 'serial' or a concurrent.futures-style object with a "
            f"submit(fn, *args) method; received {type(executor).__name__}."
        )


class _Table:
    """The map's arrays, filled point by point as chunk results arrive (in any order)."""

    def __init__(self, names: tuple[str, ...], axes: tuple[np.ndarray, ...], labels: tuple[str, ...]) -> None:
        self.names, self.axes, self.labels = names, axes, labels
        self.shape = tuple(len(a) for a in axes)
        n_m, n_points = len(labels), math.prod(self.shape)
        self.status = np.full((n_m, n_points), "", dtype=_STATUS_DTYPE)
        self.solver_time = np.full((n_m, n_points), math.nan)
        self.total_time = np.full((n_m, n_points), math.nan)
        self.model_time = np.full(n_points, math.nan)
        self.errors: list[PointError] = []

    def store(self, rows: list[Any]) -> None:
        for flat, sts, sts_t, tot_t, m_t, errs in rows:
            self.status[:, flat] = sts
            self.solver_time[:, flat] = sts_t
            self.total_time[:, flat] = tot_t
            self.model_time[flat] = m_t
            idx = tuple(int(i) for i in np.unravel_index(flat, self.shape))
            pt = {k: a[i].item() for k, a, i in zip(self.names, self.axes, idx, strict=True)}
            self.errors.extend(PointError(m, pt, idx, msg) for m, msg in errs)

    def store_error(self, flat: int, why: str) -> None:
        """Mark every method at one point ``"error"`` with the cause."""
        n_m = len(self.labels)
        self.store([(flat, ["error"] * n_m, [math.nan] * n_m, [math.nan] * n_m, math.nan,
                     [(label, why) for label in self.labels])])

    def result(self, *, wall_time: float, executor: str) -> FeasibilityMap:
        n_m, shape = len(self.labels), self.shape
        return FeasibilityMap(
            names=self.names,
            axes=self.axes,
            methods=self.labels,
            status=_readonly(self.status.reshape(n_m, *shape)),
            solver_time=_readonly(self.solver_time.reshape(n_m, *shape)),
            total_time=_readonly(self.total_time.reshape(n_m, *shape)),
            model_time=_readonly(self.model_time.reshape(shape)),
            wall_time=wall_time,
            executor=executor,
            errors=tuple(sorted(self.errors, key=lambda e: (e.index, e.method or ""))),
        )


def _run_on_executor(
    executor: Any,
    max_workers: int | None,
    chunks: list[list[tuple[int, tuple[float, ...]]]],
    task: Callable[[Any], tuple[Any, ...]],
    table: _Table,
    bar: Any,
) -> str:
    """Submit every chunk to ``executor`` (our own process pool when None) and store the results
    as they complete; points whose worker process died are rerun once in fresh pools (ours
    only) and become "error" entries if they kill it again. Returns the executor's description."""
    own = executor is None
    pool = ProcessPoolExecutor(max_workers=max_workers) if own else executor
    workers = getattr(pool, "_max_workers", None)
    desc = type(pool).__name__ + (f"({workers})" if workers else "")
    futures: dict[Any, list[tuple[int, tuple[float, ...]]]] = {}
    lost: list[tuple[int, tuple[float, ...]]] = []
    cause = ""
    try:
        for chunk in chunks:
            fn, *args = task(chunk)
            futures[pool.submit(fn, *args)] = chunk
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
            table.store(rows)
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
            died = _rerun_lost(lambda pt: task([pt]), lost, max_workers, table.store, bar)
        else:  # not our executor: we cannot replace it
            died = [(pt, f"the worker running this point died ({cause}); the executor "
                     "was given by the caller, so the point was not rerun") for pt in lost]
        for (flat, _), why in died:
            table.store_error(flat, why)
            bar.update(1)
    return desc
