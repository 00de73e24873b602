"""Closed-loop simulations, vectorized over many initial conditions.

Two plants:

- [`simulate_ts`][pendubot.simulate_ts] — the discrete TS model itself,
  ``x[k+1] = Σ h_i(ρ[k]) (G_i x + H_i u)`` with every vertex's own ``H_i`` (after ZOH they differ),
  θ3 propagated exactly from the wheel speeds (``tstoolbox.simulate(..., extra_states=)``: the
  premises read it as their exogenous signal);
- [`simulate_plant`][pendubot.simulate_plant] — the full nonlinear plant (`pendubot.plant`),
  integrated between samples by fixed-step RK4, with the controller running every ``Ts``.

and two actuation schemes for the nonlinear plant:

- ``scheme="acceleration"``: the PDC's wheel accelerations are applied through a zero-order
  hold (the design assumption);
- ``scheme="velocity"``: the Figure 4 scheme of the experiment. The acceleration command is
  turned into a speed reference ``ω_ref[k] = ω[k] + Ts α[k]`` (measured speed plus
  increment) for an inner speed loop, modelled as a **first-order lag**
  ``ω' = (ω_ref − ω)/τ`` (time constant ``tau``, default 2 ms — "virtually negligible dynamics"
  in the paper's words; the manufacturer's PI loop is not documented).

Input noise: seeded Gaussian noise of standard deviation ``noise_std`` [rad/s²] is added to
each wheel-acceleration command (drawn once, so the TS and plant runs see the same sequence).

Computation delay: ``delay=k`` (samples; one per run allowed) applies the command computed
from the sample at j from j + k on, through the toolbox's
[Delay][tstoolbox.closed_loop.blocks.Delay] block — the same one ``Realism(delay=k)`` uses with
the rest of the realistic plant. A design whose model has the delay
([robust_design][pendubot.robust_design.robust_design]) is simulated with it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from tstoolbox import TSModel, simulate
from tstoolbox._validation import as_finite_array, as_positive_scalar
from tstoolbox.closed_loop.blocks import Delay, Saturation, SensorNoise
from tstoolbox.errors import InvalidInputError

from .controller import PDC
from .mass_matrix import _check_params
from .parameters import Parameters
from .plant import PLANT_STATE_NAMES, _constants, _rhs

__all__ = ["Realism", "Simulation", "initial_state", "simulate_plant", "simulate_ts"]

Law = Callable[[int, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Realism:
    """The realistic-plant option: what the ideal sampled loop leaves out.

    Attributes
    ----------
    alpha_max, omega_max : float or None
        Actuator saturation: applied wheel accelerations are clipped to ±alpha_max [rad/s²]
        and the speed references (Figure 4 scheme; the speeds themselves in the acceleration
        scheme) to ±omega_max [rad/s]. Defaults: the assumed
        [ACTUATOR_LIMITS][pendubot.certified.ACTUATOR_LIMITS] (1000 rad/s², 40 rad/s).
    angle_noise : (float, float)
        Standard deviations of the θ1 (IMU) and θ2 (potentiometer) measurements [rad]
        (0.3° and 0.1°); the rates ω1, ω2 get ``rate_noise`` [rad/s] (0.02).
    delay : int
        Computation delay in samples: the command computed from the sample at k is applied
        from k + delay (1: one full sample, the usual "compute, then write at the next tick").

    This option stays at the acceleration level of the paper's model. The torque level —
    wheel mass and inertia, a DC motor's torque-speed limit, PI speed loops and the motors'
    reaction torque on the body, with assumed data (the paper gives no motor data) — is
    [pendubot.torque][pendubot.torque]; see ``docs/pendubot/beyond.md``.

    Examples
    --------
    >>> Realism().delay, Realism(delay=0).delay
    (1, 0)
    """

    alpha_max: float | None = 1000.0
    omega_max: float | None = 40.0
    angle_noise: tuple[float, float] = (float(np.deg2rad(0.3)), float(np.deg2rad(0.1)))
    rate_noise: float = 0.02
    delay: int = 1

    def __post_init__(self) -> None:
        if not isinstance(self.delay, int) or isinstance(self.delay, bool) or self.delay < 0:
            raise InvalidInputError(f"Realism.delay must be an integer >= 0 (samples); received {self.delay!r}.")
        for name in ("alpha_max", "omega_max"):
            v = getattr(self, name)
            if v is not None:
                as_positive_scalar(v, f"Realism.{name}")
        if len(self.angle_noise) != 2:
            raise InvalidInputError(f"Realism.angle_noise must be (sigma_theta1, sigma_theta2); received {self.angle_noise!r}.")
        for v in (*self.angle_noise, self.rate_noise):
            as_positive_scalar(v, "Realism noise level", allow_zero=True)


class StateSignals:
    """``signal``/``peak`` by state name for a run whose ``states`` (N, K+1, 9) are in the
    plant layout `PLANT_STATE_NAMES` (shared by the acceleration- and torque-level runs)."""

    states: np.ndarray

    def signal(self, name: str) -> np.ndarray:
        """One state over time, shape (N, K+1); ``name`` from `PLANT_STATE_NAMES`."""
        if name not in PLANT_STATE_NAMES:
            raise InvalidInputError(f"name must be one of {PLANT_STATE_NAMES}; received {name!r}.")
        return self.states[..., PLANT_STATE_NAMES.index(name)]

    def peak(self, name: str) -> np.ndarray:
        """Largest absolute value of one state per run, shape (N,)."""
        return np.abs(self.signal(name)).max(axis=1)


@dataclass(frozen=True, eq=False)
class Simulation(StateSignals):
    """A closed-loop run over ``N`` initial conditions.

    Attributes
    ----------
    t : array (K+1,)
        Sample times [s].
    states : array (N, K+1, 9)
        Plant states at the samples, layout ``[x, y, θ1, θ2, ω_R, ω_L, ω1, ω2, θ3]``.
    u : array (N, K, 2)
        Wheel-acceleration commands of the controller [rad/s²] (before noise).
    noise : array (N, K, 2)
        The input noise added to ``u``.
    plant : str
        ``"ts"`` or ``"nonlinear"``.
    scheme : str
        ``"acceleration"`` or ``"velocity"`` (Figure 4).
    noise_std : float
        Nominal standard deviation of the input noise [rad/s²].
    """

    t: np.ndarray
    states: np.ndarray
    u: np.ndarray
    noise: np.ndarray
    plant: str
    scheme: str
    noise_std: float = 0.0

    def __repr__(self) -> str:
        N, K1, _ = self.states.shape
        return (
            f"Simulation(plant={self.plant!r}, scheme={self.scheme!r}, N={N}, samples={K1}, "
            f"T={self.t[-1]:g} s, peak|theta1|={np.rad2deg(self.peak('theta1').max()):.2f} deg, "
            f"peak|theta2|={np.rad2deg(self.peak('theta2').max()):.2f} deg)"
        )

    def within(self, limit_deg: float = 10.0) -> np.ndarray:
        """Per run: did |θ1| and |θ2| stay within ``limit_deg`` degrees the whole time? (N,)."""
        lim = np.deg2rad(limit_deg)
        return (self.peak("theta1") <= lim) & (self.peak("theta2") <= lim)


def initial_state(
    theta1: Any = 0.15, theta2: Any = 0.15, theta3: Any = np.pi / 4, **others: Any
) -> np.ndarray:
    """Plant initial states (..., 9) — defaults: the Figure 3 scenario (θ1 = θ2 = 0.15 rad,
    θ3 = π/4, everything else zero). Other states by name, e.g. ``x=0.1``.

    Examples
    --------
    >>> initial_state().round(4).tolist()
    [0.0, 0.0, 0.15, 0.15, 0.0, 0.0, 0.0, 0.0, 0.7854]
    >>> initial_state(theta1=[0.1, 0.2]).shape
    (2, 9)
    """
    vals = {"theta1": theta1, "theta2": theta2, "theta3": theta3, **others}
    bad = set(vals) - set(PLANT_STATE_NAMES)
    if bad:
        raise InvalidInputError(f"unknown state names {sorted(bad)}; use {PLANT_STATE_NAMES}.")
    arrs = {k: as_finite_array(v, k) for k, v in vals.items()}
    shape = np.broadcast_shapes(*(a.shape for a in arrs.values()))
    out = np.zeros((*shape, 9))
    for k, a in arrs.items():
        out[..., PLANT_STATE_NAMES.index(k)] = a
    return out


def _prepare(x0: Any, T: float, Ts: float, noise_std: float, seed: int):
    s0 = as_finite_array(x0, "x0")
    if s0.ndim == 1:
        s0 = s0[None]
    if s0.ndim != 2 or s0.shape[1] != 9:
        raise InvalidInputError(
            f"x0 must have shape (9,) or (N, 9) in the plant layout {PLANT_STATE_NAMES} "
            f"(see initial_state()); received {np.shape(x0)}."
        )
    T = as_positive_scalar(T, "T")
    Ts = as_positive_scalar(Ts, "Ts")
    n_steps = round(T / Ts)
    if n_steps < 1 or abs(n_steps * Ts - T) > 1e-9 * max(1.0, T):
        raise InvalidInputError(f"T = {T} must be a positive multiple of Ts = {Ts}.")
    noise_std = as_positive_scalar(noise_std, "noise_std", allow_zero=True)
    rng = np.random.default_rng(seed)
    noise = noise_std * rng.standard_normal((s0.shape[0], n_steps, 2))
    return s0, n_steps, Ts, noise, noise_std


def _loop_law(
    law: Law,
    n_runs: int,
    n_steps: int,
    Ts: float,
    noise: np.ndarray,
    realism: Realism | None,
    delay: Any = 0,
) -> tuple[Callable[[float, np.ndarray], np.ndarray], np.ndarray]:
    """The sampled law handed to `tstoolbox.simulate`: ``law(k, measured state)`` plus the input
    noise and, with ``realism``, the computation delay and the actuator saturation — the
    toolbox's [Delay][tstoolbox.closed_loop.blocks.Delay] and
    [Saturation][tstoolbox.closed_loop.blocks.Saturation] blocks, stepped here because the
    input noise enters between them (the delayed command plus the noise is clipped) and the
    speed clamp of the Figure 4 integrator, ``ω + Ts α`` within ±omega_max, depends on the wheel
    speeds at the sample. The sensor noise is `simulate`'s own block (`_sensor_noise`).
    ``delay`` (samples, one integer or one per run; `_checked_delay`) is the computation delay
    without the rest of ``realism`` (whose own ``Realism.delay`` it must then leave at 0): the
    same Delay block, one per distinct delay over the runs that have it.
    Returns the law with the log of the controller's commands (before noise), filled as it runs."""
    u_log = np.empty((n_runs, n_steps, 2))
    R = realism
    sat = None
    delays = _checked_delay(delay, n_runs, realism)
    lines: list[tuple[np.ndarray, Delay]] = []
    if R is not None or delays.any():
        for d in np.unique(delays):
            rows = np.nonzero(delays == d)[0]
            lines.append((rows, Delay(int(d))))
            lines[-1][1].reset(rows.size, 2)
    if R is not None:
        sat = None if R.alpha_max is None else Saturation(R.alpha_max)

    def sampled(t: float, s: np.ndarray) -> np.ndarray:
        k = round(t / Ts)  # tstoolbox.simulate calls a sampled law once per sample, k < n_steps
        u = np.asarray(law(k, s), dtype=float)
        if not lines:
            ua = u + noise[:, k]
        else:
            ua = np.empty_like(u)
            for rows, line in lines:  # whole samples: one input over the sample
                ua[rows] = line.push(u[rows])[1]
            ua += noise[:, k]
        if R is not None:
            if sat is not None:
                ua = sat(ua)
            if R.omega_max is not None:
                w = s[:, 4:6]  # no sensor noise on the wheel speeds: the true speeds
                ua = (np.clip(w + Ts * ua, -R.omega_max, R.omega_max) - w) / Ts
        u_log[:, k] = u
        return ua

    return sampled, u_log


