"""A design for the torque-level robot: one sample of computation delay and both pitch models.

Issue 24 item 2. The certified design (`pendubot.certified`) is made on the paper's pitch rows
(11) and without delay; on the torque-level plant (`pendubot.torque`: the motors' reaction
torque on the body, the PI speed loops) with one sample of delay it rings at 0.6 Hz and does
not settle within 5 s. This design is certified, with
[robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis] (Tanaka & Wang 2001), on a TS model
that contains both

* the computation delay: every vertex is the ZOH model with an input delay of one sample,
  ``tstoolbox.discretize(..., input_delay=Ts)`` (Åström & Wittenmark §2.3), state
  ``ξ_k = (z_k, u_{k−1})`` (10 states: the design coordinates of `pendubot.certified` and the
  command computed one sample earlier, which is the one in force during the sample), and
* both pitch models: the paper's σ1…σ6 and those with the reaction torque
  (`pendubot.torque.reaction_sigmas`: input gain ×1.54, inertia ×1.37) as the two vertices of an
  unscheduled premise ``reaction`` ∈ [0, 1]. The certificate holds for every (also
  time-varying) convex combination of the two *discrete* models, in particular for each of them.

The gains are scheduled on the heading rate ζ only; the law is
``u_k = Σ_j h_j(ζ_k) (K_j^z z_k + K_j^u u_{k−1})``: the controller remembers its last feedback
command (`DelayedController`; one law object per run, called once per sample in order).

The certificate is fragile (measured): relative margin 1.1e-7, which `robust_pdc_synthesis`
reports in a FragileDesignWarning (κ(X) ≈ 5e8 in ξ's units is ≈ 5e5 balanced to a unit
diagonal: below the warning's 1e8).

Not covered by the certificate (as for `certified_design`): the pitch nonlinearity, holding the
premise over a sample, the PI speed loop and motor limits of the torque-level plant (checked by
simulation: `pendubot.torque`), and the parameter spread (`pendubot.monte_carlo`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import tstoolbox
from tstoolbox import Premise, TSModel
from tstoolbox._validation import as_positive_scalar
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.engine.threads import blas_single_thread

from .certified import CertifiedController, certified_lpv, default_x0, validity_slab
from .mass_matrix import _check_params, sigmas
from .parameters import Parameters
from .robust_design import _fleet, _unmeasured, _vertex_family, scheduled_on_heading_rate
from .torque import reaction_sigmas

__all__ = ["DelayDesign", "DelayedController", "box_delay_design", "box_pdlf_design", "delay_design",
           "delay_family"]


@dataclass(frozen=True, eq=False)
class DelayedController:
    """``u_k = Σ_j h_j(ζ_k) (K_j^z z_k + K_j^u u_{k−1})``: the certified law with its own memory.

    ``base`` is a [CertifiedController][pendubot.certified.CertifiedController] with the
    ``K^z`` part (coordinates, memberships, validity region); ``Ku`` (2, 2, 2) the gains on the
    previous feedback command. [for_regulation][pendubot.delay_design.DelayedController.for_regulation]
    returns a fresh law with zero memory: call it once per sample, in order, with all runs.
    """

    base: CertifiedController
    Ku: np.ndarray = field(repr=False)

    @property
    def heading_rate_max(self) -> float:
        """Ω, the premise bound [rad/s]."""
        return self.base.heading_rate_max

    def for_regulation(self, theta3_ref: Any) -> Callable[[Any, Any], np.ndarray]:
        """A stateful two-argument law ``(x, theta3) -> u`` regulating to (0, 0, theta3_ref).

        Examples
        --------
        >>> d = delay_design()
        >>> law = d.controller.for_regulation(0.0)
        >>> law(np.zeros((3, 8)), np.zeros(3)).shape
        (3, 2)
        """
        tr = np.asarray(theta3_ref, dtype=float)
        prev: list[np.ndarray] = []

        def law(x: Any, theta3: Any) -> np.ndarray:
            x = np.asarray(x, dtype=float)
            u = self.base(x, theta3, tr)
            zeta = np.clip(self.base.heading_rate(x), -self.heading_rate_max, self.heading_rate_max)
            if prev:
                G = np.tensordot(self.base.memberships(zeta), self.Ku, axes=(-1, 0))
                u = u + np.einsum("...ij,...j->...i", G, prev[0])
            prev[:] = [u.copy()]
            return u

        return law

    def for_tracking(self) -> Any:
        """A fresh stateful tracking law for [track_many][pendubot.tracking.track_many]: called
        like a [CertifiedController][pendubot.certified.CertifiedController] (``(x, theta3,
        theta3_ref, wheel_ref)``, with its ``feedforward``), once per sample in order."""
        return _Tracker(self)


class _Tracker:
    """The tracking law of a `DelayedController` with its memory (one per run)."""

    def __init__(self, ctrl: DelayedController) -> None:
        self.ctrl = ctrl
        self.prev: np.ndarray | None = None
        self.feedforward = ctrl.base.feedforward

    def __call__(self, x: Any, theta3: Any, theta3_ref: Any = None, wheel_ref: Any = None
                 ) -> np.ndarray:
        base = self.ctrl.base
        u = base(x, theta3, theta3_ref, wheel_ref)
        if self.prev is not None:
            zeta = np.clip(base.heading_rate(x, wheel_ref), -base.heading_rate_max, base.heading_rate_max)
            G = np.tensordot(base.memberships(zeta), self.ctrl.Ku, axes=(-1, 0))
            u = u + np.einsum("...ij,...j->...i", G, self.prev)
        self.prev = np.array(u, copy=True)
        return u


@dataclass(frozen=True, eq=False)
class DelayDesign:
    """Result of [delay_design][pendubot.delay_design.delay_design].

    Attributes
    ----------
    K : array (2, 2, 10)
        Gains on the heading-rate vertices, on ``ξ = (z, u_{k−1})``.
    controller : DelayedController
    family : TSModel
        The certificate's model: 4 vertices (ζ = ∓Ω) × (paper's, reaction pitch rows), each the
        ZOH model with one sample of input delay; premises ``heading_rate``, ``reaction``.
    P, X : arrays (10, 10)
        ``V = ξᵀ P ξ``, ``X = P⁻¹``; for `box_pdlf_design` (n_models, 10, 10): one per
        unscheduled vertex (``V_q = ξᵀ X(q)⁻¹ ξ``, ``X(q) = Σ q_b X_b``), ``P = X_b⁻¹``.
    radius, input_bound, delay : float
        Disk radius, ``‖u‖₂`` bound [rad/s²] on the x0 ellipsoid, input delay [s].
    x0 : array (10, 10)
    design : RobustPDCDesign or RobustPDLFDesign
    """

    K: np.ndarray
    controller: DelayedController = field(repr=False)
    family: TSModel = field(repr=False)
    P: np.ndarray = field(repr=False)
    X: np.ndarray = field(repr=False)
    radius: float
    input_bound: float
    delay: float
    x0: np.ndarray = field(repr=False)
    design: Any = field(repr=False)

    @property
    def status(self) -> str:
        """The certificate's status."""
        return str(self.design.status)


