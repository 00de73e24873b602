"""Where the guarantee holds: certified domains of attraction inside the validity region.

A certificate ``V(x) = xᵀ P x`` decreasing along the TS closed loop (every membership) speaks
about the *nonlinear* plant only where the TS model is exact — inside the model's validity
region ``𝒱 = {x : H x ≤ b}`` ([ValidityRegion][tstoolbox.ValidityRegion]). A level set
``Ω_c = {x : xᵀ P x ≤ c}`` inside ``𝒱`` is then invariant for the plant (V decreases on it, so
no trajectory starting in ``Ω_c`` reaches its boundary) and every trajectory from ``Ω_c`` tends
to 0: ``Ω_c`` is a certified estimate of the domain of attraction (Tanaka & Wang 2001, §3.5;
Khalil, *Nonlinear Systems*, §8.2). The largest such level is
``c* = min_k b_k² / (h_kᵀ P⁻¹ h_k)`` (the ellipsoid touches the face ``k``).

**Enlarging it by synthesis** (ellipsoid in a polytope, Boyd et al. 1994, §5.2.2 and §7.2.3):
with ``X = P⁻¹`` the ellipsoid ``{xᵀ X⁻¹ x ≤ 1}`` lies in ``𝒱`` iff ``h_kᵀ X h_k ≤ b_k²`` (linear
in X); maximize ``s`` subject to ``X ⪰ s R`` (R the shape, e.g. the box half-widths squared),
those face LMIs, the PDC stability conditions ``Σ w Υ_ij ≺ 0`` with ``M_j = K_j X`` and,
optionally, ``‖u‖ ≤ μ`` on the ellipsoid (``[[X, M_jᵀ], [M_j, μ² I]] ⪰ 0``). ``s`` is found by
certified bisection; each feasible X certifies ``s = λ_min(R^{-1/2} X R^{-1/2})`` exactly.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, overload

import numpy as np

from ..._validation import as_finite_array, as_positive_scalar
from ...errors import InvalidInputError
from ...model.regions import Region, as_region, default_region, stability_note, stabilizing_region
from ...model.tsmodel import TSModel
from ...model.validity import ValidityRegion, as_validity, check_premise_bounds
from ..blocks.bounds import (
    domain_region,
    domain_shape,
    norm_bound,
    shape_objective,
    shape_units,
)
from ..blocks.combine import combos_for
from ..blocks.conditions import add_combination_lmis, ellipsoid_in_polytope_lmis
from ..blocks.relaxations import Combination, get_relaxation
from ..engine.bisect import BisectionResult
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import Design, front_end
from ..engine.inputs import check_model
from ..engine.optimize import Objective, optimize
from ..engine.options import SolveOptions, merge_options
from ..engine.problem import Problem, StateData
from ..engine.program import LMIProgram, bmat
from .saturation import SaturatingDomain, saturating_domain

__all__ = [
    "DomainDesign", "DomainOfAttraction", "DomainProblem", "domain_of_attraction",
    "domain_synthesis", "shape_units"
]


@dataclass(frozen=True, repr=False)
class DomainOfAttraction(Design):
    """The certified level set ``{x : xᵀ P x ≤ level}`` inside a validity region.

    Attributes
    ----------
    P : array (n, n)
    level : float
        The largest ``c`` with the level set inside ``validity`` (it touches face ``face``).
    validity : ValidityRegion
    face : int
        Index of the half-space (row of ``validity.H``) the level set touches.
    source : str
        Which certificate gives the decrease of V (problem and region).
    """

    P: np.ndarray
    level: float
    validity: ValidityRegion
    face: int
    source: str

    def contains(self, x: Any) -> Any:
        """``xᵀ P x ≤ level`` for x of shape (n,) (bool) or (N, n) (bool array)."""
        x = as_finite_array(x, "x")
        v = np.einsum("...i,ij,...j->...", x, self.P, x)
        ok = v <= self.level
        return bool(ok) if np.ndim(ok) == 0 else ok

    @property
    def semi_axes(self) -> np.ndarray:
        """Semi-axis lengths of the ellipsoid (ascending)."""
        return np.sqrt(self.level / np.linalg.eigvalsh(self.P))[::-1]

    def extent(self) -> np.ndarray:
        """Largest ``|x_i|`` on the level set, per state: ``√(level · (P⁻¹)_ii)``."""
        return np.sqrt(self.level * np.diag(np.linalg.inv(self.P)))

    def _summary_lines(self) -> list[str]:
        """Where the certificate holds, in words."""
        names = self.validity.names or tuple(f"x{i}" for i in range(self.P.shape[0]))
        ext = ", ".join(f"|{nm}| ≤ {e:.4g}" for nm, e in zip(names, self.extent(), strict=True))
        joint = "joint loop" in self.source  # an output-feedback design: the state is (x, e)
        s, who = ("s = (x, e) : sᵀPs", "of the plant with its observer (e = x − x̂)") if joint \
            else ("x : xᵀPx", "of the plant")
        return [f"domain of attraction: {{{s} ≤ {self.level:.6g}}} inside {self.validity!r} "
                f"(touches face {self.face}); reaches {ext}. Every trajectory {who} "
                f"starting in it stays in it and tends to 0 ({self.source})."]

    def _repr_body(self) -> str:
        return (f"level={self.level:.6g}, extent={self.extent().round(4)}, "
                f"validity={self.validity!r}")

    @property
    def status(self) -> str:
        """Always "feasible": a domain of attraction is only made from a feasible certificate."""
        return "feasible"


#: problems whose ``P`` is a common Lyapunov matrix of the *plant's* loop, and that loop
_PLANT_LOOPS = {
    "quadratic_stability": "the open loop, u = 0",
    "verify_pdc": "the PDC loop u = Σ h_j K_j x with the verified gains",
    "pdc_synthesis": "the PDC loop u = Σ h_j K_j x with the designed gains",
    "domain_synthesis": "the PDC loop u = Σ h_j K_j x with the designed gains",
    "saturating_domain": ("the PDC loop u = Σ h_j K_j x without saturation (the ψ = 0 block of "
                          "the saturated decrease LMI)"),
    "hinf_analysis": "the PDC loop u = Σ h_j K_j x with w = 0",
    "hinf_synthesis": "the PDC loop u = Σ h_j K_j x with w = 0",
}
#: problems with a feasible P that is *not* the plant's quadratic Lyapunov matrix, and why
_NOT_PLANT = {
    "observer_synthesis": (
        "its P is the Lyapunov matrix of the estimation error e = x − x̂ (V = eᵀPe), not of the "
        "plant: it says nothing about where the plant's state converges"),
    "nonquadratic_synthesis": (
        "its Lyapunov function V = xᵀP(h)⁻¹x depends on the memberships: a level set of one "
        "matrix is not invariant"),
    "fuzzy_lyapunov_synthesis": (
        "its Lyapunov function V = xᵀX(h)⁻¹x depends on the memberships: a level set of one "
        "matrix is not invariant"),
}
_WHAT_WORKS = (
    "A domain of attraction needs a common quadratic Lyapunov matrix of the plant's loop: "
    "pass a feasible PDCDesign (pdc_synthesis), DomainDesign (domain_synthesis), HinfDesign, "
    "DecayRateDesign or LQRVerifyDesign, or the Certificate of quadratic_stability / verify_pdc "
    "on a region inside the stability region.")


def _design_parts(design: Any) -> tuple[np.ndarray, Certificate, str]:
    cert = design if isinstance(design, Certificate) else getattr(design, "certificate", None)
    if not isinstance(cert, Certificate):
        raise InvalidInputError(
            "design must be a result with a certificate (PDCDesign, HinfDesign, DecayRateDesign, "
            f"LQRVerifyDesign, DomainDesign) or a Certificate; received {type(design).__name__}.")
    if getattr(design, "status", cert.status) != "feasible":
        raise InvalidInputError(
            f"design is {getattr(design, 'status', cert.status)!r}: only a feasible certificate "
            "gives a Lyapunov function.")
    if type(design).__name__ == "EstimatedOutputFeedbackDesign":
        raise InvalidInputError(
            "design is an EstimatedOutputFeedbackDesign: its joint loop is certified at a decay "
            "rate with premises estimated from x̂, not as one quadratic Lyapunov function of a TS "
            "loop that equals the plant in a state region, so no level set is certified. "
            "Design with measured premises (output_feedback_synthesis(model, C)) for a joint "
            f"domain of attraction in (x, e). {_WHAT_WORKS}")
    problem = cert.problem
    if problem in _NOT_PLANT:
        raise InvalidInputError(
            f"design comes from {problem}: {_NOT_PLANT[problem]}. {_WHAT_WORKS}")
    if problem not in _PLANT_LOOPS:
        raise InvalidInputError(
            f"design comes from {problem!r}, whose P is not known to be a Lyapunov matrix of the "
            f"plant's loop. {_WHAT_WORKS}")
    P = getattr(design, "P", None)
    if P is None:
        P = cert.P
    if P is None:
        raise InvalidInputError("design has no Lyapunov matrix P.")
    return np.asarray(P, dtype=float), cert, problem


def _time_domain(cert: Certificate, model: TSModel | None) -> bool | None:
    """Whether the certified model is discrete: from ``model.dt`` when given (checked against
    the time domain the certificate records), else from the certificate; None if unknown."""
    missing = object()
    dt_cert = cert.extra.get("dt", missing)
    if model is not None:
        if dt_cert is not missing and (dt_cert is None) != (model.dt is None):
            kind = "continuous" if dt_cert is None else f"discrete (dt = {dt_cert:g})"
            raise InvalidInputError(
                f"model is {'continuous' if model.dt is None else 'discrete'}, but the design's "
                f"certificate is for a {kind} model: pass the model the design was made for.")
        return model.is_discrete
    if dt_cert is missing:
        return None
    return dt_cert is not None


def _check_decreasing(cert: Certificate, design: Any, model: TSModel | None) -> None:
    """Refuse unless the certificate makes V strictly decreasing along the plant's loop: its
    region inside the stability region of the model's time domain (decided by ``dt``, the
    shared rule ``tstoolbox.model.regions.stability_note``)."""
    if cert.problem in ("hinf_analysis", "hinf_synthesis"):
        return  # the bounded real lemma contains the Lyapunov inequality (w = 0)
    region = getattr(design, "region", None) or cert.region
    if not isinstance(region, Region):
        raise InvalidInputError("the design's certificate has no region: V is not certified to "
                                "decrease.")
    discrete = _time_domain(cert, model)
    if discrete is None:
        raise InvalidInputError(
            "the certificate does not record the time domain of its model (continuous or "
            "discrete), which decides whether its region is a stability region: pass model=.")
    note = stability_note(region, discrete)
    if note:
        hint = ""
        mrc = getattr(design, "min_radius_certificate", None)
        if isinstance(mrc, Certificate) and getattr(design, "asymptotically_stable", False):
            hint = " Use the result's min_radius_certificate (radius < 1) instead."
        raise InvalidInputError(
            f"{note} V is not certified to decrease, so no level set is invariant.{hint} Design "
            f"or verify on a region inside {default_region(discrete)!r} (pdc_synthesis "
            "intersects with it).")


def _only_with_saturation(**given: Any) -> None:
    """Refuse the saturating analysis' arguments without ``saturation`` (they would be
    ignored)."""
    bad = [k for k, g in given.items() if g is not None and g is not False]
    if bad:
        raise InvalidInputError(
            f"domain_of_attraction: {', '.join(bad)} apply only with saturation=ū (the "
            "saturating analysis solves for a new V); without it the design's own P is used.")


def _saturated_analysis(design: Any, cert: Certificate, model: TSModel | None,
                        v: ValidityRegion, saturation: Any, **kw: Any) -> SaturatingDomain:
    """``domain_of_attraction(..., saturation=ū)``: the design's gains under saturation."""
    if model is None:
        raise InvalidInputError(
            "domain_of_attraction with saturation needs model= (the vertices A_i, B_i the "
            "saturated loop is analysed on).")
    _time_domain(cert, model)  # the model must be the design's time domain
    K = getattr(design, "K", None)
    if K is None:
        raise InvalidInputError(
            f"design comes from {cert.problem} and has no gains K: with saturation, the loop "
            "u = sat(Σ h_j K_j x) needs the PDC gains of a design (PDCDesign, DomainDesign, "
            "HinfDesign, DecayRateDesign, LQRVerifyDesign, SaturatingDomain).")
    return saturating_domain(model, saturation, K=K, box=v, **kw)


