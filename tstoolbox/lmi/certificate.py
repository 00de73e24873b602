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
said). ``"infeasible"``: the solver's dual matrices, projected onto the dual equality
constraints and checked in numpy, form a Farkas certificate
([`DualCheck`][tstoolbox.lmi.DualCheck]): no decision matrices satisfy the strict LMIs. (The
solver's bare claim is used only when it returns no duals at all, and the message says so.)
``"inaccurate"``: neither is supported by the numbers.

**The final check in the original coordinates.** A solve may run in rescaled states
(``x̃ = T⁻¹ x``; then ``X = T X̃ T``, ``M_j = M̃_j T``). "feasible" additionally requires every
LMI rebuilt from the *original* model matrices and what the user receives (``X``, ``K``; for
synthesis ``M_j = K_j X``) to pass the same margin rule after a Jacobi congruence ``D⁻¹ F D⁻¹``
(sign-exact, see `check_program`); its margin is ``Certificate.original_margin``. A wrong
back-transform therefore gives "inaccurate", never "feasible". When the only failures are
strict LMIs that are negative definite but short of the *relative* margin, the problem is
solved once more maximizing the relative margin (`LMIProgram.set_margin_weights`).
Note that for the homogeneous conditions (stability, D-stability) the maximal margin ``t*`` is
never negative — ``X = 0`` gives ``t = 0`` — so "the optimum is below zero" is not a usable
infeasibility test; the dual certificate is.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from .backends.base import SolveResult
from .options import DEFAULT_MARGIN
from .program import LMIProgram

__all__ = [
    "DEFAULT_MARGIN",
    "Certificate",
    "CertificateFields",
    "DualCheck",
    "LMICheck",
    "Verdict",
    "check_program",
    "dual_check",
    "verdict",
]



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


@dataclass(frozen=True)
class DualCheck:
    """Farkas check of an infeasibility claim, from the solver's dual matrices ``Z_k``.

    The strict system ``F_k(y) ≺ 0`` (with the non-strict ``G_j(y) ⪯ 0``) has no solution if
    there are ``Z_k ⪰ 0`` (not all zero on the strict LMIs) and ``W_j ⪰ 0`` with
    ``Σ_k ⟨Z_k, F_kp⟩ + Σ_j ⟨W_j, G_jp⟩ = 0`` for every variable ``p`` and
    ``Σ_k ⟨Z_k, F_k0⟩ + Σ_j ⟨W_j, G_j0⟩ ≥ 0``: for a solution ``y`` the same sum would be
    ``Σ ⟨Z_k, F_k(y)⟩ + Σ ⟨W_j, G_j(y)⟩ < 0``. The solver's duals are projected onto the
    equality constraints exactly (least squares), normalized to ``Σ_strict tr Z_k = 1`` and
    checked: ``min_eig ≥ −tol`` and ``value ≥ −tol · scale`` (``tol = 1e-8``). With these
    tolerances the proof reads: no decision matrices satisfy the strict LMIs with a relative
    margin above about ``tol`` (for a solution with margin ``t*`` the normalized value would be
    ``≤ −t*``) — an order of magnitude below the margin a "feasible" verdict demands.
    """

    passed: bool
    min_eig: float
    value: float
    residual: float
    tol: float

    def __repr__(self) -> str:
        return (
            f"DualCheck(passed={self.passed}, min_eig={self.min_eig:.2e}, value={self.value:.2e}, "
            f"residual_before_projection={self.residual:.2e})"
        )


def _unpack(vec: np.ndarray, offsets: np.ndarray, sizes: np.ndarray):
    """svec blocks → list of (idx, full matrices) grouped by size."""
    out = []
    for s in np.unique(sizes):
        idx = np.flatnonzero(sizes == s)
        i, j = np.tril_indices(s)
        unscale = np.where(i == j, 1.0, 1.0 / np.sqrt(2.0))
        rows = offsets[idx][:, None] + np.arange(i.size)[None, :]
        F = np.zeros((idx.size, s, s))
        F[:, i, j] = vec[rows] * unscale
        F[:, j, i] = vec[rows] * unscale
        out.append((idx, F))
    return out


def svec_blocks(mats: Any, sizes: list[int]) -> np.ndarray:
    """Full symmetric matrices → the scaled lower-triangle vector used by the standard form."""
    parts = []
    for Z, s in zip(mats, sizes, strict=True):
        Z = np.asarray(Z, dtype=float).reshape(s, s)
        Z = 0.5 * (Z + Z.T)
        i, j = np.tril_indices(s)
        parts.append(Z[i, j] * np.where(i == j, 1.0, np.sqrt(2.0)))
    return np.concatenate(parts) if parts else np.zeros(0)


def dual_check(prog: LMIProgram, duals: Any, tol: float = 1e-8) -> DualCheck | None:
    """Check the solver's duals as a Farkas certificate (see
    [`DualCheck`][tstoolbox.lmi.DualCheck])."""
    if duals is None or any(d is None for d in duals):
        return None
    sf = prog.standard_form()
    try:
        z = svec_blocks(duals, sf.sizes)
    except (ValueError, TypeError):
        return None
    if not np.all(np.isfinite(z)):
        return None
    Ay = sf.A[:, : sf.t_index]
    r = Ay.T @ z
    zn = max(float(np.linalg.norm(z)), 1e-300)
    residual = float(np.linalg.norm(r)) / zn
    if Ay.shape[1]:
        G = (Ay.T @ Ay).toarray()
        coef = np.linalg.lstsq(G, r, rcond=None)[0]
        z = z - Ay @ coef
    offsets = np.concatenate([[0], np.cumsum([q * (q + 1) // 2 for q in sf.sizes])])
    sizes = np.asarray(sf.sizes)
    strict = np.array([lmi.kind == "strict" for lmi in prog.lmis])
    tr = 0.0
    mins = np.empty(len(sizes))
    for idx, Z in _unpack(z, offsets, sizes):
        mins[idx] = np.linalg.eigvalsh(Z)[:, 0]
        tr += float(np.trace(Z[strict[idx]], axis1=1, axis2=2).sum())
    if tr <= 0:
        return DualCheck(False, float(mins.min()) if mins.size else 0.0, float("nan"), residual,
                         tol)
    value = float(z @ (-sf.b)) / tr
    min_eig = float(mins.min()) / tr
    scale = max(float(np.abs(sf.b).max()) if sf.b.size else 1.0, 1.0)
    passed = bool(min_eig >= -tol and value >= -tol * scale)
    return DualCheck(passed, min_eig, value, residual, tol)


@dataclass(frozen=True, repr=False)
class Certificate:
    """A verdict with the numbers that support it (see the module docstring for the rules).

    Attributes
    ----------
    status : {"feasible", "infeasible", "inaccurate"}
    problem : str
        ``"quadratic_stability"``, ``"verify_pdc"`` or ``"pdc_synthesis"``.
    conditions : str
        Which conditions were used: ``"vertex"`` (open-loop vertices), ``"diagonal"`` (all
        pairs implied, e.g. a common B), or the relaxation's name (``"tanaka-wang"``,
        ``"tuan"``, ``"polya"``, ``"none"``, or a user relaxation's).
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
        The checks of the problem as solved (in scaled states when a state scaling was used).
    message : str
    original_margin : float
        Achieved relative margin of the *independent final check*: every LMI rebuilt from the
        original model matrices and what the user receives (``X``, ``K``; for synthesis
        ``M_j = K_j X``), Jacobi-equilibrated (``D⁻¹ F D⁻¹``, see `check_program`).
        "feasible" requires both checks to pass; ``nan`` when there were no values.
    original_lmis : tuple of LMICheck
        The checks of that final check.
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
    dual: DualCheck | None = None
    extra: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    original_margin: float = float("nan")
    original_lmis: tuple[LMICheck, ...] = ()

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
        if self.original_lmis:
            lines.append(
                f"final check in the original coordinates (from the returned X, K): margin "
                f"{self.original_margin:.3e}"
            )
        if w is not None:
            lines.append(f"worst LMI: {w!r}")
        if self.extra.get("where"):
            lines.append(str(self.extra["where"]))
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


class CertificateFields:
    """Mixin for results that carry a ``certificate``: its headline numbers as read-only properties."""

    certificate: Certificate

    @property
    def variables(self) -> Any:
        """The decision matrices by name (``"X"``, ``"M1"`` …), from ``certificate.variables``."""
        return self.certificate.variables

    @property
    def solver(self) -> str:
        """The solver that ran (``certificate.solver``)."""
        return self.certificate.solver

    @property
    def solver_time(self) -> float:
        """The solver's own time, seconds (``certificate.solver_time``)."""
        return self.certificate.solver_time

    @property
    def margin(self) -> float:
        """Achieved relative margin of the strict LMIs (``certificate.margin``)."""
        return self.certificate.margin


def check_program(
    prog: LMIProgram, y: np.ndarray, required_margin: float, equilibrate: bool = False
) -> tuple[tuple[LMICheck, ...], float]:
    """Rebuild every LMI of ``prog`` at ``y``; return the checks and the achieved margin.

    ``equilibrate=True`` checks ``D⁻¹ F D⁻¹`` instead of ``F``, with ``D = diag(√s_a)`` from the
    diagonal ``s_a`` of the term-size matrix ``|F_0| + Σ_k |F_k| |y_k|`` of the same LMI (Jacobi
    equilibration, recomputed from the numbers checked). A positive diagonal congruence does not
    change the sign of ``F`` — ``F ≺ 0 ⇔ D⁻¹ F D⁻¹ ≺ 0`` exactly — and maps the term-size matrix
    the same way, so the margin rule stays sound (it still bounds the rounding of forming F);
    it only stops badly scaled states (entries of X spanning many decades) from hiding the
    margin. This is how a check in the original coordinates of a state-scaled solve is made.
    """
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
        if equilibrate:
            dg = np.sqrt(np.diagonal(Fa, axis1=1, axis2=2))
            dg = np.where(dg > 0, dg, 1.0)
            Dinv = 1.0 / dg
            F = F * Dinv[:, :, None] * Dinv[:, None, :]
            Fa = Fa * Dinv[:, :, None] * Dinv[:, None, :]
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


@dataclass(frozen=True)
class Verdict:
    """The status of one solve, from the numbers alone (see the module docstring's rules).

    ``checks``/``margin`` are the margin-rule checks of the program as solved (empty/nan when
    the solver returned no values); ``dual`` the Farkas check when one was made.
    """

    status: str
    checks: tuple[LMICheck, ...]
    margin: float
    dual: DualCheck | None
    message: str


def verdict(prog: LMIProgram, result: SolveResult, required_margin: float) -> Verdict:
    """Judge a back end's raw result: ``"feasible"``, ``"infeasible"`` or ``"inaccurate"``.

    "feasible" needs every LMI rebuilt at the returned values to pass the margin rule;
    "infeasible" a checked Farkas certificate (or, only when the solver returns no duals at
    all, the solver's own infeasibility claim, and the message says so); else "inaccurate".
    """
    dchk = None
    if result.y is None:
        checks: tuple[LMICheck, ...] = ()
        margin = float("nan")
        dchk = dual_check(prog, result.duals)
        if dchk is not None and dchk.passed:
            status = "infeasible"
            msg = f"Infeasible: the solver's duals are a checked Farkas certificate ({dchk!r})."
        elif result.status == "infeasible" and dchk is None:
            status = "infeasible"
            msg = "The solver reports primal infeasibility (no dual certificate to check)."
        else:
            status = "inaccurate"
            msg = f"The solver returned no values (status {result.raw_status!r})."
        return Verdict(status, checks, margin, dchk, msg)
    checks, margin = check_program(prog, result.y, required_margin)
    if all(c.satisfied for c in checks):
        return Verdict("feasible", checks, margin, None,
                       "Every LMI rebuilt from the returned values satisfies the margin rule.")
    dchk = dual_check(prog, result.duals)
    if dchk is not None and dchk.passed:
        status = "infeasible"
        msg = (
            "Infeasible: the solver's dual matrices, projected and checked in numpy, are a "
            f"Farkas certificate ({dchk!r})."
        )
    elif result.status == "infeasible" and dchk is None:
        status = "infeasible"
        msg = "The solver reports primal infeasibility (no dual certificate to check)."
    else:
        status = "inaccurate"
        bad = [c for c in checks if not c.satisfied]
        msg = (
            f"{len(bad)} LMI(s) fail the margin rule and no valid Farkas certificate was "
            f"found (solver status {result.raw_status!r}, t = {result.t:.3e}"
            f"{'' if dchk is None else ', ' + repr(dchk)})."
        )
    return Verdict(status, checks, margin, dchk, msg)
