"""Lemniscate tracking (Figures 5–7) with the PDC on the full nonlinear plant.

How the PDC tracks (the paper's Figure 4 leaves this implicit; our choice):

- the PDC acts on the **error state**
  ``e = [x − x_ref, y − y_ref, θ1, θ2, ω_R − ω_R,ref, ω_L − ω_L,ref, ω1, ω2]``, where
  ``(x_ref, y_ref)`` is where the displaced point is when the axle centre runs on the path
  (the Appendix A path plus ``P (cos θ_path, sin θ_path)``, at most P = 1 mm from the paper's
  x_r, y_r) and the wheel-speed references are the corrected inverse kinematics of
  [`pendubot.lemniscate`][pendubot.lemniscate]; the pitch references are the **equilibrium
  lean** of the reference acceleration (``lean=True``, default): the pitch rows of (11),
  ``θ'' = A_p θ + b (α_R + α_L)`` with ``A_p = [[σ1, σ2], [σ4, σ5]]``, ``b = (σ3, σ6)``, are at
  rest for ``θ_ref = −A_p⁻¹ b (α_R,ref + α_L,ref)``, and ``ω_ref = dθ_ref/dt`` (central
  differences on the sample grid). The lean is small (under 0.5°) but without it the
  feedback fights the feed-forward whenever the reference accelerates: from rest with the
  4 s ramp the certified design's error was 5.5/4.9 mm RMS and 23 mm maximum without it,
  0.3/0.3 mm and 1.5 mm with it. ``lean=False`` gives zero pitch references (the paper's
  reproduction, which does not say);
- ``u = Σ h_j(ρ(θ3)) K_j e`` (+ the reference wheel accelerations when ``feedforward=True``);
- θ3 for the memberships comes from odometry, ``θ3 = θ3(0) + (r/w)(θ_R − θ_L)``, which for
  the slip-free plant is the integrated heading state;
- the robot starts upright on the path start with the path heading π/4; by default
  (``start="rest"``) at rest with a reference that accelerates along the path from rest
  (the smootherstep time law of [pendubot.trajectory.time_law][pendubot.trajectory.time_law],
  ``ramp`` = 4 s), ``start="moving"`` on the trajectory with its wheel speeds, ``start="step"``
  at rest with the paper's reference already at 0.15 m/s (a start transient).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tstoolbox._validation import as_positive_scalar
from tstoolbox.errors import InvalidInputError

from .controller import PDC
from .mass_matrix import _check_params, sigmas
from .parameters import Parameters
from .simulate import Realism, Simulation, initial_state, run_plant
from .trajectory import Lemniscate, lemniscate

__all__ = ["TrackingResult", "TrackingStats", "track_lemniscate", "track_many"]


@dataclass(frozen=True)
class TrackingStats:
    """Tracking-error statistics of one run (SI units: m and rad)."""

    rms_ex: float
    rms_ey: float
    max_ex: float
    max_ey: float
    peak_theta1: float
    peak_theta2: float
    rms_theta1: float
    rms_theta2: float

    def __repr__(self) -> str:
        return (
            f"TrackingStats(RMS e_x={1e3 * self.rms_ex:.1f} mm, RMS e_y={1e3 * self.rms_ey:.1f} mm, "
            f"max|e_x|={1e3 * self.max_ex:.1f} mm, max|e_y|={1e3 * self.max_ey:.1f} mm, "
            f"peak|theta1|={np.rad2deg(self.peak_theta1):.2f} deg, "
            f"peak|theta2|={np.rad2deg(self.peak_theta2):.2f} deg)"
        )

    def as_dict(self) -> dict[str, float]:
        """Plain dictionary (for JSON)."""
        return dict(self.__dict__)


@dataclass(frozen=True, eq=False)
class TrackingResult:
    """A lemniscate tracking run: the simulation, the reference at the samples, the errors."""

    sim: Simulation
    ref: Lemniscate
    x_ref: np.ndarray
    y_ref: np.ndarray
    error_x: np.ndarray
    error_y: np.ndarray
    stats: TrackingStats
    feedforward: bool
    start: str = "rest"

    def __repr__(self) -> str:
        return f"TrackingResult(T={self.sim.t[-1]:g} s, scheme={self.sim.scheme!r}, {self.stats!r})"


def track_lemniscate(
    controller: PDC,
    params: Parameters | None = None,
    *,
    T: float = 60.0,
    Ts: float = 0.01,
    scheme: str = "velocity",
    tau: float = 0.002,
    noise_std: float = 0.0,
    seed: int = 0,
    feedforward: bool = False,
    start: str = "rest",
    ramp: float = 4.0,
    lean: bool = True,
    progress: Callable[[int, int], None] | None = None,
    realism: Realism | None = None,
) -> TrackingResult:
    """Track the Appendix A lemniscate for ``T`` seconds on the nonlinear plant.

    Parameters
    ----------
    controller : PDC
        The vertex gains (e.g. ``PDC(paper_design().K, paper_design().model)``).
    params : Parameters, optional
    T, Ts : float
        Duration (60 s = one figure-eight) and sample time [s].
    scheme : {"velocity", "acceleration"}
        Figure 4 velocity-command scheme with a first-order inner speed loop (time constant
        ``tau``), as in the experiment, or ideal ZOH on the accelerations.
    noise_std, seed : float, int
        Gaussian input noise [rad/s²] and its seed.
    feedforward : bool
        Add the reference wheel accelerations to the PDC output (the paper does not). A
        reference-aware controller ([CertifiedController][pendubot.certified.CertifiedController]) always
        gets its exact feed-forward (the derivative of its wheel reference at the actual heading).
    start : {"rest", "moving", "step"}
        ``"rest"``: the robot starts at rest at the start of the path and the reference
        accelerates from rest along the path (speed ramp over ``ramp`` seconds, the time law of
        [time_law][pendubot.trajectory.time_law]: reference velocity and acceleration start at
        zero; after the ramp it runs ``ramp/2`` behind the paper's); ``"moving"``: it starts on
        the trajectory with the reference's wheel speeds (upright), i.e. already moving with the
        paper's reference; ``"step"``: at rest while the paper's reference moves at 0.15 m/s
        from t = 0 (a start transient; the paper's Figures 5–7).
    ramp : float
        Duration of the speed ramp of ``start="rest"`` [s] (> 0).
    lean : bool
        Pitch references = the equilibrium lean of the reference acceleration (module
        docstring); False: zero pitch references.
    realism : Realism, optional
        The realistic-plant option (saturation, sensor noise, computation delay).

    Examples
    --------
    >>> import numpy as np
    >>> from pendubot import discrete_ts_model
    >>> pdc = PDC(np.zeros((4, 2, 8)), discrete_ts_model())
    >>> res = track_lemniscate(pdc, T=0.05)        # no feedback: the pendulum starts falling
    >>> res.error_x.shape
    (6,)
    """
    return track_many([(controller, noise_std)], params, T=T, Ts=Ts, scheme=scheme, tau=tau, seed=seed,
                      feedforward=feedforward, start=start, ramp=ramp, lean=lean,
                      progress=progress,
                      realism=realism)[0]


def track_many(
    runs: Sequence[tuple[Any, float]],
    params: Parameters | None = None,
    *,
    T: float = 60.0,
    Ts: float = 0.01,
    scheme: str = "velocity",
    tau: float = 0.002,
    seed: int = 0,
    feedforward: bool = False,
    start: str = "rest",
    ramp: float = 4.0,
    lean: bool = True,
    progress: Callable[[int, int], None] | None = None,
    realism: Realism | None = None,
    delay: Any = 0,
) -> list[TrackingResult]:
    """Several [track_lemniscate][pendubot.tracking.track_lemniscate] runs integrated together.

    ``runs`` is a list of ``(controller, noise_std)``; run i gets row i of one seeded normal
    stream times its ``noise_std`` (so run 0 sees exactly the noise of a single run with the
    same seed). One simulation for all runs: the cost is about that of one run. ``delay``: the
    computation delay in the plant [samples], one integer or one per run (as in
    [simulate_plant][pendubot.simulate.simulate_plant]).

    Examples
    --------
    >>> import numpy as np
    >>> from pendubot import PDC, discrete_ts_model
    >>> pdc = PDC(np.zeros((4, 2, 8)), discrete_ts_model())
    >>> [r.sim.noise_std for r in track_many([(pdc, 0.0), (pdc, 5.0)], T=0.05)]
    [0.0, 5.0]
    """
    p = _check_params(params)
    T = as_positive_scalar(T, "T")
    if not runs:
        raise InvalidInputError("runs must name at least one (controller, noise_std) pair.")
    stds = np.array([as_positive_scalar(sd, "noise_std", allow_zero=True) for _, sd in runs])
    if start not in ("rest", "moving", "step"):
        raise InvalidInputError(f"start must be 'rest', 'moving' or 'step'; received {start!r}.")
    ramp = as_positive_scalar(ramp, "ramp")
    n = round(T / Ts)
    t = np.arange(n + 1) * Ts
    ref = lemniscate(t, p, ramp=ramp if start == "rest" else 0.0)
    x_ref = ref.x + p.P * np.cos(ref.heading)
    y_ref = ref.y + p.P * np.sin(ref.heading)
    r_states = np.zeros((n + 1, 8))
    r_states[:, 0], r_states[:, 1] = x_ref, y_ref
    r_states[:, 4], r_states[:, 5] = ref.wheel_R, ref.wheel_L
    alpha_ref = np.stack([ref.alpha_R, ref.alpha_L], axis=-1)
    if lean:
        s = sigmas(p)
        A_p = np.array([[s["sigma1"], s["sigma2"]], [s["sigma4"], s["sigma5"]]])
        b = np.array([s["sigma3"], s["sigma6"]])
        th_ref = -np.linalg.solve(A_p, np.outer(b, ref.alpha_R + ref.alpha_L)).T
        r_states[:, 2:4] = th_ref
        r_states[:, 6:8] = np.gradient(th_ref, t, axis=0) if n > 1 else 0.0

    wheel_ref = r_states[:, 4:6]
    k_rw = p.r / p.w
    groups: dict[int, tuple[Any, list[int]]] = {}
    for i, (c, _) in enumerate(runs):
        # a law with memory (`pendubot.delay_design`) gets a fresh tracker per simulation
        groups.setdefault(id(c), (c.for_tracking() if hasattr(c, "for_tracking") else c, []))[1].append(i)
    N = len(runs)

    def one(controller: Any, k: int, s: np.ndarray) -> np.ndarray:
        e = s[:, :8] - r_states[k]
        if hasattr(controller, "feedforward"):
            th = s[:, 8]
            zeta = k_rw * (s[:, 4] - s[:, 5])
            ff = controller.feedforward(th, zeta, ref.heading[k], ref.omega[k], wheel_ref[k], alpha_ref[k])
            return ff + controller(e, th, ref.heading[k], wheel_ref[k])
        u = controller(e, s[:, 8])
        return u + alpha_ref[k] if feedforward else u

    def law(k: int, s: np.ndarray) -> np.ndarray:
        u = np.empty((N, 2))
        for c, rows in groups.values():
            u[rows] = one(c, k, s[rows])
        return u

    moving = {"omega_R": wheel_ref[0, 0], "omega_L": wheel_ref[0, 1]} if start == "moving" else {}
    x0 = np.repeat(initial_state(0.0, 0.0, ref.heading[0], x=x_ref[0], y=y_ref[0], **moving)[None], N, axis=0)
    noise = stds[:, None, None] * np.random.default_rng(seed).standard_normal((N, n, 2))
    sim_all = run_plant(
        law, x0, T=T, Ts=Ts, seed=seed, params=p, scheme=scheme, tau=tau, noise=noise,
        progress=progress, realism=realism, delay=delay,
    )
    out = []
    for i, (c, _) in enumerate(runs):
        sim = dataclasses.replace(sim_all, states=sim_all.states[i:i + 1], u=sim_all.u[i:i + 1],
                                  noise=sim_all.noise[i:i + 1], noise_std=float(stds[i]))
        ex = sim.states[0, :, 0] - x_ref
        ey = sim.states[0, :, 1] - y_ref
        th1, th2 = sim.states[0, :, 2], sim.states[0, :, 3]
        stats = TrackingStats(
            rms_ex=float(np.sqrt(np.mean(ex**2))),
            rms_ey=float(np.sqrt(np.mean(ey**2))),
            max_ex=float(np.abs(ex).max()),
            max_ey=float(np.abs(ey).max()),
            peak_theta1=float(np.abs(th1).max()),
            peak_theta2=float(np.abs(th2).max()),
            rms_theta1=float(np.sqrt(np.mean(th1**2))),
            rms_theta2=float(np.sqrt(np.mean(th2**2))),
        )
        aware = hasattr(c, "feedforward") or hasattr(c, "for_tracking")
        out.append(TrackingResult(sim, ref, x_ref, y_ref, ex, ey, stats, bool(feedforward or aware), start))
    return out
