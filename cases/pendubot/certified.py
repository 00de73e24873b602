"""Beyond the paper: a certified PDC design in body-frame look-ahead coordinates.

Why the paper's polytope cannot be certified
--------------------------------------------
The paper's premises ρ = (cos θ3, sin θ3) are boxed in [−1, 1]², which contains ρ = 0 where
x and y are uncontrollable: no certificate with radius < 1 exists (errata 8). The way out is
to stop describing the heading by a box.

Coordinates (derived here; checked numerically in the tests)
-------------------------------------------------------------
Let ``u(θ) = (cos θ, sin θ)`` and ``R(θ)`` the rotation by θ. The point a distance ``d`` ahead
of the axle moves with ``ṗ_d = R(θ3) J_d ω``, ``J_d = [[r/2, r/2], [r d/w, −r d/w]]``
([`pendubot.kinematic_matrix`][pendubot.kinematic_matrix] at heading 0 with P = d). For a reference
robot with pose ``(p_ref, θ_ref)`` and wheel speeds ``ω_ref`` (the paper's point p is P ahead of the
axle), the look-ahead point's error in the robot's body frame and the wheel-speed error are

    e = R(θ3)ᵀ [(p − p_ref) + (d − P)(u(θ3) − u(θ_ref))],
    ε = ω − ω*,   ω* = J_d⁻¹ R(θ_ref − θ3) J_d ω_ref     (inverse kinematics at the *actual* heading).

Differentiating (with ``d/dt R(θ3)ᵀ = −θ3' S R(θ3)ᵀ``, ``S = [[0, −1], [1, 0]]``) gives exactly

    e' = J_d ε − θ3' S e,      ε' = α − α_ff,
    α_ff = dω*/dt = J_d⁻¹ [(θ_ref' − θ3') S R(θ_ref − θ3) J_d ω_ref + R(θ_ref − θ3) J_d α_ref].

The heading appears only through the *heading rate* ``ζ = θ3' = (r/w)(ω_R − ω_L)``, which
multiplies e linearly: with ζ bounded, ``|ζ| ≤ Ω``, the sector-nonlinearity model has 2
vertices (ζ = −Ω, +Ω) and is exact on the validity region. The pitch rows are the paper's
(11) (small angles), driven by the applied α (in regulation α_ff = 0; in tracking α_ff is
the reference's own acceleration plus the heading correction, a bounded disturbance of the
pitch rows).

Why a look-ahead point d larger than P: the lateral error is steered through the lever
``r d / w`` against the forward lever ``r/2``. With the paper's P = 1 mm the ratio is 1/89 and
the rotation term −ζ S e mixes the two channels so strongly that a common quadratic Lyapunov
function exists only for |ζ| below about 0.005 rad/s at radius 0.998 (measured: see
``docs/pendubot/beyond.md``). With ``d = 5 cm`` the ratio is 0.56 and |ζ| ≤ 1 rad/s is easy.
The paper's point is then at ``p = p_ref + (d − P)(u(θ_ref) − u(θ3)) + R(θ3) e``: it converges to
the reference up to ``(d − P)·|θ3 − θ_ref|`` — zero while tracking (the heading's internal
dynamics converge to the path heading at rate v/d when v > 0), and at rest bounded by the
heading change, which the certificate bounds through ``∫|ζ| dt``.

The design
----------
ZOH (10 ms) at the two vertices (the premise held over a sample; the toolbox records the
deviation), then [pdc_synthesis][tstoolbox.pdc_synthesis] with ``Disk(0, radius)``
(Tanaka–Wang pairwise conditions, since the ZOH input matrices differ), an input bound
``‖u_fb‖₂ ≤ μ`` for initial states in an ellipsoid that contains the Figure 3 state, and the
toolbox's certificate re-check. Theorem: discrete PDC stabilization with a common quadratic
Lyapunov function and a disk pole region (Tanaka & Wang 2001, Thm. 10.x; Chilali & Gahinet
1996 for the disk), input constraint as in Tanaka & Wang 2001, Sec. 3.4.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import tstoolbox
from tstoolbox import Disk, Premise, QuasiLPV, TSModel, ValidityRegion
from tstoolbox._validation import as_positive_scalar
from tstoolbox.errors import FragileDesignWarning, InvalidInputError

from .mass_matrix import _check_params, sigmas
from .model import INPUT_NAMES
from .parameters import Parameters

__all__ = [
    "ACTUATOR_LIMITS",
    "DESIGN_STATE_NAMES",
    "ActuatorLimits",
    "CertifiedController",
    "CertifiedDesign",
    "CertifiedDomain",
    "body_frame_model",
    "certified_design",
    "certified_lpv",
    "default_x0",
    "solve_on_the_slab",
    "validity_slab",
]

DESIGN_STATE_NAMES = ("e_f", "e_l", "theta1", "theta2", "eps_R", "eps_L", "omega1", "omega2")


@dataclass(frozen=True)
class ActuatorLimits:
    """Actuator limits of the realistic plant and of the design's input bound.

    The paper gives no motor data. Assumed values: wheel accelerations up to ``alpha_max``
    (1000 rad/s², about the paper's own first Figure 3 command of 1040 rad/s²) and wheel
    speeds up to ``omega_max`` (40 rad/s ≈ 380 rpm, 1.3 m/s, typical of the 12 V gear motors of
    such kits).
    """

    alpha_max: float = 1000.0
    omega_max: float = 40.0


#: The default limits (see [ActuatorLimits][pendubot.certified.ActuatorLimits]).
ACTUATOR_LIMITS = ActuatorLimits()


def _lookahead_matrix(p: Parameters, d: float) -> np.ndarray:
    a, b = p.r / 2, p.r * d / p.w
    return np.array([[a, a], [b, -b]])


def certified_lpv(
    params: Parameters | None = None, *, lookahead: float = 0.05, heading_rate_max: float = 1.0
) -> QuasiLPV:
    """The body-frame look-ahead error model as a quasi-LPV model in ζ = θ3' ∈ [−Ω, Ω].

    States ``[e_f, e_l, θ1, θ2, ε_R, ε_L, ω1, ω2]`` (see the module docstring), inputs the
    feedback part of the wheel accelerations.

    Examples
    --------
    >>> import numpy as np
    >>> lpv = certified_lpv()
    >>> A, B = lpv.evaluate(np.array([0.5]))
    >>> A[0, 1], A[1, 0], A[1, 4:6].round(6).tolist()
    (np.float64(0.5), np.float64(-0.5), [0.00941, -0.00941])
    """
    p = _check_params(params)
    d = as_positive_scalar(lookahead, "lookahead")
    Om = as_positive_scalar(heading_rate_max, "heading_rate_max")
    s = sigmas(p)
    A0 = np.zeros((8, 8))
    A0[0:2, 4:6] = _lookahead_matrix(p, d)
    A0[2, 6] = A0[3, 7] = 1.0
    A0[6, 2], A0[6, 3] = s["sigma1"], s["sigma2"]
    A0[7, 2], A0[7, 3] = s["sigma4"], s["sigma5"]
    B = np.zeros((8, 2))
    B[4, 0] = B[5, 1] = 1.0
    B[6, :] = s["sigma3"]
    B[7, :] = s["sigma6"]
    k = p.r / p.w

    def A(z: np.ndarray) -> np.ndarray:
        out = A0.copy()
        out[0, 1] = z[0]
        out[1, 0] = -z[0]
        return out

    premise = Premise(
        "heading_rate", (-Om, Om),
        func=_HeadingRate(k),
        note="ζ = θ3' = (r/w)(ω_R − ω_L): from the design state (ε) plus e[..., 0] = the "
        "heading rate of the wheel reference ω* (0 in regulation)",
    )
    return QuasiLPV(A, B, [premise], state_names=DESIGN_STATE_NAMES, input_names=INPUT_NAMES)


class _HeadingRate:
    """Picklable premise ``ζ = (r/w)(ε_R' − ε_L') + e[..., 0]`` of `certified_lpv` (``k = r/w``)."""

    def __init__(self, k: float) -> None:
        self.k = float(k)

    def __call__(self, x: Any, e: Any = None) -> Any:
        x = np.asarray(x)
        return self.k * (x[..., 4] - x[..., 5]) + (0.0 if e is None else np.asarray(e)[..., 0])

    def __repr__(self) -> str:
        return f"heading rate (r/w = {self.k:g})"


def validity_slab(
    params: Parameters | None = None, *, heading_rate_max: float = 1.0, n_states: int = 8
) -> ValidityRegion:
    """The validity region of the body-frame TS model: the slab ``|(r/w)(ε_R − ε_L)| ≤ Ω``.

    The model of [certified_lpv][pendubot.certified.certified_lpv] is exact where its premise,
    the heading rate ζ = θ3' = (r/w)(ω_R − ω_L), is in [−Ω, Ω]. In regulation (wheel reference
    0) ζ is that function of the design state ``z`` alone (``ε = ω``), so the region is the
    slab ``{z : |(r/w)(z[4] − z[5])| ≤ Ω}`` — two half-spaces, unbounded in the other seven
    directions (the premise does not depend on them). In tracking ζ also contains the
    reference's heading rate (the premise's exogenous signal); the slab is that of regulation.
    ``n_states`` > 8 pads the normals with zeros (the delay design's ``u_{k−1}`` states).

    Examples
    --------
    >>> v = validity_slab()
    >>> v.H.shape, v.b.tolist()
    ((2, 8), [1.0, 1.0])
    >>> bool(v.contains(np.array([0, 0, 0.15, 0.15, 0, 0, 0, 0.0])))
    True
    """
    p = _check_params(params)
    Om = as_positive_scalar(heading_rate_max, "heading_rate_max")
    if int(n_states) != n_states or n_states < 8:
        raise InvalidInputError(f"n_states must be an integer >= 8; received {n_states!r}.")
    k = p.r / p.w
    H = np.zeros((2, int(n_states)))
    H[0, 4], H[0, 5] = k, -k
    H[1] = -H[0]
    names = (*DESIGN_STATE_NAMES, *(f"x{i + 1}" for i in range(8, int(n_states))))
    return ValidityRegion(H, [Om, Om], names=names)


def body_frame_model(
    params: Parameters | None = None, *, Ts: float = 0.01, lookahead: float = 0.05,
    heading_rate_max: float = 1.0,
) -> TSModel:
    """The discrete TS model of the body-frame look-ahead coordinates, with its validity slab.

    [certified_lpv][pendubot.certified.certified_lpv] by the sector nonlinearity (2 vertices,
    ζ = ±Ω), the slab [validity_slab][pendubot.certified.validity_slab] as its validity region,
    then ZOH at ``Ts`` per vertex: the model of
    [certified_design][pendubot.certified.certified_design] and of
    [figure3_domain][pendubot.domain.figure3_domain].

    Examples
    --------
    >>> m = body_frame_model()
    >>> m.n_vertices, m.dt, m.validity.b.tolist()
    (2, 0.01, [1.0, 1.0])
    """
    p = _check_params(params)
    lpv = certified_lpv(p, lookahead=lookahead, heading_rate_max=heading_rate_max)
    slab = validity_slab(p, heading_rate_max=heading_rate_max)
    return tstoolbox.discretize(tstoolbox.sector_nonlinearity(lpv).replace(validity=slab),
                                as_positive_scalar(Ts, "Ts"), method="zoh")


def solve_on_the_slab(front_end: Any, model: TSModel, who: str, **kwargs: Any) -> Any:
    """``front_end(model, invariant_ellipsoid="unconstrained", **kwargs)``, its fragility issued
    as one FragileDesignWarning naming ``who``.

    ``pdc_synthesis`` and ``robust_pdc_synthesis`` keep the invariant ellipsoid of an input
    bound, ``{zᵀX⁻¹z ≤ 1}`` ⊇ x0, inside the model's validity region by default. With the
    Figure 3 state in x0 that is infeasible for the pendubot (a checked Farkas certificate:
    margin bound 7e-10 for `certified_design`'s LMIs; `beyond.md`), so the front end is asked
    not to (its option ``invariant_ellipsoid="unconstrained"``) and the engine states the weaker
    guarantee in the certificate's "where it holds" sentence: the decay certificate holds for
    every membership, hence on the slab; the input bound holds for the TS closed loop from x0,
    and for the plant on the level sets of V (at most 1) inside the slab
    (``domain_of_attraction(result)``, `CertifiedDomain`). The result is judged on ``model``
    with its slab (no "validity region is not known"); its warnings are issued once, naming
    ``who`` rather than the front end.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FragileDesignWarning)  # issued below, naming `who`
        res = front_end(model, invariant_ellipsoid="unconstrained", **kwargs)
    if res.warnings:
        warnings.warn(FragileDesignWarning(f"{who}: the result is fragile:\n" + "\n".join(
            f"  - {w}" for w in res.warnings)), stacklevel=3)
    return res


@dataclass(frozen=True)
class CertifiedDomain:
    """The largest level set ``{z : zᵀ P z ≤ level}`` of the certified V inside the validity
    region |ζ| ≤ Ω (and optionally the small-angle box |θ1|, |θ2| ≤ ``angle_limit``).

    ``semi_axes`` are the largest values each design state reaches on it (``sqrt(level·X_ii)``),
    ``binding`` names the constraint that fixes ``level``. Inside it every trajectory of the
    discrete TS model stays in it (V decreases) and converges at rate ``radius``; the Figure 3
    initial state's ``V/level`` is ``figure3_ratio`` (< 1: certified from there).

    Was ``DomainOfAttraction``, which shadowed
    [tstoolbox.DomainOfAttraction][tstoolbox.DomainOfAttraction]; the old name is kept for one
    release with a DeprecationWarning.
    """

    level: float
    semi_axes: np.ndarray = field(repr=False)
    binding: str = ""
    angle_limit: float = 0.0
    figure3_ratio: float = 0.0


@dataclass(frozen=True, eq=False)
class CertifiedController:
    """The certified PDC ``u = α_ff + Σ_j h_j(ζ) K_j z`` in design coordinates z.

    Call it like [PDC][pendubot.controller.PDC]: ``controller(x, theta3)`` with ``x`` the paper's eight
    states as an error to the reference (``[x − x_ref, y − y_ref, θ1, θ2, ω_R − ω_R,ref,
    ω_L − ω_L,ref, ω1, ω2]``) and the measured heading θ3. Optional keywords give the reference
    heading ``theta3_ref`` (default: θ3 itself, i.e. "stay at the current heading" — then the
    look-ahead offset cancels and the lateral lever is the paper's P) and the reference wheel
    speeds ``wheel_ref`` (default 0). [simulate_plant][pendubot.simulate.simulate_plant] passes the
    initial heading as ``theta3_ref`` (park where you stand); tracking passes the path's.

    Examples
    --------
    >>> import numpy as np
    >>> c = certified_design().controller
    >>> c(np.zeros((3, 8)), np.zeros(3)).shape
    (3, 2)
    """

    K: np.ndarray
    model: TSModel
    params: Parameters
    lookahead: float

    def __repr__(self) -> str:
        return (
            f"CertifiedController(r={self.K.shape[0]}, lookahead={self.lookahead:g} m, "
            f"|heading rate| <= {self.heading_rate_max:g} rad/s)"
        )

    @property
    def heading_rate_max(self) -> float:
        """Ω, the premise bound [rad/s]."""
        premises = self.model.premises
        assert premises is not None  # built by certified_lpv
        return float(premises[0].hi)

    def _Jd(self) -> np.ndarray:
        return _lookahead_matrix(self.params, self.lookahead)

    def coordinates(
        self, x: Any, theta3: Any, theta3_ref: Any = None, wheel_ref: Any = None
    ) -> np.ndarray:
        """Design coordinates ``z`` (..., 8) from the paper's error state (see the class)."""
        x = np.asarray(x, dtype=float)
        if x.shape[-1:] != (8,):
            raise InvalidInputError(f"x must have shape (..., 8) (the paper's states); received {x.shape}.")
        t = np.asarray(theta3, dtype=float)
        tr = t if theta3_ref is None else np.asarray(theta3_ref, dtype=float)
        wr = np.zeros(2) if wheel_ref is None else np.asarray(wheel_ref, dtype=float)
        p = self.params
        dd = self.lookahead - p.P
        c, s = np.cos(t), np.sin(t)
        ex = x[..., 0] + dd * (c - np.cos(tr))
        ey = x[..., 1] + dd * (s - np.sin(tr))
        z = np.array(x, dtype=float, copy=True)
        z[..., 0] = c * ex + s * ey
        z[..., 1] = -s * ex + c * ey
        w_star = self.wheel_star(t, tr, wr)
        z[..., 4:6] = x[..., 4:6] + wr - w_star
        return z

    def wheel_star(self, theta3: Any, theta3_ref: Any, wheel_ref: Any) -> np.ndarray:
        """ω* = J_d⁻¹ R(θ_ref − θ3) J_d ω_ref, the reference wheel speeds at the actual heading."""
        Jd = self._Jd()
        delta = np.asarray(theta3_ref, float) - np.asarray(theta3, float)
        v = np.einsum("ij,...j->...i", Jd, np.broadcast_to(np.asarray(wheel_ref, float), (*np.shape(delta), 2)))
        c, s = np.cos(delta), np.sin(delta)
        rv = np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)
        return np.einsum("ij,...j->...i", np.linalg.inv(Jd), rv)

    def feedforward(
        self, theta3: Any, heading_rate: Any, theta3_ref: Any, heading_rate_ref: Any,
        wheel_ref: Any, alpha_ref: Any,
    ) -> np.ndarray:
        """α_ff = dω*/dt (module docstring): keeps the error dynamics exactly the TS model."""
        Jd = self._Jd()
        Jinv = np.linalg.inv(Jd)
        delta = np.asarray(theta3_ref, float) - np.asarray(theta3, float)
        rate = np.asarray(heading_rate_ref, float) - np.asarray(heading_rate, float)
        shape = np.shape(delta)
        v = np.einsum("ij,...j->...i", Jd, np.broadcast_to(np.asarray(wheel_ref, float), (*shape, 2)))
        a = np.einsum("ij,...j->...i", Jd, np.broadcast_to(np.asarray(alpha_ref, float), (*shape, 2)))
        c, s = np.cos(delta), np.sin(delta)

        def rot(q: np.ndarray) -> np.ndarray:
            return np.stack([c * q[..., 0] - s * q[..., 1], s * q[..., 0] + c * q[..., 1]], axis=-1)

        rv = rot(v)
        srv = np.stack([-rv[..., 1], rv[..., 0]], axis=-1)  # S R v
        return np.einsum("ij,...j->...i", Jinv, rate[..., None] * srv + rot(a))

    def heading_rate(self, x: Any, wheel_ref: Any = None) -> np.ndarray:
        """The premise ζ = θ3' = (r/w)(ω_R − ω_L) from the error state and the wheel reference."""
        x = np.asarray(x, dtype=float)
        wr = np.zeros(2) if wheel_ref is None else np.asarray(wheel_ref, dtype=float)
        k = self.params.r / self.params.w
        return k * ((x[..., 4] + wr[..., 0]) - (x[..., 5] + wr[..., 1]))

    def memberships(self, heading_rate: Any) -> np.ndarray:
        """``h(ζ)``, shape (..., 2); raises OutOfBoundsError outside |ζ| ≤ Ω (use
        [in_validity_region][pendubot.certified.CertifiedController.in_validity_region] to test first)."""
        return self.model.memberships(np.asarray(heading_rate, float)[..., None])

    def in_validity_region(self, heading_rate: Any) -> np.ndarray:
        """Whether |ζ| ≤ Ω (bool array)."""
        return np.abs(np.asarray(heading_rate, float)) <= self.heading_rate_max

    def gain(self, heading_rate: Any) -> np.ndarray:
        """Blended gain ``Σ h_j(ζ) K_j`` (..., 2, 8); ζ is clipped to the premise interval
        (outside it the certificate does not hold: the simulations flag such runs)."""
        zeta = np.clip(np.asarray(heading_rate, float), -self.heading_rate_max, self.heading_rate_max)
        return np.tensordot(self.memberships(zeta), self.K, axes=(-1, 0))

    def __call__(
        self, x: Any, theta3: Any, theta3_ref: Any = None, wheel_ref: Any = None
    ) -> np.ndarray:
        """Feedback ``Σ_j h_j(ζ) K_j z`` for paper-state errors ``x`` (..., 8): shape (..., 2)."""
        z = self.coordinates(x, theta3, theta3_ref, wheel_ref)
        zeta = self.heading_rate(x, wheel_ref)
        return np.einsum("...ij,...j->...i", self.gain(zeta), z)

    def for_regulation(self, theta3_ref: Any) -> Any:
        """A two-argument law ``(x, theta3) -> u`` regulating to the pose (0, 0, theta3_ref)."""
        tr = np.asarray(theta3_ref, dtype=float)
        return lambda x, theta3: self(x, theta3, tr)


