"""The signals of a simulated loop around the plant: disturbance, measurement, noise, reference,
delay, saturation and the observer's state (internal to [tstoolbox.simulate][])."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .._validation import as_finite_array
from ..errors import InvalidInputError
from ..model.tsmodel import TSModel
from .blocks import Delay, Saturation, SensorNoise
from .observer_controller import ObserverController

__all__: list[str] = []

Signal = Callable[[float, int], np.ndarray]


def as_signal(value: Any, name: str, N: int, t_rec: np.ndarray) -> tuple[Signal, bool, int]:
    """A signal ``s(t, k) -> (N, q)`` from a callable ``s(t)`` or from samples held on the
    record intervals ``[t_k, t_k+1)``; also whether it is held, and ``q``."""
    K = len(t_rec) - 1
    if callable(value):
        fn = value
        v0 = np.asarray(fn(0.0), dtype=float)
        if v0.ndim > 2 or (v0.ndim == 2 and v0.shape[0] != N) or not np.all(np.isfinite(v0)):
            raise InvalidInputError(
                f"{name}(t) must return finite values of shape (q,) or (N, q) = ({N}, q); "
                f"received shape {v0.shape} at t = 0.")
        q = 1 if v0.ndim == 0 else v0.shape[-1]

        def of(t: float, k: int) -> np.ndarray:
            v = np.asarray(fn(t), dtype=float)
            return np.broadcast_to(v.reshape(-1, q) if v.ndim < 2 else v, (N, q))

        return of, False, q
    arr = as_finite_array(value, name, ndim=(1, 2, 3))
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim == 2:
        arr = np.broadcast_to(arr, (N, *arr.shape))
    if arr.shape[0] != N or arr.shape[1] not in (K, K + 1):
        raise InvalidInputError(
            f"{name} samples must have shape (K, q), (K+1, q) or (N, K, q) with K = {K} record "
            f"intervals and N = {N} runs (held on [t_k, t_k+1)); received {np.shape(value)}.")
    q = arr.shape[2]

    def held(t: float, k: int) -> np.ndarray:
        return arr[:, min(k, K - 1)]

    return held, True, q


def as_measurement(measurement: Any, n: int) -> Callable[[np.ndarray], np.ndarray] | None:
    """``y = C x`` (matrix (p, n)) or ``y = measurement(x)`` (callable on (N, n))."""
    if measurement is None:
        return None
    if callable(measurement):
        fn = measurement
        return lambda x: np.asarray(fn(x), dtype=float)
    C = as_finite_array(measurement, "measurement (the output matrix C)", ndim=(1, 2))
    C = np.atleast_2d(C)
    if C.shape[1] != n:
        raise InvalidInputError(
            f"measurement C must have shape (p, n) with n = {n} plant states; received {C.shape}.")
    Ct = np.ascontiguousarray(C.T)
    return lambda x: x @ Ct


def as_delay(delay: Any) -> Delay | None:
    if delay is None or isinstance(delay, Delay):
        return delay
    return Delay(delay)


def as_saturation(saturation: Any) -> Saturation | None:
    if saturation is None or isinstance(saturation, Saturation):
        return saturation
    if isinstance(saturation, tuple) and len(saturation) == 2:
        return Saturation(saturation[1], lo=saturation[0])
    return Saturation(saturation)


def as_noise(noise: Any, seed: Any) -> SensorNoise | None:
    if noise is None or isinstance(noise, SensorNoise):
        return noise
    return SensorNoise(noise, seed=seed)


class Wiring:
    """How the loop state, the controller and the plant are connected in one run.

    The loop state is the plant state, followed by a continuous observer's estimate when the
    controller is an [ObserverController][tstoolbox.ObserverController]."""

    def __init__(self, n: int, N: int, rhs: Callable[..., Any], has_w: bool) -> None:
        self.n, self.N, self.rhs, self.has_w = n, N, rhs, has_w
        self.law: Callable[[float, np.ndarray, np.ndarray | None], np.ndarray] | None = None
        self.observer: ObserverController | None = None
        self.obs_kernels: Any = None
        self.meas: Callable[[np.ndarray], np.ndarray] | None = None
        self.noise: SensorNoise | None = None
        self.ref: Signal | None = None
        self.delay: Delay | None = None
        self.sat: Saturation | None = None
        self.w_of: Signal | None = None
        self.w_held = False
        self.xhat_disc: np.ndarray | None = None  # a discrete observer's estimate
        self.ys: list[np.ndarray] = []
        self.xhats: list[np.ndarray] = []
        self.saturated = np.zeros(N, dtype=bool)

    @property
    def continuous_observer(self) -> bool:
        return self.observer is not None and self.observer.dt is None

    def initial(self, X0: np.ndarray) -> np.ndarray:
        """The loop's initial state (plant, then a continuous observer's estimate)."""
        if self.observer is not None:
            xh0 = np.broadcast_to(self.observer.xhat0, (X0.shape[0], self.observer.n_states))
            if self.continuous_observer:
                return np.hstack([X0, xh0])
            self.xhat_disc = np.array(xh0, dtype=float)
        return X0

    def measure(self, x: np.ndarray, sampled: bool) -> np.ndarray:
        y = x if self.meas is None else self.meas(x)
        if sampled and self.noise is not None:
            y = y + self.noise.sample(y.shape)
        return y

    def command(self, t: float, k: int, s: np.ndarray, sampled: bool) -> np.ndarray:
        """The controller's output at time ``t`` (called once per sample when sampled)."""
        x = s[:, : self.n]
        y = self.measure(x, sampled)
        if sampled:
            self.ys.append(y)
        if self.observer is not None:
            h_of, u_of, obs = self.obs_kernels
            xh = s[:, self.n:] if self.continuous_observer else self.xhat_disc
            assert xh is not None
            h = h_of(y, xh)
            u = u_of(h, xh)
            if not self.continuous_observer:
                self.xhats.append(xh)
                self.xhat_disc = obs(h, xh, u, y)
            return u
        assert self.law is not None
        r = None if self.ref is None else self.ref(t, k)
        return self.law(t, y, r)

    def applied(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The plant's input on the two parts of a sample (delay, then saturation)."""
        before, after = (u, u) if self.delay is None else self.delay.push(u)
        if self.sat is not None:
            self.saturated |= self.sat.active(before) | self.sat.active(after)
            before, after = self.sat(before), self.sat(after)
        return before, after

    def f(self, t: float, k: int, s: np.ndarray, u: np.ndarray,
          rows: np.ndarray | None = None) -> np.ndarray:
        """Right-hand side (or update) of the loop state under the plant input ``u``; ``rows``
        says which runs ``s`` holds when not all (solve_ivp integrates the active ones)."""
        x = s[:, : self.n]
        if self.has_w:
            assert self.w_of is not None
            w = self.w_of(t, k)
            dx = np.asarray(self.rhs(x, u, w if rows is None else w[rows]), dtype=float)
        else:
            dx = np.asarray(self.rhs(x, u), dtype=float)
        if not self.continuous_observer:
            return dx
        h_of, _, obs = self.obs_kernels
        xh = s[:, self.n:]
        y = self.measure(x, False)
        return np.hstack([dx, obs(h_of(y, xh), xh, u, y)])


def observer_model_checks(obs: ObserverController, n: int, measurement: Any,
                          plant: Any) -> Any:
    """The measurement an observer loop uses (default: the design's C, if it fits the plant)."""
    if measurement is None:
        if obs.model.n_vertices > 1 and not np.allclose(obs.C, obs.C[0]):
            raise InvalidInputError(
                "an ObserverController whose C varies between vertices needs measurement= (the "
                "plant's output map y = C(x)).")
        if n != obs.n_states:
            raise InvalidInputError(
                f"the plant has n = {n} states, the observer's model {obs.n_states}: give "
                "measurement= (the output map of the plant state).")
        measurement = obs.C[0]
    if isinstance(plant, TSModel) and plant.n_inputs != obs.n_inputs:
        raise InvalidInputError(
            f"the ObserverController has m = {obs.n_inputs} inputs, the TS plant {plant.n_inputs}.")
    return measurement