def _joint_validity(v: ValidityRegion, e_bound: Any, n: int, names: Any) -> ValidityRegion:
    """The region of ``(x, e)``: ``H x ≤ b`` (where the plant's TS model is exact) and, with
    ``e_bound``, ``|e_i| ≤ e_bound_i``."""
    H = np.hstack([v.H, np.zeros((v.H.shape[0], n))])
    b = np.asarray(v.b, dtype=float)
    if e_bound is not None:
        eb = as_finite_array(e_bound, "e_bound")
        eb = np.broadcast_to(eb, (n,)) if eb.ndim == 0 else eb
        if eb.shape != (n,) or np.any(eb <= 0):
            raise InvalidInputError(
                f"e_bound must be a positive number or {n} positive numbers (a bound on each "
                f"|e_i| = |x_i − x̂_i|); received {e_bound!r}.")
        E = np.eye(n)
        H = np.vstack([H, np.hstack([np.zeros((n, n)), E]), np.hstack([np.zeros((n, n)), -E])])
        b = np.concatenate([b, eb, eb])
    xs = tuple(names) if names else tuple(f"x{i}" for i in range(n))
    return ValidityRegion(H, b, names=xs + tuple(f"e_{s}" for s in xs))


def _joint_domain(design: Any, box: Any, e_bound: Any, model: TSModel | None
                  ) -> DomainOfAttraction:
    """Domain of attraction of the observer-based loop in ``(x, e)``, ``e = x − x̂``.

    The joint certificate of [output_feedback_synthesis][tstoolbox.output_feedback_synthesis]
    is ``V(x, e) = [x; e]ᵀ P [x; e]`` decreasing along ``ΣΣ h_i h_j [[A_i + B_i K_j, −B_i K_j],
    [0, A_i − L_i C_j]]`` for every membership, on a region inside the stability region. With
    measured premises (the only ones ``output_feedback_synthesis`` certifies) plant and
    observer use the same ``h(y)``, so this joint TS loop *is* the plant with its observer
    wherever ``x`` is in the validity region ``H x ≤ b`` — whatever ``e`` is (the error
    dynamics are linear in ``e``). The level set ``{[x; e]ᵀ P [x; e] ≤ c}`` inside
    ``{H x ≤ b}`` (and ``|e| ≤ e_bound`` when given) is therefore invariant for the plant and
    its observer, and attracted to ``(0, 0)`` (Khalil, *Nonlinear Systems*, §8.2, applied to
    the joint state; Tanaka & Wang 2001, §4.3 for the joint loop)."""
    cert = design.certificate
    P = np.asarray(cert.P, dtype=float)
    n = P.shape[0] // 2
    if model is not None:
        model = check_model(model)
        if model.n_states != n:
            raise InvalidInputError(
                f"the design's joint P is {2 * n} × {2 * n} (x and e of {n} states), but model "
                f"has n = {model.n_states} states: pass the model the design was made for.")
    if box is None:
        if model is None or model.validity is None:
            raise InvalidInputError(
                "domain_of_attraction needs the validity region of x: pass box=[(lo, hi), ...] "
                "or a ValidityRegion, or a design made on (or model=) a TSModel with "
                "validity=....")
        v = model.validity
    else:
        v = as_validity(box, n)
        assert v is not None
        if model is not None and model.premises:  # the box of x, as for a state feedback
            check_premise_bounds(v, model.premises, "box")
    _check_decreasing(cert, design, model)
    names = v.names or (model.state_names if model is not None else None)
    joint = _joint_validity(v, e_bound, n, names)
    return DomainOfAttraction(
        P=P, level=joint.max_level(P), validity=joint, face=joint.active(P),
        source=(f"output_feedback_synthesis, joint loop (x, e = x − x̂) on {cert.region!r}: "
                "u = Σ h_j K_j x̂ with the observer, measured premises"))