@dataclass(frozen=True, eq=False)
class CertifiedDesign:
    """Result of [certified_design][pendubot.certified.certified_design].

    Attributes
    ----------
    K : array (2, 2, 8)
        Vertex gains (ζ = −Ω, +Ω), ``u_fb = Σ h_j(ζ) K_j z`` in design coordinates.
    model : TSModel
        The discrete TS model (ZOH, 10 ms) the certificate is about.
    P : array (8, 8)
        Lyapunov matrix, ``V = zᵀ P z`` (``P = X⁻¹``).
    X : array (8, 8)
        The LMI variable.
    radius : float
        Certified disk radius: ``V(z[k+1]) ≤ radius² V(z[k])`` on the validity region.
    certificate : tstoolbox Certificate
    controller : CertifiedController
    lmi_check : pendubot.design.RadiusRecheck
        Our numpy re-check (``max ‖X^{-1/2} G X^{1/2}‖₂ < radius`` over all conditions).
    input_bound : float
        Certified ``‖u_fb‖₂`` bound for initial states in the ``x0`` ellipsoid.
    x0 : array (8, 8)
        The initial-state ellipsoid ``{z : zᵀ x0⁻¹ z ≤ 1}``.
    domain : CertifiedDomain
    lookahead, heading_rate_max, Ts : float
    """

    K: np.ndarray
    model: TSModel
    P: np.ndarray = field(repr=False)
    X: np.ndarray = field(repr=False)
    radius: float
    certificate: Any = field(repr=False)
    controller: CertifiedController = field(repr=False)
    lmi_check: Any = field(repr=False)
    input_bound: float
    x0: np.ndarray = field(repr=False)
    domain: CertifiedDomain = field(repr=False)
    lookahead: float
    heading_rate_max: float
    Ts: float
    params: Parameters = field(repr=False)
    design: Any = field(default=None, repr=False)

    def __repr__(self) -> str:
        c = self.lmi_check
        return (
            f"CertifiedDesign(status={self.status!r}, radius={self.radius:g} "
            f"(time constant {self.time_constant:.2f} s), numpy re-check "
            f"{'holds' if c.holds else 'FAILS'} (max gain {c.max_gain:.6f}), "
            f"|heading rate| <= {self.heading_rate_max:g} rad/s, lookahead {self.lookahead:g} m, "
            f"||u_fb|| <= {self.input_bound:g} rad/s^2)"
        )

    @property
    def status(self) -> str:
        """The certificate's status."""
        return str(self.certificate.status)

    @property
    def time_constant(self) -> float:
        """``−Ts / ln(radius)`` [s]: the slowest decay the certificate guarantees."""
        return float(-self.Ts / np.log(self.radius))

    @property
    def method(self) -> str:
        """One line for the C header."""
        return (
            f"PDC by LMI (tstoolbox.pdc_synthesis, Tanaka-Wang pairwise) on the body-frame "
            f"look-ahead model (d = {self.lookahead:g} m), premise heading rate in "
            f"[-{self.heading_rate_max:g}, {self.heading_rate_max:g}] rad/s, Disk(0, {self.radius:g}), "
            f"||u|| <= {self.input_bound:g} rad/s^2 from the x0 ellipsoid"
        )

    def summary(self) -> str:
        """A few lines for the CLI."""
        c, dm = self.lmi_check, self.domain
        ax = ", ".join(f"{n} {v:.3g}" for n, v in zip(DESIGN_STATE_NAMES, dm.semi_axes, strict=True))
        return "\n".join([
            f"Certified design: PDC on the body-frame look-ahead model (d = {self.lookahead:g} m), "
            f"premise heading rate |ζ| <= {self.heading_rate_max:g} rad/s (2 vertices), ZOH "
            f"{1e3 * self.Ts:g} ms.",
            f"pdc_synthesis on Disk(0, {self.radius:g}) with ||u_fb|| <= {self.input_bound:g} rad/s^2: "
            f"{self.status} (margin {self.certificate.margin:.3g}); numpy re-check max "
            f"||X^-1/2 G X^1/2|| = {c.max_gain:.6f} < {self.radius:g}: {'holds' if c.holds else 'FAILS'}.",
            f"Guaranteed decay: time constant <= {self.time_constant:.2f} s for every mode.",
            f"Domain of attraction (TS model): z'Pz <= {dm.level:.4g} (binding: {dm.binding}); "
            f"reach: {ax}; Figure 3 state at V/level = {dm.figure3_ratio:.3f}.",
        ])


