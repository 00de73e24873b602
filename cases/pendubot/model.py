"""The linearized quasi-LPV model (12) and its TS / discrete TS forms.

States ``[x, y, θ1, θ2, ω_R, ω_L, ω1, ω2]`` (m, m, rad, rad, rad/s ×4), inputs
``[α_R, α_L]`` (rad/s²), premises ρ = [cos θ3, sin θ3], each bounded in [−1, 1] (the box
[−1, 1]², which contains points such as ρ = (0, 0) that no heading reaches).

Only the x, y rows depend on ρ (through σ7…σ10); the pitch rows are (11).
"""

from __future__ import annotations

from typing import Any

import numpy as np

import tstoolbox
from tstoolbox import Premise, QuasiLPV, TSModel

from .kinematics import kinematic_matrix
from .mass_matrix import _check_params, sigmas
from .parameters import Parameters

__all__ = ["INPUT_NAMES", "STATE_NAMES", "discrete_ts_model", "linear_model", "ts_model"]

STATE_NAMES = ("x", "y", "theta1", "theta2", "omega_R", "omega_L", "omega1", "omega2")
INPUT_NAMES = ("alpha_R", "alpha_L")


def _cos_heading(x: Any, e: Any = None) -> Any:
    """Premise ``cos θ3``: θ3 is the exogenous signal ``e[..., 0]`` (picklable)."""
    return np.cos(np.asarray(e)[..., 0])


def _sin_heading(x: Any, e: Any = None) -> Any:
    """Premise ``sin θ3``: θ3 is the exogenous signal ``e[..., 0]`` (picklable)."""
    return np.sin(np.asarray(e)[..., 0])


def linear_model(params: Parameters | None = None) -> QuasiLPV:
    """The model (12) as a [`tstoolbox.QuasiLPV`][tstoolbox.QuasiLPV] in ρ = [cos θ3, sin θ3] ∈
    [−1, 1]².

    The premises' ``func(x, e)`` read θ3 from the exogenous signal ``e[..., 0]`` (θ3 is not a
    state of (12); it comes from odometry, θ3 = (r/w)(θ_R − θ_L)).

    Examples
    --------
    >>> import numpy as np
    >>> lpv = linear_model()
    >>> lpv
    QuasiLPV(n=8, m=2, premises=['cos_theta3', 'sin_theta3'])
    >>> A, B = lpv.evaluate(np.array([1.0, 0.0]))      # heading θ3 = 0
    >>> A[0, 4:6].round(5).tolist(), B[6].round(4).tolist()
    ([0.01675, 0.01675], [-0.1943, -0.1943])
    """
    p = _check_params(params)
    s = sigmas(p)
    A0 = np.zeros((8, 8))
    A0[2, 6] = A0[3, 7] = 1.0
    A0[6, 2], A0[6, 3] = s["sigma1"], s["sigma2"]
    A0[7, 2], A0[7, 3] = s["sigma4"], s["sigma5"]
    B = np.zeros((8, 2))
    B[4, 0] = B[5, 1] = 1.0
    B[6, :] = s["sigma3"]
    B[7, :] = s["sigma6"]

    def A(z: np.ndarray) -> np.ndarray:
        out = A0.copy()
        out[0:2, 4:6] = kinematic_matrix(z[0], z[1], p)
        return out

    premises = [
        Premise(
            "cos_theta3", (-1.0, 1.0), func=_cos_heading,
            note="cos of the heading θ3; θ3 is the exogenous signal e[..., 0]",
        ),
        Premise(
            "sin_theta3", (-1.0, 1.0), func=_sin_heading,
            note="sin of the heading θ3; θ3 is the exogenous signal e[..., 0]",
        ),
    ]
    return QuasiLPV(A, B, premises, state_names=STATE_NAMES, input_names=INPUT_NAMES)


def ts_model(params: Parameters | None = None) -> TSModel:
    """Continuous TS model of (12) by
    [`tstoolbox.sector_nonlinearity`][tstoolbox.sector_nonlinearity] (4 vertices).

    Vertex order (the paper's h1…h4): (cos, sin) = (−1, −1), (−1, +1), (+1, −1), (+1, +1).

    Examples
    --------
    >>> ts_model().A[3, 0, 4:6].round(6).tolist()    # vertex 4: cos = sin = 1
    [0.016562, 0.016938]
    """
    return tstoolbox.sector_nonlinearity(linear_model(params))


def discrete_ts_model(params: Parameters | None = None, Ts: float = 0.01) -> TSModel:
    """ZOH discretization of `ts_model`, vertex by vertex, at ``Ts`` [s] (default 10 ms).

    For this model per-vertex ZOH equals the ZOH of the blended model with the premises frozen
    over the sample (``matches_frozen_blend``: the ρ-dependent block is nilpotent and does not
    couple into the pitch block, so exp(A(ρ) Ts) is affine in ρ). It is not exact for the sampled
    robot: θ3 turns during a sample and the discrete model holds ρ = (cos θ3, sin θ3) at its
    value at the sample's start; the premises read θ3 from an exogenous signal, so
    ``one_step_error`` cannot be estimated from the states. The discrete input matrices H_i
    differ between vertices: their x, y rows are (Ts²/2) J(ρ_i).

    Examples
    --------
    >>> d = discrete_ts_model()
    >>> d.discretization.matches_frozen_blend, d.discretization.input_matrix_varies
    (True, True)
    """
    return tstoolbox.discretize(ts_model(params), Ts, method="zoh")