@overload
def domain_of_attraction(design: Any, box: Any = None, *, model: TSModel | None = None,
                         e_bound: Any = None,
                         saturation: None = None, region: Region | None = None,
                         shape: Any = None, relaxation: Any = "tanaka-wang",
                         rtol: float = 1e-3, max_solves: int = 30,
                         options: SolveOptions | None = None) -> DomainOfAttraction: ...
@overload
def domain_of_attraction(design: Any, box: Any = None, *, model: TSModel | None = None,
                         e_bound: Any = None,
                         saturation: Any, region: Region | None = None, shape: Any = None,
                         relaxation: Any = "tanaka-wang", rtol: float = 1e-3,
                         max_solves: int = 30, options: SolveOptions | None = None
                         ) -> SaturatingDomain: ...
@front_end
def domain_of_attraction(design: Any, box: Any = None, *, model: TSModel | None = None,
                         e_bound: Any = None,
                         saturation: Any = None, region: Region | None = None,
                         shape: Any = None, relaxation: Any = "tanaka-wang",
                         rtol: float = 1e-3, max_solves: int = 30,
                         options: SolveOptions | None = None
                         ) -> DomainOfAttraction | SaturatingDomain:
    """The largest certified level set ``{x : xᵀ P x ≤ c}`` inside the validity region.

    ``c = min_k b_k² / (h_kᵀ P⁻¹ h_k)`` (module docstring) for the Lyapunov matrix ``P`` of a
    feasible design whose ``P`` is a common quadratic Lyapunov matrix of the *plant's* loop
    (not an observer's error, not a membership-dependent V) and whose region lies inside the
    stability region of the model's time domain — decided by ``model.dt`` (the certificate
    records it), not by the region's shape. Then V decreases for every membership; inside the
    validity region the TS model is the plant, so the level set is invariant for the plant and
    attracted to 0.

    Parameters
    ----------
    design : PDCDesign, HinfDesign, DecayRateDesign, LQRVerifyDesign, DomainDesign, OutputFeedbackDesign or Certificate
        An ``OutputFeedbackDesign`` gives the joint domain in ``(x, e)``, ``e = x − x̂``
        (``contains`` takes ``[x, e]`` stacked; ``P`` is 2n × 2n), from its joint certificate.
        Refused: an ``ObserverDesign`` (its P is the error's), an
        ``EstimatedOutputFeedbackDesign``, non-quadratic and fuzzy-Lyapunov designs, and
        certificates on a region outside the stability region.
    box : ValidityRegion or array (n, 2), optional
        Where the model is valid (default: ``model.validity``). With ``model`` given, a box is
        checked against the model's premise bounds like ``TSModel(validity=...)``.
    model : TSModel, optional
        The model the design was made for: supplies ``validity`` and its time domain. Default:
        the design's own ``model`` (every front end records the model it was called on).
    e_bound : float or array (n,), optional
        Only for an [OutputFeedbackDesign][tstoolbox.OutputFeedbackDesign]: a bound on
        ``|e_i| = |x_i − x̂_i|`` added to the region of ``(x, e)`` (default: none — the joint
        loop is exact wherever ``x`` is valid, whatever ``e``).
    saturation : float or array (m,), optional
        Actuators that saturate, ``u = sat(Σ h_j K_j x)`` at ``|u_k| ≤ ū_k``: the design's gains
        ``K`` are analysed with the generalized sector condition
        (``tstoolbox.lmi.problems.saturation``; a new V, its ellipsoid maximized in ``shape``)
        and a [SaturatingDomain][tstoolbox.SaturatingDomain] is
        returned. The design's own P is not used.
    region, shape, relaxation, rtol, max_solves, options
        With ``saturation`` only (see ``tstoolbox.lmi.saturating_domain``): the decay region
        of V (``HalfPlane(α)`` / ``Disk(0, ρ)``, default the stability region), the shape
        ``R`` of ``X ⪰ s R``, the relaxation and the optimization of ``s``.

    Returns
    -------
    DomainOfAttraction or SaturatingDomain

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, pdc_synthesis, domain_of_attraction
    >>> A = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
    >>> m = TSModel.from_vertices(A, [[0.0], [1.0]], validity=[(-1.0, 1.0), (-2.0, 2.0)])
    >>> doa = domain_of_attraction(pdc_synthesis(m, max_gain=20.0))   # the design knows m
    >>> bool(doa.contains(np.zeros(2))), bool(np.all(doa.extent() <= [1.0, 2.0]))
    (True, True)
    """
    if model is None:
        model = getattr(design, "model", None)  # the model the design was made on
    if type(design).__name__ == "OutputFeedbackDesign" and design.status == "feasible":
        return _joint_domain(design, box, e_bound, model)
    if e_bound is not None:
        raise InvalidInputError(
            "e_bound bounds the estimation error of an output-feedback design (a level set in "
            f"(x, e)); design is a {type(design).__name__}: drop e_bound.")
    P, cert, problem = _design_parts(design)
    n = P.shape[0]
    if model is not None:
        model = check_model(model)
        if model.n_states != n:
            raise InvalidInputError(
                f"the design's P is {n} × {n}, but model has n = {model.n_states} states: pass "
                "the model the design was made for.")
    if box is None:
        if model is None or model.validity is None:
            raise InvalidInputError(
                "domain_of_attraction needs the validity region: pass box=[(lo, hi), ...] or a "
                "ValidityRegion, or a design made on (or model=) a TSModel built with "
                "TSModel(..., validity=...).")
        v = model.validity
    else:
        v = as_validity(box, n)
        assert v is not None  # as_validity returns None only for box=None
        if model is not None and model.premises:
            check_premise_bounds(v, model.premises, "box")
    assert v is not None
    if saturation is not None:
        return _saturated_analysis(design, cert, model, v, saturation, region=region,
                                   shape=shape, relaxation=relaxation, rtol=rtol,
                                   max_solves=max_solves, options=options)
    _only_with_saturation(region=region, shape=shape, options=options,
                          relaxation=relaxation != "tanaka-wang", rtol=rtol != 1e-3,
                          max_solves=max_solves != 30)
    _check_decreasing(cert, design, model)
    level = v.max_level(P)
    region = getattr(design, "region", None) or cert.region
    return DomainOfAttraction(P=P, level=level, validity=v, face=v.active(P),
                              source=f"{problem} on {region!r}: {_PLANT_LOOPS[problem]}")




