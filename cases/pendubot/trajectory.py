"""The lemniscate reference of Appendix A, with corrected heading, turn rate and wheel speeds.

``x_r = Θx sin(Ω t)``, ``y_r = Θy sin(2 Ω t)`` (Table A1: Θx = 1 m, Θy = 0.5 m, Ω = 2π/60).
Derived here (and checked numerically in the tests):

- ``v_x = Θx Ω cos Ωt``, ``v_y = 2 Θy Ω cos 2Ωt``, ``v = sqrt(v_x² + v_y²)`` (never zero);
- heading ``θ_path = atan2(v_y, v_x)`` on the continuous branch (−3π/2, π/2] — ``tan⁻¹(v_y/v_x)``
  as printed loses the quadrant whenever ``v_x < 0``;
- turn rate ``ω_path = dθ_path/dt = (v_x a_y − v_y a_x)/v²
  = −4 Θx Θy Ω (3 sin Ωt − 2 sin³ Ωt) / (Θx² cos 2Ωt + Θx² + 8 Θy² cos² 2Ωt)``
  (one power of Ω, and a minus sign: the right lobe is driven clockwise);
- wheel speeds for θ3' = (r/w)(ω_R − ω_L): ``ω_R = (2v + w ω_path)/(2r)``,
  ``ω_L = (2v − w ω_path)/(2r)``.

These wheel speeds make the *axle centre* follow the path with heading θ_path; the displaced
point (P ahead) then runs at ``path + P (cos θ_path, sin θ_path)``, i.e. within P = 1 mm.

**A start from rest** (``ramp = T_a > 0``; our addition, the paper's reference runs at 0.15 m/s
from t = 0). The path is traversed with the time law ``s(t)`` instead of ``t``, whose rate is
the quintic smootherstep ``ṡ = σ(t/T_a)``, ``σ(x) = 10x³ − 15x⁴ + 6x⁵`` for ``0 ≤ x ≤ 1`` and
``ṡ = 1`` after: ``ṡ(0) = s̈(0) = s⃛(0) = 0`` and ṡ is C² at both ends, so the reference
starts at rest with zero acceleration and jerk and reaches the path's own speed at ``t = T_a``
(peak ``s̈ = 1.875 / T_a``). Integrated, ``s = T_a (x⁶ − 3x⁵ + 2.5x⁴)`` and ``s = t − T_a/2``
after the ramp: the reference runs ``T_a/2`` behind the unwarped one. Chain rule:
``v(t) = v_s ṡ``, ``ω(t) = ω_s ṡ``, ``a(t) = a_s ṡ² + v_s s̈`` (components), and the wheel
accelerations ``α(t) = α_s ṡ² + ω_wheel,s s̈`` (the wheel speeds are linear in (v, ω)); the
heading is the path's at s (defined by the direction of the path tangent, also where ṡ = 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tstoolbox._validation import as_finite_array, as_positive_scalar

from .kinematics import wheel_speeds_for
from .mass_matrix import _check_params
from .parameters import Parameters

__all__ = ["Lemniscate", "lemniscate", "time_law"]


@dataclass(frozen=True, eq=False)
class Lemniscate:
    """Samples of the lemniscate reference; every field has the shape of ``t``.

    Attributes
    ----------
    t : time [s]
    x, y : path point [m]
    vx, vy, ax, ay : velocity [m/s] and acceleration [m/s²] components
    v : path speed [m/s]
    heading : θ_path [rad], continuous (no 2π jumps), counter-clockwise from +x
    omega : ω_path = dθ_path/dt [rad/s]
    wheel_R, wheel_L : reference wheel speeds [rad/s]
    alpha_R, alpha_L : their time derivatives [rad/s²] (feed-forward accelerations)
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    v: np.ndarray
    heading: np.ndarray
    omega: np.ndarray
    wheel_R: np.ndarray
    wheel_L: np.ndarray
    alpha_R: np.ndarray
    alpha_L: np.ndarray

    def __repr__(self) -> str:
        t = np.atleast_1d(self.t)
        return (
            f"Lemniscate({t.size} samples, t in [{t.min():g}, {t.max():g}] s, "
            f"max v = {np.max(self.v):.4g} m/s, max |omega| = {np.max(np.abs(self.omega)):.4g} rad/s)"
        )