def _checked_delay(delay: Any, n_runs: int, realism: Realism | None) -> np.ndarray:
    """``delay`` as one integer number of samples ≥ 0 per run, shape (n_runs,); with ``realism``
    the delay is ``Realism.delay`` and ``delay`` must be 0."""
    arr = np.asarray(delay)
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer) or np.any(arr < 0) or arr.ndim > 1 \
            or (arr.ndim == 1 and arr.shape != (n_runs,)):
        raise InvalidInputError(f"delay must be an integer number of samples >= 0, or one per run "
                                f"(shape ({n_runs},)); received {delay!r}.")
    if realism is not None:
        if np.any(arr != 0):
            raise InvalidInputError(f"delay: with realism the computation delay is Realism.delay "
                                    f"({realism.delay}); give it there, received delay={delay!r}.")
        arr = np.asarray(realism.delay)
    return np.broadcast_to(arr, (n_runs,)).astype(int)


def _sensor_noise(realism: Realism | None, seed: int) -> SensorNoise | None:
    """The realistic plant's measurement noise as the toolbox block: θ1, θ2 and the rates ω1,
    ω2 of the plant layout, from its own seeded generator."""
    if realism is None:
        return None
    sig = np.zeros(9)
    sig[2], sig[3] = realism.angle_noise
    sig[6] = sig[7] = realism.rate_noise
    return SensorNoise(sig, seed=np.random.default_rng([seed, 7]))