def delayed_controller(K: np.ndarray, nominal: TSModel, params: Parameters, lookahead: float
                       ) -> DelayedController:
    """The `DelayedController` of gains ``K`` (2, 2, 10) on ``ξ = (z, u_{k−1})``: ``K[..., :8]``
    on the coordinates (memberships and validity of the undelayed ``nominal`` model),
    ``K[..., 8:]`` on the previous command."""
    base = CertifiedController(K=np.ascontiguousarray(K[..., :8]), model=nominal, params=params,
                               lookahead=float(lookahead))
    return DelayedController(base=base, Ku=np.ascontiguousarray(K[..., 8:]))


def _continuous(p: Parameters, sig: dict[str, float], lookahead: float, Om: float) -> TSModel:
    """The sector TS model of `certified_lpv` with the pitch rows' σ's replaced by ``sig``."""
    m = tstoolbox.sector_nonlinearity(certified_lpv(p, lookahead=lookahead, heading_rate_max=Om))
    A, B = np.array(m.A), np.array(m.B)
    A[:, 6, 2], A[:, 6, 3] = sig["sigma1"], sig["sigma2"]
    A[:, 7, 2], A[:, 7, 3] = sig["sigma4"], sig["sigma5"]
    B[:, 6, :], B[:, 7, :] = sig["sigma3"], sig["sigma6"]
    return m.replace(A=A, B=B, validity=validity_slab(p, heading_rate_max=Om))


