"""Premise variables: the bounded scalar signals z_j that a TS model's memberships depend on."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import as_finite_array, as_positive_scalar
from ..errors import InvalidInputError

__all__ = ["Premise", "sector_weights"]


@dataclass(frozen=True)
class Premise:
    """A scalar premise variable ``z_j`` with its sector bounds ``lo <= z_j <= hi``.

    Parameters
    ----------
    name : str
        Identifier used in messages, plots and generated code.
    bounds : (float, float)
        ``(lo, hi)`` with ``lo < hi``, both finite. The sector-nonlinearity weights are
        ``w0 = (hi - z) / (hi - lo)`` (weight of the lower bound) and ``w1 = 1 - w0``.
    func : callable, optional
        ``func(x, e)`` computing ``z_j`` from the state ``x`` (shape ``(..., n)``) and the
        exogenous signals ``e`` (shape ``(..., k)`` or ``None``); it must broadcast over leading
        axes. Used by simulations and code generation; LMI design never calls it.
    estimated : bool
        ``True`` when the bounds came from sampling ([`estimate`][tstoolbox.Premise.estimate])
        rather than from analysis. Sampling cannot prove a bound; such a model is exact only where
        the samples are right.
    note : str
        Free text describing where the bounds came from.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise
    >>> z = Premise("cos_theta", bounds=(-1.0, 1.0), func=lambda x, e: np.cos(e[..., 0]))
    >>> z.weights(0.5)
    array([0.25, 0.75])
    """

    name: str
    bounds: tuple[float, float]
    func: Callable[..., Any] | None = field(default=None, repr=False, compare=False)
    estimated: bool = False
    note: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InvalidInputError(
                f"Premise name must be a non-empty string; received {self.name!r}."
            )
        if self.bounds is None:
            raise InvalidInputError(
                f"Premise {self.name!r}: bounds are required. If you only know the function, use "
                "Premise.estimate(name, func, state_box=...) to estimate them by sampling."
            )
        try:
            lo, hi = (float(b) for b in self.bounds)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"Premise {self.name!r}: bounds must be a pair (lo, hi) of numbers; "
                f"received {self.bounds!r}."
            ) from None
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise InvalidInputError(
                f"Premise {self.name!r}: bounds must be finite; received ({lo}, {hi}). An unbounded "
                "premise has no sector model: bound the state region first."
            )
        if not lo < hi:
            raise InvalidInputError(
                f"Premise {self.name!r}: bounds must satisfy lo < hi; received ({lo}, {hi}) "
                f"({'empty interval' if lo > hi else 'zero-width interval: the term is a constant'})."
            )
        if self.func is not None and not callable(self.func):
            raise InvalidInputError(
                f"Premise {self.name!r}: func must be callable as func(x, e); "
                f"received {type(self.func).__name__}."
            )
        object.__setattr__(self, "bounds", (lo, hi))

    @property
    def lo(self) -> float:
        """Lower sector bound."""
        return self.bounds[0]

    @property
    def hi(self) -> float:
        """Upper sector bound."""
        return self.bounds[1]

    def weights(self, z: Any, *, tol: float = 1e-9) -> np.ndarray:
        """Sector weights ``[w0, w1]`` of ``z`` (shape ``(..., 2)``); rejects ``z`` out of bounds.

        ``tol`` is relative to the interval width; values within it are used as they are
        (weights may then be negative by at most ``tol``), never clipped.
        """
        return sector_weights(np.asarray(z, dtype=float)[..., None], [self], tol=tol)[..., 0, :]

    def evaluate(self, x: Any, e: Any = None) -> np.ndarray:
        """Compute ``z_j = func(x, e)``; raises if no ``func`` was given."""
        if self.func is None:
            raise InvalidInputError(
                f"Premise {self.name!r} has no func; give Premise(..., func=lambda x, e: ...) to "
                "compute it from the state and exogenous signals."
            )
        return np.asarray(self.func(x, e), dtype=float)

    @classmethod
    def estimate(
        cls,
        name: str,
        func: Callable[..., Any],
        state_box: Sequence[tuple[float, float]],
        exo_box: Sequence[tuple[float, float]] | None = None,
        *,
        n_samples: int = 20_000,
        margin: float = 0.05,
        seed: int = 0,
    ) -> Premise:
        """Estimate bounds of ``func`` over a box of states (and exogenous signals) by sampling.

        The sampled range ``[zmin, zmax]`` is widened by ``margin * (zmax - zmin)`` on each side
        (a stated safety margin, default 5 %). The result is marked ``estimated=True``:
        sampling cannot prove a bound, so derive the bounds analytically where you can.

        Examples
        --------
        >>> import numpy as np
        >>> z = Premise.estimate("sinc", lambda x, e: np.sinc(x[..., 0]), state_box=[(-0.5, 0.5)])
        >>> z.estimated, round(z.hi, 3)
        (True, 1.018)
        """
        if not callable(func):
            raise InvalidInputError(
                f"func must be callable as func(x, e); received {type(func).__name__}."
            )
        margin = as_positive_scalar(margin, "margin", allow_zero=True)
        if int(n_samples) < 2:
            raise InvalidInputError(f"n_samples must be an integer >= 2; received {n_samples!r}.")
        rng = np.random.default_rng(seed)

        def sample(box: Sequence[tuple[float, float]] | None, label: str) -> np.ndarray | None:
            if box is None:
                return None
            b = as_finite_array(box, label, ndim=2)
            if b.shape[1] != 2:
                raise InvalidInputError(
                    f"{label} must have shape (k, 2) of (lo, hi) rows; received {b.shape}."
                )
            if np.any(b[:, 0] > b[:, 1]):
                i = int(np.argmax(b[:, 0] > b[:, 1]))
                raise InvalidInputError(f"{label} row {i} is empty: lo={b[i, 0]} > hi={b[i, 1]}.")
            pts = rng.uniform(b[:, 0], b[:, 1], size=(int(n_samples), b.shape[0]))
            # Include the box corners (up to 2**10 of them) so the extremes are seen.
            k = b.shape[0]
            if k <= 10:
                idx = (np.arange(2**k)[:, None] >> np.arange(k)[::-1]) & 1
                pts = np.vstack([pts, np.where(idx == 1, b[:, 1], b[:, 0])])
            return pts

        xs = sample(state_box, "state_box")
        es = sample(exo_box, "exo_box")
        if xs is not None and es is not None and len(xs) != len(es):
            m = min(len(xs), len(es))
            xs, es = xs[:m], es[:m]
        z = np.asarray(func(xs, es), dtype=float).reshape(-1)
        if not np.all(np.isfinite(z)):
            raise InvalidInputError(
                f"Premise {name!r}: func returned non-finite values on the box."
            )
        zmin, zmax = float(z.min()), float(z.max())
        pad = margin * (zmax - zmin) if zmax > zmin else margin * max(abs(zmax), 1.0)
        return cls(
            name,
            bounds=(zmin - pad, zmax + pad),
            func=func,
            estimated=True,
            note=f"estimated from {z.size} samples, widened by {margin:.0%} of the range",
        )


def sector_weights(z: np.ndarray, premises: Sequence[Premise], *, tol: float = 1e-9) -> np.ndarray:
    """Weights ``w[..., j, 0/1]`` of premise values ``z[..., j]``; raises out of bounds."""
    from ..errors import OutOfBoundsError

    lo = np.array([p.lo for p in premises])
    hi = np.array([p.hi for p in premises])
    width = hi - lo
    if not np.all(np.isfinite(z)):
        raise InvalidInputError("premise values z must be finite; received NaN or inf.")
    below = z < lo - tol * width
    above = z > hi + tol * width
    if np.any(below | above):
        flat = np.argwhere(below | above)[0]
        j = int(flat[-1])
        val = float(z[tuple(flat)])
        raise OutOfBoundsError(
            f"premise {premises[j].name!r} = {val!r} is outside its sector bounds "
            f"[{lo[j]}, {hi[j]}] (at index {tuple(int(i) for i in flat)}); the TS model is exact only "
            "inside the bounds. Widen the bounds when building the model (docs/modelling.md, "
            "section 'Premises and their bounds')."
        )
    w0 = (hi - z) / width
    return np.stack([w0, 1.0 - w0], axis=-1)