def simulate_ts(
    model: TSModel,
    controller: PDC,
    x0: Any,
    *,
    T: float = 5.0,
    noise_std: float = 0.0,
    seed: int = 0,
    params: Parameters | None = None,
) -> Simulation:
    """Closed loop on the discrete TS model (vectorized over initial conditions).

    Run by [tstoolbox.simulate][tstoolbox.simulate] with the TS model as the discrete plant
    (every vertex's own ``H_i``, memberships at ρ(θ3)) and θ3 propagated from the wheel
    speeds alongside it (``extra_states``).

    Parameters
    ----------
    model : TSModel
        Discrete TS model (``model.dt`` is the sample time), e.g. ``paper_design().model``.
    controller : PDC
        Or any law ``controller(x, theta3)`` on the eight states and the heading.
    x0 : array (9,) or (N, 9)
        Initial states in the plant layout (θ3 last), e.g. from `initial_state`.
    T : float
        Duration [s], a multiple of ``model.dt``.
    noise_std : float
        Standard deviation of the Gaussian input noise [rad/s²].
    seed : int
        Seed of the noise.
    params : Parameters, optional
        For θ3' = (r/w)(ω_R − ω_L).

    Examples
    --------
    >>> import numpy as np
    >>> from pendubot import discrete_ts_model
    >>> m = discrete_ts_model()
    >>> sim = simulate_ts(m, PDC(np.zeros((4, 2, 8)), m), initial_state(0.0, 0.0), T=0.1)
    >>> sim.states.shape, float(np.abs(sim.states[..., :8]).max())
    ((1, 11, 9), 0.0)
    """
    p = _check_params(params)
    if not isinstance(model, TSModel) or not model.is_discrete:
        raise InvalidInputError("model must be a discrete tstoolbox.TSModel (dt set).")
    assert model.dt is not None  # is_discrete
    s0, n_steps, Ts, noise, noise_std = _prepare(x0, T, model.dt, noise_std, seed)
    k_r = p.r / p.w

    def heading(s: np.ndarray, u: np.ndarray) -> np.ndarray:
        # θ3[k+1], exact for the wheel speeds' linear change within the sample; propagated by
        # simulate alongside the model's eight states (and read by the premises as e)
        return s[:, 8:] + k_r * (Ts * (s[:, 4:5] - s[:, 5:6]) + 0.5 * Ts**2 * (u[:, :1] - u[:, 1:]))

    law, u_log = _loop_law(lambda k, s: controller(s[:, :8], s[:, 8]), s0.shape[0], n_steps, Ts,
                           noise, None)
    res = simulate(model, law, s0, n_steps * Ts, dt=Ts, extra_states=heading, on_exit="continue")
    return Simulation(res.t, res.x, u_log, noise, "ts", "acceleration", noise_std)