def delay_design(
    params: Parameters | None = None,
    *,
    Ts: float = 0.01,
    lookahead: float = 0.05,
    heading_rate_max: float = 1.0,
    radius: float = 0.9948,
    input_bound: float = 1750.0,
) -> DelayDesign:
    """Gains certified with one sample of input delay for both pitch models (module docstring).

    Parameters
    ----------
    params : Parameters, optional
    Ts : float
        Sample time [s].
    lookahead, heading_rate_max : float
        As in [certified_design][pendubot.certified.certified_design].
    radius : float
        Disk radius (0.9948: every mode's time constant ≤ 1.9 s at 10 ms).
    input_bound : float
        ``‖u‖₂`` bound [rad/s²] for ξ0 in the ellipsoid ``diag(default_x0(), I)`` (the
        Figure 3 state with a previous command of norm ≤ 1 rad/s²).

    Returns
    -------
    DelayDesign
        Raises `tstoolbox.SolverError` when not certified.

    Examples
    --------
    >>> d = delay_design()
    >>> d.status, d.K.shape, d.family.n_vertices
    ('feasible', (2, 2, 10), 4)
    """
    p = _check_params(params)
    Ts = as_positive_scalar(Ts, "Ts")
    radius = as_positive_scalar(radius, "radius")
    if not radius < 1.0:
        raise InvalidInputError(f"radius must be in (0, 1); received {radius}.")
    mu = as_positive_scalar(input_bound, "input_bound")
    d = as_positive_scalar(lookahead, "lookahead")
    Om = as_positive_scalar(heading_rate_max, "heading_rate_max")
    models = [tstoolbox.discretize(_continuous(p, sg, d, Om), Ts, input_delay=Ts)
              for sg in (sigmas(p), reaction_sigmas(p))]
    m0 = models[0]
    # vertex (i, c) = 2 i + c: heading-rate vertex i, pitch model c (the with_parameters order)
    A = np.stack([md.A[i] for i in range(2) for md in models])
    B = np.stack([md.B[i] for i in range(2) for md in models])
    assert m0.premises is not None
    premises = (*m0.premises, Premise(
        "reaction", (0.0, 1.0), func=_unmeasured,
        note="uncertain: 0 = the paper's pitch rows, 1 = with the motors' reaction torque"))
    family = TSModel(A, B, None, Ts, premises=premises, state_names=m0.state_names,
                     input_names=m0.input_names, validity=m0.validity)
    n = family.n_states
    x0 = np.zeros((n, n))
    x0[:8, :8] = default_x0()
    x0[8:, 8:] = np.eye(n - 8)
    res, K, X, P = scheduled_on_heading_rate(family, radius, x0, mu, "delay_design")
    nominal = tstoolbox.discretize(_continuous(p, sigmas(p), d, Om), Ts)
    ctrl = delayed_controller(K, nominal, p, d)
    return DelayDesign(K=K, controller=ctrl, family=family, P=P, X=X, radius=float(radius),
                       input_bound=float(mu), delay=float(Ts), x0=x0, design=res)


