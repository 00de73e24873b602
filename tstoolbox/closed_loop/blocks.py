"""Blocks between the controller and the plant of a sampled loop: delay, saturation, sensor noise.

Each block is a small object [tstoolbox.simulate][tstoolbox.simulate] resets at the start of a
run and steps once per sample, in order; the same objects can drive a hand-written loop. The
order is: controller → Delay → Saturation → (actuator) → plant → measurement (+ SensorNoise) →
controller.

- [Delay][tstoolbox.closed_loop.blocks.Delay]: a transport delay of ``d = n + f`` samples (``n`` integer,
  ``0 ≤ f < 1``) on the held command. The command computed at ``t_j`` acts from ``t_j + d·dt``,
  so on ``[t_k, t_k + f·dt)`` the plant receives ``u_{k−n−1}`` and on ``[t_k + f·dt, t_{k+1})``
  it receives ``u_{k−n}`` (a fractional delay switches the input inside the sample; commands
  before ``t = 0`` are ``initial``, zero by default).
- [Saturation][tstoolbox.closed_loop.blocks.Saturation]: the applied input is ``min(max(u, lo), hi)``
  element-wise, a modelled actuator limit (the saturated runs are reported by the simulation).
- [SensorNoise][tstoolbox.closed_loop.blocks.SensorNoise]: zero-mean Gaussian noise of standard deviation
  ``std`` added to every sample of the measurement, from a seeded generator (reproducible).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._validation import as_finite_array, as_positive_scalar
from ..errors import InvalidInputError

__all__ = ["Delay", "Saturation", "SensorNoise"]


class Delay:
    """Transport delay of ``samples`` sample times on a held (zero-order-hold) command.

    Parameters
    ----------
    samples : float
        The delay in samples, ``≥ 0``; fractional values switch the input inside a sample.
    initial : array (m,), optional
        The commands "before t = 0" (default zero).

    Examples
    --------
    >>> import numpy as np
    >>> d = Delay(1.5)
    >>> d.reset(1, 1)
    >>> [d.push(np.array([[float(k)]]))[0].item() for k in range(1, 5)]   # u_{k-2}: 0, 0, 1, 2
    [0.0, 0.0, 1.0, 2.0]
    >>> d.fraction                   # ... on the first half of each sample, then u_{k-1}
    0.5
    """

    def __init__(self, samples: Any, initial: Any = None) -> None:
        d = as_positive_scalar(samples, "samples (the delay)", allow_zero=True)
        self.samples = d
        self.whole = math.floor(d + 1e-12)
        f = d - self.whole
        self.fraction = 0.0 if f < 1e-12 else f
        self.initial = None if initial is None else as_finite_array(initial, "initial", ndim=1)
        self._buf: list[np.ndarray] = []

    def __repr__(self) -> str:
        return f"Delay({self.samples:g} samples)"

    def reset(self, N: int, m: int) -> None:
        """Empty the line for ``N`` runs of ``m`` inputs (filled with ``initial``)."""
        init = np.zeros(m) if self.initial is None else self.initial
        if init.shape != (m,):
            raise InvalidInputError(f"Delay initial must have shape ({m},); received {init.shape}.")
        fill = np.broadcast_to(init, (N, m)).astype(float)
        self._buf = [fill.copy() for _ in range(self.whole + 1)]

    def push(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Enter the command of this sample; return ``(before, after)``: the inputs on
        ``[t_k, t_k + f·dt)`` and ``[t_k + f·dt, t_{k+1})`` (equal when ``f = 0``)."""
        self._buf.append(np.asarray(u, dtype=float))
        before = self._buf[-self.whole - 2] if self.fraction else self._buf[-self.whole - 1]
        after = self._buf[-self.whole - 1]
        del self._buf[: -self.whole - 2]
        return before, after


class Saturation:
    """Element-wise actuator limits ``lo ≤ u ≤ hi``.

    Parameters
    ----------
    hi : float or array (m,)
        Upper limits; with ``lo`` omitted the limits are symmetric, ``|u| ≤ hi``.
    lo : float or array (m,), optional
        Lower limits (``lo < hi``; ``±inf`` leaves a side free).

    Examples
    --------
    >>> Saturation(2.0)(np.array([[3.0], [-0.5]])).tolist()
    [[2.0], [-0.5]]
    """

    def __init__(self, hi: Any, lo: Any = None) -> None:
        h = np.atleast_1d(np.asarray(hi, dtype=float))
        low = -h if lo is None else np.atleast_1d(np.asarray(lo, dtype=float))
        if h.ndim != 1 or (low.shape != h.shape and low.size != 1 and h.size != 1):
            raise InvalidInputError(
                f"Saturation lo and hi must be scalars or (m,) arrays; received {low.shape}, {h.shape}.")
        if np.any(np.isnan(h)) or np.any(np.isnan(low)) or np.any(low >= h):
            raise InvalidInputError(
                f"Saturation needs lo < hi (no NaN) in every entry; received lo={low.tolist()}, "
                f"hi={h.tolist()}.")
        self.lo, self.hi = low, h

    def __repr__(self) -> str:
        return f"Saturation(lo={self.lo.tolist()}, hi={self.hi.tolist()})"

    def check(self, m: int) -> None:
        """Refuse limits whose length is not 1 or the number of inputs ``m``."""
        for nm, v in (("lo", self.lo), ("hi", self.hi)):
            if v.size not in (1, m):
                raise InvalidInputError(
                    f"Saturation {nm} has {v.size} entries; the loop has m = {m} inputs.")

    def __call__(self, u: np.ndarray) -> np.ndarray:
        """The applied input ``min(max(u, lo), hi)``."""
        return np.minimum(np.maximum(u, self.lo), self.hi)

    def active(self, u: np.ndarray) -> np.ndarray:
        """Per run: whether any entry of ``u`` (N, m) is beyond a limit."""
        return np.any((u > self.hi) | (u < self.lo), axis=-1)


class SensorNoise:
    """Zero-mean Gaussian measurement noise, one draw per sample and measured signal.

    Parameters
    ----------
    std : float or array (p,)
        Standard deviation of each measured signal (``≥ 0``).
    seed : int or numpy.random.Generator, optional
        The generator (a run is reproducible from its seed; default 0).

    Examples
    --------
    >>> s = SensorNoise(0.1, seed=1)
    >>> s.reset()
    >>> a = s.sample((2, 1))
    >>> s.reset()
    >>> bool(np.array_equal(a, s.sample((2, 1))))   # same seed, same noise
    True
    """

    def __init__(self, std: Any, seed: Any = 0) -> None:
        sd = np.atleast_1d(as_finite_array(std, "std (the noise level)"))
        if sd.ndim != 1 or np.any(sd < 0):
            raise InvalidInputError(f"std must be a scalar or (p,) array >= 0; received {std!r}.")
        self.std = sd
        self.seed = seed
        self._rng = np.random.default_rng(seed)

    def __repr__(self) -> str:
        return f"SensorNoise(std={self.std.tolist()}, seed={self.seed!r})"

    def reset(self) -> None:
        """Restart the generator from the seed (a Generator given as seed is used as is)."""
        if not isinstance(self.seed, np.random.Generator):
            self._rng = np.random.default_rng(self.seed)
        else:
            self._rng = self.seed

    def sample(self, shape: tuple[int, int]) -> np.ndarray:
        """Noise of shape ``(N, p)``."""
        if self.std.size not in (1, shape[1]):
            raise InvalidInputError(
                f"noise std has {self.std.size} entries; the measurement has p = {shape[1]}.")
        return self._rng.standard_normal(shape) * self.std
