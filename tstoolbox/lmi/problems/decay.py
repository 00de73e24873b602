"""The best certified decay rate and the smallest certified disk (certified bisection).

**Decay rate** (Tanaka & Wang 2001, §3.4; Boyd et al. 1994, §5.1.2). A common ``X ≻ 0`` with

    Σ w_ij [(A_i + B_i K_j) X + X (A_i + B_i K_j)ᵀ + 2α X] ≺ 0        (HalfPlane(α))

for every combination of the relaxation gives ``V' ≤ −2αV`` for ``V = xᵀX⁻¹x`` and every
membership, so ``‖x(t)‖ ≤ √κ(X) e^{−αt} ‖x(0)‖``. For fixed ``X`` and combination ``k``
(``S_k = Σ w_ij G_ij``, ``W_k = Σ w_ij``) this holds iff
``α < −λ_max(X^{-1/2} (S_k X + X S_kᵀ) X^{-1/2}) / (2 W_k)``, so the α a feasible ``X``
certifies is computed exactly and re-checked with the margin rule; the search over α is a
generalized eigenvalue problem, solved by certified bisection
([bisect_certified][tstoolbox.lmi.engine.bisect.bisect_certified]) over feasibility solves.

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

from ..._validation import as_positive_scalar
from ...errors import InvalidInputError
from ...model.regions import Disk, HalfPlane, Region, as_region
from ...model.tsmodel import TSModel
from ..blocks.bounds import user_bounds
from ..blocks.combine import pdc_conditions
from ..blocks.conditions import add_combination_lmis
from ..blocks.relaxations import Combination, get_relaxation
from ..engine.bisect import BisectionResult, bisect_certified
from ..engine.certificate import Certificate, CertificateFields, LMICheck, check_program
from ..engine.inputs import check_gains, check_model
from ..engine.options import SolveOptions, merge_options
from ..engine.program import LMIProgram
from ..engine.results import bracket_status, infeasible_reason, validity_note
from .pdc import PDCDesign, pdc_synthesis
from .verify import verify_pdc

__all__ = [
    "DecayRateResult", "certified_decay_rate", "certified_radius", "max_decay_rate",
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
class DecayRateResult(CertificateFields):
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

    def summary(self) -> str:
        """The certified value, its bracket and where it holds."""
        what = "ρ" if self.problem == "min_disk_radius" else "α"
        lines = [f"{self.problem}: {self.status.upper()}, certified decay rate α = "
                 f"{self.decay_rate:.6g}"
                 + ("" if math.isnan(self.radius) else f" (disk radius ρ = {self.radius:.6g})"),
                 self.bracket.describe(what), self.where, self.certificate.summary()]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"DecayRateResult(problem={self.problem!r}, status={self.status!r}, "
                f"decay_rate={self.decay_rate:.6g}, radius={self.radius:.6g}, "
                f"bracket=[{self.lower:.6g}, {self.upper:.6g}])")


def _recheck_region(model: TSModel, K: np.ndarray, X: np.ndarray, region: Region, relax: Any,
                    margin: float) -> tuple[tuple[LMICheck, ...], bool]:
    """The analysis LMIs at ``region`` rebuilt from (X, K) and checked (plain + equilibrated)."""
    prog = LMIProgram()
    Xv = prog.symmetric("X", model.n_states)
    prog.add("X > 0", -Xv, "strict", "X ≻ 0")
    combos, _ = _combo_matrices(model, K, relax)
    add_combination_lmis(prog, region, Xv, combos, model.A, model.B, K=K)
    y = prog.vector({"X": X})
    c1, _ = check_program(prog, y, margin)
    c2, _ = check_program(prog, y, margin, equilibrate=True)
    ok = all(c.satisfied for c in c1) and all(c.satisfied for c in c2)
    return c1, ok


class _BoundNames:
    """The ``user_bounds`` of the syntheses with the options ``synth`` (a bracket's reason)."""

    def __init__(self, r: int, synth: dict[str, Any]) -> None:
        self.user_bounds = user_bounds(r, synth.get("max_gain"), synth.get("m_bound"))


def _search(model: TSModel, K: np.ndarray | None, kind: str, base: Region | None, relax: Any,
            opts: SolveOptions, synth: dict[str, Any], rtol: float, max_solves: int,
            center: float, t0: float, problem: str) -> DecayRateResult:
    margin = float(opts.margin)

    def region_at(v: float) -> Region:
        part: Region = HalfPlane(v) if kind == "halfplane" else Disk(center, v)
        return part if base is None else base & part

    def gains_x(payload: Any) -> tuple[np.ndarray, np.ndarray] | None:
        cert = payload if isinstance(payload, Certificate) else payload.certificate
        if cert.X is None or cert.K is None:
            return None
        return np.asarray(cert.K), np.asarray(cert.X)

    tightened: dict[float, tuple[LMICheck, ...]] = {}

    def solve(v: float) -> tuple[str, Any]:
        reg = region_at(v)
        if K is not None:
            cert = verify_pdc(model, K, reg, relaxation=relax, options=opts)
            return bracket_status(cert), cert
        des = pdc_synthesis(model, reg, relax, options=opts, **synth)
        return bracket_status(des.certificate), des

    def tighten(payload: Any, v: float) -> float | None:
        gx = gains_x(payload)
        if gx is None:
            return None
        Kp, X = gx
        _, mats = _combo_matrices(model, Kp, relax)
        if kind == "halfplane":
            exact = certified_decay_rate(X, mats)
            cands = [exact - e * max(abs(exact), 1e-300) for e in (1e-6, 1e-4, 1e-2)]
            cands = [c for c in cands if c > v]
        else:
            exact = certified_radius(X, mats, center)
            cands = [exact * (1 + e) for e in (1e-6, 1e-4, 1e-2)]
            cands = [c for c in cands if c < v]
        for c in cands:
            checks, ok = _recheck_region(model, Kp, X, region_at(c), relax, margin)
            if ok:
                tightened[c] = checks
                return c
        return None

    # necessary bounds from the frozen closed loops (with K), else none
    nec = math.inf if kind == "halfplane" else 0.0
    reason = ""
    if K is not None:
        r = model.n_vertices
        G = model.A[:, None] + model.B[:, None] @ K[None]
        diag = G[np.arange(r), np.arange(r)]
        mids = 0.25 * (diag[:, None] + diag[None, :] + G + G.transpose(1, 0, 2, 3))
        ev = np.concatenate([np.linalg.eigvals(diag).ravel(), np.linalg.eigvals(mids).ravel()])
        if kind == "halfplane":
            nec = float(-ev.real.max())
            reason = "minus the spectral abscissa of the frozen closed loops"
        else:
            nec = float(np.abs(ev - center).max())
            reason = "spectral radius (about the center) of the frozen closed loops"
    a_scale = float(np.linalg.norm(model.A, 2, axis=(1, 2)).max()) or 1.0
    # an end proved by "infeasible" syntheses holds without the default bounds (they are
    # normalizations, never in a Farkas proof); bounds given in `synthesis` are named
    proof = infeasible_reason(_BoundNames(model.n_vertices, synth) if K is None else None)
    if kind == "halfplane":
        start = nec - 0.5 * max(abs(nec), 1e-3 * a_scale) if math.isfinite(nec) else 0.0
        res = bisect_certified(solve, lower=-math.inf, upper=nec, sense="max", rtol=rtol,
                               atol=1e-9 * a_scale, max_solves=max_solves, tighten=tighten,
                               start=start, scale=a_scale, upper_reason=reason,
                               infeasible_reason=proof)
    else:
        start = max(nec * 1.05, 1e-3 * a_scale) if K is not None else max(
            a_scale * 0.5, 1e-300)
        res = bisect_certified(solve, lower=nec, upper=math.inf, sense="min", rtol=rtol,
                               atol=1e-12 * a_scale, max_solves=max_solves, tighten=tighten,
                               start=start, scale=a_scale, lower_reason=reason,
                               infeasible_reason=proof)
    payload = res.payload
    if payload is None:
        last = res.steps[-1] if res.steps else None
        pl = solve(last.value)[1] if last is not None else solve(start)[1]
        cert = pl if isinstance(pl, Certificate) else pl.certificate
        return DecayRateResult(
            decay_rate=float("nan"), radius=float("nan"), lower=res.lower, upper=res.upper,
            other_proved=res.other_proved, status=cert.status, certificate=cert, checks=(),
            K=None, X=None, P=None, design=None, bracket=res, problem=problem,
            where=validity_note(model, get_relaxation(relax)), total_time=time.perf_counter() - t0)
    cert = payload if isinstance(payload, Certificate) else payload.certificate
    design = None if isinstance(payload, Certificate) else payload
    checks = tightened.get(res.value)
    if checks is None:
        Kp, X = gains_x(payload)  # type: ignore[misc]
        checks, ok = _recheck_region(model, Kp, X, region_at(res.value), relax, margin)
        if not ok:  # e.g. Liu–Zhang: its slack LMIs, checked in the certificate itself
            checks = cert.lmis
    if kind == "halfplane":
        alpha, rho = res.value, float("nan")
    else:
        rho = res.value
        dt = model.dt
        alpha = (-math.log(rho) / dt if (dt is not None and center == 0 and rho > 0)
                 else float("nan"))
    return DecayRateResult(
        decay_rate=float(alpha), radius=float(rho), lower=res.lower, upper=res.upper,
        other_proved=res.other_proved, status="feasible", certificate=cert, checks=checks,
        K=None if cert.K is None else np.asarray(cert.K), X=cert.X, P=cert.P, design=design,
        bracket=res, problem=problem, where=validity_note(model, get_relaxation(relax)),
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
) -> DecayRateResult:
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
    DecayRateResult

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
) -> DecayRateResult:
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
    DecayRateResult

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
    return _search(model, Kc, "disk", base, relax, opts, synth, rtol, ms, c, t0,
                   "min_disk_radius")
