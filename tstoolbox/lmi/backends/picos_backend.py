"""picos back end (CVXOPT through picos), vectorized like the cvxpy one."""

from __future__ import annotations

import time

import numpy as np

from ...errors import SolverError
from ..engine.program import LMIProgram
from .base import Backend, SolveResult, equilibrate
from .settings import require

__all__ = ["PicosBackend"]


class PicosBackend(Backend):
    """picos with ``solver="cvxopt"`` (and any other conic solver picos finds installed)."""

    name = "picos"
    solvers = ("cvxopt",)

    def available(self, solver: str) -> bool:
        try:
            picos = require("picos", f"picos/{solver}")
        except SolverError:
            return False

        return solver in self.solvers and solver in picos.available_solvers()

    def solve(self, program: LMIProgram, solver: str, *, verbose: bool = False,
              settings: dict | None = None) -> SolveResult:
        picos = require("picos", f"picos/{solver}")

        if not self.available(solver):
            raise SolverError(
                f"picos cannot use solver {solver!r} here; available: {picos.available_solvers()}."
            )
        t0 = time.perf_counter()
        sf = program.standard_form(full=True)
        eq = equilibrate(sf)  # every LMI block scaled to entries of size 1 (same constraints)
        P = picos.Problem()
        y = picos.RealVariable("y", sf.n)
        A = eq.A_full.tocsr()
        P.add_constraint(y[sf.t_index] <= sf.t_cap)
        lmis = []
        r0 = 0
        for s in sf.sizes:
            blk = A[r0 : r0 + s * s]
            expr = picos.Constant(eq.b_full[r0 : r0 + s * s]) - picos.Constant(blk) * y
            lmis.append(P.add_constraint(expr.reshaped((s, s)).hermitianized >> 0))
            r0 += s * s
        P.set_objective("max", y[sf.t_index])
        P.options.solver = solver
        P.options.verbosity = 1 if verbose else 0
        for k, v in (settings or {}).items():
            P.options[k] = v
        try:
            sol = P.solve(primals=None)
        except (picos.SolutionFailure, ArithmeticError, ValueError) as exc:
            # CVXOPT under picos can fail with a bare ZeroDivisionError (its scaling update on
            # a badly scaled problem): an "error" status, i.e. an "inaccurate" verdict
            total = time.perf_counter() - t0
            return SolveResult("error", None, f"picos/{solver}", total, 0.0,
                               f"{type(exc).__name__}: {exc}")
        total = time.perf_counter() - t0
        solve_time = float(getattr(sol, "searchTime", None) or total)
        raw = f"{sol.claimedStatus}/{sol.primalStatus}"
        ps = str(sol.primalStatus)
        cs = str(sol.claimedStatus)
        if "infeasible" in cs.lower() and "primal" in cs.lower():
            status = "infeasible"
        elif cs.lower() == "optimal" and ps.lower() in ("optimal", "feasible"):
            status = "optimal"
        elif y.value is not None:
            status = "inaccurate"
        else:
            status = "error"
        yv = None if y.value is None else np.asarray(y.value, dtype=float).ravel()
        try:
            dv = [c.dual for c in lmis]
            duals = None if any(d is None for d in dv) else eq.unscale_duals(tuple(
                np.asarray(d, dtype=float) for d in dv))
        except Exception:  # picos raises when duals were not retrieved
            duals = None
        return SolveResult(status, yv, f"picos/{solver}", solve_time, total - solve_time, raw,
                           duals)
