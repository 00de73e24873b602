"""Robust certified designs: one set of gains for the robots of the ±15 % parameter box.

Issue 24 item 1. The certified design (`pendubot.certified`) falls on robots whose pendulum
input gain σ6 is well below nominal. Three designs here, all with
[robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis] (Tanaka & Wang 2001), gains scheduled
on the heading rate ζ only, an x0 ellipsoid around the Figure 3 state and an input bound:

`robust_design` — **the robust design** of `pendubot all`: the robots of `box_design` (27 of
the ±15 % box, `BOX_ROBOTS`) *with the computation delay*: each robot's exact ZOH model with an
input delay of one sample (``discretize(..., input_delay=Ts)``, state ``ξ = (z, u_{k−1})``:
the command computed at sample k is applied from k + 1, the real robot's firmware timing), the
paper's pitch rows (11), look-ahead d = 0.2 m, radius 0.998, ``‖u‖ ≤ 1000 rad/s²`` on the
ellipsoid ``diag(default_x0(), I)``. The law is a `pendubot.delay_design.DelayedController`
and is meant for the plant *with* that delay (``simulate_plant(..., delay=1)``,
``monte_carlo(..., delay=1)``; without the delay it falls). What is proven and what is
checked:

* proven: ``V = ξᵀPξ`` contracts by 0.998² per sample, for every heading-rate membership, on
  every model in the convex hull of the 27 robots' delayed models (relative margin 2.8e-5;
  κ(X) ≈ 9e8 in ξ's units, which mix metres and radians with commands of 1000 rad/s², but
  ≈ 900 balanced to a unit diagonal, so the toolbox does not call it a needle);
* checked (tests, numpy: each robot's delayed model rebuilt with ``scipy.linalg.expm``): all
  2¹⁰ corners of the box (worst 0.997755) and 200 random robots (seed 11, worst 0.997664)
  satisfy the same Tanaka–Wang conditions — sampled robots, not a proof for every robot;
* not covered: the pitch nonlinearity, the premise held over a sample, the motors' reaction
  torque (with the reaction pitch rows the 27 delayed robots have no common certificate at
  0.998: `pendubot.delay_design.box_delay_design`, docs/pendubot/beyond.md).

Why d = 0.2 m: at d = 5 cm the same family has a certificate too, but a lateral error then
needs a large heading change, and 14 % of the Monte Carlo robots leave the validity slab
|ζ| ≤ Ω (heading rates up to 4 rad/s).

`box_design` — the same 27 robots without delay: certified on their exact ZOH models, i.e. on
their convex hull of models, at radius 0.998. **Why not interval premises:** the issue asked for the σ's as
unscheduled premises with bounds proven over the box. Every such enclosure contains the σ3,
σ6 values that corner robots attain (σ3 ∈ [0.723, 1.359], σ6 ∈ [0.156, 2.57] × nominal,
`attained_sigma_ranges`) with the other σ's nominal, and that sub-box alone has no certificate
at radius 0.998, even without the input bound (a checked Farkas certificate, margin bound
1.6e-8; also "infeasible" at ±10 % and "inaccurate" at ±5 % with the input bound) — so none
exists at any radius ≤ 0.998. The σ6 interval alone ([0.156, 2.57]) is "inaccurate" with a dual
bound of 3e-10: the problem sits on the edge of infeasibility, which is why the solve was
"inaccurate" and not a scaling or solver defect (cvxopt, clarabel give no certificate either).
The product of intervals contains robots that do not exist: the σ's move together (their
correlation, e.g. 0.40 between σ3 and σ6). Real robots are easier: the two robots with the
extreme σ6 have a common certificate (`robot_pair_family`), and the 27 robots of `box_design`
too. What is proven and what is checked:

* proven: ``V = zᵀPz`` contracts by 0.998² per sample, for every heading-rate membership, on
  every model in the convex hull of the 27 robots' models (certificate margin 4.8e-5, no
  fragility warning);
* checked (numpy, `robot_condition`: the robot's own ZOH by ``scipy.linalg.expm`` and the
  same Tanaka–Wang conditions, convex in the model): all 2¹⁰ corners of the box (worst 0.997723)
  and 1000 random robots (seed 2, worst 0.997656) satisfy them — sampled robots, not a proof for
  every robot of the box;
* not covered: the pitch nonlinearity, the ZOH with the premise held over a sample, delay.

`sigma_box_design` (formerly ``robust_design``) — the earlier prototype: σ3 and σ6 enter the model (11) only in the input
matrix ``B`` (rows ω1', ω2'), so the per-vertex ZOH input matrices ``H_i = ∫₀^Ts e^{A_i s} ds B``
are *affine* in them and the discrete TS model over a box of (σ3, σ6) is exact (the
[with_parameters][tstoolbox.with_parameters] model). Its default box σ6 ∈ [0.15, 1.2] × nominal
(every other parameter nominal) covers the direction of the certified design's Monte Carlo
failures.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

import tstoolbox
from tstoolbox import Disk, Premise, TSModel
from tstoolbox._validation import as_positive_scalar
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.engine.threads import blas_single_thread

from .certified import (
    ACTUATOR_LIMITS,
    CertifiedController,
    certified_lpv,
    default_x0,
    solve_on_the_slab,
    validity_slab,
)
from .mass_matrix import _check_params, sigmas
from .parameters import Parameters

if TYPE_CHECKING:
    from .delay_design import DelayedController

__all__ = [
    "BOX_ROBOTS",
    "BoxDesign",
    "RobustDelayDesign",
    "SigmaBoxDesign",
    "attained_sigma_ranges",
    "box_design",
    "robot_condition",
    "robot_model",
    "robot_pair_family",
    "robust_design",
    "sigma_box_design",
]


@dataclass(frozen=True, eq=False)
class SigmaBoxDesign:
    """Result of [sigma_box_design][pendubot.robust_design.sigma_box_design].

    Attributes
    ----------
    K : array (2, 2, 8)
        Gains on the heading-rate vertices (ζ = −Ω, +Ω), as `CertifiedDesign.K`.
    controller : CertifiedController
        The law with these gains (memberships of ζ from `model`).
    model : TSModel
        The nominal discrete TS model (ZOH) whose heading-rate memberships the controller uses.
    family : TSModel
        The discrete TS model over the box (premises ζ, σ3, σ6), the certificate's model.
    box : dict
        ``{"sigma3": (lo, hi), "sigma6": (lo, hi)}``, absolute values.
    P, X : arrays (8, 8)
    radius, input_bound : float
    x0 : array (8, 8)
    design : RobustPDCDesign
    """

    K: np.ndarray
    controller: CertifiedController = field(repr=False)
    model: TSModel = field(repr=False)
    family: TSModel = field(repr=False)
    box: dict[str, tuple[float, float]]
    P: np.ndarray = field(repr=False)
    X: np.ndarray = field(repr=False)
    radius: float
    input_bound: float
    x0: np.ndarray = field(repr=False)
    design: Any = field(repr=False)

    @property
    def status(self) -> str:
        """The certificate's status."""
        return str(self.design.status)


