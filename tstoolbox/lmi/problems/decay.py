"""The best certified decay rate and the smallest certified disk (certified bisection).

**Decay rate** (Tanaka & Wang 2001, §3.4; Boyd et al. 1994, §5.1.2). A common ``X ≻ 0`` with

    Σ w_ij [(A_i + B_i K_j) X + X (A_i + B_i K_j)ᵀ + 2α X] ≺ 0        (HalfPlane(α))

for every combination of the relaxation gives ``V' ≤ −2αV`` for ``V = xᵀX⁻¹x`` and every
membership, so ``‖x(t)‖ ≤ √κ(X) e^{−αt} ‖x(0)‖``. For fixed ``X`` and combination ``k``
(``S_k = Σ w_ij G_ij``, ``W_k = Σ w_ij``) this holds iff
``α < −λ_max(X^{-1/2} (S_k X + X S_kᵀ) X^{-1/2}) / (2 W_k)``, so the α a feasible ``X``
certifies is computed exactly and re-checked with the margin rule; the search over α is a
generalized eigenvalue problem, solved by the engine's certified routine
([optimize][tstoolbox.lmi.engine.optimize.optimize]) over feasibility solves. A synthesis step
at ``α < 0`` is designed for ``HalfPlane(0)`` (a controller must stabilize): its Farkas proof
is about ``α = 0`` and proves nothing about ``α`` (issue 27).

**Disk** ``Disk(0, ρ)`` (discrete time only: on a continuous model a disk about 0 reaches into
``Re s ≥ 0`` and certifies no stability, so it is refused there):
``‖X^{-1/2} S_k X^{1/2}‖₂ < ρ W_k`` (the same bound ``lqr_then_verify`` uses), hence
``V(x_{k+1}) < ρ² V(x_k)`` for every membership sequence and ``‖x_k‖ ≤ √κ(X) ρ^k ‖x_0‖`` while the
premises stay in their bounds; the decay rate is ``α = −ln(ρ)/dt``. A disk off the origin,
``Disk(c, ρ)``, places the eigenvalues of every *frozen* closed loop; for time-varying
memberships it gives ``‖x_{k+1}‖_P ≤ (|c| + ρ) ‖x_k‖_P`` only.

With gains ``K`` the solves are [verify_pdc][tstoolbox.verify_pdc]; without, they are
[pdc_synthesis][tstoolbox.pdc_synthesis] with the given options (a bound on the gains, x0 with
input bounds, …) — the answer is then "the largest α a PDC design can certify under these
options". Necessary bounds for the bracket: with ``K``, the spectral abscissa (radius) of the
frozen closed loops at the vertices and pair mid-points; for one vertex the result is minus the
spectral abscissa (to the tolerance).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._exports import deprecated_names
from ..._validation import as_positive_scalar
from ...errors import InvalidInputError
from ...model.regions import Disk, HalfPlane, Region, as_region
from ...model.tsmodel import TSModel
from ..blocks.bounds import user_bounds
from ..blocks.combine import pdc_conditions
from ..blocks.conditions import add_combination_lmis
from ..blocks.relaxations import Combination, get_relaxation
from ..engine.bisect import BisectionResult
from ..engine.certificate import (
    Certificate,
    CertificateFields,
    CheckPlan,
    LMICheck,
    check_program,
)
from ..engine.design import front_end
from ..engine.inputs import check_gains, check_model
from ..engine.optimize import Objective, optimize
from ..engine.options import SolveOptions, merge_options
from ..engine.problem import Problem
from ..engine.program import LMIProgram
from ..engine.results import infeasible_reason, validity_note
from .pdc import PDCDesign, PDCProblem
from .verify import VerifyPDCProblem

__all__ = [
    "DecayRateDesign", "certified_decay_rate", "certified_radius", "max_decay_rate",
    "min_disk_radius"
]


def _combo_matrices(model: TSModel, K: np.ndarray, relax: Any) -> tuple[list, list]:
    _, combos, _, _ = pdc_conditions(model, K, get_relaxation(relax))
    # the plain weighted sums only: a relaxation's own slack variables (Liu–Zhang) are not
    # re-checked at a fixed X; its combinations then give Tanaka–Wang-type sums (sufficient)
    combos = [Combination(c.label, c.weights) for c in combos]
    S, W = [], []
    for c in combos:
        Sm = np.zeros((model.n_states, model.n_states))
        for i, j, w in c.weights:
            Sm = Sm + w * (model.A[i] + model.B[i] @ K[j])
        S.append(Sm)
        W.append(c.total)
    return combos, list(zip(S, W, strict=True))


def _sqrt_pair(X: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    w, V = np.linalg.eigh(0.5 * (X + X.T))
    if w[0] <= 0:
        return None
    return (V * np.sqrt(w)) @ V.T, (V / np.sqrt(w)) @ V.T


def certified_decay_rate(X: Any, mats: list[tuple[np.ndarray, float]]) -> float:
    """The largest α with ``S_k X + X S_kᵀ + 2α W_k X ≺ 0`` for all ``(S_k, W_k)`` (exact).

    Examples
    --------
    >>> import numpy as np
    >>> round(certified_decay_rate(np.eye(2), [(np.diag([-1.0, -3.0]), 1.0)]), 6)
    1.0
    """
    X = np.asarray(X, dtype=float)
    sp = _sqrt_pair(X)
    if sp is None:
        return -np.inf
    _, Xih = sp
    vals = []
    for S, W in mats:
        H = Xih @ (S @ X + X @ S.T) @ Xih
        vals.append(-np.linalg.eigvalsh(0.5 * (H + H.T))[-1] / (2.0 * W))
    return float(min(vals))


def certified_radius(X: Any, mats: list[tuple[np.ndarray, float]], center: float = 0.0) -> float:
    """The smallest ρ with ``‖X^{-1/2} (S_k − c W_k I) X^{1/2}‖₂ < ρ W_k`` for all k (exact).

    Examples
    --------
    >>> import numpy as np
    >>> round(certified_radius(np.eye(2), [(np.diag([0.5, -0.8]), 1.0)]), 6)
    0.8
    """
    X = np.asarray(X, dtype=float)
    sp = _sqrt_pair(X)
    if sp is None:
        return np.inf
    Xh, Xih = sp
    n = X.shape[0]
    return float(max(np.linalg.norm(Xih @ (S - center * W * np.eye(n)) @ Xh, 2) / W
                     for S, W in mats))


@dataclass(frozen=True, repr=False)
class DecayRateDesign(CertificateFields):
    """Result of [max_decay_rate][tstoolbox.max_decay_rate] / [min_disk_radius][tstoolbox.min_disk_radius].

    Attributes
    ----------
    decay_rate : float
        Certified α: ``‖x(t)‖ ≤ √κ(X) e^{−αt} ‖x(0)‖`` for every membership signal while the
        premises stay in their bounds (discrete: ``α = −ln ρ / dt``, from a disk about 0);
        ``nan`` when none was certified (or for a disk off the origin).
    radius : float
        Certified disk radius ρ (disk problems; ``nan`` for half-planes).
    lower, upper : float
        The bracket of the bisected scalar (α for half-planes, ρ for disks).
    other_proved : bool
        Whether the uncertified end of the bracket is proved (necessary bound, Farkas).
    status : str
    certificate : Certificate
        Of the certifying solve (at the bisection value, checked).
    checks : tuple of LMICheck
        The region LMIs rebuilt in numpy at the *reported* value from the same X and K.
    K, X, P : arrays or None
    design : PDCDesign or None
        The synthesis at the certifying step (``K=None``).
    bracket : BisectionResult
    where : str
    """

    decay_rate: float
    radius: float
    lower: float
    upper: float
    other_proved: bool
    status: str
    certificate: Certificate
    checks: tuple[LMICheck, ...]
    K: np.ndarray | None
    X: np.ndarray | None
    P: np.ndarray | None
    design: PDCDesign | None
    bracket: BisectionResult
    problem: str
    where: str
    total_time: float

    def _summary_lines(self) -> list[str]:
        """The certified value, its bracket and where it holds."""
        what = "ρ" if self.problem == "min_disk_radius" else "α"
        lines = [f"{self.problem}: {self.status.upper()}, certified decay rate α = "
                 f"{self.decay_rate:.6g}"
                 + ("" if math.isnan(self.radius) else f" (disk radius ρ = {self.radius:.6g})"),
                 self.bracket.describe(what), self.where, self.certificate.summary()]
        return lines

    def _repr_body(self) -> str:
        return (f"problem={self.problem!r}, status={self.status!r}, "
                f"decay_rate={self.decay_rate:.6g}, radius={self.radius:.6g}, "
                f"bracket=[{self.lower:.6g}, {self.upper:.6g}]")

    def _margin_applies(self) -> bool:
        return False  # the value is tightened until it just holds

    def _unproved(self) -> list[str]:
        other = self.upper if self.problem == "max_decay_rate" else self.lower
        if self.other_proved or not self.bracket.found or math.isinf(other):
            return []
        end = "upper" if self.problem == "max_decay_rate" else "lower"
        return [f"the {end} end {other:.6g} of the bracket is NOT proved (an \"inaccurate\" "
                "solve moved it): a better value may be certifiable — try another solver "
                "(solver=)" + ("" if self.design is None else " or bound the gains "
                               "(synthesis={'max_gain': ...}: a bounded problem is one the "
                               "solver settles)") + "."]


def _recheck_region(model: TSModel, K: np.ndarray, X: np.ndarray, region: Region, relax: Any,
                    margin: float) -> tuple[tuple[LMICheck, ...], bool]:
    """The analysis LMIs at ``region`` rebuilt from (X, K) and checked (plain + equilibrated)."""
    prog = LMIProgram()
    Xv = prog.symmetric("X", model.n_states)
    prog.add("X > 0", -Xv, "strict", "X ≻ 0")
    combos, _ = _combo_matrices(model, K, relax)
    add_combination_lmis(prog, region, Xv, combos, model.A, model.B, K=K)
    y = prog.vector({"X": X})
    plan = CheckPlan()
    c1, _ = check_program(prog, y, margin, plan=plan)
    c2, _ = check_program(prog, y, margin, equilibrate=True, plan=plan)
    ok = all(c.satisfied for c in c1) and all(c.satisfied for c in c2)
    return c1, ok


class _BoundNames:
    """The ``user_bounds`` of the syntheses with the options ``synth`` (a bracket's reason)."""

    def __init__(self, r: int, synth: dict[str, Any]) -> None:
        self.user_bounds = user_bounds(r, synth.get("max_gain"), synth.get("m_bound"))


def _necessary(model: TSModel, K: np.ndarray | None, kind: str,
               center: float) -> tuple[float, str]:
    """The necessary end of the bracket: from the frozen closed loops (with K), else none."""
    if K is None:
        return (math.inf if kind == "halfplane" else 0.0), ""
    r = model.n_vertices
    G = model.A[:, None] + model.B[:, None] @ K[None]
    diag = G[np.arange(r), np.arange(r)]
    mids = 0.25 * (diag[:, None] + diag[None, :] + G + G.transpose(1, 0, 2, 3))
    ev = np.concatenate([np.linalg.eigvals(diag).ravel(), np.linalg.eigvals(mids).ravel()])
    if kind == "halfplane":
        return float(-ev.real.max()), "minus the spectral abscissa of the frozen closed loops"
    return (float(np.abs(ev - center).max()),
            "spectral radius (about the center) of the frozen closed loops")


def _search(model: TSModel, K: np.ndarray | None, kind: str, base: Region | None, relax: Any,
            opts: SolveOptions, synth: dict[str, Any], rtol: float, max_solves: int,
            center: float, t0: float, problem: str) -> DecayRateDesign:
    """α (or ρ) by the engine's certified routine over `verify_pdc` / `pdc_synthesis` problems."""
    margin = float(opts.margin)
    discrete = model.is_discrete

    def region_at(v: float) -> Region:
        part: Region = HalfPlane(v) if kind == "halfplane" else Disk(center, v)
        return part if base is None else base & part

    def at(v: float) -> Problem:
        if K is not None:
            return VerifyPDCProblem(model, K, region_at(v), relax)
        return PDCProblem(model, region_at(v), relax, **synth)

    def about(v: float) -> float | None:
        # a synthesis designs for the region ∩ the stability region (`stabilizing_region`):
        # at α < 0 (ρ > 1) it solves the problem at α = 0 (ρ = 1) — its Farkas proof is about
        # that value, never about v (issue 27: the sign-changing-B model); a disk off the
        # origin cut by the unit disk is no disk of the family: it proves nothing
        if K is not None or region_at(v).within_stability_region(discrete):
            return v
        if kind == "halfplane":
            return 0.0
        return 1.0 if center == 0.0 else None

    def certifies(values: Any, outputs: Any) -> float:
        _, mats = _combo_matrices(model, np.asarray(outputs["K"]), relax)
        if kind == "halfplane":
            return certified_decay_rate(values["X"], mats)
        return certified_radius(values["X"], mats, center)

    nec, reason = _necessary(model, K, kind, center)
    a_scale = float(np.linalg.norm(model.A, 2, axis=(1, 2)).max()) or 1.0
    # an end proved by "infeasible" syntheses holds without the default bounds (they are
    # normalizations, never in a Farkas proof); bounds given in `synthesis` are named
    proof = infeasible_reason(_BoundNames(model.n_vertices, synth) if K is None else None)
    if kind == "halfplane":
        start = nec - 0.5 * max(abs(nec), 1e-3 * a_scale) if math.isfinite(nec) else 0.0
        objective = Objective("α", "maximize", at, bound=nec, bound_reason=reason,
                              certifies=certifies, start=start, scale=a_scale,
                              atol=1e-9 * a_scale, about=about, proof_reason=proof)
    else:
        start = max(nec * 1.05, 1e-3 * a_scale) if K is not None else max(
            a_scale * 0.5, 1e-300)
        objective = Objective("ρ", "minimize", at, bound=nec, bound_reason=reason,
                              certifies=certifies, start=start, scale=a_scale,
                              atol=1e-12 * a_scale, about=about, proof_reason=proof)
    opt = optimize(objective, opts, rtol=rtol, max_solves=max_solves, t_start=t0)
    res = opt.bracket
    assert res is not None
    where = validity_note(model, get_relaxation(relax))
    cert = opt.certificate
    if not opt.found:
        return DecayRateDesign(
            decay_rate=float("nan"), radius=float("nan"), lower=res.lower, upper=res.upper,
            other_proved=res.other_proved, status=cert.status, certificate=cert, checks=(),
            K=None, X=None, P=None, design=None, bracket=res, problem=problem,
            where=where, total_time=time.perf_counter() - t0)
    design = (None if K is not None
              else PDCDesign.from_solution(opt.solution, opt.problem))
    Kp, X = np.asarray(cert.K), np.asarray(cert.X)
    checks, ok = _recheck_region(model, Kp, X, region_at(opt.value), relax, margin)
    if not ok:  # e.g. Liu–Zhang: its slack LMIs, checked in the certificate itself
        checks = cert.lmis
    if kind == "halfplane":
        alpha, rho = opt.value, float("nan")
    else:
        rho = opt.value
        dt = model.dt
        alpha = (-math.log(rho) / dt if (dt is not None and center == 0 and rho > 0)
                 else float("nan"))
    return DecayRateDesign(
        decay_rate=float(alpha), radius=float(rho), lower=res.lower, upper=res.upper,
        other_proved=res.other_proved, status="feasible", certificate=cert, checks=checks,
        K=Kp, X=cert.X, P=cert.P, design=design, bracket=res, problem=problem, where=where,
        total_time=time.perf_counter() - t0)


def _prepare(func: Any, model: Any, K: Any, region: Any, relaxation: Any, rtol: Any,
             max_solves: Any, synthesis: Any) -> tuple[
        TSModel, np.ndarray | None, Region | None, Any, float, int, dict[str, Any]]:
    model = check_model(model)
    get_relaxation(relaxation)
    Kc = None if K is None else check_gains(model, K)
    base = None if region is None else as_region(region, model.is_discrete)
    rtol = as_positive_scalar(rtol, "rtol")
    if not isinstance(max_solves, int) or isinstance(max_solves, bool) or max_solves < 1:
        raise InvalidInputError(f"max_solves must be an int >= 1; received {max_solves!r}.")
    if synthesis is not None and not isinstance(synthesis, dict):
        raise InvalidInputError(f"synthesis must be a dict of pdc_synthesis options; received "
                                f"{type(synthesis).__name__}.")
    synth = dict(synthesis or {})
    if K is not None and synth:
        raise InvalidInputError("synthesis options apply only without K (K is given here).")
    bad = {"region", "relaxation", "decay_rate"} & set(synth)
    if bad:
        raise InvalidInputError(f"synthesis must not set {sorted(bad)}: {func.__name__} sets them.")
    return model, Kc, base, relaxation, rtol, max_solves, synth


@front_end
def max_decay_rate(
    model: TSModel,
    K: Any = None,
    *,
    region: Region | None = None,
    relaxation: Any = "tanaka-wang",
    rtol: float = 1e-3,
    max_solves: int = 30,
    synthesis: dict[str, Any] | None = None,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> DecayRateDesign:
    """The largest certified decay rate α: of the PDC loop with gains ``K``, or of any PDC design.

    Continuous models: the largest α with a common X on ``HalfPlane(α)`` (& ``region``);
    discrete models: the smallest radius ρ of ``Disk(0, ρ)``, reported as ``α = −ln ρ / dt``
    (see [min_disk_radius][tstoolbox.min_disk_radius]). Certified bisection; every feasible
    step is tightened to the exact value its X certifies (module docstring) and re-checked.

    Parameters
    ----------
    model : TSModel
    K : array (r, m, n), optional
        Gains to analyse ([verify_pdc][tstoolbox.verify_pdc] at each step). Without K the steps
        are [pdc_synthesis][tstoolbox.pdc_synthesis] with the options in ``synthesis``.
    region : Region, optional
        Further pole constraints kept at every step (e.g. a sector).
    relaxation : {"tanaka-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
    rtol : float
        Relative width of the final bracket.
    max_solves : int
    synthesis : dict, optional
        [pdc_synthesis][tstoolbox.pdc_synthesis] options (``max_gain``, ``x0``,
        ``input_bound`` …) — the answer is the best α a design can certify under them.
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields, used by every solve;
        anything else is refused.

    Returns
    -------
    DecayRateDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, max_decay_rate
    >>> m = TSModel.from_vertices([[[0.0, 1.0], [-2.0, -3.0]]], [[0.0], [1.0]])  # poles −1, −2
    >>> res = max_decay_rate(m, np.zeros((1, 1, 2)))
    >>> res.status, round(res.decay_rate, 2)       # minus the spectral abscissa
    ('feasible', 1.0)
    """
    t0 = time.perf_counter()
    opts = merge_options(max_decay_rate, options, solve_options)
    model, Kc, base, relax, rtol, ms, synth = _prepare(
        max_decay_rate, model, K, region, relaxation, rtol, max_solves, synthesis)
    if model.is_discrete:
        return _search(model, Kc, "disk", base, relax, opts, synth, rtol, ms, 0.0, t0,
                       "max_decay_rate")
    return _search(model, Kc, "halfplane", base, relax, opts, synth, rtol, ms, 0.0, t0,
                   "max_decay_rate")


@front_end
def min_disk_radius(
    model: TSModel,
    K: Any = None,
    *,
    center: float = 0.0,
    region: Region | None = None,
    relaxation: Any = "tanaka-wang",
    rtol: float = 1e-4,
    max_solves: int = 30,
    synthesis: dict[str, Any] | None = None,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> DecayRateDesign:
    """The smallest certified radius ρ of ``Disk(center, ρ)`` (gains ``K`` or a PDC design).

    A common X on ``Disk(0, ρ)`` (a discrete model) gives ``‖x_k‖ ≤ √κ(X) ρ^k ‖x_0‖`` for every
    membership sequence while the premises stay in bounds; only ``ρ < 1`` certifies asymptotic
    stability. On ``Disk(c, ρ)``, ``c ≠ 0``, the eigenvalues of every frozen closed loop lie in
    the disk, and time-varying memberships only get ``‖x_{k+1}‖_P ≤ (|c| + ρ) ‖x_k‖_P``. Certified bisection with the exact radius each
    feasible X certifies (``‖X^{-1/2}(S_k − cW_k I)X^{1/2}‖₂ / W_k``); the lower end starts at
    the spectral radius of the frozen closed loops (with K).

    Parameters
    ----------
    model : TSModel
    K : array (r, m, n), optional
    center : float
        Center of the disk (real).
    region, relaxation, rtol, max_solves, synthesis, options, **solve_options
        As in [max_decay_rate][tstoolbox.max_decay_rate].

    Returns
    -------
    DecayRateDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, min_disk_radius
    >>> m = TSModel.from_vertices([[[0.5, 0.1], [0.0, 0.3]]], np.zeros((2, 1)), dt=0.1)
    >>> res = min_disk_radius(m, np.zeros((1, 1, 2)))
    >>> res.status, round(res.radius, 3)          # the spectral radius
    ('feasible', 0.5)
    """
    t0 = time.perf_counter()
    opts = merge_options(min_disk_radius, options, solve_options)
    model, Kc, base, relax, rtol, ms, synth = _prepare(
        min_disk_radius, model, K, region, relaxation, rtol, max_solves, synthesis)
    try:
        c = float(center)
    except (TypeError, ValueError):
        raise InvalidInputError(f"center must be a real number; received {center!r}.") from None
    if not math.isfinite(c):
        raise InvalidInputError(f"center must be finite; received {center!r}.")
    if not model.is_discrete and c >= 0:
        raise InvalidInputError(
            f"center = {c:g} on a continuous model: every Disk(center, ρ) then reaches into "
            "Re s ≥ 0 and certifies no stability. Pass center < 0 (a disk in the left "
            "half-plane), use max_decay_rate(model, ...) for the decay rate, or discretize the "
            "model (discretize(model, Ts)) for a spectral-radius bound.")
    _check_center_scale(model, Kc, c)
    return _search(model, Kc, "disk", base, relax, opts, synth, rtol, ms, c, t0,
                   "min_disk_radius")

#: A disk centre farther than this many times the model's scale from 0 is refused.
CENTER_RANGE = 1e12


def _check_center_scale(model: TSModel, K: Any, c: float) -> None:
    """Refuse a centre the disk cannot resolve the eigenvalues from: ``|c|`` above
    `CENTER_RANGE` times the model's scale (``max(1, ‖A_i‖, ‖A_i + B_i K_j‖)``, spectral norms;
    the stability circle's radius 1 for a discrete model). There every radius about ``c`` equals
    ``|c|`` to within the rounding of ``A − cI`` (``u |c|``), so the certified radius says
    nothing about the closed loop — and beyond ~1e154 ``(A − cI)ᵀ(A − cI)`` overflows."""
    A = np.asarray(model.A, float)
    scale = max(1.0, float(np.linalg.norm(A, 2, axis=(1, 2)).max()))
    if K is not None:
        G = A[:, None] + np.einsum("inm,jmk->ijnk", model.B, np.asarray(K, float))
        if np.all(np.isfinite(G)):
            scale = max(scale, float(np.linalg.norm(G.reshape(-1, *G.shape[2:]), 2,
                                                    axis=(1, 2)).max()))
    if abs(c) > CENTER_RANGE * scale:
        raise InvalidInputError(
            f"center must lie within {CENTER_RANGE:g} times the model's scale "
            f"(max(1, ‖A_i‖, ‖A_i + B_i K_j‖) = {scale:.3g}) of 0, i.e. |center| <= "
            f"{CENTER_RANGE * scale:.3g}; received {c!r}. Farther, every disk radius about the "
            "centre equals |center| to double precision and says nothing about the eigenvalues.")


#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"DecayRateResult": ("DecayRateDesign", DecayRateDesign)})
