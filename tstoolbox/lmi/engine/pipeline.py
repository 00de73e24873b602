"""The one pipeline every LMI result goes through.

``solve_problem(problem, options)``:

1. **scale** — for problems that declare the laws, choose input and time units (powers of ten
   from the data norms, [choose_unit_scaling][tstoolbox.lmi.engine.scaling.choose_unit_scaling]),
   then a diagonal state scaling ([choose_scaling][tstoolbox.lmi.engine.scaling.choose_scaling]) on
   those data — times the size of the states the problem speaks of (``problem.state_size``:
   ``|x0|`` for an x0 set, so that ``X̃ ~ 1``) — and apply them to the problem's data;
2. **build** — ``problem.build(prog, scaled_data)``;
3. **solve** — the back end and solver from ``options`` ([resolve][tstoolbox.lmi.backends.resolve]),
   BLAS pinned to one thread;
4. **judge** — every LMI rebuilt in numpy at the returned values, the margin rule, the Farkas
   check of infeasibility claims ([verdict][tstoolbox.lmi.engine.certificate.verdict]);
5. **re-solve once for relative margin** when the only failures are strict LMIs that are
   negative definite but short of the *relative* margin;
6. **invert** the scaling by each variable's declared law, **read back** the user's results
   and run the **final check in the original coordinates**: the problem rebuilt from the
   original data at the values rebuilt from what the user receives
   (``problem.check_values``), Jacobi-equilibrated; failing it turns "feasible" into
   "inaccurate";
7. with ``scaling="auto"``, when the answer is marginal or "inaccurate", **retry once** in
   the scaling of the answer's own Lyapunov matrix and keep the better-ranked certificate
   (an "infeasible" is not retried: its Farkas bound holds in every scaling, see
   `DualCheck`);
8. with ``solver="auto"``, an answer still "inaccurate" gets **one second opinion** from
   another solver (`SECOND_OPINION`: CVXOPT, whose dual matrices were the most accurate
   Farkas certificates in our measurements; the built-in IPM when CVXOPT gave the first
   answer), and the better-ranked verdict is kept (feasible > infeasible > inaccurate; both
   are judged by the same rules, so either verdict is proven). A solver you name is used alone;
9. with ``scaling="auto"``, an answer still "inaccurate" is solved **once more in equivariant
   coordinates** (`equivariant_scaling`: balanced states in the size of x0, input and time
   units chosen there; the problem states its normalizations in them, ``StateData.
   solved_frame``), the same solved problem in every unit of each state, of the inputs and of
   time (issue "units"); the better-ranked verdict is kept.

No front end handles scaling, certificates or timing itself. Under
[run_batched][tstoolbox.lmi.engine.batch.run_batched] the solve of step 3 of a call's first
attempt may come from a stack of same-structure programs (issue 25); steps 4–8 are the same.

Examples
--------
>>> import numpy as np
>>> import tstoolbox as ts
>>> from tstoolbox.lmi.engine.pipeline import solve_problem
>>> from tstoolbox.lmi.problems.stability import QuadraticStabilityProblem
>>> m = ts.TSModel.from_vertices([[[0.5, 0.2], [0.0, 0.4]]], np.zeros((2, 1)), dt=0.1)
>>> sol = solve_problem(QuadraticStabilityProblem(m, None), ts.SolveOptions())
>>> sol.certificate.status, sorted(sol.values)
('feasible', ['X'])
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from ...errors import TSToolboxError
from ..backends import resolve
from .certificate import (
    Certificate,
    CheckPlan,
    LMICheck,
    check_program,
    solver_advice,
    verdict,
)
from .options import SolveOptions
from .problem import Problem, StateData
from .program import Aff, KronAff, LMIProgram
from .results import region_note, validity_note
from .scaling import (
    StateScaling,
    balanced_states,
    choose_scaling,
    choose_unit_scaling,
    lyapunov_hint,
    riccati_hint,
    scaling_from_values,
)
from .threads import blas_single_thread

__all__ = ["Solution", "blas_single_thread", "solve_problem"]

#: An answer is "comfortable" (no re-solve in its own scaling) at this multiple of the margin.
COMFORTABLE = 100.0
#: The re-solve for relative margin floors the per-LMI weights here (relative to the largest
#: strict LMI: the weights are each strict LMI's scale over the largest strict scale).
MIN_WEIGHT = 1e-6
_RANK = {"feasible": 2, "infeasible": 1, "inaccurate": 0}
#: Solvers asked for a second opinion on an "inaccurate" answer (``solver="auto"`` only), in
#: order of preference; the first that is installed and did not give the first answer is used.
SECOND_OPINION = ("cvxopt", "ipm")
#: Factor on the normalizations (default bounds) of an inhomogeneous problem for the one
#: re-solve after an "inaccurate" answer that touches one of them.
WIDEN = 1e3
WHAT_TO_DO = "What to do: docs/verdicts.md."


@dataclass(frozen=True, repr=False)
class Solution:
    """A checked answer: the certificate, the decision matrices and the read-back results.

    Attributes
    ----------
    certificate : Certificate
    values : mapping
        Decision matrices by name, in the original coordinates (read-only arrays).
    outputs : mapping
        What ``problem.read_back`` returned (gains, γ, …).
    scaling : StateScaling or None
        The states/inputs/time reduction of the solve whose answer this is.
    """

    certificate: Certificate
    values: Mapping[str, np.ndarray]
    outputs: Mapping[str, Any]
    #: The reduction the kept answer was solved in (None: as built); its LMIs
    #: (``certificate.lmis``) were judged in those coordinates.
    scaling: StateScaling | None = None

    @property
    def status(self) -> str:
        """``certificate.status``."""
        return self.certificate.status

    def feasible_outputs(self, names: tuple[str, ...]) -> dict[str, np.ndarray | None]:
        """The outputs ``names`` as read-only array copies; every one None unless feasible."""
        out: dict[str, np.ndarray | None] = dict.fromkeys(names)
        if self.status == "feasible":
            for k in out:
                v = np.array(self.outputs[k])
                v.setflags(write=False)
                out[k] = v
        return out

    def __repr__(self) -> str:
        return (f"Solution(status={self.status!r}, problem={self.certificate.problem!r}, "
                f"values={sorted(self.values)}, outputs={sorted(self.outputs)})")


def _hint(problem: Problem, d: StateData) -> np.ndarray | None:
    try:
        h = problem.scaling_hint(d)
        if h is None:
            if np.any(d.B):
                h = riccati_hint(d.A[0], d.B[0], d.is_discrete)
            else:
                h = lyapunov_hint(d.A[0], d.is_discrete)
        return None if h is None else np.asarray(h, dtype=float)
    except (np.linalg.LinAlgError, ValueError, ArithmeticError):
        return None  # no scaling; the problem is still solved


class _Run:
    """One call of `solve_problem`: the original program is built once and shared."""

    def __init__(self, problem: Problem, options: SolveOptions, t_start: float) -> None:
        self.problem = problem
        self.options = options
        self.t_start = t_start
        self.d0 = problem.data()
        self._original: LMIProgram | None = None
        #: (scaling, program built in it, its solve or None) prepared outside the run — by a
        #: batched solve (`tstoolbox.lmi.engine.batch`) — for the run's first attempt
        self.presolved: tuple[StateScaling | None, LMIProgram, Any] | None = None

    def original_program(self) -> LMIProgram:
        if self._original is None:
            prog = LMIProgram(t_cap=1.0)
            self.problem.build(prog, self.d0)
            self._original = prog
        return self._original

    # ------------------------------------------------------------------ one scaling
    def attempt(self, scaling: StateScaling | None, options: SolveOptions | None = None) -> Solution:
        """One solve in ``scaling``; ``options`` overrides the run's (a second opinion's solver;
        the margin rule stays the run's). An "inaccurate" answer of an inhomogeneous problem
        that touches one of its normalizations (default bounds) is solved once more with
        them widened `WIDEN`-fold (`_widen`); the better-ranked answer is kept."""
        sol = self.attempt_once(scaling, options)
        c = sol.certificate
        if (c.status != "inaccurate" or getattr(self.problem, "homogeneous", True)
                or not _touches_normalization(c)):
            return sol
        wide = self.attempt_once(scaling, options, widen=WIDEN)
        keep, drop = _ranked(sol, wide)
        return _merge_times(
            keep, drop, self.t_start,
            f"(Re-solved once with the default bounds widened {WIDEN:g}-fold after an "
            f"'inaccurate' answer that touched one: now {wide.certificate.status} with margin "
            f"{wide.certificate.margin:.2e}; the better-ranked verdict is kept, solver times "
            "summed.)")

    def attempt_once(self, scaling: StateScaling | None, options: SolveOptions | None = None,
                     widen: float = 1.0) -> Solution:
        """`attempt` without the widened re-solve (``widen``: the factor on the
        normalizations)."""
        t0 = time.perf_counter()
        pre, self.presolved = self.presolved, None
        if pre is not None and (pre[0] is not scaling or widen != 1.0 or options is not None):
            pre = None  # prepared for another attempt: not this one
        if pre is not None:
            prog = pre[1]
        else:
            d = self.d0 if scaling is None else scaling.apply(self.d0)
            prog = LMIProgram(t_cap=1.0)
            self.problem.build(prog, d)
        if widen != 1.0:
            _widen(prog, widen)
        elif scaling is None:
            self._original = prog
        build = time.perf_counter() - t0
        n_rows = sum(lmi.size * (lmi.size + 1) // 2 for lmi in prog.lmis)
        max_block = max((lmi.size for lmi in prog.lmis), default=0)
        o = self.options if options is None else options
        be, solver = resolve(o.backend, o.solver, n_rows=n_rows, max_block=max_block)
        settings = None if o.solver_settings is None else dict(o.solver_settings)
        if settings:  # against the solver "auto" picked here, before the solve
            be.check_settings(solver, settings)
        with blas_single_thread():
            if pre is not None and pre[2] is not None:
                res = pre[2]  # solved in a stack with others (same solver and settings)
            else:
                res = be.solve(prog, solver, verbose=o.verbose, settings=settings)
            res = dataclasses.replace(res, build_time=res.build_time + build)
            sol = self.certify(prog, res, scaling)
            weights = _relative_weights(sol.certificate)
            if weights is None:
                return sol
            prog.set_margin_weights(weights)
            try:
                res2 = be.solve(prog, solver, verbose=o.verbose, settings=settings)
            finally:
                prog.set_margin_weights(np.ones(len(prog.lmis)))
            sol2 = self.certify(prog, res2, scaling)
        c1, c2 = sol.certificate, sol2.certificate
        better = c2.status == "feasible" or (c2.status == "inaccurate" and c2.margin > c1.margin)
        keep = sol2 if better else sol
        return _merge_times(
            keep, sol2 if keep is sol else sol, self.t_start,
            f"(Re-solved once maximizing the relative margin after an 'inaccurate' answer with "
            f"margin {c1.margin:.2e}: now {c2.status} with margin {c2.margin:.2e}; solver "
            "times summed.)")

    # ------------------------------------------------------------------ the certificate
    def certify(self, prog: LMIProgram, res: Any, scaling: StateScaling | None) -> Solution:
        o, problem = self.options, self.problem
        plan = CheckPlan()  # the two checks below: one program when the solve is unscaled
        v = verdict(prog, res, o.margin, plan)
        status, msg = v.status, v.message
        values: dict[str, np.ndarray] = {} if res.y is None else prog.values(res.y)
        if values and scaling is not None:
            values = scaling.invert(values, prog)
        outputs: dict[str, Any] = {}
        if values:
            try:
                outputs = dict(problem.read_back(values, self.d0))
            except np.linalg.LinAlgError:
                outputs = {}
        original_checks: tuple[LMICheck, ...] = ()
        original_margin = float("nan")
        # the final check can only turn "feasible" into "inaccurate"; after a checked Farkas
        # certificate it would only describe the solver's (failing) point, so it is not made
        # (issue 25: a fifth of an infeasible small problem's call, most points of a map)
        if values and status != "infeasible":
            oprog = self.original_program()
            try:
                y0 = oprog.vector(problem.check_values(values, outputs))
                ok_y = bool(np.all(np.isfinite(y0)))
            except (np.linalg.LinAlgError, KeyError, ValueError):
                ok_y = False
            if ok_y:
                original_checks, original_margin = check_program(
                    oprog, y0, o.margin, equilibrate=True, plan=plan)
            if status == "feasible" and not (ok_y and all(c.satisfied for c in original_checks)):
                status = "inaccurate"
                bad = [c for c in original_checks if not c.satisfied]
                msg = (
                    "The solved problem passes the margin rule, but the final check in the "
                    "original coordinates (LMIs rebuilt from the model and what you receive) fails"
                    + (f": {len(bad)} LMI(s), worst "
                       f"{max(bad, key=lambda c: c.violation / c.scale)!r}" if bad
                       else " (no finite values)")
                    + " — the mapping back from the solved problem is wrong or too inaccurate. "
                    + solver_advice(res.solver)
                )
        within = _bounds_used(problem, prog, v.dual) if status == "infeasible" else ()
        if within:
            msg = (f"Infeasible within {'; '.join(within)}: the Farkas proof uses these bounds "
                   "you asked for, so it covers the conditions with them and says nothing "
                   f"about decision matrices outside them. {msg}")
        notes = problem.notes()
        region_note = getattr(problem, "region_note", "")
        if region_note:
            msg = f"{msg} {region_note}"
        if status != "feasible":
            msg = f"{msg} {WHAT_TO_DO}"
        X, P = problem.lyapunov(values) if values else (None, None)
        if status != "feasible":
            P = None
        K = outputs.get("K")
        K = None if K is None else np.array(K, dtype=float)
        for arr in (X, P, K, *values.values()):
            if isinstance(arr, np.ndarray):
                arr.setflags(write=False)
        description = problem.description()
        if notes:
            description = f"{description}; {'; '.join(notes)}"
        if scaling is not None:
            description = f"{description}; {scaling.describe()}"
        cert = Certificate(
            status=status,
            problem=problem.name,
            conditions=problem.conditions,
            description=description + ("" if description.endswith(".") else "."),
            region=problem.region,
            X=X,
            P=P,
            K=K,
            variables=MappingProxyType(values),
            solver=res.solver,
            solver_status=res.raw_status,
            solver_time=res.solver_time,
            build_time=res.build_time,
            total_time=time.perf_counter() - self.t_start,
            margin=v.margin,
            required_margin=o.margin,
            t=res.t,
            lmis=v.checks,
            message=msg,
            dual=v.dual,
            # "dt": the time domain of the model certified (a domain of attraction needs it)
            extra=MappingProxyType({"where": _where(self.d0.model, problem, status),
                                    "dt": self.d0.model.dt, **problem.extra(),
                                    **({"within": within} if within else {})}),
            original_margin=original_margin,
            original_lmis=original_checks,
        )
        return Solution(cert, MappingProxyType(values), MappingProxyType(outputs), scaling)


def _where(model: Any, problem: Any, status: str) -> str:
    """Where the certificate holds; for a feasible one also what its region does not say."""
    where = validity_note(model, getattr(problem, "combos", None))
    extra = problem.where_note() if isinstance(problem, Problem) else ""
    if extra:
        where = f"{where} {extra}"
    note = region_note(getattr(problem, "region", None), model.is_discrete) if (
        status == "feasible") else ""
    return f"{note} {where}" if note else where


def _bounds_used(problem: Problem, prog: LMIProgram, dual: Any) -> tuple[str, ...]:
    """The user-given bounds an "infeasible" proof rests on, in words (issue 30).

    ``problem.user_bounds`` (optional) maps LMI names to the bound they state (a given
    ``m_bound``, ``max_gain``); the certificate's `DualCheck.used` lists the non-strict LMIs
    whose duals it uses. Default bounds are "normalization" LMIs and never appear here: their
    duals are no part of any Farkas proof.
    """
    names: dict[str, str] = getattr(problem, "user_bounds", None) or {}
    if dual is None or not names:
        return ()
    out: list[str] = []
    for k in dual.used:
        text = names.get(prog.lmis[k].name)
        if text is not None and text not in out:
            out.append(text)
    return tuple(out)


def _touches_normalization(cert: Certificate) -> bool:
    """Whether the answer lies on a normalization (``λ_max ≥ −10⁻³ · scale``): a default bound
    that may be what stands between it and a solution."""
    return any(c.kind == "normalization" and c.relative >= -1e-3 for c in cert.lmis)


def _widen(prog: LMIProgram, factor: float) -> None:
    """Multiply the constant of every normalization LMI with a negative semidefinite constant
    by ``factor ≥ 1`` (``X ⪯ x̄ I → X ⪯ f x̄ I``, ``‖M‖ ≤ m̄ → ‖M‖ ≤ f m̄``): the feasible set of
    the solve grows; nothing that is judged changes (normalizations are neither required by
    "feasible" nor part of a Farkas proof)."""
    for lmi in prog.lmis:
        if lmi.kind != "normalization":
            continue
        e = lmi.expr
        c = np.asarray(e.const, dtype=float)
        if c.size and np.linalg.eigvalsh(0.5 * (c + c.T))[-1] <= 0:
            lmi.expr = (KronAff(factor * c, e.factors) if isinstance(e, KronAff)
                        else Aff(factor * c, e.terms))
    prog._sf.clear()


def _relative_weights(cert: Certificate) -> np.ndarray | None:
    """Per-LMI margin weights for the relative-margin re-solve, or None when it cannot help.

    Only for an "inaccurate" verdict whose failing LMIs are all strict and negative definite
    (``λ_max < 0``): the answer is a solution, just not by the required relative margin.
    """
    if cert.status != "inaccurate" or not cert.lmis:
        return None
    bad = [c for c in cert.lmis if not c.satisfied]
    if not bad:  # the final check in the original coordinates failed: not a margin problem
        return None
    if any(c.kind != "strict" or not c.max_eig < 0 for c in bad):
        return None
    sc = np.array([c.scale for c in cert.lmis])
    strict = np.array([c.kind == "strict" for c in cert.lmis])
    # relative to the largest *strict* LMI: only strict LMIs carry the margin, and a
    # normalization far larger than them (a default bound) must not push every strict weight
    # to the floor, where t <= t_cap caps the relative margin below the rule's
    return np.clip(sc / sc[strict].max(), MIN_WEIGHT, 1.0)


def _merge_times(keep: Solution, other: Solution, t_start: float, note: str) -> Solution:
    k, o = keep.certificate, other.certificate
    cert = dataclasses.replace(
        k,
        solver_time=k.solver_time + o.solver_time,
        build_time=k.build_time + o.build_time,
        total_time=time.perf_counter() - t_start,
        message=f"{k.message} {note}",
    )
    return dataclasses.replace(keep, certificate=cert)


def solve_problem(problem: Problem, options: SolveOptions | None = None, *,
                  t_start: float | None = None) -> Solution:
    """Scale, build, solve, check and read back one LMI problem (see the module docstring).

    Parameters
    ----------
    problem : Problem
        The theorem instance (validated inputs).
    options : SolveOptions, optional
    t_start : float, optional
        ``time.perf_counter()`` at the start of the front end (for ``total_time``).

    Returns
    -------
    Solution
    """
    t0 = time.perf_counter() if t_start is None else t_start
    o = options if options is not None else SolveOptions()
    run = _Run(problem, o, t0)
    with blas_single_thread():  # the hint and the checks too (small dense LAPACK calls)
        join = getattr(BATCH, "join", None)
        if join is None:
            sol, scaling = _solve_scaled(run, problem, o, t0)
            sol = _second_opinion(run, sol, scaling, t0)
            return _retry_equivariant(run, problem, sol, scaling, t0)[0]
        # a solve of a call run by `batch.run_batched`: its first attempt solved in a stack
        BATCH.join = None
        try:
            scaling = first_scaling(run)
            join(run, scaling)
            return finish(run, scaling)
        finally:
            if getattr(BATCH, "lockstep", False):
                BATCH.join = join  # the call's next solve joins the next stack


def finish(run: _Run, scaling: StateScaling | None) -> Solution:
    """Steps 3–9 of a run whose first attempt is in ``scaling`` (`first_scaling`); its solve
    may have been prepared outside (``run.presolved``, a stack: `tstoolbox.lmi.engine.batch`)."""
    sol, scaling = _after_first_scaling(run, run.problem, run.options, scaling, run.t_start)
    sol = _second_opinion(run, sol, scaling, run.t_start)
    return _retry_equivariant(run, run.problem, sol, scaling, run.t_start)[0]


#: Per thread: ``join(run, scaling)`` for the next `solve_problem` of a call that
#: `tstoolbox.lmi.engine.batch.run_batched` runs (unset elsewhere: every solve alone), and
#: ``lockstep``: whether every later solve of the call joins too (else only the first).
BATCH = threading.local()


def _ranked(first: Solution, second: Solution) -> tuple[Solution, Solution]:
    """(kept, dropped): the better-ranked verdict (feasible > infeasible > inaccurate), at equal
    rank the larger achieved margin, ties to ``first``. A verdict backed by numbers beats
    "inaccurate". (A checked "infeasible" and a "feasible" exclude each other — the Farkas
    bound holds in every scaling — so they never compete.)"""
    c1, c2 = first.certificate, second.certificate
    better = _RANK[c2.status] > _RANK[c1.status] or (
        c2.status == c1.status and c2.margin > c1.margin)
    return (second, first) if better else (first, second)


def _second_opinion(run: _Run, sol: Solution, scaling: StateScaling | None, t0: float) -> Solution:
    """Step 8 of the module docstring: one other solver on an "inaccurate" automatic answer."""
    o, c = run.options, sol.certificate
    if c.status != "inaccurate" or o.solver != "auto":
        return sol
    used = c.solver.rsplit("/", 1)[-1]
    for name in SECOND_OPINION:
        if name == used:
            continue
        try:
            o2 = o.replace(solver=name)
        except TSToolboxError:  # not installed, or not offered by this back end
            continue
        try:
            other = run.attempt(scaling, o2)
            if isinstance(o.scaling, str) and o.scaling == "auto":
                # the other solver's answer gets the same retry in its own scaling (a badly
                # scaled model: in the data's scaling no solver passed, in the scaling of the
                # second solver's first answer it did — the first solver's answer gave none)
                other, _ = _retry_in_own_scaling(run, run.problem, other, scaling, t0, o2)
        except TSToolboxError:
            return sol
        c2 = other.certificate
        keep, drop = _ranked(sol, other)
        return _merge_times(
            keep, drop, t0,
            f"(Second opinion after an 'inaccurate' answer from {c.solver}: {c2.solver} says "
            f"{c2.status} with margin {c2.margin:.2e}; the better-ranked verdict is kept, solver "
            "times summed.)")
    return sol


def _sized(state: StateScaling | None, problem: Problem, n: int) -> StateScaling | None:
    """``state`` times the size of the states the problem speaks of (``problem.state_size``,
    e.g. ``|x0|`` for an x0 set: ``X ~ |x0|²``), so that the solve sees ``X̃ ~ 1`` whatever the
    units of x0 (issue 30: an x0 ball of radius 10⁶ put ``X ⪰ 10¹² I`` next to LMIs of unit
    size, and the solver failed). The scaling is a congruence of every LMI like any other
    state scaling (``x = T x̃``, here ``T = |x0| · diag(t)``); None/1: unchanged."""
    size = float(getattr(problem, "state_size", 1.0) or 1.0)
    if size == 1.0 or not (np.isfinite(size) and size > 0):
        return state
    t = np.ones(n) if state is None or state.state is None else np.asarray(state.state)
    base = StateScaling(None) if state is None else state
    return dataclasses.replace(base, state=t * size)


def _state_size(problem: Problem, d0: StateData, t: np.ndarray) -> float:
    """The size of the states the problem speaks of in the states ``x = diag(t) x̃``
    (``problem.state_size_in``; 1 when it is not finite and positive)."""
    size = float(problem.state_size_in(d0.scaled(np.asarray(t, dtype=float))) or 1.0)
    return size if np.isfinite(size) and size > 0 else 1.0


def equivariant_scaling(problem: Problem, d0: StateData) -> StateScaling:
    """Coordinates chosen *equivariantly*: a change of the units of any state, of the inputs
    or of time gives the same solved problem, to rounding (issue "units").

    1. the balanced states of the model (`balanced_states`: Osborne, equivariant — unlike
       LAPACK ``gebal``, which stops at a factor 2 and counts the diagonal) in the size of
       the states the problem speaks of, measured there (``problem.state_size_in``);
    2. input and time units (`choose_unit_scaling`, every power of ten: no `DECADES`
       threshold) chosen on the data in those states — in
       the user's states ``B`` carries the units of x (a state in units 10⁻³: an input scale
       10⁴, which left the input bound's ``μ² S⁻²`` at 10⁻⁶ next to ``X̃ ~ 10⁻²``);
    3. the state scaling of the hint (`choose_scaling`; the ``Q = I``, ``R = I`` of the
       Riccati hint are units-free in these data) composed with the balancing, and sized
       again in its own states.

    The result is marked ``equivariant``: a problem states its normalizations in it
    (``StateData.solved_frame``). A congruence like every state scaling, so any verdict in it
    is a verdict on the problem.
    """
    bal = balanced_states(d0.A, d0.B)
    t0 = bal * _state_size(problem, d0, bal)
    dt = d0.scaled(t0)
    # no threshold (least=0): units off by a power of ten give exactly the shifted units
    base = choose_unit_scaling(dt, inputs=problem.input_scalable, time=problem.time_scalable,
                               least=0)
    d1 = dt if base is None else base.apply(dt)
    hint = _hint(problem, d1)
    own = None if hint is None else choose_scaling("auto", d1, hint)
    t = bal * (1.0 if own is None or own.state is None else own.state)
    t = t / float(np.exp(np.mean(np.log(t))))
    t = t * _state_size(problem, d0, t)
    return StateScaling(t, None if base is None else base.inputs,
                        1.0 if base is None else base.time, equivariant=True)


def _solve_scaled(run: _Run, problem: Problem, o: SolveOptions,
                  t0: float) -> tuple[Solution, StateScaling | None]:
    """Steps 1–7: the scaled solve and, when marginal, the retry in the answer's scaling."""
    scaling = first_scaling(run)
    return _after_first_scaling(run, problem, run.options, scaling, t0)