@dataclass(frozen=True, repr=False)
class DomainDesign(CertificateFields):
    """Result of [domain_synthesis][tstoolbox.domain_synthesis].

    Attributes
    ----------
    K : array (r, m, n) or None
    X, P : arrays or None
        ``P = X⁻¹``; the certified domain is ``{x : xᵀ P x ≤ 1}``, inside the validity region.
    domain : DomainOfAttraction or None
        The largest level set of this P inside the validity region (level ≥ 1).
    scale : float
        Certified ``s`` with ``X ⪰ s R``.
    status : str
    certificate : Certificate
    bracket : BisectionResult
    region : Region
    """

    K: np.ndarray | None
    X: np.ndarray | None
    P: np.ndarray | None
    domain: DomainOfAttraction | None
    scale: float
    status: str
    certificate: Certificate
    bracket: BisectionResult
    region: Region
    total_time: float

    def _summary_lines(self) -> list[str]:
        """Verdict, size of the certified domain, where it holds."""
        head = f"domain_synthesis: {self.status.upper()}, X ⪰ {self.scale:.6g}·R"
        lines = [head, self.bracket.describe("s")]
        if self.domain is not None:
            lines.append(self.domain.summary())
        lines.append(self.certificate.summary())
        return lines

    def _repr_body(self) -> str:
        return (f"status={self.status!r}, scale={self.scale:.6g}, "
                f"domain={self.domain!r}")

    def _margin_applies(self) -> bool:
        return False  # the size s is tightened until it just holds

    def _unproved(self) -> list[str]:
        b = self.bracket
        if b.other_proved or not b.found or math.isinf(b.upper):
            return []
        return [f"the upper end s ≤ {b.upper:.6g} of the bracket is NOT proved (an "
                "\"inaccurate\" solve moved it): a larger domain may be certifiable — bound the "
                "gains with m_bound= (a bounded problem is one the solver settles) "
                "or try another solver (solver=)."]