def delay_family(p: Parameters, robots: Any, spread: float, pitch: str, Ts: float,
                 lookahead: float, Om: float) -> tuple[TSModel, np.ndarray, TSModel,
                                                       list[Parameters]]:
    """The family of `box_delay_design` (checked arguments): the delayed ZOH models of the
    ``robots`` (default `BOX_ROBOTS`) with the pitch models ``pitch`` as unscheduled vertices
    (premises ``heading_rate``, ``robot_bit0``…, padded to a power of two with the first
    model), the ξ0 ellipsoid ``diag(default_x0(), I)``, the nominal undelayed model (the
    controller's memberships) and the robots."""
    d = lookahead
    fleet = list(_fleet(p, robots, spread)[1])
    with blas_single_thread():  # 12×12 expm's
        models = [m for q in fleet for m in _robot_delay_models(q, p, pitch, Ts, d, Om)]
        nominal = tstoolbox.discretize(_continuous(p, sigmas(p), d, Om), Ts)
        delayed = tstoolbox.discretize(_continuous(p, sigmas(p), d, Om), Ts, input_delay=Ts)
    family = _vertex_family(models, delayed, models[0],
                            "uncertain: which robot and pitch model (a bit of the index)")
    n = family.n_states
    x0 = np.zeros((n, n))
    x0[:8, :8] = default_x0()
    x0[8:, 8:] = np.eye(n - 8)
    return family, x0, nominal, fleet


#: The pitch models of `box_delay_design`: the paper's σ's, those with the motors' reaction
#: torque (`pendubot.torque.reaction_sigmas`), or both as an unscheduled pair per robot.
PITCH_MODELS = ("paper", "reaction", "both")


def _robot_delay_models(q: Parameters, p: Parameters, pitch: str, Ts: float, d: float,
                        Om: float) -> list[TSModel]:
    """``robot q``'s ZOH models with one sample of input delay, in the memberships of a
    controller built for ``p`` (`pendubot.robust_design.robot_model`: its vertices at
    ζ = ±ρΩ, ρ = (r/w)_q / (r/w)_p), for the pitch models ``pitch``."""
    rho = (q.r / q.w) / (p.r / p.w)
    sig = {"paper": [sigmas(q)], "reaction": [reaction_sigmas(q)],
           "both": [sigmas(q), reaction_sigmas(q)]}[pitch]
    return [tstoolbox.discretize(_continuous(q, sg, d, rho * Om), Ts, input_delay=Ts)
            for sg in sig]


def _checked_family(params: Parameters | None, robots: Any, spread: float, pitch: str,
                    Ts: float, lookahead: float, heading_rate_max: float, radius: float,
                    input_bound: float) -> tuple[Parameters, float, float, float, tuple]:
    """The arguments of `box_delay_design` / `box_pdlf_design` checked, and their
    `delay_family`: ``(params, radius, input_bound, lookahead, family)``."""
    p = _check_params(params)
    sp = as_positive_scalar(spread, "spread")
    if not sp < 1:
        raise InvalidInputError(f"spread must be in (0, 1); received {spread}.")
    if pitch not in PITCH_MODELS:
        raise InvalidInputError(f"pitch must be one of {PITCH_MODELS}; received {pitch!r}.")
    Ts = as_positive_scalar(Ts, "Ts")
    radius = as_positive_scalar(radius, "radius")
    if not radius < 1.0:
        raise InvalidInputError(f"radius must be in (0, 1); received {radius}.")
    mu = as_positive_scalar(input_bound, "input_bound")
    d = as_positive_scalar(lookahead, "lookahead")
    Om = as_positive_scalar(heading_rate_max, "heading_rate_max")
    return p, radius, mu, d, delay_family(p, robots, sp, pitch, Ts, d, Om)


