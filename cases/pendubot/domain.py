"""A certified domain of attraction that contains the Figure 3 state (issue 24, item 4).

The certificate
---------------
The body-frame look-ahead TS model of [certified_design][pendubot.certified_design]
(premise ζ = θ3' = (r/w)(ω_R − ω_L), |ζ| ≤ Ω, 2 vertices, ZOH 10 ms; validity region the slab
|ζ| ≤ Ω, [validity_slab][pendubot.certified.validity_slab]) with the wheels allowed to
saturate at ``|u_k| ≤ ū`` (1000 rad/s², the assumed actuator limit): the saturated PDC loop
``u = sat(Σ_j h_j(ζ) K_j z)`` and ``V = zᵀPz`` with ``V(z⁺) < ρ² V(z)`` on the level set
``{zᵀPz ≤ level}``, which lies inside the slab (and, by default, inside |θ1|, |θ2| ≤ 0.5 rad)
and inside the sets where the generalized
sector condition holds (Tarbouriech, Garcia, Gomes da Silva & Queinnec 2011, Lemma 1.6; the
TS form of Cao & Lin 2003): [tstoolbox.domain_synthesis][tstoolbox.domain_synthesis] with
``saturation=ū``, maximizing ``X ⪰ s R`` with ``R`` along the Figure 3 state ``z₃``
(θ1 = θ2 = 0.15 rad, everything else 0), the toolbox's certified optimization (the pipeline
re-checks every feasible step). ``V(z₃) ≤ level`` means every trajectory of the saturated TS
loop from the Figure 3 state stays in the slab and tends to 0 at rate ρ (Khalil, *Nonlinear
Systems*, §8.2).

Why a longer look-ahead
-----------------------
In the body frame the lateral error moves with ``e_l' = (r d / w)(ε_R − ε_L) − ζ e_f``, in
regulation ``= ζ (d − e_f)`` (module docstring of `pendubot.certified`): the look-ahead distance ``d`` is
the lever of the heading rate on the lateral error, against which the forward error ``e_f``
of the Figure 3 run (the robot drives forward to catch the tilt) acts through the rotation
term. The TS model treats ζ as a free parameter in [−Ω, Ω], so a common quadratic V must
cover ``ζ e_f`` for every ζ of the slab: with d = 5 cm the forward reach the Figure 3 state
needs is comparable to d and the certified domain does not reach z₃ at ρ = 0.998
(V(z₃)/level = 1.32, measured; ``docs/pendubot/beyond.md``). With d = 20 cm it is 0.23 at
ρ = 0.998 and 0.43 at 0.996 on the slab alone, 0.51 and 0.91 with |θ1|, |θ2| ≤ 0.5 rad
(0.62 at 0.998 in the five solves `figure3_domain` spends). The Figure 3 state is the same in every d's coordinates
(no position or heading error: ``e = 0``), so the certificate is about the same initial
state; the point it regulates is d ahead of the axle.

What it does not cover (as for the certified design): the pitch rows are the paper's
small-angle model (11), and the ZOH holds the premise over a sample.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

import tstoolbox
from tstoolbox import Disk, TSModel, ValidityRegion
from tstoolbox._validation import as_positive_scalar
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.engine.threads import blas_single_thread

from .certified import ACTUATOR_LIMITS, DESIGN_STATE_NAMES, CertifiedController, body_frame_model
from .mass_matrix import _check_params
from .parameters import Parameters
from .simulate import Realism, Simulation, initial_state, simulate_plant

__all__ = ["FIGURE3_STATE", "Figure3Domain", "domain_shape", "figure3_domain", "simulate_figure3"]

#: The Figure 3 initial state in design coordinates ``z`` (θ1 = θ2 = 0.15 rad; no position,
#: heading or speed error, whatever the look-ahead distance).
FIGURE3_STATE = np.array([0, 0, 0.15, 0.15, 0, 0, 0, 0.0])
FIGURE3_STATE.setflags(write=False)


def domain_shape() -> np.ndarray:
    """The shape ``R = z₃ z₃ᵀ + diag(10⁻³ (×4), 10⁻² (×4))²`` of the domain sought.

    ``X ⪰ s R`` with ``s ≥ 1`` puts ``z₃`` inside ``{zᵀX⁻¹z ≤ 1}`` (``X ⪰ z₃z₃ᵀ`` iff
    ``z₃ᵀX⁻¹z₃ ≤ 1``); the small diagonal keeps ``R`` positive definite (1 mm, 1 mrad,
    0.01 rad/s around the Figure 3 direction).

    Examples
    --------
    >>> R = domain_shape()
    >>> bool(np.all(np.linalg.eigvalsh(R) > 0)), float(FIGURE3_STATE @ np.linalg.solve(R, FIGURE3_STATE)) < 1
    (True, True)
    """
    z3 = FIGURE3_STATE
    return np.outer(z3, z3) + np.diag([1e-3] * 4 + [1e-2] * 4) ** 2


@dataclass(frozen=True, eq=False)
class Figure3Domain:
    """Result of [figure3_domain][pendubot.domain.figure3_domain].

    Attributes
    ----------
    result : tstoolbox.SaturatingDomain
        The toolbox's result (certificate, gains ``K``, sector matrices ``G``, ``P``, ``level``).
    model : TSModel
        The discrete TS model (ZOH ``Ts``) with its validity slab.
    controller : CertifiedController
        The PDC law ``Σ_j h_j(ζ) K_j z`` with the domain's gains (saturate it at ``saturation``).
    figure3_ratio : float
        ``V(z₃) / level`` (≤ 1: the Figure 3 state is inside the certified domain).
    lookahead, heading_rate_max, radius, saturation, Ts : float
    angle_limit : float or None
        The faces |θ1|, |θ2| ≤ ``angle_limit`` of the domain's region (None: only the slab).
    """

    result: Any = field(repr=False)
    model: TSModel = field(repr=False)
    controller: CertifiedController = field(repr=False)
    figure3_ratio: float
    lookahead: float
    heading_rate_max: float
    radius: float
    saturation: float
    Ts: float
    params: Parameters = field(repr=False)
    angle_limit: float | None = None

    @property
    def status(self) -> str:
        """The certificate's status ("feasible" when a domain is certified)."""
        return str(self.result.status)

    @property
    def P(self) -> np.ndarray:
        """``V = zᵀPz``."""
        return np.asarray(self.result.P)

    @property
    def level(self) -> float:
        """The certified level: the domain is ``{zᵀPz ≤ level}``."""
        return float(self.result.level)

    @property
    def K(self) -> np.ndarray:
        """Vertex gains (ζ = −Ω, +Ω), shape (2, 2, 8)."""
        return np.asarray(self.result.K)

    @property
    def contains_figure3(self) -> bool:
        """Whether the Figure 3 state is inside the certified domain."""
        return self.status == "feasible" and self.figure3_ratio <= 1.0

    @property
    def time_constant(self) -> float:
        """``−Ts / ln(radius)`` [s]: the decay of V the certificate guarantees."""
        return float(-self.Ts / np.log(self.radius))

    def summary(self) -> str:
        """Two lines for the CLI."""
        ext = ", ".join(f"{n} {v:.3g}" for n, v in
                        zip(DESIGN_STATE_NAMES, self.result.extent(), strict=True)) \
            if self.status == "feasible" else "none"
        inside = "inside" if self.contains_figure3 else "NOT inside"
        binding = str(self.result.binding)
        if binding.startswith("validity face "):  # name the face: the slab's two, then ±θ1, ±θ2
            k = int(binding.rsplit(" ", 1)[1])
            names = ["the slab |ζ| <= Ω"] * 2 + ["|θ1| <= angle limit"] * 2 + \
                ["|θ2| <= angle limit"] * 2
            binding = f"{binding}: {names[k]}" if k < len(names) else binding
        return "\n".join([
            f"Certified domain (domain_synthesis, saturation {self.saturation:g} rad/s² allowed, "
            f"look-ahead {self.lookahead:g} m, |ζ| <= {self.heading_rate_max:g} rad/s"
            f"{'' if self.angle_limit is None else f', |θ1|, |θ2| <= {self.angle_limit:g} rad'}, "
            f"Disk(0, {self.radius:g}) = time constant {self.time_constant:.2f} s): "
            f"{self.status}, z'Pz <= {self.level:.4g} (binding: {binding}).",
            f"Figure 3 state {inside} the certified domain: V(z3)/level = {self.figure3_ratio:.3f}; "
            f"reach: {ext}.",
        ])


