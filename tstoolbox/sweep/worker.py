"""Feasibility maps: what runs in a worker (one chunk of grid points)."""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from typing import Any

from ..errors import InvalidInputError
from ..lmi.engine.batch import run_batched
from ..model.tsmodel import TSModel
from .result import RESULT_STATUSES

__all__: list[str] = []

# ----------------------------------------------------------------------------- worker side
def _solver_time(res: Any) -> float:
    """``res.solver_time``, else ``res.certificate.solver_time`` (a PDCDesign), else NaN."""
    for obj in (res, getattr(res, "certificate", None)):
        st = getattr(obj, "solver_time", None)
        if st is not None:
            return float(st)
    return math.nan


def _model_at(make_model: Callable[..., Any], names: tuple[str, ...],
              values: tuple[float, ...], to_model: tuple[bool, ...], record_errors: bool,
              ) -> tuple[str, TSModel | None, dict[str, Any], str]:
    """One grid point: its description ``where``, the model ``make_model`` builds from the axes
    with ``to_model`` True (checked to be a TSModel), the other axes as the methods' keywords,
    and the error row when it raised (model None; raised again, with a note, when errors are
    not recorded)."""
    point = dict(zip(names, values, strict=True))
    where = ", ".join(f"{k}={v:g}" for k, v in point.items())
    kwargs = {k: v for (k, v), mine in zip(point.items(), to_model, strict=True) if mine}
    design_kw = {k: v for (k, v), mine in zip(point.items(), to_model, strict=True) if not mine}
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
        return where, None, design_kw, f"{type(exc).__name__}: {exc}"
    return where, model, design_kw, ""


def _judged(res: Any, label: str, where: str) -> tuple[str, float]:
    """A method's result at one point: its status (one of RESULT_STATUSES, else refused naming
    the method and the point) and its solver time."""
    status = getattr(res, "status", None)
    if status not in RESULT_STATUSES:
        raise InvalidInputError(
            f"method {label!r} must return a result whose .status is one of "
            f"{list(RESULT_STATUSES)}; at {where} it returned {type(res).__name__} "
            f"with status {status!r}."
        )
    return status, _solver_time(res)


def _recorded(exc: Exception, label: str, where: str, record_errors: bool) -> str:
    """The error row of a method that raised at one point, or ``exc`` raised again (with a note
    naming the method and the point) when errors are not recorded."""
    if not record_errors:
        exc.add_note(f"raised by method {label!r} at {where} in feasibility_map")
        raise exc
    return f"{type(exc).__name__}: {exc}"


def _evaluate_chunk(
    make_model: Callable[..., Any],
    labels: tuple[str, ...],
    fns: tuple[Callable[[TSModel], Any], ...],
    names: tuple[str, ...],
    points: list[tuple[int, tuple[float, ...]]],
    record_errors: bool,
    to_model: tuple[bool, ...] | None = None,
    batch: bool = False,
) -> list[tuple[int, list[str], list[float], list[float], float, list[tuple[str | None, str]]]]:
    """Evaluate every method at each point of one chunk (runs in the worker); the axes with
    ``to_model[i]`` False are keywords of the methods; ``batch``: `_evaluate_batched`."""
    if batch:
        return _evaluate_batched(make_model, labels, fns, names, points, record_errors,
                                 to_model)
    if to_model is None:
        to_model = (True,) * len(names)
    out: list[tuple[int, list[str], list[float], list[float], float,
                    list[tuple[str | None, str]]]] = []
    n = len(fns)
    for flat, values in points:
        errs: list[tuple[str | None, str]] = []
        t0 = time.perf_counter()
        where, model, design_kw, failed = _model_at(make_model, names, values, to_model,
                                                    record_errors)
        if model is None:
            out.append((flat, ["error"] * n, [math.nan] * n, [math.nan] * n,
                        time.perf_counter() - t0, [(None, failed)]))
            continue
        model_time = time.perf_counter() - t0
        statuses: list[str] = []
        solver_times: list[float] = []
        total_times: list[float] = []
        for label, fn in zip(labels, fns, strict=True):
            t1 = time.perf_counter()
            try:
                status, solver_time = _judged(fn(model, **design_kw), label, where)
            except Exception as exc:
                status, solver_time = "error", math.nan
                errs.append((label, _recorded(exc, label, where, record_errors)))
            statuses.append(status)
            solver_times.append(solver_time)
            total_times.append(time.perf_counter() - t1)
        out.append((flat, statuses, solver_times, total_times, model_time, errs))
    return out


def _evaluate_batched(
    make_model: Callable[..., Any],
    labels: tuple[str, ...],
    fns: tuple[Callable[[TSModel], Any], ...],
    names: tuple[str, ...],
    points: list[tuple[int, tuple[float, ...]]],
    record_errors: bool,
    to_model: tuple[bool, ...] | None = None,
) -> list[tuple[int, list[str], list[float], list[float], float, list[tuple[str | None, str]]]]:
    """`_evaluate_chunk` with each method's calls over the chunk's points run together, their
    solves stacked (`tstoolbox.lmi.engine.batch`) — every solve, in lockstep: a method that
    bisects (γ, a decay rate, a gain phase) advances all points' bisections together, each
    step one stack, a point leaving when its bracket closes; the total time of each call is its own
    (its code, and its share of the stack it was solved in). Every model is made first, then each method runs on all of
    them (with ``record_errors`` False the first exception in that order is raised)."""
    if to_model is None:
        to_model = (True,) * len(names)
    rows: list[tuple[int, list[str], list[float], list[float], float,
                     list[tuple[str | None, str]]]] = []
    todo: list[tuple[int, str, TSModel, dict[str, Any]]] = []  # (row, where, model, design kw)
    for flat, values in points:
        t0 = time.perf_counter()
        n = len(fns)
        where, model, design_kw, failed = _model_at(make_model, names, values, to_model,
                                                    record_errors)
        if model is None:
            rows.append((flat, ["error"] * n, [math.nan] * n, [math.nan] * n,
                         time.perf_counter() - t0, [(None, failed)]))
            continue
        rows.append((flat, [""] * n, [math.nan] * n, [math.nan] * n, time.perf_counter() - t0,
                     []))
        todo.append((len(rows) - 1, where, model, design_kw))
    for m, (label, fn) in enumerate(zip(labels, fns, strict=True)):
        calls = [functools.partial(fn, model, **kw) for _, _, model, kw in todo]
        if len(calls) > 1:
            done = run_batched(calls, lockstep=True)  # bisections too, step by step
            answers = [(ok, res) for ok, res, _ in done]
            times = [t for _, _, t in done]
        else:
            answers, times = [], []
            for call in calls:
                t1 = time.perf_counter()
                try:
                    answers.append((True, call()))
                except Exception as exc:
                    answers.append((False, exc))
                times.append(time.perf_counter() - t1)
        for (r, where, _, _), (ok, res), t_call in zip(todo, answers, times, strict=True):
            row = rows[r]
            try:
                if not ok:
                    raise res
                status, solver_time = _judged(res, label, where)
            except Exception as exc:
                status, solver_time = "error", math.nan
                row[5].append((label, _recorded(exc, label, where, record_errors)))
            row[1][m] = status
            row[2][m] = solver_time
            row[3][m] = t_call
    return rows