def _factory(cont: TSModel, Ts: float) -> Any:
    """``(σ3, σ6) ↦`` the ZOH TS model: ``G_i = e^{A_i Ts}`` (independent of σ) and
    ``H_i = Γ_i B(σ)``, ``Γ_i = ∫₀^Ts e^{A_i s} ds`` (the top-right block of
    ``exp([[A_i, I], [0, 0]] Ts)``), computed once; the nominal model is `tstoolbox.discretize`'s."""
    from scipy.linalg import expm

    n = cont.n_states
    gamma = np.stack([expm(np.block([[A, np.eye(n)], [np.zeros((n, 2 * n))]]) * Ts)[:n, n:]
                      for A in cont.A])
    nominal = tstoolbox.discretize(cont, Ts, method="zoh")

    def model(sigma3: float, sigma6: float) -> TSModel:
        B = np.array(cont.B)
        B[:, 6, :] = sigma3
        B[:, 7, :] = sigma6
        return nominal.replace(B=gamma @ B)

    return model


def attained_sigma_ranges(spread: float = 0.15, params: Parameters | None = None
                          ) -> dict[str, tuple[float, float, tuple[float, ...], tuple[float, ...]]]:
    """The smallest and largest σ1…σ6 (as factors of nominal) over the 2¹⁰ corners of the
    ±``spread`` box of the ten physical parameters (`pendubot.robust.VARIED_PARAMETERS`), with
    the corners that attain them: ``{name: (lo, hi, corner_lo, corner_hi)}``.

    These values are *attained* by robots of the box, so every enclosure of σ over the box
    (every interval premise "whose bounds are proven over the box") contains them; they are not
    themselves proven bounds (σ6 is a difference of nearly equal terms, not monotone).

    Examples
    --------
    >>> r = attained_sigma_ranges(0.15)
    >>> [round(v, 3) for v in r["sigma6"][:2]], [round(v, 3) for v in r["sigma3"][:2]]
    ([0.156, 2.57], [0.723, 1.359])
    """
    import itertools

    from .robust import VARIED_PARAMETERS

    p = _check_params(params)
    sp = as_positive_scalar(spread, "spread")
    if not sp < 1:
        raise InvalidInputError(f"spread must be in (0, 1); received {spread}.")
    s0 = sigmas(p)
    out: dict[str, tuple[float, float, tuple[float, ...], tuple[float, ...]]] = {}
    for c in itertools.product((1 - sp, 1 + sp), repeat=len(VARIED_PARAMETERS)):
        s = sigmas(p.replace(**{k: getattr(p, k) * f
                                for k, f in zip(VARIED_PARAMETERS, c, strict=True)}))
        for k, v in s.items():
            f = v / s0[k]
            lo, hi, clo, chi = out.get(k, (np.inf, -np.inf, c, c))
            out[k] = (min(lo, f), max(hi, f), c if f < lo else clo, c if f > hi else chi)
    return out


