"""The full nonlinear plant: pitch dynamics (6)–(7) without small-angle approximations and the
differential-drive kinematics (4) with θ3 integrated from the wheel speeds.

This is the "real robot" of every simulation; the TS model is only used for design.

State layout (9 entries, last axis): ``[x, y, θ1, θ2, ω_R, ω_L, ω1, ω2, θ3]`` — the eight
states of the linear model (12) in the paper's order, then the heading θ3. Units: m, rad, rad/s.
Inputs: ``[α_R, α_L]``, wheel angular accelerations [rad/s²]. Sign conventions are those of
:mod:`pendubot.mass_matrix` (angles from the upright, positive leaning forward) and
:mod:`pendubot.kinematics` (θ3 counter-clockwise, θ3' = (r/w)(ω_R − ω_L)).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from tstoolbox.errors import InvalidInputError

from .kinematics import point_velocity
from .mass_matrix import _check_params, mass_matrix
from .parameters import Parameters

__all__ = ["PLANT_STATE_NAMES", "plant_rhs", "rk4_hold"]

PLANT_STATE_NAMES = ("x", "y", "theta1", "theta2", "omega_R", "omega_L", "omega1", "omega2", "theta3")


def plant_rhs(state: Any, alpha: Any, params: Parameters | None = None) -> np.ndarray:
    """Time derivative of the plant state, vectorized over leading axes.

    Parameters
    ----------
    state : array (..., 9)
        ``[x, y, θ1, θ2, ω_R, ω_L, ω1, ω2, θ3]``.
    alpha : array (..., 2)
        Wheel accelerations ``[α_R, α_L]`` [rad/s²].
    params : Parameters, optional

    Returns
    -------
    ndarray (..., 9)

    Examples
    --------
    >>> import numpy as np
    >>> s = np.zeros(9); s[2] = 0.1          # cart leaning forward, at rest
    >>> d = plant_rhs(s, [0.0, 0.0])
    >>> bool(d[6] > 0)                       # it falls forward
    True
    """
    p = _check_params(params)
    s = np.asarray(state, dtype=float)
    a = np.asarray(alpha, dtype=float)
    if s.shape[-1:] != (9,):
        raise InvalidInputError(f"state must have shape (..., 9); received {s.shape}.")
    if a.shape[-1:] != (2,):
        raise InvalidInputError(f"alpha must have shape (..., 2) = [alpha_R, alpha_L]; received {a.shape}.")
    lead = np.broadcast_shapes(s.shape[:-1], a.shape[:-1])
    s, a = np.broadcast_to(s, (*lead, 9)), np.broadcast_to(a, (*lead, 2))
    t1, t2 = s[..., 2], s[..., 3]
    wR, wL, w1, w2, t3 = s[..., 4], s[..., 5], s[..., 6], s[..., 7], s[..., 8]
    c1 = p.m1 * p.l1 + p.m2 * p.L1
    c2 = p.m2 * p.l2
    m12 = p.m2 * p.L1 * p.l2
    acc = p.r / 2 * (a[..., 0] + a[..., 1])  # axle acceleration s''
    sd = np.sin(t1 - t2)
    f1 = c1 * (p.g * np.sin(t1) - acc * np.cos(t1)) - m12 * sd * w2**2
    f2 = c2 * (p.g * np.sin(t2) - acc * np.cos(t2)) + m12 * sd * w1**2
    M = mass_matrix(t1, t2, p)
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] ** 2
    dw1 = (M[..., 1, 1] * f1 - M[..., 0, 1] * f2) / det
    dw2 = (M[..., 0, 0] * f2 - M[..., 0, 1] * f1) / det
    xd, yd, td = point_velocity(t3, wR, wL, p)
    return np.stack([xd, yd, w1, w2, a[..., 0], a[..., 1], dw1, dw2, td], axis=-1)


def rk4_hold(
    state: np.ndarray,
    alpha: np.ndarray | Callable[[np.ndarray], np.ndarray],
    Ts: float,
    params: Parameters | None = None,
    *,
    n_sub: int = 10,
) -> np.ndarray:
    """Advance the plant by one sample ``Ts`` with fixed-step RK4 (``n_sub`` sub-steps).

    ``alpha`` is either the held wheel acceleration (zero-order hold, shape (..., 2)) or a
    function ``alpha(state) -> (..., 2)`` evaluated at every RK stage (used for an inner speed
    loop). Vectorized over the leading axes of ``state``.

    >>> import numpy as np
    >>> s1 = rk4_hold(np.zeros((5, 9)), np.ones((5, 2)), 0.01)
    >>> s1[0, 4].round(12)                     # ω_R after 10 ms of 1 rad/s²
    np.float64(0.01)
    """
    p = _check_params(params)
    h = Ts / n_sub
    f = alpha if callable(alpha) else (lambda _s: alpha)
    s = np.asarray(state, dtype=float)
    for _ in range(n_sub):
        k1 = plant_rhs(s, f(s), p)
        k2 = plant_rhs(s + 0.5 * h * k1, f(s + 0.5 * h * k1), p)
        k3 = plant_rhs(s + 0.5 * h * k2, f(s + 0.5 * h * k2), p)
        k4 = plant_rhs(s + h * k3, f(s + h * k3), p)
        s = s + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return s