def first_scaling(run: _Run) -> StateScaling | None:
    """Step 1: the scaling of a run's first attempt (sets ``run.options.scaling`` to None for a
    problem that is not scalable)."""
    problem, o = run.problem, run.options
    # input and time units first (canonical powers of ten from the data norms), then the
    # state scaling chosen on those data; scaling=None/False solves the problem as built
    base = None
    if o.scaling is not None and o.scaling is not False:
        base = choose_unit_scaling(run.d0, inputs=problem.input_scalable,
                                   time=problem.time_scalable)
    if not problem.scalable and o.scaling is not None and o.scaling is not False:
        o = o.replace(scaling=None)
        run.options = o
    d1 = run.d0 if base is None else base.apply(run.d0)
    hint = _hint(problem, d1) if isinstance(o.scaling, str) else None
    state = choose_scaling(o.scaling, d1, hint)
    if isinstance(o.scaling, str):
        state = _sized(state, problem, run.d0.n)
    return state if base is None else base.with_state(state)


def _after_first_scaling(run: _Run, problem: Problem, o: SolveOptions,
                         scaling: StateScaling | None,
                         t0: float) -> tuple[Solution, StateScaling | None]:
    first = run.attempt(scaling)
    if not (isinstance(o.scaling, str) and o.scaling == "auto"):
        return first, scaling
    return _retry_in_own_scaling(run, problem, first, scaling, t0)


