"""Checked certificates: every LMI is rebuilt in numpy from the returned numbers.

**The margin rule.** A strict LMI ``F(y) ≺ 0`` counts as satisfied only when

    λ_max(F(y)) ≤ −required_margin · scale,     scale = λ_max(|F_0| + Σ_k |F_k| |y_k|),

i.e. the largest eigenvalue is negative by a margin *relative to the size of the terms that make
up the LMI* (``|·|`` entrywise; ``scale ≥ ‖F(y)‖₂`` and bounds the rounding error of forming F,
so the verdict does not change when the decision matrices are rescaled). Non-strict LMIs
(performance bounds) must satisfy ``λ_max ≤ +required_margin · scale``; normalization LMIs
(``X ⪯ I``, without loss of generality for homogeneous conditions) are reported, not required.
The default ``required_margin`` is ``1e-7``: seven orders of magnitude above double-precision
rounding. The *achieved* margin is ``min_k (−λ_max(F_k) / scale_k)`` over the strict LMIs.

**Verdicts.** ``"feasible"``: every LMI satisfied by the rule above (whatever the solver
said). ``"infeasible"``: the solver proves it — it reports primal infeasibility, or it converged
(status optimal) with optimal margin ``t* < −1e-6 · scale`` in ``max t s.t. F_k + tI ⪯ 0``: then no
decision matrices satisfy the strict LMIs (the optimum of a convex problem is global).
``"inaccurate"``: neither is supported by the numbers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from .backends.base import SolveResult
from .program import LMIProgram

__all__ = ["Certificate", "LMICheck", "check_program"]

DEFAULT_MARGIN = 1e-7
INFEASIBLE_TOL = 1e-6


@dataclass(frozen=True)
class LMICheck:
    """One rebuilt LMI ``F ≺ 0`` (strict), ``F ⪯ 0`` (non-strict) or a normalization.

    ``max_eig`` is the largest eigenvalue of ``F`` at the returned values, ``scale`` the size
    of its terms, ``required`` the absolute margin demanded (``required_margin · scale``).
    ``violation > 0`` means the check fails (by that much, in absolute terms).
    """

    name: str
    kind: str
    size: int
    max_eig: float
    scale: float
    required: float
    formula: str = ""

    @property
    def relative(self) -> float:
        """``max_eig / scale`` (negative: satisfied with that relative margin)."""
        return self.max_eig / self.scale if self.scale > 0 else float(np.sign(self.max_eig))

    @property
    def violation(self) -> float:
        if self.kind == "strict":
            return self.max_eig + self.required
        if self.kind == "nonstrict":
            return self.max_eig - self.required
        return -np.inf

    @property
    def satisfied(self) -> bool:
        return bool(self.violation <= 0.0)

    def __repr__(self) -> str:
        ok = "ok" if self.satisfied else f"VIOLATED by {self.violation:.3g}"
        return (
            f"LMICheck({self.name!r}, {self.kind}, size={self.size}, max_eig={self.max_eig:.3e}, "
            f"scale={self.scale:.3g}, {ok})"
        )


@dataclass(frozen=True, repr=False)
class Certificate:
    """A verdict with the numbers that support it (see the module docstring for the rules).

    Attributes
    ----------
    status : {"feasible", "infeasible", "inaccurate"}
    problem : str
        ``"quadratic_stability"``, ``"verify_pdc"`` or ``"pdc_synthesis"``.
    conditions : str
        Which conditions were used: ``"vertex"`` (open-loop vertices), ``"diagonal"``,
        ``"pairwise"`` (Tanaka–Wang i<j sums), ``"tuan"``, ``"polya"``, ``"all-terms"``.
    description : str
        A plain sentence saying what was checked and why it suffices.
    region : Region
    X, P : arrays or None
        The common matrix ``X`` of the region LMIs and ``P = X⁻¹`` (``V(x) = xᵀ P x``).
    K : array (r, m, n) or None
        The gains (given or designed), convention ``u = Σ_j h_j K_j x``.
    variables : mapping
        Every decision matrix by name (``"X"``, ``"M1"``, …).
    solver, solver_status : str
    solver_time, build_time, total_time : float
        The solver's own time, the problem-building time and the end-to-end time, seconds.
    margin : float
        Achieved relative margin ``min_k (−λ_max(F_k) / scale_k)`` over the strict LMIs.
    required_margin : float
    t : float
        The solver's optimal value of the margin variable (absolute units of the normalization).
    lmis : tuple of LMICheck
    message : str
    """

    status: str
    problem: str
    conditions: str
    description: str
    region: Any
    X: np.ndarray | None
    P: np.ndarray | None
    K: np.ndarray | None
    variables: MappingProxyType
    solver: str
    solver_status: str
    solver_time: float
    build_time: float
    total_time: float
    margin: float
    required_margin: float
    t: float
    lmis: tuple[LMICheck, ...]
    message: str = ""
    extra: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))

    @property
    def feasible(self) -> bool:
        """True when ``status == "feasible"``."""
        return self.status == "feasible"

    def worst(self) -> LMICheck | None:
        """The checked LMI closest to (or furthest into) violation, by relative margin."""
        checked = [c for c in self.lmis if c.kind != "normalization"]
        if not checked:
            return None
        return max(checked, key=lambda c: c.violation / c.scale if c.scale > 0 else c.violation)

    def violated(self) -> tuple[LMICheck, ...]:
        """All LMIs that fail the margin rule."""
        return tuple(c for c in self.lmis if not c.satisfied)

    def summary(self) -> str:
        """A few human-readable lines."""
        w = self.worst()
        lines = [
            f"{self.problem}: {self.status.upper()} ({self.conditions} conditions, "
            f"{len(self.lmis)} LMIs, region {self.region!r})",
            self.description,
            f"achieved margin {self.margin:.3e} (required {self.required_margin:.1e}, relative); "
            f"solver {self.solver} [{self.solver_status}] {self.solver_time * 1e3:.1f} ms, "
            f"total {self.total_time * 1e3:.1f} ms",
        ]
        if w is not None:
            lines.append(f"worst LMI: {w!r}")
        if self.message:
            lines.append(self.message)
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (
            f"Certificate(status={self.status!r}, problem={self.problem!r}, "
            f"conditions={self.conditions!r}, n_lmis={len(self.lmis)}, margin={self.margin:.3e}, "
            f"required_margin={self.required_margin:.1e}, solver={self.solver!r}, "
            f"solver_time={self.solver_time:.3g}, total_time={self.total_time:.3g})"
        )


def check_program(
    prog: LMIProgram, y: np.ndarray, required_margin: float
) -> tuple[tuple[LMICheck, ...], float]:
    """Rebuild every LMI of ``prog`` at ``y``; return the checks and the achieved margin."""
    sf = prog.standard_form()
    y0 = np.array(y, dtype=float, copy=True)
    y0[sf.t_index] = 0.0
    vals = sf.A @ y0 - sf.b  # svec(F(y)), scaled
    absv = abs(sf.A) @ np.abs(y0) + np.abs(sf.b)
    offsets = np.concatenate([[0], np.cumsum([s * (s + 1) // 2 for s in sf.sizes])])
    max_eig = np.empty(len(sf.sizes))
    scale = np.empty(len(sf.sizes))
    sizes = np.asarray(sf.sizes)
    for s in np.unique(sizes):
        idx = np.flatnonzero(sizes == s)
        i, j = np.tril_indices(s)
        unscale = np.where(i == j, 1.0, 1.0 / np.sqrt(2.0))
        rows = offsets[idx][:, None] + np.arange(i.size)[None, :]
        F = np.zeros((idx.size, s, s))
        Fa = np.zeros((idx.size, s, s))
        F[:, i, j] = vals[rows] * unscale
        F[:, j, i] = vals[rows] * unscale
        Fa[:, i, j] = absv[rows] * unscale
        Fa[:, j, i] = absv[rows] * unscale
        max_eig[idx] = np.linalg.eigvalsh(F)[:, -1]
        scale[idx] = np.linalg.eigvalsh(Fa)[:, -1]
    checks = []
    rel = []
    for k, lmi in enumerate(prog.lmis):
        sc = float(max(scale[k], np.finfo(float).tiny))
        checks.append(
            LMICheck(lmi.name, lmi.kind, lmi.size, float(max_eig[k]), sc, required_margin * sc,
                     lmi.formula)
        )
        if lmi.kind == "strict":
            rel.append(-max_eig[k] / sc)
    margin = float(min(rel)) if rel else float("inf")
    return tuple(checks), margin


def make_certificate(
    *,
    prog: LMIProgram,
    result: SolveResult,
    required_margin: float,
    problem: str,
    conditions: str,
    description: str,
    region: Any,
    K: np.ndarray | None,
    t_start: float,
    extract_K: Any = None,
    message: str = "",
    extra: dict | None = None,
) -> Certificate:
    """Turn a back end's raw result into a checked :class:`Certificate`."""
    t_check = time.perf_counter()
    if result.y is None:
        checks: tuple[LMICheck, ...] = ()
        margin = float("nan")
        variables: dict[str, np.ndarray] = {}
        status = "infeasible" if result.status == "infeasible" else "inaccurate"
        msg = (
            "The solver reports the constraints primal infeasible."
            if status == "infeasible"
            else f"The solver returned no values (status {result.raw_status!r})."
        )
    else:
        checks, margin = check_program(prog, result.y, required_margin)
        variables = prog.values(result.y)
        ok = all(c.satisfied for c in checks)
        strict_scales = [c.scale for c in checks if c.kind == "strict"]
        typical = float(np.median(strict_scales)) if strict_scales else 1.0
        if ok:
            status = "feasible"
            msg = "Every LMI rebuilt from the returned values satisfies the margin rule."
        elif result.status == "optimal" and result.t < -INFEASIBLE_TOL * typical:
            status = "infeasible"
            msg = (
                f"The solver converged with optimal margin t* = {result.t:.3e} < 0 in "
                "max t s.t. F_k + tI ⪯ 0: no decision matrices satisfy the strict LMIs."
            )
        elif result.status == "infeasible":
            status = "infeasible"
            msg = "The solver reports the constraints primal infeasible."
        else:
            status = "inaccurate"
            bad = [c for c in checks if not c.satisfied]
            msg = (
                f"{len(bad)} LMI(s) fail the margin rule and the solver's optimum "
                f"(t* = {result.t:.3e}, status {result.raw_status!r}) proves nothing either way."
            )
    if message:
        msg = f"{msg} {message}"
    X = variables.get("X")
    P = None
    if X is not None and status == "feasible":
        P = np.linalg.inv(X)
        P = 0.5 * (P + P.T)
    if extract_K is not None and variables:
        K = extract_K(variables)
    for arr in (X, P, K):
        if arr is not None:
            arr.setflags(write=False)
    for v in variables.values():
        v.setflags(write=False)
    total = time.perf_counter() - t_start
    del t_check
    return Certificate(
        status=status,
        problem=problem,
        conditions=conditions,
        description=description,
        region=region,
        X=X,
        P=P,
        K=K,
        variables=MappingProxyType(variables),
        solver=result.solver,
        solver_status=result.raw_status,
        solver_time=result.solver_time,
        build_time=result.build_time,
        total_time=total,
        margin=margin,
        required_margin=required_margin,
        t=result.t,
        lmis=checks,
        message=msg,
        extra=MappingProxyType(dict(extra or {})),
    )