class DomainProblem(Problem):
    """PDC conditions with the ellipsoid ``{xᵀ X⁻¹ x ≤ 1}`` inside the validity region and
    ``X ⪰ s R`` (for one ``s``).

    Units. Every condition is stated with role-carrying data (StateData), so a state scaling
    is a congruence: ``R`` transforms as ``T⁻¹ R T⁻¹`` (role "X"), the face normals as ``H T``
    (role "C"). The well-posedness bounds are stated in the shape of the domain, so that they
    do not depend on the units of the states either: ``‖S₀⁻¹ M_j R^{-1/2}‖₂ ≤ m̄``
    (``[[m̄ S₀², M_j], [M_jᵀ, m̄ R]] ⪰ 0``) and, for an unbounded validity region,
    ``X ⪯ 10³ x_z R`` (see ``tstoolbox.lmi.problems.domain.shape_units``). (Until
    issue 9 they were ``‖M_j‖₂ ≤ m̄`` and ``X ⪯ x̄ I`` with ``m̄`` from ``‖A‖/‖B‖`` and the
    largest half-width: states rescaled by ``diag(1e-3, 1e2)`` made ``m̄ ≈ 1.6e11`` and the
    bound's LMI span 17 decades in the solved coordinates, and the solver returned faces
    violated by 121 — "inaccurate" at ``s = 0.75`` where the unscaled problem certifies 0.99.)
    Input units ``u = S ũ``: ``M_j = S M̃_j T`` (law ``("S", "T")``), the bounds imposed on the
    original ``M_j`` (congruence by ``S⁻¹``); time units (continuous): the region LMIs are
    ``c`` times themselves at the same ``X``, ``M_j``, every other LMI unchanged (a
    Liu–Zhang slack maps back as ``("T", "T", -1)``). So the problem declares
    ``input_scalable`` and ``time_scalable``.
    """

    name = "domain_synthesis"
    input_scalable = True
    time_scalable = True
    #: X ⪰ s R and the faces are inhomogeneous: an "inaccurate" answer on a default bound is
    #: re-solved once with the bounds widened (`tstoolbox.lmi.engine.pipeline`)
    homogeneous = False

    def __init__(self, model: TSModel, validity: ValidityRegion, region: Region,
                 combos: list[Combination], conditions: str, R: np.ndarray, mu: float | None,
                 m_bound: float, s: float, m_weight: np.ndarray | None = None,
                 x_z: float | None = None, m_given: bool = False,
                 region_note: str = "") -> None:
        self.model, self.validity, self.region = model, validity, region
        self.region_note = region_note
        self.combos, self.conditions, self.R = combos, conditions, R
        self.mu, self.m_bound, self.s = mu, m_bound, float(s)
        # the default m̄ is a normalization (never in a Farkas proof: an upper end of the
        # bracket of s holds without it); a given m_bound is part of the problem, named by an
        # "infeasible" that uses it
        self.m_given = bool(m_given)
        self.user_bounds = ({f"M bound M{j}": f"‖M_j R^(-1/2)‖₂ ≤ {m_bound:g} (m_bound)"
                             for j in range(model.n_vertices)} if self.m_given else {})
        self.m_weight = np.ones(model.n_inputs) if m_weight is None else np.asarray(m_weight)
        self.x_z = (float(np.max(validity.b**2 / np.einsum("ki,ij,kj->k", validity.H, R,
                                                           validity.H)))
                    if x_z is None else float(x_z))
        self._data = StateData(model, R=(R, "X"), H=(validity.H, "C"))

    def at(self, s: float) -> DomainProblem:
        """The same problem for another ``s``."""
        return DomainProblem(self.model, self.validity, self.region, self.combos,
                             self.conditions, self.R, self.mu, self.m_bound, s, self.m_weight,
                             self.x_z, self.m_given, self.region_note)

    def data(self) -> StateData:
        return self._data

    def build(self, prog: LMIProgram, d: StateData) -> None:
        n, m, r = d.n, d.m, d.r
        v, s, mu, mb = self.validity, self.s, self.mu, self.m_bound
        R = d["R"]
        X = prog.symmetric("X", n, role="state")
        Ms = [prog.full(f"M{j}", m, n, role="input_state") for j in range(r)]
        prog.add("X > 0", -X, "strict", "X ≻ 0")
        add_combination_lmis(prog, self.region, X, self.combos, d.A, d.B, Ms=Ms,
                             region_scale=d.region_scale)
        ellipsoid_in_polytope_lmis(prog, X, v, H=d["H"])
        prog.add("X >= s R", s * R - X, "nonstrict", "X ⪰ s R")
        if not v.bounded:
            prog.add("X bound", X - 1e3 * self.x_z * R, "normalization", "X ⪯ 10³ x_z R")
        if mu is not None:
            # on the original M_j = S M̃_j, balanced: congruence by diag(I, S/μ) of
            # [[X, M_jᵀ], [M_j, μ² I]] — not [[X̃, M̃ᵀ], [M̃, μ² S⁻²]], whose constant block
            # μ² S⁻² can be 1e-14 next to X̃ ~ 1 (B ~ 1e-8 in canonical units), below what a
            # margin relative to the LMI's size resolves
            G = np.diag(d.input_scale / mu)
            for j, Mj in enumerate(Ms):
                prog.add(f"input bound M{j}",
                         -bmat([[X, Mj.T @ G], [G @ Mj, np.eye(m)]]),
                         "nonstrict", "[[X, M_jᵀ], [M_j, μ² I]] ⪰ 0")
        for j, Mj in enumerate(Ms):
            prog.add(f"M bound M{j}", -norm_bound(Mj, mb, self.m_weight * d.input_scale, R),
                     "nonstrict" if self.m_given else "normalization",
                     "‖S₀⁻¹ M_j R^{-1/2}‖₂ ≤ m_bound")
        prog.initial["X"] = 0.5 * max(s, 0.0) * R

    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        X = values["X"]
        return {"K": np.stack([np.linalg.solve(X.T, values[f"M{j}"].T).T
                               for j in range(d.r)])}

    def check_values(self, values: Any, outputs: Any) -> dict[str, np.ndarray]:
        K = np.asarray(outputs["K"])
        return {**values, "X": values["X"],  # (+ a relaxation's slack matrices, as received)
                **{f"M{j}": K[j] @ values["X"] for j in range(K.shape[0])}}

    def objective(self) -> Objective:
        """Maximize ``s`` (``X ⪰ s R``): a feasible X certifies ``λ_min(R^{-1/2} X R^{-1/2})``
        exactly; ``X ⪰ sR`` must fit the faces, ``s ≤ min_k b_k² / h_kᵀ R h_k`` (necessary)."""
        return shape_objective(self.validity, self.R, self.at)

    def description(self) -> str:
        mu = self.mu
        return (f"domain_synthesis at s = {self.s:.6g}: X ⪰ s R, ellipsoid {{xᵀX⁻¹x ≤ 1}} inside "
                f"{self.validity!r} (h_kᵀ X h_k ≤ b_k²), PDC conditions on {self.region!r} "
                f"({self.conditions}), K_j = M_j X⁻¹"
                f"{'' if mu is None else f', ‖u‖ ≤ {mu:g} on the ellipsoid'}")