def box_delay_design(
    params: Parameters | None = None,
    *,
    robots: Any = None,
    spread: float = 0.15,
    pitch: str = "both",
    Ts: float = 0.01,
    lookahead: float = 0.05,
    heading_rate_max: float = 1.0,
    radius: float = 0.998,
    input_bound: float = 1750.0,
) -> DelayDesign:
    """`delay_design` on robots of the ±``spread`` box (issue 24 item 2 with item 1).

    Every unscheduled vertex is one robot of ``robots`` (sign strings or factor rows as in
    [box_design][pendubot.robust_design.box_design]; default `BOX_ROBOTS`) with one pitch model
    (``pitch``: ``"paper"``, ``"reaction"`` or ``"both"``), its exact ZOH model with one
    sample of input delay (``tstoolbox.discretize(..., input_delay=Ts)``, Åström & Wittenmark
    §2.3), in the memberships of the nominal controller (`robot_model`). Certified with
    [robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis] (Tanaka & Wang 2001) for every
    model in the convex hull of these delayed models; the law is `DelayedController`'s.
    Measured (`benchmarks/pendubot_box_delay.py`, beyond.md): the 27 robots with both pitch
    models have no certificate at radius 0.998; see there for the points that do.

    Returns
    -------
    DelayDesign
        ``family`` has premises ``heading_rate`` and ``robot_bit0``… (vertices padded to a
        power of two with the first model). Raises `tstoolbox.SolverError` when not certified.

    Examples
    --------
    >>> d = box_delay_design(robots=["0000000000", "----------"])  # two robots, both pitch rows
    >>> d.status, d.K.shape, d.family.n_vertices
    ('feasible', (2, 2, 10), 8)
    """
    p, radius, mu, d, (family, x0, nominal, fleet) = _checked_family(
        params, robots, spread, pitch, Ts, lookahead, heading_rate_max, radius, input_bound)
    res, K, X, P = scheduled_on_heading_rate(
        family, radius, x0, mu, f"box_delay_design ({len(fleet)} robots, pitch {pitch!r})")
    ctrl = delayed_controller(K, nominal, p, d)
    return DelayDesign(K=K, controller=ctrl, family=family, P=P, X=X, radius=float(radius),
                       input_bound=float(mu), delay=float(Ts), x0=x0, design=res)


def box_pdlf_design(
    params: Parameters | None = None,
    *,
    robots: Any = None,
    spread: float = 0.15,
    pitch: str = "both",
    Ts: float = 0.01,
    lookahead: float = 0.05,
    heading_rate_max: float = 1.0,
    radius: float = 0.998,
    input_bound: float = 1750.0,
    solver: str = "auto",
) -> DelayDesign:
    """`box_delay_design` with a robot-dependent Lyapunov function (issue 24 item 1).

    The same delayed family (`delay_family`: robots × pitch models as unscheduled vertices),
    certified with [robust_pdlf_synthesis][tstoolbox.robust_pdlf_synthesis] (de Oliveira,
    Bernussou & Geromel 1999): one gain set ``K_c = L_c G⁻¹`` on the heading-rate vertices and
    one ``X_b`` per delayed model, so ``V_q = ξᵀ X(q)⁻¹ ξ`` may differ between robots (the
    robot is constant in time). It contains `box_delay_design`'s common quadratic certificate
    (``X_b = G = X``). Measured (beyond.md, `benchmarks/pendubot_box_delay.py --pdlf`): see
    the table there.

    Returns
    -------
    DelayDesign
        ``X``, ``P`` are (n_models, 10, 10) stacks; ``design`` the RobustPDLFDesign. Raises
        `tstoolbox.SolverError` when not certified.

    Examples
    --------
    >>> d = box_pdlf_design(robots=["0000000000", "----------"])  # two robots, both pitch rows
    >>> d.status, d.K.shape, d.X.shape
    ('feasible', (2, 2, 10), (4, 10, 10))
    """
    p, radius, mu, d, (family, x0, nominal, fleet) = _checked_family(
        params, robots, spread, pitch, Ts, lookahead, heading_rate_max, radius, input_bound)
    who = f"box_pdlf_design ({len(fleet)} robots, pitch {pitch!r})"
    res = tstoolbox.robust_pdlf_synthesis(family, ["heading_rate"], tstoolbox.Disk(0.0, radius),
                                          x0=x0, input_bound=mu, solver=solver)
    if res.status != "feasible" or res.K_scheduled is None or res.X is None:
        raise tstoolbox.SolverError(
            f"{who}: robust_pdlf_synthesis returned {res.status!r} at radius {radius}, input "
            f"bound {mu}: {res.certificate.message}")
    K = np.asarray(res.K_scheduled, dtype=float)
    n_models = len(fleet) * (2 if pitch == "both" else 1)
    X = np.asarray(res.X, dtype=float)[:n_models]
    P = np.linalg.inv(X)
    ctrl = delayed_controller(K, nominal, p, d)
    return DelayDesign(K=K, controller=ctrl, family=family, P=0.5 * (P + P.transpose(0, 2, 1)),
                       X=X, radius=float(radius), input_bound=float(mu), delay=float(Ts), x0=x0,
                       design=res)