def _retry_equivariant(run: _Run, problem: Problem, sol: Solution,
                       scaling: StateScaling | None,
                       t0: float) -> tuple[Solution, StateScaling | None]:
    """Step 9: with ``scaling="auto"``, an answer still "inaccurate" (after the second
    opinion) is solved once more in the equivariant coordinates (`equivariant_scaling`),
    where the solved problem — normalizations included — is the same for every unit of each
    state, of the inputs and of time; the better-ranked answer is kept (issue "units": the
    first attempts' coordinates and the user-frame normalizations depend on the units, and
    with one state in units 10⁻⁶ an x0 design came back "inaccurate" where in SI units it was
    feasible). Last, so that every answer the earlier steps settle stays as it was."""
    o = run.options
    if (sol.certificate.status != "inaccurate" or not problem.scalable
            or not (isinstance(o.scaling, str) and o.scaling == "auto")):
        return sol, scaling
    try:  # a retry: whatever goes wrong in it leaves the answer as it was
        eq = equivariant_scaling(problem, run.d0)
        second = run.attempt(eq)
    except (TSToolboxError, np.linalg.LinAlgError, ValueError, ArithmeticError):
        return sol, scaling
    c, c2 = sol.certificate, second.certificate
    keep, other = _ranked(sol, second)
    return _merge_times(
        keep, other, t0,
        f"(Re-solved once in the equivariant coordinates (balanced states; the same problem "
        f"in every unit) after an 'inaccurate' answer with margin {c.margin:.2e}: now "
        f"{c2.status} with margin {c2.margin:.2e}.)"), (eq if keep is second else scaling)


