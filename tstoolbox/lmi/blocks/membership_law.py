"""Shared parts of the membership-dependent designs (internal).

A law ``u = N(h) D(h)⁻¹ x`` with a Lyapunov function ``V = xᵀ W(h)⁻¹ x`` (all three blended
``Σ h_i (·)_i``): ``(N, D, W) = (F, G, P)`` for [nonquadratic_synthesis][tstoolbox.nonquadratic_synthesis],
``(M, X, X)`` for [fuzzy_lyapunov_synthesis][tstoolbox.fuzzy_lyapunov_synthesis].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._validation import as_finite_array
from ...errors import InvalidInputError

__all__ = ["MembershipLaw"]


class MembershipLaw:
    """Mixin: ``gain``, ``control`` (also ``__call__``) and ``lyapunov`` from ``_matrices()``."""

    status: str

    def _matrices(self) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        raise NotImplementedError

    def _need(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        N, D, W = self._matrices()
        if N is None or D is None or W is None:
            raise InvalidInputError(
                f"this design is {self.status!r}, so it has no control law; see "
                "design.certificate.message."
            )
        return N, D, W

    def _h(self, h: Any) -> np.ndarray:
        r = self._need()[0].shape[0]
        h = as_finite_array(h, "h")
        if h.ndim not in (1, 2) or h.shape[-1] != r:
            raise InvalidInputError(
                f"h must have shape (r,) or (N, r) with r = {r} memberships; received {h.shape}."
            )
        if np.any(h < -1e-9) or np.any(np.abs(h.sum(axis=-1) - 1.0) > 1e-6):
            raise InvalidInputError(
                "h must be memberships: non-negative and summing to one (per row); received "
                f"min {h.min():.3g}, sums in [{h.sum(axis=-1).min():.6g}, "
                f"{h.sum(axis=-1).max():.6g}]."
            )
        return h

    def gain(self, h: Any) -> np.ndarray:
        """The gain ``K(h) = N(h) D(h)⁻¹``: (m, n) for h (r,), (N, m, n) for h (N, r)."""
        N, D, _ = self._need()
        h = self._h(h)
        Nh = np.tensordot(h, N, axes=(-1, 0))
        Dh = np.tensordot(h, D, axes=(-1, 0))
        # K = N D⁻¹  ⇔  Dᵀ Kᵀ = Nᵀ
        return np.swapaxes(np.linalg.solve(np.swapaxes(Dh, -1, -2), np.swapaxes(Nh, -1, -2)),
                           -1, -2)

    def _gain_terms(self) -> list[tuple[str, np.ndarray, np.ndarray | None]]:
        """The vertex gains ``K_k = N_k D_k⁻¹`` for the fragility hooks (none if infeasible)."""
        N, D, _ = self._matrices()
        if N is None or D is None:
            return []
        return [("K", np.stack([np.linalg.solve(Dk.T, Nk.T).T for Nk, Dk in zip(N, D,
                                                                           strict=True)]), None)]

    def control(self, x: Any, h: Any) -> np.ndarray:
        """The law ``u = K(h) x`` (x (n,) with h (r,), or x (N, n) with h (N, r))."""
        K = self.gain(h)
        x = as_finite_array(x, "x")
        if x.shape[-1] != K.shape[-1] or x.ndim != K.ndim - 1:
            raise InvalidInputError(
                f"x must have shape (n,) with h (r,), or (N, n) with h (N, r), n = {K.shape[-1]};"
                f" received x {x.shape}."
            )
        return np.einsum("...mn,...n->...m", K, x)

    def __call__(self, x: Any, h: Any) -> np.ndarray:
        """Same as ``control(x, h)``."""
        return self.control(x, h)

    def lyapunov_matrix(self, h: Any) -> np.ndarray:
        """The Lyapunov matrix ``P(h) = W(h)⁻¹`` of ``V(x) = xᵀ P(h) x`` at the memberships
        ``h``: (n, n) for h (r,), (N, n, n) for h (N, r)."""
        _, _, W = self._need()
        return np.linalg.inv(np.tensordot(self._h(h), W, axes=(-1, 0)))

    def lyapunov(self, x: Any, h: Any) -> np.ndarray:
        """``V(x) = xᵀ W(h)⁻¹ x`` (vectorized like ``control``)."""
        _, _, W = self._need()
        h = self._h(h)
        x = as_finite_array(x, "x")
        Wh = np.tensordot(h, W, axes=(-1, 0))
        return np.einsum("...n,...n->...", x, np.linalg.solve(Wh, x[..., None])[..., 0])
