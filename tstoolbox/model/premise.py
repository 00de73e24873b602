"""Premise variables: the bounded scalar signals z_j that a TS model's memberships depend on."""

from __future__ import annotations

import itertools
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
    levels : tuple of str
        The names of the premise's membership levels, lowest first. A sector premise has the
        two levels ``("low", "high")`` (the weights ``w0`` of ``lo`` and ``w1`` of ``hi``);
        a partition ([partition][tstoolbox.Premise.partition]) names its own.
    cores : tuple of (float, float), optional
        A piecewise-linear (Ruspini) partition of ``[lo, hi]``: level ``k`` is 1 on its core
        ``[l_k, r_k]`` and falls linearly to 0 at the neighbouring cores (triangular when
        ``l_k = r_k``, trapezoidal otherwise), so the memberships sum to one. ``None``: the
        sector weights (the two cores ``[lo, lo]`` and ``[hi, hi]``).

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
    levels: tuple[str, ...] = ("low", "high")
    cores: tuple[tuple[float, float], ...] | None = None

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
        self._check_levels(lo, hi)

    def _check_levels(self, lo: float, hi: float) -> None:
        """Validate ``levels`` and ``cores`` (a Ruspini partition of ``[lo, hi]``)."""
        try:
            levels = tuple(self.levels)
        except TypeError:
            raise InvalidInputError(
                f"Premise {self.name!r}: levels must be a sequence of level names; received "
                f"{self.levels!r}.") from None
        if len(levels) < 2 or not all(isinstance(v, str) and v for v in levels):
            raise InvalidInputError(
                f"Premise {self.name!r}: levels must be at least two non-empty strings; "
                f"received {levels!r}.")
        if len(set(levels)) != len(levels):
            raise InvalidInputError(
                f"Premise {self.name!r}: level names must be unique; received {levels!r}.")
        object.__setattr__(self, "levels", levels)
        if self.cores is None:
            if len(levels) != 2:
                raise InvalidInputError(
                    f"Premise {self.name!r}: {len(levels)} levels {levels!r} need their "
                    "memberships: give cores=... or use Premise.partition(...); a sector "
                    "premise has exactly two levels.")
            return
        try:
            cores = tuple((float(a), float(b)) for a, b in self.cores)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"Premise {self.name!r}: cores must be a sequence of (l, r) pairs; received "
                f"{self.cores!r}.") from None
        if len(cores) != len(levels):
            raise InvalidInputError(
                f"Premise {self.name!r}: {len(levels)} levels {levels!r} but {len(cores)} cores "
                "were given; give one core (l, r) per level.")
        ends = [v for c in cores for v in c]
        if not all(np.isfinite(ends)):
            raise InvalidInputError(f"Premise {self.name!r}: cores must be finite; received {cores}.")
        ok = all(a <= b for a, b in cores) and all(
            cores[k][1] < cores[k + 1][0] for k in range(len(cores) - 1))
        if not ok:
            raise InvalidInputError(
                f"Premise {self.name!r}: cores must be ordered l_0 <= r_0 < l_1 <= r_1 < ...; "
                f"received {cores}.")
        if cores[0][0] != lo or cores[-1][1] != hi:
            raise InvalidInputError(
                f"Premise {self.name!r}: the cores must span the bounds (l_0 = lo = {lo:g}, "
                f"r_last = hi = {hi:g}); received cores {cores}.")
        object.__setattr__(self, "cores", cores)

    @classmethod
    def partition(
        cls,
        name: str,
        points: Sequence[Any],
        levels: Sequence[str],
        *,
        func: Callable[..., Any] | None = None,
        estimated: bool = False,
        note: str = "",
    ) -> Premise:
        """A premise with a triangular or trapezoidal partition (the textbooks' grid rule bases).

        Parameters
        ----------
        name : str
        points : sequence
            One entry per level, lowest first: a number ``c_k`` (a triangular membership peaking
            at ``c_k``) or a pair ``(l_k, r_k)`` (a trapezoid equal to 1 on ``[l_k, r_k]``).
            Between two cores a membership falls linearly from 1 to 0 while its neighbour rises,
            so the memberships are non-negative and sum to one (a Ruspini partition). The bounds
            are ``(l_0, r_last)``.
        levels : sequence of str
            The level names (used as rule keys by [TSModel.from_rules][tstoolbox.TSModel.from_rules]).
        func, estimated, note
            As for ``Premise``.

        Examples
        --------
        >>> z = Premise.partition("v", [-1.0, 0.0, 1.0], ["neg", "zero", "pos"])
        >>> z.bounds, z.weights(0.25).tolist()
        ((-1.0, 1.0), [0.0, 0.75, 0.25])
        """
        cores = []
        for k, pt in enumerate(points):
            if np.ndim(pt) == 0:
                cores.append((pt, pt))
            elif np.shape(pt) == (2,):
                cores.append(tuple(pt))
            else:
                raise InvalidInputError(
                    f"Premise {name!r}: points[{k}] must be a number (triangle peak) or a pair "
                    f"(l, r) (trapezoid core); received {pt!r}.")
        if len(cores) < 2:
            raise InvalidInputError(
                f"Premise {name!r}: a partition needs at least two levels; received {points!r}.")
        try:
            lo, hi = float(cores[0][0]), float(cores[-1][1])
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"Premise {name!r}: points must be numbers; received {points!r}.") from None
        return cls(name, (lo, hi), func=func, estimated=estimated, note=note,
                   levels=tuple(levels), cores=tuple(cores))

    @property
    def n_levels(self) -> int:
        """Number of membership levels (2 for a sector premise)."""
        return len(self.levels)

    @property
    def is_sector(self) -> bool:
        """True for the sector weights (two levels at the bounds, ``cores`` None)."""
        return self.cores is None

    def supports(self) -> list[tuple[float, float]]:
        """The open intervals ``(a_k, b_k)`` (clipped to the bounds) where level ``k`` is > 0.

        A level's membership is positive exactly on ``(r_{k−1}, l_{k+1})`` (the bound itself
        on the outer side of the first and last level, included there): neighbouring
        levels overlap, others never do.
        """
        cores = self.cores if self.cores is not None else ((self.lo, self.lo), (self.hi, self.hi))
        K = len(cores)
        return [(cores[k - 1][1] if k > 0 else self.lo, cores[k + 1][0] if k < K - 1 else self.hi)
                for k in range(K)]

    def co_firing(self) -> np.ndarray:
        """(K, K) bool: levels ``a, b`` that are both positive at some ``z`` in the bounds.

        Proof for the partitions: level ``k`` is positive exactly on its support interval
        ([supports][tstoolbox.Premise.supports]); two levels co-fire iff their supports meet in
        an open interval, i.e. iff they are neighbours (``|a − b| ≤ 1``). Sector weights:
        ``w0 w1 > 0`` on ``(lo, hi)``.
        """
        sup = self.supports()
        K = len(sup)
        out = np.eye(K, dtype=bool)
        for a in range(K):
            for b in range(a + 1, K):
                meet = max(sup[a][0], sup[b][0]) < min(sup[a][1], sup[b][1])
                out[a, b] = out[b, a] = meet
        return out

    def max_active(self) -> int:
        """The largest number of levels positive at one ``z`` (2 for any partition: at most
        two neighbours overlap at a point)."""
        sup = self.supports()
        pts = sorted({v for s in sup for v in s})
        mids = [0.5 * (a + b) for a, b in itertools.pairwise(pts)] or pts
        return max(sum(1 for a, b in sup if a < z < b or (a == b == z)) for z in mids)

    @property
    def lo(self) -> float:
        """Lower sector bound."""
        return self.bounds[0]

    @property
    def hi(self) -> float:
        """Upper sector bound."""
        return self.bounds[1]

    def weights(self, z: Any, *, tol: float = 1e-9) -> np.ndarray:
        """Membership weights of ``z`` (shape ``(..., n_levels)``); rejects ``z`` out of bounds.

        Sector premise: ``[w0, w1]``. ``tol`` is relative to the interval width; values within
        it are used as they are (sector weights may then be negative by at most ``tol``, a
        partition's memberships stay at their value at the bound), never clipped.
        """
        z = np.asarray(z, dtype=float)
        if self.cores is None:
            return sector_weights(z[..., None], [self], tol=tol)[..., 0, :]
        width = self.hi - self.lo
        if not (np.all(z >= self.lo - tol * width) and np.all(z <= self.hi + tol * width)):
            sector_weights(z[..., None], [self], tol=tol)  # raises, naming the value
        knots, values = self._knots()
        return np.stack([np.interp(z, knots, v) for v in values], axis=-1)

    def _knots(self) -> tuple[np.ndarray, np.ndarray]:
        """The partition's knots and each level's values there (cached)."""
        cached = self.__dict__.get("_knot_table")
        if cached is None:
            knots = np.array(sorted({v for c in self.cores or () for v in c}))
            values = np.array([((knots >= a) & (knots <= b)).astype(float)
                               for a, b in self.cores or ()])
            cached = (knots, values)
            object.__setattr__(self, "_knot_table", cached)
        return cached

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


class _FirstStates:
    """Picklable ``func(ξ, e) = func(ξ[..., :n], e)``: a premise of the plant's state ``x`` read
    from an augmented state ``ξ = (x, …)`` (past inputs: `discretize(input_delay=)`; integral
    states: `augment_integral`)."""

    def __init__(self, func: Any, n: int) -> None:
        self.func, self.n = func, int(n)

    def __call__(self, x: Any, e: Any = None) -> Any:
        return self.func(np.asarray(x, dtype=float)[..., :self.n], e)

    def __repr__(self) -> str:
        return f"first {self.n} states of {getattr(self.func, '__name__', repr(self.func))}"


class _Constant:
    """Picklable ``func(x, e) = value`` for every state: the nominal value of an unscheduled
    (uncertain) parameter (`with_parameters`)."""

    def __init__(self, value: float) -> None:
        self.value = float(value)

    def __call__(self, x: Any, e: Any = None) -> Any:
        return np.full(np.shape(x)[:-1], self.value)

    def __repr__(self) -> str:
        return f"constant {self.value:g}"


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
