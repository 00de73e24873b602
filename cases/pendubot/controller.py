"""The PDC control law  u = Σ_j h_j(ρ) K_j x  with ρ = [cos θ3, sin θ3] (θ3 from odometry).

The law is the toolbox's [PDCController][tstoolbox.PDCController]: it measures the plant
vector ``[x (8 states), θ3]`` (`pendubot.plant.PLANT_STATE_NAMES`), computes the premises
``(cos θ3, sin θ3)`` from the heading and applies the gains to the eight states. `PDC` only
adds the case study's calling convention, ``pdc(x, theta3)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tstoolbox import PDCController, TSModel
from tstoolbox.errors import InvalidInputError

__all__ = ["PDC", "heading_premises"]


def heading_premises(y: np.ndarray) -> np.ndarray:
    """Premises ``ρ = (cos θ3, sin θ3)`` of plant vectors ``y`` (..., 9): shape (..., 2)."""
    th = np.asarray(y, dtype=float)[..., 8]
    return np.stack([np.cos(th), np.sin(th)], axis=-1)


class PDC(PDCController):
    """Parallel distributed compensation ``u = Σ_j h_j(ρ(θ3)) K_j x`` for the pendubot.

    A [tstoolbox.PDCController][tstoolbox.PDCController] on the 9-entry plant vector
    ``[x, y, θ1, θ2, ω_R, ω_L, ω1, ω2, θ3]`` (states 0–7, premises from θ3), so
    `tstoolbox.simulate`, ``to_iosys`` and the firmware export take it as it is.

    Parameters
    ----------
    K : array (4, 2, 8)
        Vertex gains in the paper's vertex order (h1 … h4 of `pendubot.ts_model`), for
        ``u = +Σ h_j K_j x`` (a gain from ``control.dlqr``, made for u = −Kx, enters as −K).
    model : TSModel
        Supplies the memberships (premises cos θ3, sin θ3 on [−1, 1]).

    Calling
    -------
    ``pdc(x, theta3)`` with the eight states ``x`` (..., 8) and headings ``theta3`` (...), or
    ``pdc(y)`` with plant vectors ``y`` (..., 9). `gain_at` gives the blended gain at a
    heading; the inherited ``gain``/``memberships`` take plant vectors.

    Examples
    --------
    >>> import numpy as np
    >>> from pendubot import discrete_ts_model
    >>> pdc = PDC(np.zeros((4, 2, 8)), discrete_ts_model())
    >>> pdc(np.ones((3, 8)), np.zeros(3)).shape
    (3, 2)
    >>> pdc(np.ones(9)).shape
    (2,)
    """

    def __init__(self, K: Any, model: TSModel) -> None:
        if isinstance(model, TSModel) and (model.n_states, model.n_inputs) != (8, 2):
            raise InvalidInputError(
                f"model must be a pendubot TS model with n = 8 states and m = 2 inputs; received "
                f"n = {model.n_states}, m = {model.n_inputs}."
            )
        super().__init__(
            model=model, K=K, premise_fn=heading_premises, state_index=tuple(range(8)), n_measured=9
        )

    def __repr__(self) -> str:
        r, m, n = self.K.shape
        return f"PDC(r={r}, m={m}, n={n}, dt={self.dt})"

    @staticmethod
    def _plant_vector(x: Any, theta3: Any) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if theta3 is None:
            return x
        th = np.asarray(theta3, dtype=float)
        if x.shape[-1:] != (8,):
            raise InvalidInputError(
                f"x must have shape (..., 8) (the paper's eight states) when theta3 is given; "
                f"received {x.shape}."
            )
        lead = np.broadcast_shapes(x.shape[:-1], th.shape)
        return np.concatenate([np.broadcast_to(x, (*lead, 8)), np.broadcast_to(th, lead)[..., None]], axis=-1)

    def __call__(self, x: Any, theta3: Any = None) -> np.ndarray:
        """Control ``u`` (..., 2) for states ``x`` (..., 8) at headings ``theta3`` (...), or for
        plant vectors ``x`` (..., 9) when ``theta3`` is omitted."""
        return super().__call__(self._plant_vector(x, theta3))

    def gain_at(self, theta3: Any) -> np.ndarray:
        """Blended gain ``Σ h_j(ρ(θ3)) K_j`` at headings ``theta3``, shape ``(..., 2, 8)``.

        Examples
        --------
        >>> import numpy as np
        >>> from pendubot import discrete_ts_model
        >>> PDC(np.ones((4, 2, 8)), discrete_ts_model()).gain_at([0.0, 1.0]).shape
        (2, 2, 8)
        """
        th = np.asarray(theta3, dtype=float)
        return self.gain(self._plant_vector(np.zeros((*th.shape, 8)), th))