def robot_pair_family(robots: tuple[Parameters, Parameters], *, Ts: float = 0.01,
                      lookahead: float = 0.05, heading_rate_max: float = 1.0) -> TSModel:
    """The TS model whose unscheduled premise ``robot`` ∈ [0, 1] blends the exact ZOH models of
    two robots (``tstoolbox.discretize`` of each robot's `certified_lpv`): its unscheduled
    vertices *are* the two robots, so a certificate over it holds for each of them and an
    infeasible one proves that no common V and gains exist for the pair (with the relaxation
    used).

    Examples
    --------
    >>> fam = robot_pair_family((Parameters(), Parameters().replace(m2=0.11)))
    >>> fam.n_vertices, [q.name for q in fam.premises]
    (4, ['heading_rate', 'robot'])
    """
    def model(q: Parameters) -> TSModel:
        q = _check_params(q)
        cont = tstoolbox.sector_nonlinearity(
            certified_lpv(q, lookahead=lookahead, heading_rate_max=heading_rate_max))
        return tstoolbox.discretize(cont.replace(
            validity=validity_slab(q, heading_rate_max=heading_rate_max)), Ts, method="zoh")

    m0, m1 = (model(q) for q in robots)
    return tstoolbox.with_parameters(
        lambda robot: m0.replace(A=(1 - robot) * m0.A + robot * m1.A,
                                 B=(1 - robot) * m0.B + robot * m1.B), {"robot": (0.0, 1.0)})


def _range(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a pair (lo, hi) of factors; received "
                                f"{value!r}.") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise InvalidInputError(f"{name} must satisfy 0 < lo < hi; received ({lo}, {hi}).")
    return lo, hi


def sigma_box_design(
    params: Parameters | None = None,
    *,
    sigma6_range: tuple[float, float] = (0.15, 1.2),
    sigma3_range: tuple[float, float] | None = None,
    Ts: float = 0.01,
    lookahead: float = 0.05,
    heading_rate_max: float = 1.0,
    radius: float = 0.998,
    input_bound: float | None = None,
    x0: Any = None,
) -> SigmaBoxDesign:
    """Gains certified for σ6 (and σ3) in a box of factors of their nominal values (the earlier
    prototype, formerly named ``robust_design``).

    Parameters
    ----------
    params : Parameters, optional
        The nominal robot (Table 2).
    sigma6_range, sigma3_range : (float, float)
        Factors ``(lo, hi)`` of the nominal σ6, σ3 (σ3 None: nominal only).
    Ts, lookahead, heading_rate_max, radius, input_bound, x0
        As in [certified_design][pendubot.certified.certified_design] (radius default 0.998).

    Returns
    -------
    SigmaBoxDesign
        Raises `tstoolbox.SolverError` when the box is not certified.

    Examples
    --------
    >>> d = sigma_box_design()
    >>> d.status, d.K.shape, [round(v / sigmas()["sigma6"], 2) for v in d.box["sigma6"]]
    ('feasible', (2, 2, 8), [0.15, 1.2])
    """
    p = _check_params(params)
    Ts = as_positive_scalar(Ts, "Ts")
    radius = as_positive_scalar(radius, "radius")
    if not radius < 1.0:
        raise InvalidInputError(f"radius must be in (0, 1); received {radius}.")
    mu = ACTUATOR_LIMITS.alpha_max if input_bound is None else as_positive_scalar(
        input_bound, "input_bound")
    x0 = default_x0() if x0 is None else np.asarray(x0, dtype=float)
    s = sigmas(p)
    f6 = _range("sigma6_range", sigma6_range)
    lo6, hi6 = sorted(s["sigma6"] * f for f in f6)
    box: dict[str, tuple[float, float]] = {"sigma6": (lo6, hi6)}
    if sigma3_range is not None:
        f3 = _range("sigma3_range", sigma3_range)
        lo3, hi3 = sorted(s["sigma3"] * f for f in f3)
        box["sigma3"] = (lo3, hi3)
    cont = tstoolbox.sector_nonlinearity(
        certified_lpv(p, lookahead=lookahead, heading_rate_max=heading_rate_max)).replace(
        validity=validity_slab(p, heading_rate_max=heading_rate_max))
    make = _factory(cont, Ts)
    fixed = {k: s[k] for k in ("sigma3", "sigma6") if k not in box}
    family = tstoolbox.with_parameters(lambda **th: make(**{**fixed, **th}), box)
    res, K, X, P = scheduled_on_heading_rate(family, radius, x0, mu,
                                             f"sigma_box_design (box {box})")
    nominal = make(s["sigma3"], s["sigma6"])
    ctrl = CertifiedController(K=K, model=nominal, params=p, lookahead=float(lookahead))
    return SigmaBoxDesign(K=K, controller=ctrl, model=nominal, family=family, box=box, P=P, X=X,
                        radius=float(radius), input_bound=float(mu), x0=x0, design=res)