def figure3_domain(
    params: Parameters | None = None,
    *,
    lookahead: float = 0.2,
    heading_rate_max: float = 1.0,
    radius: float = 0.998,
    saturation: float | None = None,
    angle_limit: float | None = 0.5,
    Ts: float = 0.01,
    max_solves: int = 5,
) -> Figure3Domain:
    """A certified domain of attraction with saturating wheels that contains the Figure 3 state.

    [tstoolbox.domain_synthesis][tstoolbox.domain_synthesis] on
    [body_frame_model][pendubot.certified.body_frame_model] (look-ahead ``lookahead``,
    premise bound and validity slab ``heading_rate_max``) with ``Disk(0, radius)``,
    ``saturation`` and the shape [domain_shape][pendubot.domain.domain_shape] (module
    docstring), with the toolbox's default solver; ``max_solves`` bounds the certified
    optimization of ``s`` — every feasible step is a certificate, so fewer solves give a
    smaller but still certified domain.

    Parameters
    ----------
    params : Parameters, optional
    lookahead : float
        Distance d [m] of the regulated point ahead of the axle (module docstring: 0.2).
    heading_rate_max : float
        Ω [rad/s]: premise bound and validity slab |ζ| ≤ Ω.
    radius : float
        ρ in (0, 1): ``V(z⁺) < ρ² V(z)`` on the domain.
    saturation : float, optional
        ū [rad/s²] per wheel; default ``ACTUATOR_LIMITS.alpha_max``.
    angle_limit : float or None
        Also keep the domain inside |θ1|, |θ2| ≤ ``angle_limit`` [rad] (default 0.5: the
        pitch rows are the small-angle model (11); None: only the slab, and the domain then
        reaches tilts of several radians away from the Figure 3 direction).
    Ts : float
        Sample time [s].
    max_solves : int
        Budget of the optimization of ``s``.

    Returns
    -------
    Figure3Domain

    Examples
    --------
    >>> d = figure3_domain()  # doctest: +SKIP
    >>> d.status, d.contains_figure3  # doctest: +SKIP
    ('feasible', True)
    """
    p = _check_params(params)
    radius = as_positive_scalar(radius, "radius")
    if not radius < 1.0:
        raise InvalidInputError(
            f"radius must be in (0, 1) for a decay certificate; received {radius}.")
    ubar = ACTUATOR_LIMITS.alpha_max if saturation is None else as_positive_scalar(
        saturation, "saturation")
    d = as_positive_scalar(lookahead, "lookahead")
    Om = as_positive_scalar(heading_rate_max, "heading_rate_max")
    a = None if angle_limit is None else as_positive_scalar(angle_limit, "angle_limit")
    Ts = as_positive_scalar(Ts, "Ts")
    model = body_frame_model(p, Ts=Ts, lookahead=d, heading_rate_max=Om)
    box = _domain_region(model, a)
    with blas_single_thread():  # small dense LMIs
        res = tstoolbox.domain_synthesis(model, box, Disk(0.0, radius), shape=domain_shape(),
                                         saturation=ubar, rtol=0.1, max_solves=max_solves)
    z3 = FIGURE3_STATE
    ratio = (float(z3 @ res.P @ z3) / float(res.level) if res.status == "feasible"
             else float("inf"))
    K = np.asarray(res.K) if res.K is not None else np.zeros((2, 2, 8))
    ctrl = CertifiedController(K=K, model=model, params=p, lookahead=d)
    return Figure3Domain(result=res, model=model, controller=ctrl, figure3_ratio=ratio,
                         lookahead=d, heading_rate_max=Om, radius=float(radius),
                         saturation=float(ubar), Ts=Ts, params=p,
                         angle_limit=a)


