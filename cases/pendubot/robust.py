"""Monte Carlo robustness: random robots, random initial tilts, input noise, vectorized.

Each run draws its own robot — every mass, length, inertia, the wheel radius and the track
width scaled by an independent factor ``U(1 − spread, 1 + spread)`` — its own initial tilts
``θ1, θ2 ~ U(−tilt, tilt)``, heading ``θ3 ~ U(−π, π)`` and its own Gaussian input noise. The
controller keeps the *nominal* design (it does not know the robot it runs on); it measures the
true state. All runs are integrated together (the plant constants are arrays over the runs).

A run **succeeds** when, for the whole run, the robot stays upright (|θ1|, |θ2| ≤
``upright_deg``) and within the controller's validity region (for a
[CertifiedController][pendubot.certified.CertifiedController]: |θ3'| ≤ Ω; the paper's premises
are always in their box), and at the end it has settled (|θ1|, |θ2| < ``settled_deg``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tstoolbox._validation import as_positive_scalar
from tstoolbox.errors import InvalidInputError

from .mass_matrix import _check_params
from .parameters import Parameters
from .plant import plant_constants
from .simulate import initial_state, run_plant

__all__ = ["VARIED_PARAMETERS", "MonteCarloResult", "monte_carlo"]

#: The parameters that each Monte Carlo run scales by its own factor.
VARIED_PARAMETERS = ("m1", "m2", "L1", "L2", "l1", "l2", "I1", "I2", "r", "w")


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """Outcome of [monte_carlo][pendubot.robust.monte_carlo] (arrays over the ``n`` runs).

    Attributes
    ----------
    success : bool array (n,)
    factors : array (n, len(VARIED_PARAMETERS))
        The parameter scale factors of each run.
    theta0 : array (n, 3)
        Initial θ1, θ2, θ3 [rad].
    final_position_error : array (n,)
        Distance of the paper's point (x, y) from the origin at the end [m].
    peak_theta1, peak_theta2 : array (n,)
        Largest |θ1|, |θ2| over the run [rad].
    final_angle : array (n,)
        max(|θ1|, |θ2|) at the end [rad].
    peak_heading_rate : array (n,)
        Largest |θ3'| [rad/s].
    peak_input : array (n,)
        Largest |α| commanded [rad/s²].
    upright, in_validity, settled : bool arrays (n,)
        The three parts of ``success``.
    T, spread, tilt, noise_std : float
    label : str
    delay : int
        Computation delay in the plant [samples].
    """

    success: np.ndarray = field(repr=False)
    factors: np.ndarray = field(repr=False)
    theta0: np.ndarray = field(repr=False)
    final_position_error: np.ndarray = field(repr=False)
    peak_theta1: np.ndarray = field(repr=False)
    peak_theta2: np.ndarray = field(repr=False)
    final_angle: np.ndarray = field(repr=False)
    peak_heading_rate: np.ndarray = field(repr=False)
    peak_input: np.ndarray = field(repr=False)
    upright: np.ndarray = field(repr=False)
    in_validity: np.ndarray = field(repr=False)
    settled: np.ndarray = field(repr=False)
    T: float = 0.0
    spread: float = 0.0
    tilt: float = 0.0
    noise_std: float = 0.0
    label: str = ""
    delay: int = 0

    @property
    def n(self) -> int:
        """Number of runs."""
        return int(self.success.size)

    @property
    def success_rate(self) -> float:
        """Fraction of successful runs."""
        return float(self.success.mean())

    def percentiles(self, q: Any = (50, 90, 99)) -> dict[str, np.ndarray]:
        """Percentiles of the error distributions over the successful runs (SI units)."""
        ok = self.success if self.success.any() else np.ones_like(self.success)
        return {
            name: np.percentile(getattr(self, name)[ok], q)
            for name in ("final_position_error", "peak_theta1", "peak_theta2", "peak_input",
                         "peak_heading_rate")
        }

    def __repr__(self) -> str:
        pe = self.percentiles((50, 99))["final_position_error"]
        return (
            f"MonteCarloResult({self.label + ': ' if self.label else ''}n={self.n}, "
            f"spread=±{100 * self.spread:g} %{f', {self.delay}-sample delay' if self.delay else ''}, success {100 * self.success_rate:.1f} % "
            f"(upright {100 * self.upright.mean():.1f} %, in validity region "
            f"{100 * self.in_validity.mean():.1f} %, settled {100 * self.settled.mean():.1f} %), "
            f"final position error median {1e3 * pe[0]:.1f} mm, 99 % {1e3 * pe[1]:.1f} mm)"
        )


def _draw(p: Parameters, n: int, spread: float, rng: np.random.Generator
          ) -> tuple[np.ndarray, list[Parameters]]:
    factors = rng.uniform(1 - spread, 1 + spread, size=(n, len(VARIED_PARAMETERS)))
    return factors, _robots_of(p, factors)


def _robots_of(p: Parameters, factors: Any) -> list[Parameters]:
    """The robots ``p`` with each of `VARIED_PARAMETERS` scaled by a row of ``factors``
    (n, 10)."""
    return [p.replace(**{k: getattr(p, k) * f for k, f in zip(VARIED_PARAMETERS, row, strict=True)})
            for row in factors]


def monte_carlo(
    controller: Any,
    n: int = 1000,
    spread: float = 0.15,
    seed: int = 0,
    *,
    T: float = 5.0,
    tilt: float = 0.1,
    noise_std: float = 10.0,
    params: Parameters | None = None,
    scheme: str = "velocity",
    tau: float = 0.002,
    upright_deg: float = 20.0,
    settled_deg: float = 1.0,
    label: str = "",
    delay: int = 0,
) -> MonteCarloResult:
    """Run ``n`` randomized closed loops on the nonlinear plant at once.

    Parameters
    ----------
    controller : PDC or CertifiedController
        The (nominal) controller.
    n : int
        Number of runs.
    spread : float
        Relative parameter spread: each of [VARIED_PARAMETERS][pendubot.robust.VARIED_PARAMETERS]
        is scaled by ``U(1 − spread, 1 + spread)``, independently; ``0 <= spread < 1``.
    seed : int
        Seed of every draw (robots, initial states, noise).
    T : float
        Duration [s].
    tilt : float
        Initial θ1, θ2 ~ U(−tilt, tilt) [rad] (0.1 rad = 5.7°).
    noise_std : float
        Input noise [rad/s²] per wheel and sample.
    params : Parameters, optional
        The nominal robot (Table 2).
    scheme, tau
        Actuation scheme and inner speed-loop time constant, as in
        [simulate_plant][pendubot.simulate.simulate_plant] (default: the Figure 4 scheme, 2 ms).
    upright_deg, settled_deg : float
        Thresholds of the success rule (module docstring).
    label : str
        Name shown in the repr and figures.
    delay : int
        Computation delay in the plant [samples] (as in
        [simulate_plant][pendubot.simulate.simulate_plant]): for a design that assumes it, e.g.
        [robust_design][pendubot.robust_design.robust_design] (one sample).

    Examples
    --------
    >>> import pendubot
    >>> d = pendubot.paper_design()
    >>> mc = monte_carlo(pendubot.PDC(d.K, d.model), n=20, seed=1, T=2.0)
    >>> mc.n, 0.0 <= mc.success_rate <= 1.0
    (20, True)
    """
    p = _check_params(params)
    if not isinstance(n, int | np.integer) or isinstance(n, bool) or n < 1:
        raise InvalidInputError(f"n must be a positive integer; received {n!r}.")
    spread = as_positive_scalar(spread, "spread", allow_zero=True)
    if spread >= 1:
        raise InvalidInputError(f"spread must be in [0, 1); received {spread}.")
    tilt = as_positive_scalar(tilt, "tilt", allow_zero=True)
    if not isinstance(delay, int | np.integer) or isinstance(delay, bool) or delay < 0:
        raise InvalidInputError(f"delay must be an integer number of samples >= 0; received {delay!r}.")
    rng = np.random.default_rng(seed)
    factors, robots = _draw(p, int(n), spread, rng)
    th0 = np.stack([rng.uniform(-tilt, tilt, n), rng.uniform(-tilt, tilt, n),
                    rng.uniform(-np.pi, np.pi, n)], axis=-1)
    x0 = initial_state(th0[:, 0], th0[:, 1], th0[:, 2])
    Ts = 0.01
    K = round(as_positive_scalar(T, "T") / Ts)
    noise = as_positive_scalar(noise_std, "noise_std", allow_zero=True) * rng.standard_normal((n, K, 2))
    fallen = np.zeros(n, dtype=bool)

    def guarded(k: int, s: np.ndarray) -> np.ndarray:
        # A run that has fallen (|angle| > 60°) gets no more input: its controller would only
        # spin the wheels up to overflow; it counts as failed anyway.
        fallen[:] |= ~np.all(np.isfinite(s), axis=1) | (np.abs(s[:, 2:4]).max(axis=1) > np.pi / 3)
        ok = ~fallen
        # every run is evaluated (the fallen ones at a zero state) so that a law with memory
        # (`pendubot.delay_design`) keeps one row per run
        s_ok = np.where(ok[:, None], s, 0.0)
        return np.where(ok[:, None], law(s_ok[:, :8], s_ok[:, 8]), 0.0)

    law = controller.for_regulation(th0[:, 2]) if hasattr(controller, "for_regulation") else controller
    sim = run_plant(guarded, x0, T=T, Ts=Ts, params=p, scheme=scheme,
                    tau=tau, constants=plant_constants(robots), noise=noise, noise_std=noise_std,
                    delay=delay)
    st = sim.states
    finite = np.all(np.isfinite(st), axis=(1, 2))
    st = np.where(np.isfinite(st), st, np.inf)
    pk1, pk2 = np.abs(st[:, :, 2]).max(axis=1), np.abs(st[:, :, 3]).max(axis=1)
    r_w = np.array([rb.r / rb.w for rb in robots])
    rate = np.abs(r_w[:, None] * (st[:, :, 4] - st[:, :, 5])).max(axis=1)
    rate = np.where(finite, rate, np.inf)
    final_angle = np.abs(st[:, -1, 2:4]).max(axis=1)
    upright = finite & (np.maximum(pk1, pk2) <= np.deg2rad(upright_deg))
    bound = getattr(controller, "heading_rate_max", np.inf)
    in_valid = rate <= bound
    settled = final_angle < np.deg2rad(settled_deg)
    return MonteCarloResult(
        success=upright & in_valid & settled, factors=factors, theta0=th0,
        final_position_error=np.hypot(st[:, -1, 0], st[:, -1, 1]), peak_theta1=pk1, peak_theta2=pk2,
        final_angle=final_angle, peak_heading_rate=rate,
        peak_input=np.where(finite, np.abs(sim.u).max(axis=(1, 2)), np.inf),
        upright=upright, in_validity=in_valid, settled=settled, T=float(T), spread=float(spread),
        tilt=float(tilt), noise_std=float(noise_std), label=label, delay=int(delay),
    )