def scheduled_on_heading_rate(family: Any, radius: float, x0: np.ndarray, mu: float, who: str,
                              **solve_options: Any
                              ) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
    """``robust_pdc_synthesis`` of a pendubot family scheduled on the heading rate only, in the
    disk of ``radius`` with the input bound ``mu`` from the ``x0`` ellipsoid: the result, the
    scheduled gains ``K``, ``X`` and ``P = X⁻¹`` (symmetrized); SolverError naming ``who``
    unless feasible. The family's validity region is recorded on the result and the x0
    ellipsoid's invariant ellipsoid is not kept inside it (`solve_on_the_slab`:
    ``invariant_ellipsoid="unconstrained"``, the weaker guarantee stated by the result). (The
    robust and the delay designs.)"""
    res = solve_on_the_slab(tstoolbox.robust_pdc_synthesis, family, who,
                            schedule=["heading_rate"], region=Disk(0.0, radius), x0=x0,
                            input_bound=mu, **solve_options)
    if res.status != "feasible" or res.K_scheduled is None:
        raise tstoolbox.SolverError(
            f"{who}: robust_pdc_synthesis returned {res.status!r} at radius {radius}, input "
            f"bound {mu}: {res.certificate.message}")
    K = np.asarray(res.K_scheduled, dtype=float)
    X = np.asarray(res.certificate.X, dtype=float)
    P = np.linalg.inv(X)
    return res, K, X, 0.5 * (P + P.T)


def _unmeasured(x: Any, e: Any = None) -> Any:
    """The func of an unscheduled premise (which robot, which pitch model): never measured,
    the controller does not use it; zeros of the states' batch shape (picklable)."""
    return np.zeros(np.shape(x)[:-1])


#: The robots of the box design (`box_design`), as sign patterns of the ten parameter factors
#: (`pendubot.robust.VARIED_PARAMETERS`; ``+`` = 1 + spread, ``-`` = 1 − spread, ``0`` =
#: nominal): the nominal robot, the corners with the smallest and largest σ1…σ6, r and r/w,
#: and the corners a cutting-plane loop added (solve, check all 2¹⁰ corners and 300 random
#: robots, add the worst violators, solve again: the nominal robot and 14 extreme corners,
#: then 8 and 4 corners in two rounds; ``python benchmarks/pendubot_box.py`` re-runs the loop
#: from this set and stops at once).
#: With them every corner's and random robot's conditions hold (benchmark: worst 0.997723 at
#: the corners, 0.997644 at random robots, against the radius 0.998). A set of 16 (the most
#: binding of these) leaves 60 corners uncovered.
BOX_ROBOTS = (
    "0000000000", "----------", "--+-+-++--", "+++--+----", "----++++--", "+----+--+-",
    "-++--+----", "+++-----+-", "--------+-", "+---++++--", "---------+", "+---+-++--",
    "+++-------", "-++-------", "-++-+-++--", "-+-++-+---", "-+--+-+---", "-+--+-+--+",
    "-+-++-+--+", "-+-++-+-+-", "-+--+-+-+-", "-+--+-+-++", "-+-++-+-++", "+-++-+-++-",
    "+-+--+-++-", "+-+--+-+++", "+-++-+-+++",
)


@dataclass(frozen=True, eq=False)
class _Certified:
    """The fields shared by the results certified for a family of robots (`BoxDesign`,
    `RobustDelayDesign`; documented there), and their ``status`` and ``certificate`` from the
    wrapped toolbox design ``.design``."""

    K: np.ndarray
    controller: Any = field(repr=False)
    model: TSModel = field(repr=False)
    family: TSModel = field(repr=False)
    robots: tuple[Parameters, ...] = field(repr=False)
    factors: np.ndarray = field(repr=False)
    spread: float
    radius: float
    input_bound: float
    P: np.ndarray = field(repr=False)
    X: np.ndarray = field(repr=False)
    x0: np.ndarray = field(repr=False)
    design: Any = field(repr=False)

    @property
    def status(self) -> str:
        """The certificate's status."""
        return str(self.design.status)

    @property
    def certificate(self) -> Any:
        """The toolbox certificate (for the C header's comment)."""
        return self.design.certificate