def time_law(t: Any, ramp: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The path parameter ``s(t)`` of a start from rest and its rates ``ṡ``, ``s̈`` (module docstring).

    ``ṡ`` rises from 0 to 1 over ``ramp`` seconds along the quintic smootherstep
    ``10x³ − 15x⁴ + 6x⁵`` (x = t/ramp); ``ramp = 0`` gives ``s = t``. Times before 0 are at rest.

    Examples
    --------
    >>> s, sd, sdd = time_law([0.0, 2.0, 4.0, 5.0], 4.0)
    >>> s.tolist(), sd.tolist(), sdd.tolist()
    ([0.0, 0.3125, 2.0, 3.0], [0.0, 0.5, 1.0, 1.0], [0.0, 0.46875, 0.0, 0.0])
    """
    t = as_finite_array(t, "t")
    T_a = as_positive_scalar(ramp, "ramp", allow_zero=True)
    if T_a == 0.0:
        return t.copy(), np.ones_like(t), np.zeros_like(t)
    x = np.clip(t / T_a, 0.0, 1.0)
    s = np.where(t >= T_a, t - T_a / 2, T_a * (x**6 - 3 * x**5 + 2.5 * x**4))
    sd = 10 * x**3 - 15 * x**4 + 6 * x**5
    sdd = (30 * x**2 - 60 * x**3 + 30 * x**4) / T_a
    return s, sd, sdd


def lemniscate(
    t: Any,
    params: Parameters | None = None,
    *,
    amplitude_x: float = 1.0,
    amplitude_y: float = 0.5,
    Omega: float = 2 * np.pi / 60,
    ramp: float = 0.0,
) -> Lemniscate:
    """The Appendix A lemniscate at times ``t`` (any shape), Table A1 defaults.

    Parameters
    ----------
    t : array_like
        Times [s].
    params : Parameters, optional
        For the wheel radius r and track width w of the inverse kinematics.
    amplitude_x, amplitude_y : float
        Θx, Θy [m] (1.0 and 0.5).
    Omega : float
        Ω = 2π / T_r [rad/s] (2π/60: one figure-eight per minute).
    ramp : float
        Start from rest: the path is run with the time law of
        [time_law][pendubot.trajectory.time_law] (speed ramp over ``ramp`` seconds; 0: none, the
        paper's reference, at full speed from t = 0).

    Examples
    --------
    >>> import numpy as np
    >>> ref = lemniscate(np.array([0.0, 15.0]))
    >>> ref.heading.round(4).tolist()     # π/4 at the start, −π/2 at the right-hand tip
    [0.7854, -1.5708]
    >>> ref.wheel_R.round(3).tolist(), ref.wheel_L.round(3).tolist()
    ([4.421, 2.848], [4.421, 3.404])
    >>> slow = lemniscate(np.array([0.0, 10.0]), ramp=4.0)   # from rest, 2 s behind after the ramp
    >>> slow.v.round(4).tolist(), bool(np.isclose(slow.x[1], lemniscate(np.array([8.0])).x[0]))
    ([0.0, 0.0709], True)
    """
    p = _check_params(params)
    t_in = as_finite_array(t, "t")
    s_t, sd, sdd = time_law(t_in, ramp)
    ref = _lemniscate_at(s_t, p, amplitude_x, amplitude_y, Omega)
    if float(ramp) == 0.0:
        return ref
    sd2 = sd**2
    return Lemniscate(t_in, ref.x, ref.y, ref.vx * sd, ref.vy * sd, ref.ax * sd2 + ref.vx * sdd,
                      ref.ay * sd2 + ref.vy * sdd, ref.v * sd, ref.heading, ref.omega * sd,
                      ref.wheel_R * sd, ref.wheel_L * sd, ref.alpha_R * sd2 + ref.wheel_R * sdd,
                      ref.alpha_L * sd2 + ref.wheel_L * sdd)


def _lemniscate_at(t: np.ndarray, p: Parameters, amplitude_x: float, amplitude_y: float,
                   Omega: float) -> Lemniscate:
    """The unwarped lemniscate at path times ``t``."""
    ax_ = as_positive_scalar(amplitude_x, "amplitude_x")
    ay_ = as_positive_scalar(amplitude_y, "amplitude_y")
    W = as_positive_scalar(Omega, "Omega")
    s1, c1 = np.sin(W * t), np.cos(W * t)
    s2, c2 = np.sin(2 * W * t), np.cos(2 * W * t)
    x, y = ax_ * s1, ay_ * s2
    vx, vy = ax_ * W * c1, 2 * ay_ * W * c2
    acx, acy = -ax_ * W**2 * s1, -4 * ay_ * W**2 * s2
    jx, jy = -ax_ * W**3 * c1, -8 * ay_ * W**3 * c2
    v2 = vx**2 + vy**2
    v = np.sqrt(v2)
    omega = (vx * acy - vy * acx) / v2
    vdot = (vx * acx + vy * acy) / v
    omegadot = (vx * jy - vy * jx) / v2 - 2 * omega * vdot / v
    # Continuous branch: the heading stays within (−π/2 − π, −π/2 + π) for any amplitudes
    # (it swings monotonically between atan(2Θy/Θx) and −π − atan(2Θy/Θx)).
    centre = -np.pi / 2
    heading = centre + np.angle(np.exp(1j * (np.arctan2(vy, vx) - centre)))
    wR, wL = wheel_speeds_for(v, omega, p)
    aR, aL = wheel_speeds_for(vdot, omegadot, p)
    return Lemniscate(t, x, y, vx, vy, acx, acy, v, heading, omega, wR, wL, aR, aL)
