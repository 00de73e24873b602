"""Many calls, their solves stacked (issue 25): `run_batched`, `solve_stacked`.

A feasibility map calls one front end hundreds of times on models of one shape; each call
builds, solves and certifies one small program, and the built-in IPM's Python overhead per
iteration is most of a call. `run_batched(calls)` runs the calls together: each call runs in a
thread of its own up to its first `solve_problem`, where the pipeline builds the program in the
scaling the call would use and hands it over; once every call has arrived (or finished), the
programs that the built-in IPM would solve and that share one structure
(`tstoolbox.lmi.backends.ipm_batch.structure_key`) are solved as one stack
(`ipm_solve_batch`), and every call goes on with its own answer exactly as after its own solve:
the same certificate (each answer judged on its own, the Farkas check of an "infeasible"),
re-solves, retries in the answer's scaling and second opinions, one call at a time.

Nothing else changes: a call whose solver is not the built-in IPM (a named solver, tiny problems
on Clarabel, ``verbose=True``, solver settings the stack does not take), a program of more
than `STACK_MAX_VARS` variables (its Kronecker structure matters more than stacking), a
stack that would not fit in memory, a program of a
structure no other call shares, a later solve of the same call (a gain phase) unless
``lockstep=True``, or a stack that fails as a whole are solved alone, as without
`run_batched`. The verdicts are those of one call at a time: the stack runs the IPM's own rules
per problem (step lengths, stopping, iteration limits), and every answer is certified by the
same code.

**Lockstep** (``run_batched(calls, lockstep=True)``, what `feasibility_map` uses): every
`solve_problem` of a call joins a stack, not only its first. Calls that bisect — `optimize`
over γ, a decay rate, a disk radius, the gain phase — then advance together without any change
to the bisection code: each call runs to its k-th solve, the k-th solves are stacked, each call
takes its answer through its own certificate, tightening and bracket rule (`bisect_certified`)
to its next solve; a call whose bracket has closed returns and leaves the stack, so later steps
stack fewer programs. The brackets are those of one call at a time up to the stack's rounding
(the same rules; on the tests' Fang points the steps' values were equal bit for bit).

`solve_stacked(problems, options)` is the same without threads, for a caller that holds the
problems themselves (one `solve_problem` each: `tstoolbox.verify_many`).
"""

from __future__ import annotations

import contextvars
import dataclasses
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from ...errors import InvalidInputError, TSToolboxError
from ..backends import resolve
from ..backends.ipm_batch import ipm_solve_batch, structure_key
from ..backends.native import NativeBackend, ipm_solve_result
from .options import SolveOptions
from .pipeline import BATCH, Solution, _ranked, _Run, finish, first_scaling, solve_problem
from .problem import Problem
from .program import LMIProgram
from .scaling import StateScaling
from .threads import blas_single_thread

__all__ = ["BATCH_SETTINGS", "MAX_BATCH", "MAX_STACK", "STACK_MAX_VARS", "run_batched",
           "solve_stacked"]

#: Calls run (and solves stacked) together at most; more are run in rounds of this size.
MAX_BATCH = 256
#: `solve_stacked`: problems prepared and solved as one stack at most (the rest in further
#: stacks; no threads, so larger than `MAX_BATCH`).
MAX_STACK = 1024
#: Programs with more variables than this are solved alone: the stack takes the IPM's dense
#: path, as cheap as its Kronecker path only for small programs (``ipm.MERGE_MAX_VARS``).
STACK_MAX_VARS = 64
#: The IPM settings a stack takes (any other setting: that call is solved alone).
BATCH_SETTINGS = frozenset({"target", "gap_tol", "feas_tol", "infeasible_tol", "max_iter",
                            "early_stop", "time_limit"})