@dataclass(frozen=True, eq=False)
class BoxDesign(_Certified):
    """Result of [box_design][pendubot.robust_design.box_design].

    Attributes
    ----------
    K : array (2, 2, 8)
        Gains on the heading-rate vertices (as measured by the controller, nominal r/w).
    controller : CertifiedController
    model : TSModel
        The nominal discrete TS model (the controller's memberships, validity slab).
    family : TSModel
        The certificate's model: 2 heading-rate vertices × the robots' exact ZOH models
        (padded to a power of two by repeating the nominal robot).
    robots : tuple of Parameters
        The robots whose convex hull of models is certified.
    factors : array (n_robots, 10)
        Their parameter factors.
    spread, radius, input_bound : float
    P, X, x0 : arrays (8, 8)
    design : RobustPDCDesign
    """

    controller: CertifiedController = field(repr=False)  # (the base's field, typed; same place)

    @property
    def method(self) -> str:
        """One line for the C header."""
        return (f"robust PDC by LMI (tstoolbox.robust_pdc_synthesis, Tanaka-Wang) on the exact "
                f"ZOH models of {len(self.robots)} robots of the +-{100 * self.spread:g} % box "
                f"(pendubot.robust_design.box_design), gains scheduled on the measured heading "
                f"rate, Disk(0, {self.radius:g}), ||u|| <= {self.input_bound:g} rad/s^2 from "
                "the x0 ellipsoid")


def robot_model(robot: Parameters, nominal: Parameters | None = None, *, Ts: float = 0.01,
                lookahead: float = 0.05, heading_rate_max: float = 1.0,
                template: TSModel | None = None) -> TSModel:
    """The exact ZOH TS model of ``robot`` in the memberships of a controller built for
    ``nominal``: that controller measures ζ_c = (r/w)_nom (ε_R − ε_L) while the robot turns at
    ζ = (r/w)_robot (ε_R − ε_L) = ρ ζ_c, so the robot's vertices at ζ_c = ±Ω are its
    `certified_lpv` at ζ = ±ρΩ (heading_rate_max ρΩ), on the controller's slab |ζ_c| ≤ Ω.
    ``template``: the nominal model (memberships, slab), if already built with the same
    ``Ts``, ``lookahead`` and ``heading_rate_max``.

    Examples
    --------
    >>> m = robot_model(Parameters().replace(r=0.035))
    >>> m.n_vertices, round(float(m.A[1, 0, 1] - m.A[0, 0, 1]), 4) > 0
    (2, True)
    """
    q = _check_params(robot)
    p = _check_params(nominal)
    Om = as_positive_scalar(heading_rate_max, "heading_rate_max")
    rho = (q.r / q.w) / (p.r / p.w)
    with blas_single_thread():  # 10×10 expm's
        return _robot_model(q, p, Ts, lookahead, Om, rho, template)


def _robot_model(q: Parameters, p: Parameters, Ts: float, lookahead: float, Om: float,
                 rho: float, template: TSModel | None) -> TSModel:
    cont = tstoolbox.sector_nonlinearity(
        certified_lpv(q, lookahead=lookahead, heading_rate_max=rho * Om))
    model = tstoolbox.discretize(cont, Ts, method="zoh")
    nominal_model = template if template is not None else tstoolbox.discretize(
        tstoolbox.sector_nonlinearity(certified_lpv(p, lookahead=lookahead, heading_rate_max=Om)
                                      ).replace(validity=validity_slab(p, heading_rate_max=Om)),
        Ts, method="zoh")
    return nominal_model.replace(A=model.A, B=model.B, discretization=model.discretization)


