"""Differential-drive kinematics of the displaced point, equation (4), and σ7…σ10.

Conventions
-----------
``(x, y)`` is the displaced point a distance ``P`` ahead of the axle centre along the heading
θ3, measured from the +x axis, counter-clockwise positive. ω_R, ω_L are the wheel angular
speeds [rad/s], positive when the wheel rolls the car forward. Then

$$
v = \\tfrac r2 (ω_R + ω_L), \\qquad θ_3' = \\tfrac r w (ω_R - ω_L),
$$

$$
x' = v \\cos θ_3 - P θ_3' \\sin θ_3
   = (\\tfrac r2 \\cos θ_3 - \\tfrac{rP}{w} \\sin θ_3) ω_R
   + (\\tfrac r2 \\cos θ_3 + \\tfrac{rP}{w} \\sin θ_3) ω_L,
$$

$$
y' = v \\sin θ_3 + P θ_3' \\cos θ_3
   = (\\tfrac r2 \\sin θ_3 + \\tfrac{rP}{w} \\cos θ_3) ω_R
   + (\\tfrac r2 \\sin θ_3 - \\tfrac{rP}{w} \\cos θ_3) ω_L.
$$

In the notation of (12), with σ7 = 2 P r sin θ3, σ8 = 2 P r cos θ3, σ9 = r w sin θ3 and
σ10 = r w cos θ3, the x row is ``[(σ10 − σ7), (σ10 + σ7)] / (2w)`` and the y row is
``[(σ9 + σ8), (σ9 − σ8)] / (2w)`` (in the columns of ω_R, ω_L).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .mass_matrix import _check_params
from .parameters import Parameters

__all__ = ["kinematic_matrix", "kinematic_sigmas", "point_velocity", "wheel_speeds_for"]


def kinematic_sigmas(theta3: Any, params: Parameters | None = None) -> dict[str, np.ndarray]:
    """σ7 … σ10 of (12) at heading ``theta3`` [rad] (vectorized), keys ``"sigma7"`` … ``"sigma10"``.

    Examples
    --------
    >>> s = kinematic_sigmas(0.0)
    >>> float(s["sigma8"]), float(s["sigma7"])
    (6.7e-05, 0.0)
    """
    p = _check_params(params)
    t = np.asarray(theta3, dtype=float)
    return {
        "sigma7": 2 * p.P * p.r * np.sin(t),
        "sigma8": 2 * p.P * p.r * np.cos(t),
        "sigma9": p.r * p.w * np.sin(t),
        "sigma10": p.r * p.w * np.cos(t),
    }


def kinematic_matrix(cos_t: Any, sin_t: Any, params: Parameters | None = None) -> np.ndarray:
    """The 2×2 map ``[x', y'] = J [ω_R, ω_L]`` as a function of ρ = (cos θ3, sin θ3).

    Affine in each of ``cos_t`` and ``sin_t`` (which the TS model treats as independent
    premises in [−1, 1]); vectorized, shape ``(..., 2, 2)``. Its determinant is
    ``−2 (r/2)(rP/w)(cos² + sin²)``: invertible on the physical unit circle, singular at ρ = 0.

    Examples
    --------
    >>> J = kinematic_matrix(1.0, 0.0)
    >>> J.round(6).tolist()
    [[0.01675, 0.01675], [0.000188, -0.000188]]
    """
    p = _check_params(params)
    c, s = np.broadcast_arrays(np.asarray(cos_t, float), np.asarray(sin_t, float))
    a, b = p.r / 2, p.r * p.P / p.w
    J = np.empty((*c.shape, 2, 2))
    J[..., 0, 0] = a * c - b * s
    J[..., 0, 1] = a * c + b * s
    J[..., 1, 0] = a * s + b * c
    J[..., 1, 1] = a * s - b * c
    return J


def point_velocity(
    theta3: Any, wheel_R: Any, wheel_L: Any, params: Parameters | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocities ``(x', y', θ3')`` of the displaced point for wheel speeds [rad/s].

    Examples
    --------
    >>> xd, yd, td = point_velocity(0.0, 1.0, 1.0)
    >>> float(xd), float(yd), float(td)
    (0.0335, 0.0, 0.0)
    """
    p = _check_params(params)
    t = np.asarray(theta3, float)
    wR, wL = np.asarray(wheel_R, float), np.asarray(wheel_L, float)
    v = p.r / 2 * (wR + wL)
    om = p.r / p.w * (wR - wL)
    return v * np.cos(t) - p.P * om * np.sin(t), v * np.sin(t) + p.P * om * np.cos(t), om


def wheel_speeds_for(
    v: Any, omega: Any, params: Parameters | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Inverse kinematics: wheel speeds ``(ω_R, ω_L)`` [rad/s] giving forward speed ``v`` [m/s]
    and turn rate ``omega`` = θ3' [rad/s, counter-clockwise positive].

    ``ω_R = (2v + w ω) / (2r)``, ``ω_L = (2v − w ω) / (2r)`` — consistent with
    θ3' = (r/w)(ω_R − ω_L). (The paper's Appendix A prints R and L the other way round; see
    ``docs/pendubot/errata.md``.)

    Examples
    --------
    >>> wR, wL = wheel_speeds_for(0.0, 1.0)
    >>> float(wR) > 0 > float(wL)
    True
    """
    p = _check_params(params)
    v, omega = np.asarray(v, float), np.asarray(omega, float)
    return (2 * v + p.w * omega) / (2 * p.r), (2 * v - p.w * omega) / (2 * p.r)
