"""The PDC control law  u = Σ_j h_j(ρ) K_j x  with ρ = [cos θ3, sin θ3] (θ3 from odometry)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tstoolbox import TSModel
from tstoolbox.errors import InvalidInputError

__all__ = ["PDC"]


@dataclass(frozen=True, eq=False)
class PDC:
    """Parallel distributed compensation ``u = Σ_j h_j(ρ(θ3)) K_j x`` for the pendubot.

    Parameters
    ----------
    K : array (4, 2, 8)
        Vertex gains in the paper's vertex order (h1 … h4 of `pendubot.ts_model`), for
        ``u = +Σ h_j K_j x`` (a gain from ``control.dlqr``, made for u = −Kx, enters as −K).
    model : TSModel
        Supplies the memberships (premises cos θ3, sin θ3 on [−1, 1]).

    Examples
    --------
    >>> import numpy as np
    >>> from pendubot import discrete_ts_model
    >>> pdc = PDC(np.zeros((4, 2, 8)), discrete_ts_model())
    >>> pdc(np.ones((3, 8)), np.zeros(3)).shape
    (3, 2)
    """

    K: np.ndarray
    model: TSModel

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=float)
        r, n, m = self.model.n_vertices, self.model.n_states, self.model.n_inputs
        if K.shape != (r, m, n):
            raise InvalidInputError(f"K must have shape (r, m, n) = ({r}, {m}, {n}); received {K.shape}.")
        if not np.all(np.isfinite(K)):
            raise InvalidInputError("K must be finite.")
        object.__setattr__(self, "K", K)

    def __repr__(self) -> str:
        return f"PDC(r={self.K.shape[0]}, m={self.K.shape[1]}, n={self.K.shape[2]})"

    def memberships(self, theta3: Any) -> np.ndarray:
        """``h(ρ(θ3))``, shape ``(..., 4)``."""
        t = np.asarray(theta3, dtype=float)
        return self.model.memberships(np.stack([np.cos(t), np.sin(t)], axis=-1))

    def gain(self, theta3: Any) -> np.ndarray:
        """Blended gain ``Σ h_j K_j`` at heading ``theta3``, shape ``(..., 2, 8)``."""
        return np.tensordot(self.memberships(theta3), self.K, axes=(-1, 0))

    def __call__(self, x: Any, theta3: Any) -> np.ndarray:
        """Control ``u`` for states ``x`` (..., 8) at headings ``theta3`` (...): shape (..., 2)."""
        x = np.asarray(x, dtype=float)
        return np.einsum("...ij,...j->...i", self.gain(theta3), x)
