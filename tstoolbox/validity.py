"""Where a TS model holds: its validity region in the state space.

A sector-nonlinearity TS model equals the nonlinear plant only where the premises stay in
their bounds; that is a set of *states* (e.g. ``|x1| ≤ 88°, |x2| ≤ 3 rad/s`` for the
cart-pendulum), which the premise bounds alone do not describe. A
[ValidityRegion][tstoolbox.ValidityRegion] is that set as a polytope ``{x : H x ≤ b}`` with
``b > 0`` (the origin, the equilibrium, strictly inside), given by the user as a box or as
half-spaces and attached to a model with ``TSModel(..., validity=...)``. Certificates hold
inside it; [domain_of_attraction][tstoolbox.domain_of_attraction] finds the largest Lyapunov
level set it contains.

An ellipsoid ``E = {x : xᵀ P x ≤ c}`` lies in the half-space ``hᵀ x ≤ b`` iff
``max_{x ∈ E} hᵀx = √(c · hᵀ P⁻¹ h) ≤ b``; so the largest level inside the polytope is
``c* = min_k b_k² / (h_kᵀ P⁻¹ h_k)`` and, for ``E = {xᵀ X⁻¹ x ≤ 1}``, the condition is the
LMI (linear in X) ``h_kᵀ X h_k ≤ b_k²`` (Boyd et al. 1994, §5.2.2).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ._validation import as_finite_array
from .errors import InvalidInputError

__all__ = ["ValidityRegion"]


class ValidityRegion:
    """The polytope ``{x : H x ≤ b}`` (``b > 0``) where a TS model is exact.

    Parameters
    ----------
    H : array (k, n)
        One row per half-space (non-zero rows).
    b : array (k,)
        Right-hand sides, all ``> 0`` (the origin strictly inside).
    names : sequence of str, optional
        State names used in ``repr``.

    Examples
    --------
    >>> import numpy as np
    >>> v = ValidityRegion.box([(-1.0, 1.0), (-3.0, 3.0)])
    >>> v.contains(np.array([[0.5, 2.0], [1.5, 0.0]]))
    array([ True, False])
    >>> round(v.max_level(np.eye(2)), 6)          # the unit disk touches |x1| <= 1
    1.0
    """

    def __init__(self, H: Any, b: Any, *, names: Sequence[str] | None = None,
                 _box: np.ndarray | None = None) -> None:
        H = as_finite_array(H, "H", ndim=2)
        b = as_finite_array(b, "b", ndim=1)
        if H.shape[0] != b.shape[0] or H.shape[0] == 0:
            raise InvalidInputError(
                f"H (k, n) and b (k,) must have the same k >= 1 rows; received H {H.shape}, "
                f"b {b.shape}.")
        norms = np.linalg.norm(H, axis=1)
        if np.any(norms == 0):
            raise InvalidInputError(f"H has a zero row (row {int(np.argmin(norms))}): "
                                    "each row must define a half-space.")
        if np.any(b <= 0):
            k = int(np.argmin(b))
            raise InvalidInputError(
                f"b must be > 0 (the origin strictly inside the validity region); row {k} has "
                f"b = {b[k]!r}.")
        self.H = H.copy()
        self.b = b.copy()
        self.H.setflags(write=False)
        self.b.setflags(write=False)
        self.names = None if names is None else tuple(str(s) for s in names)
        self._box = _box

    @classmethod
    def box(cls, bounds: Any, *, names: Sequence[str] | None = None) -> ValidityRegion:
        """The box ``lo_i ≤ x_i ≤ hi_i``; ``±inf`` leaves that side unbounded.

        ``bounds`` is an (n, 2) array of ``(lo, hi)`` rows with ``lo < 0 < hi``.

        Examples
        --------
        >>> ValidityRegion.box([(-1, 1), (-np.inf, 2.0)]).H.shape
        (3, 2)
        """
        try:
            bd = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"bounds must be an (n, 2) array of (lo, hi) rows; received {bounds!r}.") from None
        if bd.ndim != 2 or bd.shape[1] != 2 or bd.shape[0] == 0:
            raise InvalidInputError(
                f"bounds must be an (n, 2) array of (lo, hi) rows; received shape {bd.shape}.")
        if np.any(np.isnan(bd)):
            raise InvalidInputError("bounds must not contain NaN.")
        if np.any(bd[:, 0] >= 0) or np.any(bd[:, 1] <= 0):
            i = int(np.flatnonzero((bd[:, 0] >= 0) | (bd[:, 1] <= 0))[0])
            raise InvalidInputError(
                f"bounds row {i} = ({bd[i, 0]}, {bd[i, 1]}) must satisfy lo < 0 < hi (the "
                "equilibrium x = 0 strictly inside).")
        n = bd.shape[0]
        rows, rhs = [], []
        for i in range(n):
            if np.isfinite(bd[i, 1]):
                rows.append(np.eye(n)[i])
                rhs.append(bd[i, 1])
            if np.isfinite(bd[i, 0]):
                rows.append(-np.eye(n)[i])
                rhs.append(-bd[i, 0])
        if not rows:
            raise InvalidInputError("bounds are unbounded on every side: no region.")
        return cls(np.array(rows), np.array(rhs), names=names, _box=bd)

    @property
    def n_states(self) -> int:
        """State dimension n."""
        return int(self.H.shape[1])

    @property
    def bounded(self) -> bool:
        """True when every direction is bounded (the polytope is compact)."""
        # bounded iff no d != 0 with H d <= 0: check the cone by an LP on each axis sign
        from scipy.optimize import linprog

        n = self.n_states
        for i in range(n):
            for sgn in (1.0, -1.0):
                c = np.zeros(n)
                c[i] = -sgn
                res = linprog(c, A_ub=self.H, b_ub=self.b, bounds=[(None, None)] * n,
                              method="highs")
                if res.status == 3:  # unbounded
                    return False
        return True

    def contains(self, x: Any, tol: float = 0.0) -> np.ndarray | bool:
        """``H x ≤ b (1 + tol)`` for x of shape (n,) (bool) or (N, n) (bool array)."""
        x = as_finite_array(x, "x")
        if x.shape[-1] != self.n_states:
            raise InvalidInputError(f"x must have shape (n,) or (N, n) with n = "
                                    f"{self.n_states}; received {x.shape}.")
        ok = np.all(x @ self.H.T <= self.b * (1 + tol), axis=-1)
        return bool(ok) if x.ndim == 1 else ok

    def max_level(self, P: Any) -> float:
        """Largest ``c`` with ``{x : xᵀ P x ≤ c}`` inside the region: ``min_k b_k²/(h_kᵀP⁻¹h_k)``."""
        P = as_finite_array(P, "P", ndim=2)
        if P.shape != (self.n_states, self.n_states):
            raise InvalidInputError(f"P must be ({self.n_states}, {self.n_states}); received "
                                    f"{P.shape}.")
        Pi = np.linalg.inv(0.5 * (P + P.T))
        q = np.einsum("ki,ij,kj->k", self.H, Pi, self.H)
        return float(np.min(self.b**2 / q))

    def active(self, P: Any) -> int:
        """Index of the half-space the largest level set touches."""
        Pi = np.linalg.inv(np.asarray(P, dtype=float))
        q = np.einsum("ki,ij,kj->k", self.H, Pi, self.H)
        return int(np.argmin(self.b**2 / q))

    def ellipsoid_inside(self, S: Any, tol: float = 0.0) -> bool:
        """Whether ``{x : xᵀ S⁻¹ x ≤ 1}`` lies inside: ``h_kᵀ S h_k ≤ b_k² (1 + tol)``."""
        S = as_finite_array(S, "S", ndim=2)
        q = np.einsum("ki,ij,kj->k", self.H, S, self.H)
        return bool(np.all(q <= self.b**2 * (1 + tol)))

    def scale(self) -> float:
        """A length scale of the region: ``min_k b_k / ‖h_k‖`` (distance of the nearest face)."""
        return float(np.min(self.b / np.linalg.norm(self.H, axis=1)))

    def __repr__(self) -> str:
        if self._box is not None:
            names = self.names or tuple(f"x{i}" for i in range(self.n_states))
            parts = []
            for nm, (lo, hi) in zip(names, self._box, strict=True):
                if np.isfinite(lo) and np.isfinite(hi) and lo == -hi:
                    parts.append(f"|{nm}| ≤ {hi:g}")
                else:
                    parts.append(f"{lo:g} ≤ {nm} ≤ {hi:g}")
            return "ValidityRegion(" + ", ".join(parts) + ")"
        return f"ValidityRegion({self.H.shape[0]} half-spaces H x ≤ b in R^{self.n_states})"


def as_validity(value: Any, n: int) -> ValidityRegion | None:
    """``None``, a [ValidityRegion][tstoolbox.ValidityRegion] or an (n, 2) box → region."""
    if value is None:
        return None
    v = value if isinstance(value, ValidityRegion) else ValidityRegion.box(value)
    if v.n_states != n:
        raise InvalidInputError(
            f"validity must describe the {n} states of the model; it has {v.n_states}.")
    return v
