"""The full nonlinear plant: pitch dynamics (6)–(7) without small-angle approximations and the
differential-drive kinematics (4) with θ3 integrated from the wheel speeds.

This is the "real robot" of every simulation; the TS model is only used for design.

State layout (9 entries, last axis): ``[x, y, θ1, θ2, ω_R, ω_L, ω1, ω2, θ3]`` — the eight
states of the linear model (12) in the paper's order, then the heading θ3. Units: m, rad, rad/s.
Inputs: ``[α_R, α_L]``, wheel angular accelerations [rad/s²]. Sign conventions are those of
`pendubot.mass_matrix` (angles from the upright, positive leaning forward) and
`pendubot.kinematics` (θ3 counter-clockwise, θ3' = (r/w)(ω_R − ω_L)).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from tstoolbox.errors import InvalidInputError

from .mass_matrix import _check_params, mass_matrix
from .parameters import Parameters

__all__ = ["PLANT_STATE_NAMES", "plant_constants", "plant_rhs", "rk4_hold"]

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
    return _rhs(s, a, _constants(p))


def plant_constants(params: Sequence[Parameters]) -> tuple[np.ndarray, ...]:
    """The constants of the equations of motion for several robots, as arrays (one per run).

    Examples
    --------
    >>> from pendubot import Parameters
    >>> k = plant_constants([Parameters(), Parameters(m1=1.0)])
    >>> len(k), k[0].shape
    (9, (2,))
    """
    rows = [_constants(_check_params(p)) for p in params]
    return tuple(np.array(col, dtype=float) for col in zip(*rows, strict=True))


def _constants(p: Parameters) -> tuple[float, ...]:
    """Constants of the equations of motion (see `pendubot.mass_matrix`)."""
    M0 = mass_matrix(0.0, 0.0, p)
    return (
        p.m1 * p.l1 + p.m2 * p.L1,  # c1
        p.m2 * p.l2,  # c2
        float(M0[0, 0]),  # m11
        float(M0[1, 1]),  # m22
        float(M0[0, 1]),  # m12 at θ1 = θ2 (times cos(θ1 − θ2) in general)
        p.g,
        p.r / 2,
        p.r / p.w,
        p.P,
    )


def _rhs(s: np.ndarray, a: np.ndarray, k: tuple[float, ...]) -> np.ndarray:
    """Unchecked right-hand side (few numpy calls: it is the inner loop of every simulation)."""
    c1, c2, m11, m22, m12, g, half_r, r_w, P = k
    t1, t2, t3 = s[..., 2], s[..., 3], s[..., 8]
    w1, w2 = s[..., 6], s[..., 7]
    aR, aL = a[..., 0], a[..., 1]
    acc = half_r * (aR + aL)  # axle acceleration s''
    d = t1 - t2
    cd, sd = np.cos(d), np.sin(d)
    f1 = c1 * (g * np.sin(t1) - acc * np.cos(t1)) - m12 * sd * w2 * w2
    f2 = c2 * (g * np.sin(t2) - acc * np.cos(t2)) + m12 * sd * w1 * w1
    mc = m12 * cd
    inv_det = 1.0 / (m11 * m22 - mc * mc)
    wR, wL = s[..., 4], s[..., 5]
    v = half_r * (wR + wL)
    om = r_w * (wR - wL)
    c3, s3 = np.cos(t3), np.sin(t3)
    out = np.empty(s.shape)
    out[..., 0] = v * c3 - P * om * s3
    out[..., 1] = v * s3 + P * om * c3
    out[..., 2] = w1
    out[..., 3] = w2
    out[..., 4] = aR
    out[..., 5] = aL
    out[..., 6] = (m22 * f1 - mc * f2) * inv_det
    out[..., 7] = (m11 * f2 - mc * f1) * inv_det
    out[..., 8] = om
    return out


def rk4_hold(
    state: np.ndarray,
    alpha: np.ndarray | Callable[[np.ndarray, float], np.ndarray],
    Ts: float,
    params: Parameters | None = None,
    *,
    n_sub: int = 10,
    constants: tuple[Any, ...] | None = None,
) -> np.ndarray:
    """Advance the plant by one sample ``Ts`` with fixed-step RK4 (``n_sub`` sub-steps).

    ``alpha`` is either the held wheel acceleration (zero-order hold, shape (..., 2)) or a
    function ``alpha(state, t) -> (..., 2)`` of the state and the time ``t`` since the start
    of the sample, evaluated at every RK stage (used for an inner speed loop). Vectorized over
    the leading axes of ``state``. ``constants`` (from
    [plant_constants][pendubot.plant.plant_constants]) replaces ``params``; its entries may be
    arrays over the runs (one robot per run).

    Examples
    --------
    >>> import numpy as np
    >>> s1 = rk4_hold(np.zeros((5, 9)), np.ones((5, 2)), 0.01)
    >>> s1[0, 4].round(12)                     # ω_R after 10 ms of 1 rad/s²
    np.float64(0.01)
    """
    p = _check_params(params)
    s = np.asarray(state, dtype=float)
    if s.shape[-1:] != (9,):
        raise InvalidInputError(f"state must have shape (..., 9); received {s.shape}.")
    f: Callable[[np.ndarray, float], np.ndarray]
    if callable(alpha):
        f = alpha
    else:
        held = np.broadcast_to(np.asarray(alpha, dtype=float), (*s.shape[:-1], 2))

        def f(_s: np.ndarray, _t: float) -> np.ndarray:
            return held

    k = _constants(p) if constants is None else constants
    h = Ts / n_sub
    for i in range(n_sub):
        t0 = i * h
        k1 = _rhs(s, f(s, t0), k)
        s1 = s + (0.5 * h) * k1
        k2 = _rhs(s1, f(s1, t0 + 0.5 * h), k)
        s2 = s + (0.5 * h) * k2
        k3 = _rhs(s2, f(s2, t0 + 0.5 * h), k)
        s3 = s + h * k3
        k4 = _rhs(s3, f(s3, t0 + h), k)
        s = s + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return s