def box_design(
    params: Parameters | None = None,
    *,
    spread: float = 0.15,
    robots: Any = None,
    Ts: float = 0.01,
    lookahead: float = 0.05,
    heading_rate_max: float = 1.0,
    radius: float = 0.998,
    input_bound: float | None = None,
    x0: Any = None,
    solver: str = "auto",
) -> BoxDesign:
    """Gains certified for a set of robots of the ±``spread`` box (issue 24 item 1).

    The σ's as interval premises over the ±15 % box admit no certificate (a checked Farkas
    proof, `tests/case_pendubot/test_pendubot_robust_design.py`): the product of intervals
    contains robots that do not exist (σ6 at 0.16 × nominal with σ3 at 1.36 ×). Instead the
    unscheduled vertices here are *real robots*: the exact ZOH models
    ([robot_model][pendubot.robust_design.robot_model]) of the robots of `BOX_ROBOTS` (or
    ``robots``: sign strings or factor rows), one unscheduled premise per bit of the robot
    index, certified with [robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis]
    (Tanaka & Wang 2001) on ``Disk(0, radius)`` with the input bound from ``x0``, gains
    scheduled on the heading rate the controller measures. The certificate holds for every
    model in the convex hull of those robots' models; the Tanaka–Wang conditions with the same
    ``X`` and gains are convex in the model, so a robot whose conditions a numpy check passes
    ([robot_condition][pendubot.robust_design.robot_condition]) is covered too — the tests do
    this for all 2¹⁰ corners and random robots of the box. That is a check at sampled robots,
    not a proof for every robot of the box.

    Examples
    --------
    >>> d = box_design(robots=BOX_ROBOTS[:2])     # two robots (the default 27: a few seconds)
    >>> d.status, d.family.n_vertices, robot_condition(d, d.robots[1]) < d.radius
    ('feasible', 4, True)
    """

    p = _check_params(params)
    sp = as_positive_scalar(spread, "spread")
    if not sp < 1:
        raise InvalidInputError(f"spread must be in (0, 1); received {spread}.")
    radius = as_positive_scalar(radius, "radius")
    if not radius < 1.0:
        raise InvalidInputError(f"radius must be in (0, 1); received {radius}.")
    mu = ACTUATOR_LIMITS.alpha_max if input_bound is None else as_positive_scalar(
        input_bound, "input_bound")
    x0 = default_x0() if x0 is None else np.asarray(x0, dtype=float)
    factors, fleet = _fleet(p, robots, sp)
    with blas_single_thread():  # 10×10 expm's: two OpenBLAS threads made them 10× slower
        nominal = robot_model(p, p, Ts=Ts, lookahead=lookahead, heading_rate_max=heading_rate_max)
        models = [robot_model(q, p, Ts=Ts, lookahead=lookahead, heading_rate_max=heading_rate_max,
                              template=nominal) for q in fleet]
    family = _vertex_family(models, nominal, nominal,
                            "uncertain: which robot of the set (a bit of its index)")
    res, K, X, P = scheduled_on_heading_rate(family, radius, x0, mu,
                                             f"box_design ({len(models)} robots, ±{sp:g})",
                                             solver=solver)
    ctrl = CertifiedController(K=K, model=nominal, params=p, lookahead=float(lookahead))
    return BoxDesign(K=K, controller=ctrl, model=nominal, family=family, robots=fleet,
                     factors=factors, spread=float(sp), radius=float(radius), input_bound=float(mu),
                     P=P, X=X, x0=x0, design=res)


def _fleet(p: Parameters, robots: Any, spread: float) -> tuple[np.ndarray, tuple[Parameters, ...]]:
    """The factor rows (n, 10) of ``robots`` (sign strings or factor rows; default
    `BOX_ROBOTS`) for the ±``spread`` box, and those robots of ``p``."""
    from .robust import VARIED_PARAMETERS, _robots_of

    rows = BOX_ROBOTS if robots is None else robots
    factors = np.array([_factor_row(r, spread, len(VARIED_PARAMETERS)) for r in rows])
    return factors, tuple(_robots_of(p, factors))


def _vertex_family(models: list[TSModel], template: TSModel, pad: TSModel, note: str) -> TSModel:
    """One TS model whose unscheduled vertices are ``models`` (each with the two heading-rate
    vertices of ``template``'s premise): vertex ``(i, c) = i 2^q + c`` is heading-rate vertex i
    of model c (the `tstoolbox.with_parameters` order), the models padded to ``2^q`` with
    ``pad``, one unscheduled premise ``robot_bit<b>`` per bit of the index (its ``note``);
    ``template``'s premises, names, validity and sample time."""
    q_bits = max(1, int(np.ceil(np.log2(len(models)))))
    padded = models + [pad] * (2**q_bits - len(models))
    A = np.stack([md.A[i] for i in range(2) for md in padded])
    B = np.stack([md.B[i] for i in range(2) for md in padded])
    assert template.premises is not None
    bits = tuple(Premise(f"robot_bit{b}", (0.0, 1.0), func=_unmeasured,
                         note=note)
                 for b in range(q_bits))
    return TSModel(A, B, None, template.dt, premises=(*template.premises, *bits),
                   state_names=template.state_names, input_names=template.input_names,
                   validity=template.validity)


def _factor_row(row: Any, spread: float, n: int) -> np.ndarray:
    if isinstance(row, str):
        signs = {"+": 1.0, "-": -1.0, "0": 0.0}
        if len(row) != n or any(ch not in signs for ch in row):
            raise InvalidInputError(f"robots: a sign string has {n} characters of '+', '-', "
                                    f"'0'; received {row!r}.")
        return np.array([1.0 + spread * signs[ch] for ch in row])
    out = np.asarray(row, dtype=float)
    if out.shape != (n,) or not np.all((out > 0) & np.isfinite(out)):
        raise InvalidInputError(f"robots: a factor row has {n} positive finite factors; "
                                f"received {row!r}.")
    return out