def _retry_in_own_scaling(run: _Run, problem: Problem, first: Solution,
                          scaling: StateScaling | None, t0: float,
                          options: SolveOptions | None = None,
                          ) -> tuple[Solution, StateScaling | None]:
    """Step 7: a marginal or "inaccurate" answer solved once more in the scaling of its own
    Lyapunov matrix (same input/time units), with ``options`` (None: the run's)."""
    o = run.options
    c = first.certificate
    if c.status == "feasible" and c.margin >= COMFORTABLE * o.margin:
        return first, scaling
    if c.status == "infeasible":
        return first, scaling  # its Farkas bound holds in every scaling: nothing to retry
    if not first.values:
        return first, scaling
    sc2 = _sized(scaling_from_values(first.values, run.original_program()), problem,
                 run.d0.n)
    if sc2 is None:
        return first, scaling
    if scaling is not None:
        sc2 = scaling.with_state(sc2)
    second = run.attempt(sc2, options)
    c2 = second.certificate
    keep, other = _ranked(first, second)
    return _merge_times(
        keep, other, t0,
        f"(Re-solved once in the scaling of the first answer's Lyapunov matrix: {c.status} with "
        f"margin {c.margin:.2e} → {c2.status} with margin {c2.margin:.2e}.)"), (
        sc2 if keep is second else scaling)