def _domain_region(model: TSModel, angle_limit: float | None) -> ValidityRegion:
    """The model's slab, and with ``angle_limit`` the faces ``±θ1, ±θ2 ≤ angle_limit``."""
    v = model.validity
    assert v is not None  # body_frame_model sets the slab
    if angle_limit is None:
        return v
    a = float(angle_limit)
    E = np.eye(model.n_states)[[2, 2, 3, 3]] * np.array([1.0, -1.0, 1.0, -1.0])[:, None]
    return ValidityRegion(np.vstack([v.H, E]), np.concatenate([v.b, [a] * 4]), names=v.names)


def simulate_figure3(domain: Figure3Domain, *, T: float = 10.0) -> Simulation:
    """The domain's gains on the nonlinear plant from the Figure 3 state (not a certificate).

    The acceleration scheme (ZOH on the wheel accelerations, the loop the certificate is
    about) with the wheels saturating at ``domain.saturation`` and no noise, speed limit or
    delay (``Realism(alpha_max=ū, omega_max=None, noise 0, delay=0)``), the full nonlinear
    plant of `pendubot.plant` (pitch nonlinearity included, which the TS model's small-angle
    rows leave out).
    """
    re = Realism(alpha_max=domain.saturation, omega_max=None, angle_noise=(0.0, 0.0),
                 rate_noise=0.0, delay=0)
    law: Any = domain.controller  # a reference-aware law (simulate_plant: for_regulation)
    return simulate_plant(law, initial_state(), T=T, Ts=domain.Ts,
                          params=domain.params, scheme="acceleration", realism=re)
