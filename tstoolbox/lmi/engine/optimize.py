"""One certified routine for a theorem's scalar objective (γ, a cost bound λ, a domain size s, α).

A [Problem][tstoolbox.lmi.engine.problem.Problem] whose theorem has a scalar to optimize
declares it in ``objective()``: an [Objective][tstoolbox.lmi.engine.optimize.Objective] that
names the scalar, says whether it is minimized or maximized, how the problem is rebuilt at a
value (``at``), the necessary bound that starts the proved end of the bracket, and the exact
value a feasible answer's decision matrices certify (``certifies``). The engine then runs
[optimize][tstoolbox.lmi.engine.optimize.optimize]:

* every step is the whole pipeline ([solve_problem][tstoolbox.lmi.engine.pipeline.solve_problem])
  on ``objective.at(v)``; its verdict enters the bisection only as
  `tstoolbox.lmi.engine.results.bracket_status` gives it ("infeasible" only with
  a passed Farkas check);
* **the certified end** is the value of a checked certificate: after a feasible step the exact
  value its decision matrices certify is moved by a small relative step to the easy side, the
  problem is rebuilt there and the *same* decision matrices are re-checked with the margin
  rule (in the solve's coordinates and, equilibrated, in the original ones) — the first
  candidate that passes is the certified value and its certificate is the one returned;
* **the proved end** starts at the objective's necessary bound (a stated necessary condition,
  e.g. the frozen-vertex H∞ norm, ``X ⪰ sR`` fitting the faces) and moves only by checked
  Farkas certificates of the problem *at that value* — an "inaccurate" step, or a step whose
  problem had to be changed (``objective.about``), never moves it
  ([bisect_certified][tstoolbox.lmi.engine.bisect.bisect_certified], issue 27 item 7);
* ``converged`` only when the certified value is within the tolerance of the proved end.

**One minimizing solve** (an objective with ``as_variable``, e.g. the gain phase's ``k̄``): a
max-margin answer uses the room it is given, so a feasible step certifies little below the
value asked and a bisection from a far start halves its way down (9 steps on the Fang
et al. 2006 Example 1 model). At the first feasible step the conditions are solved once more
with the scalar a decision variable, the strict LMIs at a fixed margin (`_minimized`); that
answer — moved towards the step's own where it falls short of the margin (`_toward_margin`)
— is only a candidate for the same tightening rule, and the bisection's next step is the one
that closes the bracket below what it certifies (`bisect_certified`'s ``close_after``). A
Farkas certificate there converges the search in that step; the proofs are unchanged.

Monotonicity is the theorem's promise: a certificate at ``v`` must also be one at every easier
value (for γ or λ: a larger value only adds a negative multiple of a fixed matrix to the
conditions; for s or α: the reverse).

Examples
--------
The smallest ``γ`` with ``A X + X Aᵀ + I ≺ 0`` and ``X ⪯ γ I`` — for ``A = −I`` the
Lyapunov inequality needs ``X ≻ I/2``, so the optimum is ``γ = 1/2``:

>>> import numpy as np
>>> from tstoolbox import TSModel
>>> from tstoolbox.lmi.engine.problem import Problem, StateData
>>> from tstoolbox.lmi.engine.options import SolveOptions
>>> class Demo(Problem):
...     name = "demo"
...     scalable = False  # X ⪯ γ I is stated in the original coordinates
...     def __init__(self, model, g=1.0):
...         self.model, self.g, self.conditions = model, g, "vertex"
...         self._d = StateData(model)
...     def data(self):
...         return self._d
...     def build(self, prog, d):
...         X = prog.symmetric("X", d.n, role="state")
...         prog.add("lyapunov", d.A[0] @ X + X @ d.A[0].T + np.eye(d.n), "strict")
...         prog.add("X <= g I", X - self.g * np.eye(d.n), "nonstrict")
...     def objective(self):
...         return Objective("γ", "minimize", lambda g: Demo(self.model, g), bound=0.0,
...                          bound_reason="γ ≥ λ_max(X) > 0",
...                          certifies=lambda v, out: float(np.linalg.eigvalsh(v["X"])[-1]))
>>> m = TSModel.from_vertices([[[-1.0, 0.0], [0.0, -1.0]]], np.zeros((2, 1)))
>>> opt = optimize(Demo(m), SolveOptions(), rtol=1e-3)
>>> opt.found, round(opt.value, 3), opt.certificate.status
(True, 0.5, 'feasible')
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from ...errors import InvalidInputError, TSToolboxError
from ..backends import resolve
from .bisect import BisectionResult, bisect_certified
from .certificate import Certificate, CheckPlan, LMICheck, check_program
from .options import SolveOptions
from .pipeline import solve_problem
from .problem import Objective, Problem
from .program import LMI, Aff, KronAff, LMIProgram
from .results import bracket_status, infeasible_reason, recheck, solved_program

# Objective is defined in .problem (the lowest module that needs it: Problem.objective()
# returns one), so that no import circle runs through the engine; it is re-exported here
__all__ = ["Objective", "Optimum", "optimize"]


@dataclass(frozen=True, repr=False)
class Optimum:
    """Outcome of [optimize][tstoolbox.lmi.engine.optimize.optimize].

    Attributes
    ----------
    value : float
        The certified value (``nan`` when none).
    certificate : Certificate
        Checked at ``value`` (its LMIs rebuilt there), or the last solve's when nothing was
        certified or when ``value`` is the objective's own ``certified`` value
        (``by_step`` False).
    problem : Problem
        The theorem at the step that gave ``certificate``'s decision matrices (the certifying
        step, or the last one tried).
    bracket : BisectionResult or None
        The search (None when one value was checked, ``value=`` given).
    solution : Solution
        The pipeline's answer at that step (its certificate at the step's own value).
    by_step : bool
        False when ``value`` is the objective's ``certified`` value, never improved by a step
        (the caller holds its certificate).
    """

    value: float
    certificate: Certificate
    problem: Any
    bracket: BisectionResult | None
    solution: Any = None
    by_step: bool = True

    @property
    def found(self) -> bool:
        """True when a value is certified."""
        return not math.isnan(self.value)

    def __repr__(self) -> str:
        return (f"Optimum(value={self.value:.6g}, status={self.certificate.status!r}, "
                f"bracket={self.bracket!r})")


def _tightened(problem_at: Callable[[float], Any], objective: Objective, cert: Certificate,
               v: float, scaling: Any, margin: float) -> tuple[float, Certificate] | None:
    """The exact value ``cert``'s decision matrices certify, re-checked; None when none is
    strictly better than ``v`` (the one tightening rule)."""
    if objective.certifies is None:
        return None
    values = dict(cert.variables)
    pv = problem_at(v)
    exact = float(objective.certifies(values, pv.read_back(values, pv.data())))
    easy = 1.0 if objective.sense == "minimize" else -1.0  # the direction of easier values
    if not math.isfinite(exact) or easy * (exact - v) >= 0:
        return None
    for eps in objective.steps:
        c = exact + easy * eps * abs(exact) + easy * 1e-300
        if easy * (c - v) >= 0:
            return None
        pc = problem_at(c)
        prog = LMIProgram()
        d = pc.data()
        pc.build(prog, d)
        cv = pc.check_values(values, pc.read_back(values, d))
        what = (pc.description() + f" ({objective.name} tightened from {v:.6g}: the exact "
                f"{objective.name} these decision matrices certify, re-checked with the "
                "margin rule)")
        if scaling is not None:  # as the pipeline's certificates say where they were solved
            what = f"{what}; {scaling.describe()}"
        c2 = recheck(cert, prog, cv, margin, what, solved=solved_program(pc, scaling, cv))
        if c2 is not None:
            extra = {**dict(c2.extra or {}), **pc.extra()}
            return c, dataclasses.replace(c2, extra=MappingProxyType(extra),
                                          required_margin=margin)
    return None


#: the fixed relative margin of the minimizing solve (`_minimized`), in multiples of the
#: required one: above it, so that the answer keeps the required margin where its terms grew
#: (the margin rule's ``scale`` is measured at the answer, the fixed margin at the step's)
FIXED_MARGIN = 1.5
#: the share of the largest proved step towards the minimizing answer (`_toward_margin`):
#: below 1, for the rounding of the checks
TOWARD_SHARE = 0.98


def _shifted(lmi: LMI, delta: float) -> LMI:
    """``lmi`` as the non-strict ``F + δ I ⪯ 0`` (a fixed absolute margin ``δ``)."""
    e = lmi.expr
    shift = delta * np.eye(e.shape[0])
    expr: Aff = (KronAff(e.const + shift, e.factors) if isinstance(e, KronAff)
                 else Aff(e.const + shift, dict(e.terms)))
    return dataclasses.replace(lmi, expr=expr, kind="nonstrict", t_weight=1.0)


def _minimized(objective: Objective, pv: Any, cert: Certificate, scaling: Any, v: float,
               need: float, options: SolveOptions) -> dict[str, np.ndarray] | None:
    """Decision matrices that optimize the objective's scalar at a fixed margin: the hint of a
    feasible step (None when there is none).

    ``pv`` (the problem at ``v``) is built in the coordinates of the step's solve
    (``scaling``); every strict LMI ``F_k ≺ 0`` becomes ``F_k + FIXED_MARGIN · need · s_k I ⪯ 0``
    with ``s_k`` its term size (the margin rule's ``scale``) at the step's answer
    (``cert.lmis``), ``objective.as_variable`` makes the scalar a decision variable whose
    improvement is the margin ``t``, and the built-in IPM runs to optimality
    (`TO_OPTIMUM`: its default early stop would end at the first comfortable ``t``). The
    answer's own term sizes can be larger (smaller gains, a larger ``X``): when its relative
    margins fall short of ``need``, the candidate is the point towards the step's answer
    that provably keeps them (`_toward_margin`). A bisection whose feasible answers hold the scalar near the value
    asked (the solver uses the room it is given) halves its way down; this answer is near the
    optimum at once. Nothing here is a verdict: the values (original coordinates, the added
    variables dropped) are checked by `_tightened` with the margin rule at the value they
    certify.
    """
    if objective.as_variable is None or options.solver not in ("auto", "ipm") or \
            options.solver_settings is not None:
        return None
    scales = {c.name: c.scale for c in cert.lmis if c.kind == "strict"}
    d = pv.data() if scaling is None else scaling.apply(pv.data())
    plain = LMIProgram(t_cap=1.0)
    pv.build(plain, d)
    if any(lmi.kind == "strict" and lmi.name not in scales for lmi in plain.lmis):
        return None  # not the program the step solved
    try:
        be, solver = resolve(options.backend, "ipm")
    except TSToolboxError:
        return None
    prog = LMIProgram(t_cap=1.0)
    pv.build(prog, d)
    prog.lmis = [_shifted(lmi, FIXED_MARGIN * need * scales[lmi.name])
                 if lmi.kind == "strict" else lmi for lmi in prog.lmis]
    added = set(objective.as_variable(prog, v))
    try:
        res = be.solve(prog, solver, verbose=options.verbose, settings=dict(TO_OPTIMUM))
    except (TSToolboxError, np.linalg.LinAlgError, ValueError, ArithmeticError):
        return None
    if res.y is None or not np.all(np.isfinite(res.y)):
        return None
    values = {k: val for k, val in prog.values(res.y).items() if k not in added}
    step = dict(cert.variables)
    step = step if scaling is None else scaling.forward(step, plain)
    values = _toward_margin(plain, values, step, need)
    return values if scaling is None else scaling.invert(values, plain)


def _toward_margin(prog: LMIProgram, hint: dict[str, np.ndarray],
                   step: dict[str, np.ndarray], need: float) -> dict[str, np.ndarray]:
    """``hint`` when its strict LMIs have the relative margin ``need`` in ``prog``, else the
    point ``z = θ hint + (1 − θ) step`` towards the step's answer (which has it) with the
    largest θ that the bound below keeps at ``need``.

    For an LMI affine in the decision matrices, ``λ_max(F(z)) ≤ θ λ_max(F(h)) + (1 − θ)
    λ_max(F(s))`` (λ_max is convex), and its term size ``scale(z) ≤ θ scale(h) + (1 − θ)
    scale(s)`` (entrywise ``|θa + (1 − θ)b| ≤ θ|a| + (1 − θ)|b|``, and λ_max is monotone on
    non-negative symmetric matrices, Perron–Frobenius). So with the slacks ``r = −λ_max −
    need · scale`` (``r_h < 0 ≤ r_s``) every ``θ ≤ r_s / (r_s − r_h)`` keeps the margin rule;
    the norm bounds are convex too, so ``z`` certifies at most ``θ k_h + (1 − θ) k_s``. The
    result is a candidate only (re-checked by `_tightened`).
    """
    plan = CheckPlan()
    ch, _ = check_program(prog, prog.vector(hint), need, plan=plan)
    cs, _ = check_program(prog, prog.vector(step), need, plan=plan)
    theta = 1.0
    for a, b in zip(ch, cs, strict=True):
        if a.kind != "strict":
            continue
        ra, rb = -a.max_eig - need * a.scale, -b.max_eig - need * b.scale
        if ra < 0:
            theta = min(theta, max(rb, 0.0) / (rb - ra))
    if theta >= 1.0:
        return hint
    theta *= TOWARD_SHARE
    return {k: theta * hint[k] + (1.0 - theta) * step[k] for k in hint}


def _with_values(cert: Certificate, pv: Any, values: dict[str, np.ndarray]) -> Certificate:
    """``cert`` (a feasible step's) carrying other decision matrices of the same problem, and
    what they give (``X``, ``P``, ``K``): the template `_tightened` re-checks."""
    outputs = pv.read_back(values, pv.data())
    X, P = pv.lyapunov(values)
    K = outputs.get("K")
    K = None if K is None else np.array(K, dtype=float)
    for arr in (X, P, K, *values.values()):
        if isinstance(arr, np.ndarray):
            arr.setflags(write=False)
    return dataclasses.replace(cert, variables=MappingProxyType(dict(values)), X=X, P=P, K=K)


def _rejudged(cert: Certificate, margin: float) -> Certificate | None:
    """A feasible step's certificate judged again at the stricter relative ``margin``: the
    same checks (the solve's and the final one in the original coordinates, each LMI's
    ``max_eig`` and term size ``scale`` as measured) with ``required = margin · scale`` —
    exactly the verdict `check_program` gives at ``margin`` — or None when one falls short."""
    def at(checks: tuple[LMICheck, ...]) -> tuple[LMICheck, ...]:
        return tuple(dataclasses.replace(c, required=margin * c.scale) for c in checks)
    lmis, orig = at(cert.lmis), at(cert.original_lmis)
    if not lmis or not all(c.satisfied for c in lmis + orig):
        return None
    return dataclasses.replace(cert, lmis=lmis, original_lmis=orig, required_margin=margin)


#: the one re-solve of a step short of a stricter margin (`optimize`'s ``margin=``): the
#: built-in IPM run to optimality — by default it stops as soon as its absolute margin is
#: comfortable (a feasibility answer, `tstoolbox.lmi.backends.ipm`), which can leave the
#: relative margin short of a margin the conditions allow
TO_OPTIMUM = MappingProxyType({"early_stop": False})


def _at_margin(pv: Any, sol: Any, status: str, options: SolveOptions, need: float,
               t0: float) -> tuple[Any, str]:
    """A step's solution and bracket status judged at the stricter relative margin ``need``.

    A feasible answer short of it is solved once more by the built-in IPM run to optimality
    (`TO_OPTIMUM`; with ``solver="auto"`` or ``"ipm"`` and no solver settings: a solver you
    name otherwise is used alone), whose relative margins were the largest in our
    measurements (Clarabel's and CVXOPT's optimal points of the same max-margin problem,
    another point of its optimal face, had up to 5 times smaller ones), and kept when it
    passes; still short, the step is "inaccurate" — it
    holds, by less than ``need``: no proof either way.
    """
    if status != "feasible":
        return sol, status
    cert = sol.certificate
    judged = _rejudged(cert, need)
    if judged is None and options.solver in ("auto", "ipm") and options.solver_settings is None:
        try:
            o2 = options.replace(solver="ipm", solver_settings=dict(TO_OPTIMUM))
        except TSToolboxError:  # a back end without the built-in IPM
            return _short(sol, need)
        again = solve_problem(pv, o2, t_start=t0)
        j2 = _rejudged(again.certificate, need) if bracket_status(again.certificate) == \
            "feasible" else None
        spent = dict(solver_time=cert.solver_time + again.certificate.solver_time,
                     build_time=cert.build_time + again.certificate.build_time)
        if j2 is not None:
            note = (f" (Re-solved once to optimality after a first answer with relative margin "
                    f"{cert.margin:.2e}, short of the required {need:.2e}; solver times summed.)")
            return dataclasses.replace(again, certificate=dataclasses.replace(
                j2, message=j2.message + note, **spent)), "feasible"
        sol = dataclasses.replace(sol, certificate=dataclasses.replace(cert, **spent))
    if judged is None:
        return _short(sol, need)
    return dataclasses.replace(sol, certificate=judged), "feasible"


def _short(sol: Any, need: float) -> tuple[Any, str]:
    """A feasible step short of the stricter margin ``need``: "inaccurate", unproved."""
    cert = sol.certificate
    short = dataclasses.replace(cert, status="inaccurate", required_margin=need,
                                message=f"{cert.message} (Holds, but short of the required "
                                f"relative margin {need:.2e}: no proof either way.)")
    return dataclasses.replace(sol, certificate=short), "inaccurate"


def optimize(problem: Problem | Objective, options: SolveOptions, *, rtol: float,
             max_solves: int = 30, value: float | None = None,
             t_start: float | None = None, margin: float | None = None) -> Optimum:
    """Optimize the objective ``problem.objective()`` declares, with checked certificates.

    Parameters
    ----------
    problem : Problem or Objective
        A theorem with an objective (``problem.objective()`` not None), or an objective over
        theorems of other modules (e.g. the decay rate of a PDC design).
    options : SolveOptions
        Used by every solve.
    rtol : float
        Relative width of the final bracket (with ``objective.atol``).
    max_solves : int
        Cap on solves.
    value : float, optional
        Check this value only (no search).
    t_start : float, optional
        ``time.perf_counter()`` at the front end's start (for the certificates' total time).
    margin : float, optional
        A relative margin ``≥ options.margin`` the result's certificate must have (default:
        ``options.margin``), e.g. a share of an earlier design's margin. Every step is still
        *solved* at ``options.margin``, and its certificate is then judged again at
        ``margin`` (the margin rule, both checks); a step that falls short is a failed,
        unproved step ("inaccurate" to the bisection). Solving at ``margin`` instead made the
        pipeline treat the conditions' own shortfall as numerical trouble: its re-solves,
        widened bounds, scaling retry and second opinion (CVXOPT), several solves per step
        that cannot raise the margin the conditions allow at that value. An "infeasible"
        step's Farkas bound is below ``options.margin ≤ margin``: it proves its end here too.

    Returns
    -------
    Optimum
        The certified value with its certificate and the bracket (module docstring).
    """
    if isinstance(problem, Objective):
        objective = problem
        proof = objective.proof_reason or infeasible_reason(None)
    else:
        obj = problem.objective()
        if obj is None:
            raise InvalidInputError(f"{type(problem).__name__} declares no objective "
                                    "(Problem.objective() returned None).")
        objective = obj
        proof = objective.proof_reason or infeasible_reason(problem)
    t0 = time.perf_counter() if t_start is None else t_start
    need = float(options.margin) if margin is None else float(margin)
    if not (need >= float(options.margin)):
        raise InvalidInputError(f"margin must be ≥ options.margin = {options.margin:g} (a "
                                f"stricter rule for the result); received {margin!r}.")
    strict = need > float(options.margin)
    at = objective.at
    last: list[Any] = []
    solved: dict[float, tuple[Any, Any]] = {}  # value -> (problem, solution)
    checked: dict[float, Certificate] = {}

    def solve(v: float) -> tuple[Any, ...]:
        pv = at(v)
        sol = solve_problem(pv, options, t_start=t0)
        status = bracket_status(sol.certificate)
        if strict:
            sol, status = _at_margin(pv, sol, status, options, need, t0)
        cert = sol.certificate
        last[:] = [cert, pv, sol]
        solved[v] = (pv, sol)
        about = v if objective.about is None else objective.about(v)
        return status, cert, about

    if value is not None:
        status, cert, _ = solve(float(value))
        ok = status == "feasible"
        return Optimum(float(value) if ok else math.nan, cert, last[1], None, last[2])

    hinted: list[float] = []  # the value the minimizing solve certified (at most one try)
    tried: list[bool] = []

    def tighten(cert: Certificate, v: float) -> float | None:
        pv, sol = solved[v]
        out = _tightened(at, objective, cert, v, sol.scaling, need)
        if objective.as_variable is not None and not tried:
            tried.append(True)
            t1 = time.perf_counter()
            values = _minimized(objective, pv, cert, sol.scaling, v, need, options)
            spent = time.perf_counter() - t1
            if values is not None:
                better = _tightened(at, objective, _with_values(cert, pv, values), v,
                                    sol.scaling, need)
                easy = 1.0 if objective.sense == "minimize" else -1.0
                if better is not None and (out is None or easy * (better[0] - out[0]) < 0):
                    c = better[1]
                    out = better[0], dataclasses.replace(c, solver_time=c.solver_time + spent,
                        message=c.message + f" (Decision matrices of one more solve at the "
                        f"step's {objective.name} = {v:.6g}: the conditions at "
                        f"{FIXED_MARGIN:g} × the required relative margin with "
                        f"{objective.name} {objective.sense}d, re-checked.)")
                    hinted.append(out[0])
        if out is None:
            return None
        checked[out[0]] = out[1]
        return out[0]

    nec = objective.necessary
    known = objective.certified
    if objective.sense == "minimize":
        lower, upper, sense = nec, (math.inf if math.isnan(known) else known), "min"
    else:
        lower, upper, sense = (-math.inf if math.isnan(known) else known), nec, "max"
    res = bisect_certified(
        solve, lower=lower, upper=upper, sense=sense, rtol=rtol, atol=objective.atol,
        max_solves=max_solves, tighten=tighten, start=objective.start, factor=objective.factor,
        scale=objective.scale, lower_reason=objective.bound_reason if sense == "min" else "",
        upper_reason=objective.bound_reason if sense == "max" else "",
        infeasible_reason=proof, close_after=lambda w: w in hinted)
    if res.found:
        step_v = next((st.value for st in res.steps if st.certified == res.value), None)
        if step_v is None:  # the caller's certified value, never improved
            if not last:
                solve(res.value)
            return Optimum(res.value, last[0], last[1], res, last[2], by_step=False)
        pv, sol = solved[step_v]
        return Optimum(res.value, checked.get(res.value, res.payload), pv, res, sol)
    return Optimum(math.nan, last[0], last[1], res, last[2])