@overload
def domain_synthesis(
    model: TSModel, box: Any = None, region: Region | None = None,
    relaxation: Any = "tanaka-wang", *, shape: Any = None, input_bound: float | None = None,
    saturation: None = None, m_bound: float | None = None, rtol: float = 1e-3,
    max_solves: int = 30, options: SolveOptions | None = None, **solve_options: Any,
) -> DomainDesign: ...
@overload
def domain_synthesis(
    model: TSModel, box: Any = None, region: Region | None = None,
    relaxation: Any = "tanaka-wang", *, shape: Any = None, input_bound: float | None = None,
    saturation: Any, m_bound: float | None = None, rtol: float = 1e-3,
    max_solves: int = 30, options: SolveOptions | None = None, **solve_options: Any,
) -> SaturatingDomain: ...
@front_end
def domain_synthesis(
    model: TSModel,
    box: Any = None,
    region: Region | None = None,
    relaxation: Any = "tanaka-wang",
    *,
    shape: Any = None,
    input_bound: float | None = None,
    saturation: Any = None,
    m_bound: float | None = None,
    rtol: float = 1e-3,
    max_solves: int = 30,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> DomainDesign | SaturatingDomain:
    """PDC gains that maximize the certified domain of attraction inside the validity region.

    Maximize ``s`` subject to ``X ⪰ s R``, ``h_kᵀ X h_k ≤ b_k²`` (the ellipsoid
    ``{xᵀ X⁻¹ x ≤ 1}`` inside ``{H x ≤ b}``), the PDC region conditions ``Σ w Υ_ij ≺ 0`` with
    ``M_j = K_j X`` (module docstring) and optionally ``[[X, M_jᵀ], [M_j, μ² I]] ⪰ 0``
    (``‖u‖ ≤ μ`` on the ellipsoid). Certified bisection on ``s``.

    Parameters
    ----------
    model : TSModel
    box : ValidityRegion or array (n, 2), optional
        Default: ``model.validity``.
    region : Region, optional
        Pole region (default: the stability region; a region not inside it is intersected with
        it, as in pdc_synthesis).
    relaxation : {"tanaka-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
    shape : array (n, n), optional
        SPD ``R`` (default: for a box, ``diag(min(|lo_i|, hi_i)²)`` over the bounded states,
        else I scaled to the region).
    input_bound : float, optional
        ``‖u(t)‖₂ ≤ μ`` for trajectories in the domain: the actuators never saturate there.
    saturation : float or array (m,), optional
        Actuators that *may* saturate, ``u = sat(Σ h_j K_j x)`` at ``|u_k| ≤ ū_k``: the
        generalized sector condition (``tstoolbox.lmi.problems.saturation``,
        Tarbouriech et al. 2011) and a
        [SaturatingDomain][tstoolbox.SaturatingDomain] result; ``region``
        is then the decay of V (``HalfPlane(α)`` / ``Disk(0, ρ)``). Not with ``input_bound``.
        (For a quadratic V the largest ellipsoid is the same as with ``|u_k| ≤ ū_k`` and no
        saturation — module docstring of ``tstoolbox.lmi.problems.saturation``; the gains differ.)
    m_bound : float, optional
        ``‖M_j R^{-1/2}‖₂ ≤ m_bound``, part of the problem (checked; an "infeasible" step that
        uses it, and the bracket end it moves, names it). Default: a normalization, never in a
        Farkas proof, so an upper end of the bracket of s holds without it: ``‖S₀⁻¹ M_j R^{-1/2}‖₂ ≤ 1e3 · max(1, ‖A_z‖/
        ‖B_z S₀‖) · x_z`` in the shape coordinates ``z = R^{-1/2} x`` and canonical input units
        ``S₀``, see ``tstoolbox.lmi.problems.domain.shape_units``: it does not depend on the
        units of states, inputs or time).
    rtol, max_solves
        Bisection tolerance and budget.
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.
        (Solved in scaled states by default: every LMI is stated with role-carrying data, so the
        scaled LMIs are congruent to the original ones.)

    Returns
    -------
    DomainDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, domain_synthesis
    >>> A = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
    >>> m = TSModel.from_vertices(A, [[0.0], [1.0]], validity=[(-1.0, 1.0), (-2.0, 2.0)])
    >>> d = domain_synthesis(m, input_bound=10.0, rtol=1e-2)
    >>> d.status, bool(d.domain.level >= 1.0), bool(np.all(d.domain.extent() <= [1.0, 2.0]))
    ('feasible', True, True)
    """
    t0 = time.perf_counter()
    opts = merge_options(domain_synthesis, options, solve_options)
    model = check_model(model)
    if saturation is not None:
        if input_bound is not None:
            raise InvalidInputError(
                "domain_synthesis: pass input_bound= (‖u‖ ≤ μ on the domain, no saturation) or "
                f"saturation= (|u_k| ≤ ū_k, saturation allowed), not both; received "
                f"input_bound={input_bound!r} and saturation={saturation!r}.")
        return saturating_domain(model, saturation, box=box, region=region, shape=shape,
                                 relaxation=relaxation, m_bound=m_bound, rtol=rtol,
                                 max_solves=max_solves, options=opts)
    n, r = model.n_states, model.n_vertices
    v = domain_region(model, box, "domain_synthesis")
    assert v is not None
    # V must decrease for the level set to be invariant: the shared rule of every design
    reg, region_note = stabilizing_region(as_region(region, model.is_discrete, closed_loop=True),
                                          model.is_discrete)
    R = domain_shape(v, shape, n)
    mu = None if input_bound is None else as_positive_scalar(input_bound, "input_bound")
    relax = get_relaxation(relaxation)
    combos, cond = combos_for(relax, r, [model.B], model=model)
    x_z, s0, mb0 = shape_units(model, v, R)
    if m_bound is None:
        mb, m_weight = mb0, 1.0 / s0
    else:
        mb, m_weight = as_positive_scalar(m_bound, "m_bound"), np.ones(model.n_inputs)
    rtol = as_positive_scalar(rtol, "rtol")
    if not isinstance(max_solves, int) or isinstance(max_solves, bool) or max_solves < 1:
        raise InvalidInputError(f"max_solves must be an int >= 1; received {max_solves!r}.")

    base = DomainProblem(model, v, reg, combos, cond, R, mu, mb, 0.0, m_weight, x_z,
                         m_given=m_bound is not None, region_note=region_note)
    opt = optimize(base, opts, rtol=rtol, max_solves=max_solves, t_start=t0)
    res = opt.bracket
    assert res is not None
    if opt.found:
        cert = opt.certificate
        X = np.asarray(cert.X)
        P = np.linalg.inv(X)
        P = 0.5 * (P + P.T)
        doa = DomainOfAttraction(P=P, level=v.max_level(P), validity=v, face=v.active(P),
                                 source=f"domain_synthesis on {reg!r}: "
                                        f"{_PLANT_LOOPS['domain_synthesis']}")
        K = np.asarray(cert.K)
        status = "feasible"
    else:
        cert = opt.certificate  # the last solve's
        X = P = K = None  # type: ignore[assignment]
        doa = None
        status = cert.status
    return DomainDesign(K=K, X=X, P=P, domain=doa, scale=res.value, status=status,
                        certificate=cert, bracket=res, region=reg,
                        total_time=time.perf_counter() - t0)