def run_plant(
    law: Law,
    x0: Any,
    *,
    T: float,
    Ts: float = 0.01,
    noise_std: float = 0.0,
    seed: int = 0,
    params: Parameters | None = None,
    scheme: str = "acceleration",
    tau: float = 0.002,
    n_sub: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    constants: tuple[Any, ...] | None = None,
    noise: np.ndarray | None = None,
    realism: Realism | None = None,
    delay: Any = 0,
) -> Simulation:
    """Sampled-data loop on the nonlinear plant with a general control law ``law(k, state)``.

    ``state`` is the (N, 9) plant state at sample ``k`` (what the controller measures); the law
    returns (N, 2) wheel-acceleration commands. ``constants`` (per-run plant constants, see
    `pendubot.plant.plant_constants`) overrides ``params`` for the plant; ``noise`` (N, K, 2)
    replaces the drawn input noise; ``realism`` adds saturation, sensor noise and delay
    ([Realism][pendubot.simulate.Realism]); ``delay`` the computation delay alone (samples, one
    integer or one per run; the same Delay block as ``Realism.delay``). The loop is run by
    [tstoolbox.simulate][tstoolbox.simulate] (fixed-step RK4, zero-order hold; the Figure 4
    inner speed loop as its ``actuator``); a run whose state becomes non-finite is NaN from
    there on. See [`simulate_plant`][pendubot.simulate_plant] for the rest.
    """
    p = _check_params(params)
    if scheme not in ("acceleration", "velocity"):
        raise InvalidInputError(f"scheme must be 'acceleration' or 'velocity'; received {scheme!r}.")
    s0, n_steps, Ts, drawn, noise_std = _prepare(x0, T, Ts, noise_std, seed)
    if noise is None:
        noise = drawn
    elif np.shape(noise) != drawn.shape:
        raise InvalidInputError(f"noise must have shape {drawn.shape}; received {np.shape(noise)}.")
    tau = as_positive_scalar(tau, "tau")
    if n_sub is None:
        # RK4 at 2 ms is accurate to ~1e-6 here (the open-loop modes are ~12 rad/s); the
        # exponential forcing of the inner lag wants h <= tau / 2 (wheel speeds to ~1e-5).
        n_sub = max(5, int(np.ceil(2 * Ts / tau))) if scheme == "velocity" else 5
    k_plant = _constants(p) if constants is None else constants

    def f(s: np.ndarray, a: np.ndarray) -> np.ndarray:
        return _rhs(s, a, k_plant)

    actuator = None
    if scheme == "velocity":
        # The lag is linear, so within the sample the wheel acceleration is known exactly:
        # ω(t) = ω_ref + (ω[k] − ω_ref) e^{−t/τ}, α(t) = (ω_ref − ω[k]) e^{−t/τ} / τ, with
        # ω_ref − ω[k] = Ts α[k]. RK4 then only has to integrate a smooth forcing.
        def actuator(ua: np.ndarray, t: float, _s: np.ndarray) -> np.ndarray:
            return (Ts * ua / tau) * np.exp(-t / tau)

    sampled, u_log = _loop_law(law, s0.shape[0], n_steps, Ts, noise, realism, delay)
    every = max(1, n_steps // 20)
    report = None
    if progress is not None:
        def report(k: int, n: int) -> None:
            if (k - 1) % every == 0 or k == n:
                progress(k, n)
    res = simulate(f, sampled, s0, n_steps * Ts, dt=Ts, n_sub=int(n_sub), actuator=actuator,
                   progress=report, noise=_sensor_noise(realism, seed))
    return Simulation(res.t, res.x, u_log, noise, "nonlinear", scheme, noise_std)


def simulate_plant(
    controller: PDC,
    x0: Any,
    *,
    T: float = 5.0,
    Ts: float = 0.01,
    noise_std: float = 0.0,
    seed: int = 0,
    params: Parameters | None = None,
    scheme: str = "acceleration",
    tau: float = 0.002,
    n_sub: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    realism: Realism | None = None,
    delay: Any = 0,
) -> Simulation:
    """PDC regulation on the full nonlinear plant (vectorized over initial conditions).

    The controller samples the state every ``Ts`` and computes ``u = Σ h_j(ρ(θ3)) K_j x``
    (θ3 from odometry, which for this slip-free plant equals the integrated heading).
    A reference-aware controller (one with ``for_regulation``, e.g.
    [CertifiedController][pendubot.certified.CertifiedController]) regulates to the pose
    (0, 0, initial heading).

    Parameters
    ----------
    controller : PDC
    x0 : array (9,) or (N, 9)
        Initial plant states (see `initial_state`).
    T, Ts : float
        Duration and controller sample time [s].
    noise_std, seed : float, int
        Gaussian input noise [rad/s²] and its seed.
    params : Parameters, optional
    scheme : {"acceleration", "velocity"}
        ZOH on the accelerations, or the Figure 4 velocity-command scheme with a first-order
        inner speed loop of time constant ``tau`` [s].
    n_sub : int, optional
        RK4 sub-steps per sample (default 5, i.e. 2 ms; at least 2 Ts / tau for the inner loop).
    progress : callable(k, n), optional
        Called now and then with the number of samples done.
    realism : Realism, optional
        The realistic-plant option (saturation, sensor noise, computation delay).
    delay : int or array of int (N,)
        Computation delay alone, in samples (default 0): the command computed from the sample
        at k is applied from k + delay (zero before), by the same
        [Delay][tstoolbox.closed_loop.blocks.Delay] block as ``Realism.delay`` (with
        ``realism``, give the delay there). A design that assumes the delay in its model
        ([robust_design][pendubot.robust_design.robust_design]: one sample) is simulated with it.

    Examples
    --------
    >>> import numpy as np
    >>> from pendubot import discrete_ts_model
    >>> pdc = PDC(np.zeros((4, 2, 8)), discrete_ts_model())
    >>> sim = simulate_plant(pdc, initial_state(0.01, 0.0), T=0.2)   # no control: it falls
    >>> bool(sim.peak("theta1")[0] > 0.05)
    True
    """
    s0 = as_finite_array(x0, "x0")
    law = controller
    if hasattr(controller, "for_regulation"):
        # a reference-aware controller parks at the pose (0, 0, initial heading)
        law = controller.for_regulation(s0.reshape(-1, s0.shape[-1])[:, -1] if s0.shape[-1:] == (9,) else 0.0)
    return run_plant(
        lambda k, s: law(s[:, :8], s[:, 8]),
        x0, T=T, Ts=Ts, noise_std=noise_std, seed=seed, params=params, scheme=scheme,
        tau=tau, n_sub=n_sub, progress=progress, realism=realism, delay=delay,
    )