def _domain(P: np.ndarray, X: np.ndarray, p: Parameters, Om: float, angle_limit: float | None,
            z_fig3: np.ndarray) -> CertifiedDomain:
    # max of (c·z) over {zᵀPz ≤ L} is sqrt(L cᵀXc): the level set fits in a slab |c·z| ≤ b
    # when L ≤ b² / (cᵀXc). The TS model is exact where |ζ| ≤ Ω; in regulation ζ is the
    # (r/w)(ε_R − ε_L) direction of z. ``angle_limit`` optionally adds the small-angle box.
    k = p.r / p.w
    slabs = {"|heading rate| <= Omega": (np.array([0, 0, 0, 0, k, -k, 0, 0.0]), Om)}
    if angle_limit is not None:
        slabs["|theta1| <= angle limit"] = (np.eye(8)[2], angle_limit)
        slabs["|theta2| <= angle limit"] = (np.eye(8)[3], angle_limit)
    levels = {name: b**2 / float(c @ X @ c) for name, (c, b) in slabs.items()}
    binding = min(levels, key=levels.__getitem__)
    L = levels[binding]
    axes = np.sqrt(L * np.diag(X))
    return CertifiedDomain(
        level=float(L), semi_axes=axes, binding=binding,
        angle_limit=float("nan") if angle_limit is None else float(angle_limit),
        figure3_ratio=float(z_fig3 @ P @ z_fig3 / L),
    )