def robot_condition(design: Any, robot: Parameters, nominal: Parameters | None = None) -> float:
    """``max ‖L⁻¹ G L‖₂`` over the Tanaka–Wang conditions (``G = G_ii`` and
    ``(G_ij + G_ji)/2``, ``G_ij = A_i + B_i K_j``) of ``robot``'s ZOH model, ``X = L Lᵀ`` the
    design's: below ``design.radius`` the design's ``V`` contracts by ``radius²`` per sample
    on that robot for every heading-rate membership. The ZOH is computed here with
    ``scipy.linalg.expm`` (not `tstoolbox.discretize`), from the robot's continuous
    `certified_lpv` at ζ = ±ρΩ (`robot_model`). For a design with a ``delay`` of one sample
    (`robust_design`) the robot's model is the delayed one (the paper's pitch rows) on
    ``ξ = (z, u_{k−1})``,
    ``ξ⁺ = [[Φ, Γ], [0, 0]] ξ + [0; I] u`` (Åström & Wittenmark §2.3).

    Examples
    --------
    >>> d = sigma_box_design()
    >>> robot_condition(d, Parameters()) < d.radius
    True
    """
    with blas_single_thread():  # small dense matrices (as box_design)
        return _robot_condition(design, robot, nominal)


def _robot_condition(design: Any, robot: Parameters, nominal: Parameters | None) -> float:
    from scipy.linalg import expm

    q = _check_params(robot)
    p = _check_params(nominal)
    Ts = float(design.model.dt)
    Om = float(design.model.premises[0].hi)
    rho = (q.r / q.w) / (p.r / p.w)
    delayed = getattr(design, "delay", 0.0) > 0
    if delayed and not np.isclose(design.delay, Ts, rtol=1e-9, atol=0):
        raise InvalidInputError(f"robot_condition: a delay of one sample is modelled; the design "
                                f"has delay {design.delay} s at Ts = {Ts} s.")
    ctrl = design.controller  # a DelayedController keeps the coordinates in its base
    lpv = certified_lpv(q, lookahead=float(getattr(ctrl, "base", ctrl).lookahead),
                        heading_rate_max=rho * Om)
    n, m = 8, 2
    L = np.linalg.cholesky(np.asarray(design.X, dtype=float))
    K = np.asarray(design.K, dtype=float)
    G, H = [], []
    for zeta in (-rho * Om, rho * Om):
        Ac, Bc = lpv.evaluate(np.array([zeta]))
        E = expm(np.block([[Ac, Bc], [np.zeros((m, n + m))]]) * Ts)
        if delayed:
            G.append(np.block([[E[:n, :n], E[:n, n:]], [np.zeros((m, n + m))]]))
            H.append(np.vstack([np.zeros((n, m)), np.eye(m)]))
        else:
            G.append(E[:n, :n])
            H.append(E[:n, n:])
    worst = 0.0
    for i in range(2):
        for j in range(i, 2):
            Gij = 0.5 * (G[i] + H[i] @ K[j] + G[j] + H[j] @ K[i])
            worst = max(worst, float(np.linalg.norm(np.linalg.solve(L, Gij @ L), 2)))
    return worst


@dataclass(frozen=True, eq=False)
class RobustDelayDesign(_Certified):
    """Result of [robust_design][pendubot.robust_design.robust_design]: the certificate fields
    of [certified_design][pendubot.certified.certified_design] plus the parameter box.

    Attributes
    ----------
    K : array (2, 2, 10)
        Gains on the heading-rate vertices (ζ = −Ω, +Ω, as the controller measures it, nominal
        r/w) on ``ξ = (z, u_{k−1})``: ``K[..., :8]`` on the look-ahead coordinates, ``K[..., 8:]``
        on the command computed one sample earlier.
    controller : DelayedController
        The law ``u_k = Σ_j h_j(ζ_k) (K_j^z z_k + K_j^u u_{k−1})`` (it remembers its last command).
    model : TSModel
        The nominal discrete TS model without delay (the controller's memberships, validity slab).
    family : TSModel
        The certificate's model: 2 heading-rate vertices × each robot's exact ZOH model with one
        sample of input delay (padded to a power of two by repeating the first robot).
    robots : tuple of Parameters
        The robots whose convex hull of delayed models is certified.
    factors : array (n_robots, 10)
        Their parameter factors (`pendubot.robust.VARIED_PARAMETERS`).
    spread, radius, input_bound, delay, lookahead, heading_rate_max : float
        Box half-width (relative), disk radius, ``‖u‖₂`` bound [rad/s²] on the x0 ellipsoid,
        input delay [s], look-ahead d [m], premise bound Ω [rad/s].
    P, X, x0 : arrays (10, 10)
        ``V = ξᵀPξ``, ``X = P⁻¹``, the initial-state ellipsoid ``diag(default_x0(), I)``.
    design : RobustPDCDesign
    """

    controller: DelayedController = field(repr=False)  # (the base's field, typed; same place)
    delay: float
    lookahead: float
    heading_rate_max: float

    @property
    def method(self) -> str:
        """One line for the C header."""
        samples = self.delay / float(self.family.dt or self.delay)
        return (f"robust PDC by LMI (tstoolbox.robust_pdc_synthesis, Tanaka-Wang) on the exact "
                f"ZOH models with {samples:g} sample of input delay of "
                f"{len(self.robots)} robots of the +-{100 * self.spread:g} % box "
                f"(pendubot.robust_design.robust_design; paper's pitch rows, look-ahead "
                f"{self.lookahead:g} m), gains on xi = (z, u[k-1]) scheduled on the measured heading "
                f"rate, Disk(0, {self.radius:g}), ||u|| <= {self.input_bound:g} rad/s^2 from the "
                "x0 ellipsoid")


