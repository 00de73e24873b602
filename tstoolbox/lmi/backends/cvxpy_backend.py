"""cvxpy back end (Clarabel, SCS, CVXOPT — and any other SDP solver cvxpy has installed).

The LMIs are passed to cvxpy *vectorized*: one decision vector ``y`` and, per LMI, a single
sparse-matrix product ``reshape(b_k − A_k y, (s, s)) ⪰ 0`` — a handful of atoms per LMI instead of
one per matrix block, which keeps cvxpy's canonicalization time low.
"""

from __future__ import annotations

import time

import numpy as np

from ...errors import SolverError
from ..engine.program import LMIProgram
from .base import Backend, SolveResult, equilibrate
from .settings import require

__all__ = ["CvxpyBackend", "sdp_solvers"]


_BASE_SOLVERS = ("clarabel", "scs", "cvxopt")  # installed with tstoolbox; "auto" = the first


def sdp_solvers() -> tuple[str, ...]:
    """Lower-case names of the solvers cvxpy has installed here that accept PSD constraints.

    Read from cvxpy itself (``cp.installed_solvers()`` and each solver's supported
    constraints), so COPT, MOSEK or SDPA become usable by name as soon as they are installed.
    """
    import cvxpy as cp
    from cvxpy.reductions.solvers.defines import SOLVER_MAP_CONIC

    out = []
    for name in cp.installed_solvers():
        cls = SOLVER_MAP_CONIC.get(name)
        cons = {c.__name__ for c in getattr(cls, "SUPPORTED_CONSTRAINTS", ())}
        if cons & {"PSD", "SvecPSD"}:
            out.append(name.lower())
    return tuple(out)


class _SolverNames(tuple):
    """The bundled solver names, plus — looked up only when asked — cvxpy's other SDP solvers.

    ``"auto"`` is the first entry; membership tests and listing consult `sdp_solvers` lazily,
    so importing cvxpy stays off the path of designs that do not use this back end.
    """

    def _all(self) -> tuple[str, ...]:
        return tuple(self) + tuple(s for s in sdp_solvers() if s not in tuple(self))

    def __contains__(self, name: object) -> bool:
        return tuple.__contains__(self, name) or (isinstance(name, str) and name in self._all())

    def __repr__(self) -> str:
        return repr(self._all())

    __str__ = __repr__


class CvxpyBackend(Backend):
    """cvxpy with Clarabel, SCS, CVXOPT, or any other SDP solver cvxpy has installed.

    ``solver`` is a lower-case cvxpy solver name: "clarabel", "scs", "cvxopt" (installed with
    tstoolbox) or e.g. "copt", "mosek", "sdpa" when cvxpy can use them (see `sdp_solvers`).
    Their answers pass the same certificate as every other back end's.
    """

    name = "cvxpy"
    solvers: tuple[str, ...] = _SolverNames(_BASE_SOLVERS)

    def available(self, solver: str) -> bool:
        return isinstance(solver, str) and solver in sdp_solvers()

    def solve(self, program: LMIProgram, solver: str, *, verbose: bool = False,
              settings: dict | None = None) -> SolveResult:
        cp = require("cvxpy", f"cvxpy/{solver}")

        if not self.available(solver):
            raise SolverError(
                f"cvxpy cannot use solver {solver!r} here; its SDP solvers installed here: "
                f"{sdp_solvers()}."
            )
        t0 = time.perf_counter()
        sf = program.standard_form(full=True)
        eq = equilibrate(sf)  # every LMI block scaled to entries of size 1 (same constraints)
        y = cp.Variable(sf.n)
        A = eq.A_full.tocsr()
        cons = [y[sf.t_index] <= sf.t_cap]
        r0 = 0
        for s in sf.sizes:
            blk = A[r0 : r0 + s * s]
            expr = cp.reshape(eq.b_full[r0 : r0 + s * s] - blk @ y, (s, s), order="F")
            cons.append(expr >> 0)
            r0 += s * s
        prob = cp.Problem(cp.Maximize(y[sf.t_index]), cons)
        opts = dict(settings or {})
        if solver == "scs":  # SCS's defaults (1e-4) are too loose for checked certificates
            opts.setdefault("eps_abs", 1e-7)
            opts.setdefault("eps_rel", 1e-7)
            opts.setdefault("max_iters", 200_000)
        try:
            prob.solve(solver=solver.upper(), verbose=verbose, **opts)
        except (cp.error.SolverError, ArithmeticError) as exc:  # (a solver's bare arithmetic)
            total = time.perf_counter() - t0
            return SolveResult("error", None, f"cvxpy/{solver}", total, 0.0,
                               f"{type(exc).__name__}: {exc}")
        total = time.perf_counter() - t0
        stats = prob.solver_stats
        solve_time = stats.solve_time if stats is not None and stats.solve_time else None
        if solve_time is None:
            solve_time = float(getattr(prob, "_solve_time", total))
        raw = str(prob.status)
        status = {
            cp.OPTIMAL: "optimal",
            cp.OPTIMAL_INACCURATE: "inaccurate",
            cp.INFEASIBLE: "infeasible",
            cp.INFEASIBLE_INACCURATE: "inaccurate",
        }.get(prob.status, "error")
        yv = None if y.value is None else np.asarray(y.value, dtype=float).ravel()
        dv = [c.dual_value for c in cons[1:]]
        duals = None if any(d is None for d in dv) else eq.unscale_duals(
            tuple(np.asarray(d, float) for d in dv))
        return SolveResult(status, yv, f"cvxpy/{solver}", float(solve_time),
                           total - float(solve_time), raw, duals,
                           int(getattr(stats, "num_iters", -1) or -1))