def default_x0() -> np.ndarray:
    """The default initial-state ellipsoid ``{z : zᵀ S⁻¹ z ≤ 1}`` of the input bound.

    ``S = 1.02 z₃ z₃ᵀ + diag(0.005, 0.005, 0.01, 0.01, 0.2, 0.2, 0.1, 0.1)²`` with ``z₃`` the
    Figure 3 state (θ1 = θ2 = 0.15 rad): the Figure 3 direction (and 2 % beyond), plus position
    errors of 5 mm, independent tilts of 0.6°, wheel-speed errors of 0.2 rad/s and pitch rates of
    0.1 rad/s around it. (A box of independent ±0.15 rad tilts would need ‖u‖ > 3000 rad/s².)

    Examples
    --------
    >>> S = default_x0()
    >>> z3 = np.array([0, 0, 0.15, 0.15, 0, 0, 0, 0.0])
    >>> bool(z3 @ np.linalg.solve(S, z3) < 1)
    True
    """
    z3 = np.array([0, 0, 0.15, 0.15, 0, 0, 0, 0.0])
    return 1.02 * np.outer(z3, z3) + np.diag([0.005, 0.005, 0.01, 0.01, 0.2, 0.2, 0.1, 0.1]) ** 2


def certified_design(
    params: Parameters | None = None,
    *,
    Ts: float = 0.01,
    lookahead: float = 0.05,
    heading_rate_max: float = 1.0,
    radius: float = 0.996,
    input_bound: float | None = None,
    x0: Any = None,
    angle_limit: float | None = None,
) -> CertifiedDesign:
    """PDC design with a certificate of exponential stability (radius < 1) for the pendubot.

    Parameters
    ----------
    params : Parameters, optional
    Ts : float
        Sample time [s] (10 ms).
    lookahead : float
        Distance d [m] of the controlled point ahead of the axle (module docstring).
    heading_rate_max : float
        Ω: premise bound |θ3'| ≤ Ω [rad/s] (the validity region).
    radius : float
        Disk radius of the pole region / decay certificate (0.996: every mode's time constant
        ≤ 2.5 s; 0.998 is 5 s).
    input_bound : float, optional
        ``‖u_fb‖₂`` bound [rad/s²] for initial states in ``x0``; default the actuator limit
        ``ACTUATOR_LIMITS.alpha_max``.
    x0 : array (8, 8), optional
        SPD ellipsoid of initial design states; default
        [default_x0][pendubot.certified.default_x0] (contains the Figure 3 state).
    angle_limit : float, optional
        Also keep the domain of attraction inside |θ1|, |θ2| ≤ ``angle_limit`` [rad] (the
        pitch rows are the paper's small-angle model; default: only the premise bound).

    Examples
    --------
    >>> d = certified_design()
    >>> d.status, d.K.shape, bool(d.lmi_check.holds), d.radius <= 0.9995
    ('feasible', (2, 2, 8), True, True)
    """
    p = _check_params(params)
    Ts = as_positive_scalar(Ts, "Ts")
    radius = as_positive_scalar(radius, "radius")
    if not radius < 1.0:
        raise InvalidInputError(f"radius must be in (0, 1) for a stability certificate; received {radius}.")
    mu = ACTUATOR_LIMITS.alpha_max if input_bound is None else as_positive_scalar(input_bound, "input_bound")
    if x0 is None:
        x0 = default_x0()
    model = body_frame_model(p, Ts=Ts, lookahead=lookahead, heading_rate_max=heading_rate_max)
    # objective="margin": the case's certified design (and the firmware headers generated
    # from it, firmware/) is the margin design; the gain phase would change the gains. The
    # input bound's invariant ellipsoid is not kept inside |ζ| ≤ Ω (infeasible with the
    # Figure 3 state in x0, solve_on_the_slab): the result states the weaker guarantee, and
    # `domain.figure3_ratio` > 1 says the Figure 3 state's level set leaves the slab
    res = solve_on_the_slab(tstoolbox.pdc_synthesis, model, "certified_design",
                            region=Disk(0.0, radius), x0=x0, input_bound=mu,
                            objective="margin")
    if res.K is None or res.status != "feasible":
        raise tstoolbox.SolverError(
            f"certified_design: pdc_synthesis returned {res.status!r} for radius {radius}, "
            f"|heading rate| <= {heading_rate_max}, lookahead {lookahead}, input bound {mu}: "
            f"{res.certificate.message} Try a larger radius, a smaller heading-rate bound or a "
            "larger input bound."
        )
    from .design import _lmi_check

    K = np.asarray(res.K, dtype=float)
    X = np.asarray(res.certificate.X, dtype=float)
    P = np.linalg.inv(X)
    P = 0.5 * (P + P.T)
    check = _lmi_check(model, K, X, radius)
    z3 = np.array([0, 0, 0.15, 0.15, 0, 0, 0, 0.0])
    dom = _domain(P, X, p, float(heading_rate_max), angle_limit, z3)
    for a in (K, X, P):
        a.setflags(write=False)
    ctrl = CertifiedController(K=K, model=model, params=p, lookahead=float(lookahead))
    return CertifiedDesign(
        K=K, model=model, P=P, X=X, radius=float(radius), certificate=res.certificate,
        controller=ctrl, lmi_check=check, input_bound=float(mu), x0=np.asarray(x0, float),
        domain=dom, lookahead=float(lookahead), heading_rate_max=float(heading_rate_max),
        Ts=float(Ts), params=p, design=res,
    )


def __getattr__(name: str) -> object:
    """Old names kept for one release (issue 21: ``DomainOfAttraction`` shadowed
    ``tstoolbox.DomainOfAttraction``)."""
    if name == "DomainOfAttraction":
        warnings.warn("pendubot.certified.DomainOfAttraction is deprecated: use "
                      "pendubot.certified.CertifiedDomain (the old name goes in the next release).",
                      DeprecationWarning, stacklevel=2)
        return CertifiedDomain
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
