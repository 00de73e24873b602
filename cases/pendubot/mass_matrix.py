"""The 2×2 mass matrix of the pitch dynamics and the coefficients σ1…σ6 of equation (11).

Derivation (our own; the extracted paper lost the minus signs)
--------------------------------------------------------------
Generalised coordinates ``q = [θ1, θ2]``: θ1 is the pitch of the cart body, θ2 the *absolute*
angle of the pendulum, both measured from the upright vertical, positive when the top leans
towards the direction of travel (+x of the body). The wheels are prescribed through their
accelerations α_R, α_L (the motors have speed loops), so the axle moves by
``s'' = (r/2)(α_R + α_L)``. The Euler–Lagrange equations (6)–(7) are

$$
M(q) q'' = g\\,[c_1 \\sin θ_1,\\; c_2 \\sin θ_2]
          - \\tfrac r2 (α_R+α_L)\\,[c_1 \\cos θ_1,\\; c_2 \\cos θ_2]
          + m_2 L_1 l_2 \\sin(θ_1-θ_2)\\,[-ω_2^2,\\; ω_1^2]
$$

with ``c1 = m1 l1 + m2 L1``, ``c2 = m2 l2`` and the mass matrix

$$
M(q) = \\begin{bmatrix} m_1 l_1^2 + m_2 L_1^2 + I_1 & m_2 L_1 l_2 \\cos(θ_1-θ_2) \\\\
                        m_2 L_1 l_2 \\cos(θ_1-θ_2) & m_2 l_2^2 + I_2 \\end{bmatrix}.
$$

Near upright (cos → 1, sin θ → θ, ω² → 0) this is (9)–(10), and ``M0⁻¹`` gives (11):
``ω1' = σ1 θ1 + σ2 θ2 + σ3 (α_R + α_L)``, ``ω2' = σ4 θ1 + σ5 θ2 + σ6 (α_R + α_L)`` with
(``Δ = det M0``):

    σ1 =  g c1 M22 / Δ          σ2 = -g c2 M12 / Δ          σ3 = -(r/2)(c1 M22 - c2 M12) / Δ
    σ4 = -g c1 M12 / Δ          σ5 =  g c2 M11 / Δ          σ6 = -(r/2)(c2 M11 - c1 M12) / Δ

which expand to the paper's printed fractions with the signs σ2, σ3, σ4 < 0 and, for Table 2,
σ6 > 0 (because ``m1 l1² + I1 − m1 l1 L1 = −m1 L1²/6 < 0`` when ``l1 = L1/2``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .parameters import Parameters

__all__ = ["mass_matrix", "sigmas", "upright_mass_matrix"]


def _check_params(params: Any) -> Parameters:
    from tstoolbox.errors import InvalidInputError

    if params is None:
        return Parameters()
    if not isinstance(params, Parameters):
        raise InvalidInputError(
            f"params must be a pendubot.Parameters; received {type(params).__name__}."
        )
    return params


def upright_mass_matrix(params: Parameters | None = None) -> np.ndarray:
    """The constant mass matrix ``M0`` of (9)–(10) (θ1 = θ2), shape (2, 2) [kg·m²].

    Examples
    --------
    >>> M0 = upright_mass_matrix()
    >>> M0.round(6).tolist()
    [[0.00635, 0.002457], [0.002457, 0.00507]]
    """
    return mass_matrix(0.0, 0.0, params)


def mass_matrix(theta1: Any, theta2: Any, params: Parameters | None = None) -> np.ndarray:
    """Mass matrix ``M(q)`` of the pitch dynamics (6)–(7), vectorized: shape ``(..., 2, 2)``.

    Parameters
    ----------
    theta1, theta2 : array_like
        Cart pitch and absolute pendulum angle [rad], broadcast against each other.
    params : Parameters, optional
        Defaults to Table 2.

    Examples
    --------
    >>> import numpy as np
    >>> mass_matrix(np.zeros(3), 0.1).shape
    (3, 2, 2)
    """
    p = _check_params(params)
    t1, t2 = np.broadcast_arrays(np.asarray(theta1, float), np.asarray(theta2, float))
    m11 = p.m1 * p.l1**2 + p.m2 * p.L1**2 + p.I1
    m22 = p.m2 * p.l2**2 + p.I2
    m12 = p.m2 * p.L1 * p.l2 * np.cos(t1 - t2)
    M = np.empty((*t1.shape, 2, 2))
    M[..., 0, 0] = m11
    M[..., 1, 1] = m22
    M[..., 0, 1] = m12
    M[..., 1, 0] = m12
    return M


def sigmas(params: Parameters | None = None) -> dict[str, float]:
    """The coefficients σ1…σ6 of (11), as ``{"sigma1": ..., ..., "sigma6": ...}``.

    Units: σ1, σ2, σ4, σ5 in 1/s² (per rad of angle); σ3, σ6 dimensionless (rad/s² of pitch per
    rad/s² of *each* wheel's acceleration). Keys are strings ``"sigma1"`` … ``"sigma6"``.
    The kinematic σ7…σ10 depend on θ3; see `pendubot.kinematic_sigmas`.

    Examples
    --------
    >>> s = sigmas()
    >>> {k: round(v, 4) for k, v in s.items()}  # doctest: +NORMALIZE_WHITESPACE
    {'sigma1': 131.6239, 'sigma2': -17.9487, 'sigma3': -0.1943,
     'sigma4': -63.787, 'sigma5': 46.3905, 'sigma6': 0.0297}
    """
    p = _check_params(params)
    M0 = upright_mass_matrix(p)
    m11, m12, m22 = M0[0, 0], M0[0, 1], M0[1, 1]
    det = m11 * m22 - m12**2
    c1 = p.m1 * p.l1 + p.m2 * p.L1
    c2 = p.m2 * p.l2
    half_r = p.r / 2
    return {
        "sigma1": float(p.g * c1 * m22 / det),
        "sigma2": float(-p.g * c2 * m12 / det),
        "sigma3": float(-half_r * (c1 * m22 - c2 * m12) / det),
        "sigma4": float(-p.g * c1 * m12 / det),
        "sigma5": float(p.g * c2 * m11 / det),
        "sigma6": float(-half_r * (c2 * m11 - c1 * m12) / det),
    }