def robust_design(
    params: Parameters | None = None,
    *,
    robots: Any = None,
    spread: float = 0.15,
    Ts: float = 0.01,
    lookahead: float = 0.2,
    heading_rate_max: float = 1.0,
    radius: float = 0.998,
    input_bound: float | None = None,
    solver: str = "auto",
) -> RobustDelayDesign:
    """Gains certified for the robots of the ±``spread`` box with one sample of computation
    delay (issue 24 item 1; the module docstring).

    [box_design][pendubot.robust_design.box_design]'s robots (`BOX_ROBOTS`, or ``robots``:
    sign strings or factor rows), each as its exact ZOH model with an input delay of one
    sample (``tstoolbox.discretize(..., input_delay=Ts)``, Åström & Wittenmark §2.3; state
    ``ξ = (z, u_{k−1})``) in the nominal controller's heading-rate memberships
    (`robot_model`), the paper's pitch rows (11), one unscheduled vertex per robot
    (`pendubot.delay_design.delay_family`); certified with
    [robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis] (Tanaka & Wang 2001) on
    ``Disk(0, radius)`` with ``‖u‖₂ ≤ input_bound`` from the ellipsoid ``diag(default_x0(), I)``.
    The law is a [DelayedController][pendubot.delay_design.DelayedController]: simulate it with
    its delay (``simulate_plant(..., delay=1)``, ``monte_carlo(..., delay=1)``).

    Parameters
    ----------
    params : Parameters, optional
        The nominal robot (Table 2).
    robots : sequence, optional
        The robots (default `BOX_ROBOTS`, 27).
    spread : float
        Half-width of the box (0.15: ±15 %).
    Ts : float
        Sample time and input delay [s].
    lookahead : float
        Look-ahead d [m] of the coordinates (0.2: at 5 cm a lateral error needs a heading change
        that leaves the slab |ζ| ≤ Ω; see docs/pendubot/beyond.md).
    heading_rate_max, radius : float
        Ω [rad/s] and the disk radius, as in [certified_design][pendubot.certified.certified_design].
    input_bound : float, optional
        ``‖u‖₂`` bound [rad/s²] (default: the wheels' ``ACTUATOR_LIMITS.alpha_max``, 1000).
    solver : str
        As in [robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis].

    Returns
    -------
    RobustDelayDesign
        Raises `tstoolbox.SolverError` when not certified.

    Examples
    --------
    >>> d = robust_design(robots=BOX_ROBOTS[:2])   # two robots (the default 27: a few seconds)
    >>> d.status, d.K.shape, d.family.n_vertices, d.delay
    ('feasible', (2, 2, 10), 4, 0.01)
    """
    from .delay_design import _checked_family, delayed_controller

    mu = ACTUATOR_LIMITS.alpha_max if input_bound is None else input_bound
    p, radius, mu, d, (family, x0, nominal, fleet) = _checked_family(
        params, robots, spread, "paper", Ts, lookahead, heading_rate_max, radius, mu)
    factors = _fleet(p, robots, float(spread))[0]
    res, K, X, P = scheduled_on_heading_rate(
        family, radius, x0, mu, f"robust_design ({len(fleet)} delayed robots, ±{spread:g})",
        solver=solver)
    return RobustDelayDesign(
        K=K, controller=delayed_controller(K, nominal, p, d), model=nominal, family=family,
        robots=tuple(fleet), factors=factors, spread=float(spread), radius=float(radius),
        input_bound=float(mu), delay=float(family.dt), lookahead=float(d),
        heading_rate_max=float(heading_rate_max), P=P, X=X, x0=x0, design=res)