def _prepare(run: _Run, scaling: StateScaling | None) -> tuple[Any, LMIProgram] | None:
    """Build the run's first program in ``scaling`` (what its first attempt would build); the
    stack key, or None when this solve is not for a stack (then only the program is kept)."""
    d = run.d0 if scaling is None else scaling.apply(run.d0)
    prog = LMIProgram(t_cap=1.0)
    run.problem.build(prog, d)
    o = run.options
    n_rows = sum(lmi.size * (lmi.size + 1) // 2 for lmi in prog.lmis)
    max_block = max((lmi.size for lmi in prog.lmis), default=0)
    be, solver = resolve(o.backend, o.solver, n_rows=n_rows, max_block=max_block)
    settings = dict(o.solver_settings or {})
    if (not isinstance(be, NativeBackend) or solver != "ipm" or o.verbose
            or not set(settings) <= BATCH_SETTINGS or prog.n_vars + 2 > STACK_MAX_VARS):
        run.presolved = (scaling, prog, None)
        return None
    key = structure_key(prog)
    if key is None:
        run.presolved = (scaling, prog, None)
        return None
    return (key, tuple(sorted(settings.items()))), prog


def _solve_stacks(entries: Sequence[tuple[Any, _Run, LMIProgram, threading.Event | None]],
                  scalings: dict[int, StateScaling | None]) -> dict[int, float]:
    """Solve every group of ≥ 2 same-key entries as one stack; set each run's ``presolved``.
    Returns each stacked run's share of its stack's time (by ``id(run)``)."""
    groups: dict[Any, list[tuple[_Run, LMIProgram]]] = {}
    for key, run, prog, _ in entries:
        groups.setdefault(key, []).append((run, prog))
    shares: dict[int, float] = {}
    for (_, settings), items in groups.items():
        results = None
        t0 = time.perf_counter()
        if len(items) >= 2:
            try:
                results = ipm_solve_batch([p for _, p in items],
                                          y0s=[p.initial_vector() for _, p in items],
                                          **dict(settings))
            except Exception:
                results = None
        share = (time.perf_counter() - t0) / len(items)
        for k, (run, prog) in enumerate(items):
            res = None if results is None else ipm_solve_result(results[k], prog)
            run.presolved = (scalings[id(run)], prog, res)
            shares[id(run)] = share
    return shares


def run_batched(calls: Sequence[Callable[[], Any]], *, max_batch: int = MAX_BATCH,
                lockstep: bool = False) -> list[tuple[bool, Any, float]]:
    """Run ``calls`` with their first solves — with ``lockstep``, every solve — stacked
    (module docstring).

    Parameters
    ----------
    calls : sequence of callables
        Each ``call()`` runs one front end (or anything that calls `solve_problem`).
    max_batch : int
        Calls run together at most (the rest in further rounds).
    lockstep : bool
        False: only each call's first `solve_problem` joins a stack. True: every one does, so
        calls that solve again and again — a bisection over γ or a decay rate (`optimize`),
        a gain phase — advance in lockstep: all calls run to their k-th solve, those solves
        are stacked, each call goes on with its own answer to its next solve, and a call
        whose bisection has closed its bracket leaves (returns). Each step is judged by the
        unchanged code, one call at a time (its certificate, tightening, bracket rule).

    Returns
    -------
    list of (bool, object, float)
        Per call, in order: ``(True, its return value, seconds)`` or ``(False, the exception
        it raised, seconds)``; the seconds are the call's own (its code, and its share of
        the stacks it was solved in).

    Examples
    --------
    >>> import numpy as np
    >>> import tstoolbox as ts
    >>> def design(a):
    ...     m = ts.TSModel.from_vertices([[[a, 1.0], [0.0, -1.0]], [[a, 0.5], [0.2, -1.0]]],
    ...                                  [[[0.0], [1.0]], [[1.0], [1.0]]])
    ...     return lambda: ts.pdc_synthesis(m, relaxation="liu-zhang", objective="margin")
    >>> [ok and d.status for ok, d, _ in run_batched([design(a) for a in (0.5, 1.0, 2.0)])]
    ['feasible', 'feasible', 'feasible']
    """
    if not isinstance(lockstep, bool):
        raise InvalidInputError(f"lockstep must be True or False; received {lockstep!r}.")
    out: list[tuple[bool, Any, float]] = []
    with blas_single_thread():  # held here: the calls' own limits are then no-ops
        for start in range(0, len(calls), max_batch):
            out.extend(_round(list(calls[start: start + max_batch]), lockstep))
    return out


def _round(calls: list[Callable[[], Any]], lockstep: bool) -> list[tuple[bool, Any, float]]:
    """One round: the calls one after another up to their first solve (threads, but never
    two running at once: no contention for the interpreter) — a call whose solve is not for a
    stack goes on at once —, the stacks, then each stacked call in turn to its end or (with
    ``lockstep``) to its next solve, and again the stacks, until every call has returned."""
    results: list[tuple[bool, Any, float]] = [(False, None, 0.0)] * len(calls)
    spent = [0.0] * len(calls)  # each call's own seconds (waiting excluded)
    shared = [0.0] * len(calls)  # each call's shares of the stacks
    run_of: dict[int, int] = {}  # id(run) → call
    entries: list[tuple[Any, _Run, LMIProgram, threading.Event | None]] = []
    scalings: dict[int, StateScaling | None] = {}
    arrived = [threading.Event() for _ in calls]  # at a solve for a stack, or returned
    waiting: list[tuple[int, threading.Event]] = []  # (call, its go) at a stack, in order
    stopped = [False]  # the round is being wound up: every further solve alone

    contexts = [contextvars.copy_context() for _ in calls]  # each call in the caller's context

    def body(i: int) -> None:
        t_on = [time.perf_counter()]

        def join(run: _Run, scaling: StateScaling | None) -> None:
            run_of[id(run)] = i
            if stopped[0]:
                return
            try:
                ready = _prepare(run, scaling)
            except Exception:
                ready = None
            if ready is None:
                return  # not for a stack: the call goes on at once (in cache)
            key, prog = ready
            go = threading.Event()
            scalings[id(run)] = scaling
            entries.append((key, run, prog, go))
            waiting.append((i, go))
            spent[i] += time.perf_counter() - t_on[0]
            arrived[i].set()
            go.wait()
            t_on[0] = time.perf_counter()

        BATCH.join = join
        BATCH.lockstep = lockstep
        try:
            value: tuple[bool, Any] = (True, contexts[i].run(calls[i]))
        except BaseException as exc:
            value = (False, exc)
        finally:
            BATCH.join = None
            BATCH.lockstep = False
        spent[i] += time.perf_counter() - t_on[0]
        results[i] = (*value, spent[i])
        arrived[i].set()

    threads = [threading.Thread(target=body, args=(i,), daemon=True) for i in range(len(calls))]
    for i, th in enumerate(threads):
        th.start()
        arrived[i].wait()  # at its first solve, or returned
    pending: list[tuple[int, threading.Event]] = []  # this step's calls not yet released
    try:
        while waiting:
            step = list(entries)
            pending[:] = waiting
            entries.clear()
            waiting.clear()
            shares = _solve_stacks(step, scalings)
            for rid, share in shares.items():
                shared[run_of[rid]] += share
            while pending:  # each in turn to its end, or to its next solve (lockstep)
                i, go = pending.pop(0)
                arrived[i].clear()
                go.set()
                arrived[i].wait()
    finally:
        stopped[0] = True
        for _, go in pending + waiting:  # only after an error: each call on alone
            go.set()
        for th in threads:
            th.join()
    return [(ok, value, t + shared[i]) for i, (ok, value, t) in enumerate(results)]


def solve_stacked(problems: Sequence[Problem], options: SolveOptions, *,
                  max_stack: int = MAX_STACK) -> list[Solution]:
    """`solve_problem` for each of ``problems``, their first solves stacked — without threads.

    For a caller that holds the problems themselves (one `solve_problem` each, e.g.
    `tstoolbox.verify_many`): each problem's first attempt is scaled and built as
    `solve_problem` would (`first_scaling`), the programs the built-in IPM would solve and that
    share a structure are solved as one stack (`ipm_solve_batch`, as in `run_batched`), and
    each problem then goes on alone (`finish`): its own certificate — margin rule, Farkas check
    of an "infeasible", final check in the original coordinates —, re-solves, the retry in
    its answer's scaling. A program the stack does not take (module docstring) is solved alone.

    The stack is the built-in IPM: with ``options.solver == "auto"`` the problems are solved
    with ``solver="ipm"`` (the automatic choice would give the tiniest ones to Clarabel, which
    has no stack), and an answer still "inaccurate" is then solved once more by
    ``solve_problem(problem, options)`` — the automatic path with its second opinion — and
    the better-ranked verdict is kept (feasible > infeasible > inaccurate, ties to the stack's;
    both are judged by the same rules). With ``solver="ipm"`` each solution is the one of
    ``solve_problem(problem, options)`` up to the stack's rounding (its dense Schur path
    against the single IPM's Kronecker path: the same rules and iteration counts, iterates
    equal to rounding). Any other solver or back end: ``solve_problem`` one at a time.

    Parameters
    ----------
    problems : sequence of Problem
    options : SolveOptions
        One set for all problems.
    max_stack : int
        Problems prepared and stacked together at most.

    Returns
    -------
    list of Solution
        One per problem, in order; each certificate's times are its own (its share of the
        stack included, waiting excluded).
    """
    auto = options.solver == "auto"
    be = None
    if options.solver in ("auto", "ipm"):
        try:
            be, _ = resolve(options.backend, "ipm")
        except TSToolboxError:  # a back end without the IPM: no stack
            be = None
    if not isinstance(be, NativeBackend):
        return [solve_problem(p, options) for p in problems]
    o = options.replace(solver="ipm") if auto else options
    out: list[Solution] = []
    with blas_single_thread():
        for start in range(0, len(problems), max_stack):
            out.extend(_stacked(list(problems[start: start + max_stack]), o))
        if auto:
            out = [sol if sol.status != "inaccurate" else _second_path(p, sol, options)
                   for p, sol in zip(problems, out, strict=True)]
    return out


def _stacked(problems: list[Problem], o: SolveOptions) -> list[Solution]:
    """One stack of `solve_stacked`: prepare every run, solve the stacks, finish each run."""
    runs: list[tuple[_Run, StateScaling | None, float]] = []
    entries: list[tuple[Any, _Run, LMIProgram, threading.Event | None]] = []
    scalings: dict[int, StateScaling | None] = {}
    for problem in problems:
        t0 = time.perf_counter()
        run = _Run(problem, o, t0)
        scaling = first_scaling(run)
        ready = _prepare(run, scaling)
        if ready is not None:
            scalings[id(run)] = scaling
            entries.append((ready[0], run, ready[1], None))
        runs.append((run, scaling, time.perf_counter() - t0))
    shares = _solve_stacks(entries, scalings)
    out = []
    for run, scaling, own in runs:
        run.t_start = time.perf_counter() - own - shares.get(id(run), 0.0)
        out.append(finish(run, scaling))
    return out


def _second_path(problem: Problem, sol: Solution, options: SolveOptions) -> Solution:
    """An "inaccurate" stacked answer against ``solve_problem(problem, options)`` (automatic
    solver, second opinion): the better-ranked solution, ties to the stack's."""
    other = solve_problem(problem, options)
    if _ranked(sol, other)[0] is sol:
        return sol
    c1, c2 = sol.certificate, other.certificate
    note = (f"(Solved in a stack of same-structure problems by {c1.solver}: {c1.status} with "
            f"margin {c1.margin:.2e}; solved again alone with solver='auto': {c2.status} with "
            f"margin {c2.margin:.2e}, kept; solver times summed.)")
    cert = dataclasses.replace(c2, solver_time=c1.solver_time + c2.solver_time,
                               build_time=c1.build_time + c2.build_time,
                               total_time=c1.total_time + c2.total_time,
                               message=f"{c2.message} {note}")
    return dataclasses.replace(other, certificate=cert)
