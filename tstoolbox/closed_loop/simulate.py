"""Closed-loop simulation of a plant under a (PDC) controller, vectorized over initial states.

One function, [simulate][tstoolbox.simulate], for three kinds of plant:

- a user's nonlinear right-hand side ``f(x, u)`` (continuous time), integrated by fixed-step
  RK4 (default) or ``scipy.integrate.solve_ivp``;
- a continuous TS model, ``x' = Σ_i h_i(z(x)) (A_i x + B_i u)``;
- a discrete TS model, ``x[k+1] = Σ_i h_i(z[k]) (A_i x[k] + B_i u[k])``.

A discrete controller (one designed on a discrete model, or any law with ``dt``) is sampled
every ``dt`` and its output held (zero-order hold) while the continuous plant is integrated
between samples; a continuous controller is evaluated wherever the integrator needs it.

Around the plant, the loop a user runs: a disturbance ``w`` (``f(x, u, w)``, or a TS model's
``Bw``), a reference, a measurement ``y = C x`` with sensor noise, an input delay and
saturation ([tstoolbox.closed_loop.blocks][]), states propagated alongside a TS plant, and observer-based
output feedback ([ObserverController][tstoolbox.ObserverController]). The result measures
``‖z‖₂/‖w‖₂`` (``l2_gain``) and cost integrals (``cost``).

Along every trajectory the premises are compared with their bounds: the result says which
trajectories left the premise box (the region where the TS model, and so the design's
guarantee, holds) and when, and reports the largest membership rates ``|ḣ_k|`` seen inside the
box (fuzzy Lyapunov conditions need bounds on them).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._display import html_card
from .._pickling import ResultPickling
from .._validation import as_finite_array, as_positive_scalar
from ..errors import InvalidInputError, OutOfBoundsError
from ..model.descriptor import TSDescriptorModel
from ..model.tsmodel import TSModel
from ..model.validity import ValidityRegion, as_validity
from ..saving import save as save_result
from . import _wiring
from .controller import PDCController, _blend_apply, _membership_kernel, _operating_point
from .observer_controller import ObserverController, _premise_box

__all__ = ["SimulationResult", "simulate"]

Law = Callable[[float, np.ndarray], Any]
LawR = Callable[[float, np.ndarray, np.ndarray | None], np.ndarray]
Actuator = Callable[[np.ndarray, float, np.ndarray], Any]
InputFn = Callable[[float, np.ndarray], np.ndarray]

_ON_EXIT = ("stop", "continue", "raise")
_METHODS = ("rk4", "solve_ivp")


@dataclass(frozen=True, eq=False)
class SimulationResult(ResultPickling):
    """A closed-loop run over ``N`` initial states (arrays are always batched).

    Attributes
    ----------
    t : array (K+1,)
        Record times [s]: the sample times of a sampled loop, else a uniform output grid.
    x : array (N, K+1, n)
        Plant states at ``t``. A trajectory stopped at its exit from the premise box
        (``on_exit="stop"``) or because its state became non-finite is NaN afterwards.
    u : array (N, K, m)
        The controller's output on ``[t_k, t_k+1)``: the held sample of a sampled loop, the
        value at ``t_k`` of a continuous one (before any ``actuator`` hook). NaN once stopped.
    premises : array (N, K+1, p) or None
        Premise values at ``t`` (None when neither the controller nor the plant has premises).
    premise_names : tuple of str
    bounds : array (p, 2)
        The premise box, ``(lo, hi)`` rows.
    left_box : array (N,) of bool
        Whether the trajectory left the premise box (checked after every integration step).
    exit_time : array (N,)
        First time found outside the box (NaN where it never left). Resolution: one
        integration step (``dt / n_sub``), one sample for a discrete plant.
    hdot_max : array (r,) or None
        Largest ``|dh_k/dt|`` [1/s] seen inside the box, over all trajectories, estimated by
        differences over each integration step (so at most the true supremum); a discrete
        plant reports ``|h_k[j+1] − h_k[j]| / dt``.
    diverged : array (N,) of bool
        Trajectories whose state became non-finite (stopped there).
    w : array (N, K+1, q) or None
        The disturbance at the record times (``w_held``: sampled values held on each interval).
    y : array (N, K, p) or None
        What the controller measured at each sample (with the sensor noise); sampled loops.
    xhat : array (N, K+1, n) or None
        An [ObserverController][tstoolbox.ObserverController]'s estimate at the record times.
    u_applied : array (N, K, m)
        What the plant received at the start of each interval: the command after the delay
        and the saturation (before an ``actuator``).
    u_final : array (N, m) or None
        The continuous law's value at ``T`` (for the integrals of ``cost``/``l2_gain``).
    saturated : array (N,) of bool or None
        Whether the saturation was active in the run (None: no saturation).
    state_names, input_names : tuple of str or None
        From the TS plant, or the controller's model where its states are the plant's (entries
        it does not name read ``x[j]``); None when no model names them.
    dt : float or None
        Sample time of the controller (None: continuous-time feedback).
    plant : str
        ``"nonlinear"`` (continuous ``f``), ``"discrete"`` (a map ``f``), ``"ts"`` (continuous
        TS model), ``"ts-discrete"`` or ``"ts-descriptor"`` (a
        [TSDescriptorModel][tstoolbox.TSDescriptorModel]).
    method : str
        ``"rk4"``, ``"solve_ivp"`` or ``"discrete"``.
    n_sub : int
        Integration steps per record interval.
    on_exit : str
    validity : ValidityRegion or None
        The model's validity region ``{x : H x ≤ b}`` the runs were checked against (the
        plant's, else the controller's model's, or the ``validity`` argument); None: none known.
    left_validity : array (N,) of bool
        Whether the trajectory left the validity region (checked after every integration
        step, with a relative tolerance of 1e-9 on ``b``). A run may leave it while its premises
        stay in their box: the TS model is still exact there, but the certificates that hold
        on the validity region (domains of attraction, the H∞ bound's region) do not.
    validity_exit_time : array (N,)
        First time found outside the validity region (NaN where it stayed). Resolution: one
        integration step.
    validity_exit_face : array (N,) of int
        Row ``k`` of ``H x ≤ b`` most violated (relative to ``b_k``) at the exit; -1 where it
        stayed.
    validity_exit_state : array (N,) of int
        The state component that face bounds (a face of a box bounds one component; index into
        the validity region's states, the controller's model's); -1 where the run stayed or the
        face is not along one axis.
    controller_outside : array (N,) of int or None
        Per run, how many evaluations of a [PDCController][tstoolbox.PDCController] law had
        its premises outside the box and applied its ``outside="clip"`` / ``"hold"`` policy
        (None: no PDC controller, or ``outside="raise"``: then ``on_exit`` is in charge).
    observer_clipped : array (N,) of int or None
        With an [ObserverController][tstoolbox.ObserverController]: at how many record times
        the premises its memberships come from (of the estimate, or of the measurement) were
        outside their bounds (by more than 1e-9 of the width) and were clipped to them
        (``TSModel.memberships(..., outside="clip")``); None without an observer.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    premises: np.ndarray | None
    premise_names: tuple[str, ...]
    bounds: np.ndarray
    left_box: np.ndarray
    exit_time: np.ndarray
    hdot_max: np.ndarray | None
    diverged: np.ndarray
    dt: float | None
    plant: str
    method: str
    n_sub: int
    on_exit: str
    validity: ValidityRegion | None = None
    left_validity: np.ndarray | None = None
    validity_exit_time: np.ndarray | None = None
    validity_exit_face: np.ndarray | None = None
    validity_exit_state: np.ndarray | None = None
    observer_clipped: np.ndarray | None = None
    w: np.ndarray | None = None
    w_held: bool = False
    y: np.ndarray | None = None
    xhat: np.ndarray | None = None
    u_applied: np.ndarray | None = None
    u_final: np.ndarray | None = None
    saturated: np.ndarray | None = None
    state_names: tuple[str, ...] | None = None
    input_names: tuple[str, ...] | None = None
    controller_outside: np.ndarray | None = None

    def _integrand_ends(self, fn: Callable[[np.ndarray, np.ndarray, np.ndarray | None], np.ndarray]
                        ) -> tuple[np.ndarray, np.ndarray]:
        """``fn(x, u, w)`` at both ends of every record interval, (N, K) each, with the input
        of the interval: held (sampled loop) or the value at each end (continuous loop)."""
        u = self.u if self.u_applied is None else self.u_applied
        x0, x1 = self.x[:, :-1], self.x[:, 1:]
        if self.dt is None:
            end = u[:, -1:] if self.u_final is None else self.u_final[:, None]
            u1 = np.concatenate([u[:, 1:], end], axis=1)
        else:
            u1 = u
        w0 = w1 = None
        if self.w is not None:
            w0 = self.w[:, :-1]
            w1 = w0 if self.w_held else self.w[:, 1:]
        return fn(x0, u, w0), fn(x1, u1, w1)

    def _integral(self, fn: Callable[[np.ndarray, np.ndarray, np.ndarray | None], np.ndarray]
                  ) -> np.ndarray:
        a, b = self._integrand_ends(fn)
        return np.sum(0.5 * (a + b) * np.diff(self.t), axis=1)

    def cost(self, Q: Any, R: Any = None, S: Any = None) -> np.ndarray:
        """Per run, ``∫₀^T (xᵀQx + uᵀRu + 2xᵀSu) dt`` (trapezoid rule on the record grid, with
        the held input of a sampled loop; NaN for runs that stopped or diverged).

        Parameters
        ----------
        Q : array (n, n)
        R : array (m, m), optional
        S : array (n, m), optional

        Returns
        -------
        array (N,)

        Examples
        --------
        >>> import numpy as np
        >>> from tstoolbox import TSModel, simulate
        >>> m = TSModel.from_vertices([[[-1.0]]], [[1.0]])
        >>> res = simulate(m, lambda t, x: 0 * x, [1.0], T=5.0)
        >>> round(float(res.cost([[1.0]])[0]), 5)        # ∫ e^{-2t} dt = (1 − e^{-10}) / 2
        0.49998
        """
        n, m = self.x.shape[2], self.u.shape[2]
        Qm = _weight(Q, (n, n), "Q")
        Rm = np.zeros((m, m)) if R is None else _weight(R, (m, m), "R")
        Sm = np.zeros((n, m)) if S is None else _weight(S, (n, m), "S")

        def q(x: np.ndarray, u: np.ndarray, w: np.ndarray | None) -> np.ndarray:
            return (np.einsum("...i,ij,...j->...", x, Qm, x) + np.einsum("...i,ij,...j->...", u, Rm, u)
                    + 2 * np.einsum("...i,ij,...j->...", x, Sm, u))

        return self._integral(q)

    def l2_gain(self, Cz: Any, Dzu: Any = None, Dzw: Any = None) -> np.ndarray:
        """Per run, the measured ``‖z‖₂ / ‖w‖₂`` on ``[0, T]`` for ``z = Cz x + Dzu u + Dzw w``.

        From rest (``x0 = 0``) this is a lower bound of the loop's L2 gain, so it must not
        exceed a certified H∞ bound γ while the run stays where the certificate holds
        (``left_validity``). Integrals by the trapezoid rule on the record grid (refine
        ``output_dt`` to check); NaN for runs that stopped or diverged.

        Returns
        -------
        array (N,)
        """
        if self.w is None:
            raise InvalidInputError("l2_gain needs a run with a disturbance (simulate(..., disturbance=w)).")
        n, m, q = self.x.shape[2], self.u.shape[2], self.w.shape[2]
        Czm = as_finite_array(Cz, "Cz", ndim=2)
        nz = Czm.shape[0]
        Czm = _weight(Czm, (nz, n), "Cz")
        Du = np.zeros((nz, m)) if Dzu is None else _weight(Dzu, (nz, m), "Dzu")
        Dw = np.zeros((nz, q)) if Dzw is None else _weight(Dzw, (nz, q), "Dzw")

        def zz(x: np.ndarray, u: np.ndarray, w: np.ndarray | None) -> np.ndarray:
            assert w is not None
            z = x @ Czm.T + u @ Du.T + w @ Dw.T
            return np.sum(z * z, axis=-1)

        def ww(x: np.ndarray, u: np.ndarray, w: np.ndarray | None) -> np.ndarray:
            assert w is not None
            return np.sum(w * w, axis=-1)

        wn = self._integral(ww)
        if np.any(wn <= 0):
            raise InvalidInputError("l2_gain: the disturbance is zero on [0, T] in some run (‖w‖₂ = 0).")
        return np.sqrt(self._integral(zz) / wn)

    def __post_init__(self) -> None:
        N = int(self.x.shape[0])
        for name, fill, dtype in (("left_validity", False, bool), ("validity_exit_time", np.nan, float),
                                  ("validity_exit_face", -1, int), ("validity_exit_state", -1, int)):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full(N, fill, dtype=dtype))

    @property
    def n_runs(self) -> int:
        """Number of trajectories N."""
        return int(self.x.shape[0])

    @property
    def stayed_in_box(self) -> np.ndarray:
        """Per trajectory: stayed in the premise box and finite the whole time, shape (N,)."""
        return ~self.left_box & ~self.diverged

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write this result to one ``.npz`` file (see [tstoolbox.save][tstoolbox.save]; read
        it back with [tstoolbox.load][tstoolbox.load])."""
        return save_result(self, path)

    @property
    def stayed_valid(self) -> np.ndarray:
        """Per trajectory: stayed in the validity region (if any), the premise box and finite."""
        assert self.left_validity is not None
        return self.stayed_in_box & ~self.left_validity

    def _state_label(self, j: int) -> str:
        v = self.validity
        if v is not None and v.names is not None and 0 <= j < len(v.names):
            return v.names[j]
        if self.state_names is not None and v is not None and v.n_states == len(self.state_names):
            return self.state_names[j]
        return f"x[{j}]"

    def _validity_text(self) -> str:
        """The validity region's repr, its states labelled as in the exit lines."""
        v = self.validity
        assert v is not None
        if v.names is not None:
            return repr(v)
        labels = [self._state_label(j) for j in range(v.n_states)]
        return repr(ValidityRegion(v.H, v.b, names=labels, _box=v._box))

    def _face_text(self, i: int) -> str:
        """``x1 ≤ 1.5`` (or ``row k of H x ≤ b``) for the face run ``i`` left through."""
        assert self.validity_exit_face is not None and self.validity_exit_state is not None
        v, k, j = self.validity, int(self.validity_exit_face[i]), int(self.validity_exit_state[i])
        if v is None or k < 0:
            return ""
        if j >= 0:
            bound = v.b[k] / v.H[k, j]
            op = "≤" if v.H[k, j] > 0 else "≥"
            return f"{self._state_label(j)} {op} {bound:g}"
        return f"half-space {k} of H x ≤ b"

    def summary(self, max_runs: int = 10) -> str:
        """Per-run exits from the validity region and the premise box, divergence, |ḣ|.

        Parameters
        ----------
        max_runs : int
            How many runs that left are listed one by one (the counts are always complete).

        Returns
        -------
        str
        """
        assert self.left_validity is not None and self.validity_exit_time is not None
        N = self.n_runs
        lines = [repr(self)]
        if self.validity is None:
            lines.append("validity region: none known (give the model a validity region, or "
                         "simulate(..., validity=...)); only the premise box was checked")
        else:
            lv = int(self.left_validity.sum())
            lines.append(f"validity region {self._validity_text()}: {lv}/{N} runs left it")
            for i in np.flatnonzero(self.left_validity)[:max_runs]:
                inbox = "" if self.left_box[i] else " (premises still in their box)"
                lines.append(f"  run {i}: left at t={self.validity_exit_time[i]:.4g} through "
                             f"{self._face_text(int(i))}{inbox}")
            if lv > max_runs:
                lines.append(f"  ... and {lv - max_runs} more")
        if self.observer_clipped is not None:
            nc = int((self.observer_clipped > 0).sum())
            lines.append(f"observer memberships clipped to the premise box: {nc}/{N} runs")
            for i in np.flatnonzero(self.observer_clipped)[:max_runs]:
                lines.append(f"  run {i}: at {int(self.observer_clipped[i])} of "
                             f"{len(self.t)} record times")
        lb = int(self.left_box.sum())
        lines.append(f"premise box: {lb}/{N} runs left it")
        for i in np.flatnonzero(self.left_box)[:max_runs]:
            lines.append(f"  run {i}: left at t={self.exit_time[i]:.4g}")
        if self.diverged.any():
            lines.append(f"diverged: runs {np.flatnonzero(self.diverged).tolist()[:max_runs]}")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        """Jupyter's rich display: the run's set-up and its exits in a table, then
        ``summary()`` (all text escaped).

        Examples
        --------
        >>> import numpy as np
        >>> from tstoolbox import simulate
        >>> res = simulate(lambda x, u: -x + u, lambda t, x: 0 * x, [[1.0]], T=1.0)
        >>> "<th" in res._repr_html_() and "premise box" in res._repr_html_()
        True
        """
        N = self.n_runs
        rows: list[tuple[str, object]] = [
            ("plant", self.plant), ("runs", N), ("duration", f"T = {self.t[-1]:g} s"),
            ("feedback", "continuous" if self.dt is None else f"sampled, dt = {self.dt:g} s"),
            ("integration", f"{self.method}, {self.n_sub} steps per interval"),
        ]
        if self.state_names is not None:
            rows.append(("states", ", ".join(self.state_names)))
        if self.input_names is not None:
            rows.append(("inputs", ", ".join(self.input_names)))
        if self.validity is None:
            rows.append(("validity region", "none known (only the premise box was checked)"))
        elif self.left_validity is not None:
            rows.append(("left the validity region", f"{int(self.left_validity.sum())}/{N}"))
        rows.append(("left the premise box", f"{int(self.left_box.sum())}/{N}"))
        rows.append(("diverged", f"{int(self.diverged.sum())}/{N}"))
        if self.saturated is not None:
            rows.append(("saturated", f"{int(self.saturated.sum())}/{N}"))
        if self.hdot_max is not None:
            rows.append(("max |dh/dt| in the box", f"{float(self.hdot_max.max()):.3g} 1/s"))
        return html_card("SimulationResult", rows, text=self.summary())

    def __repr__(self) -> str:
        kind = "continuous feedback" if self.dt is None else f"sampled at dt={self.dt:g}"
        left = int(self.left_box.sum())
        out = f"{left}/{self.n_runs} left the premise box"
        if left:
            out += f" (first at t={np.nanmin(self.exit_time):.4g})"
        if self.validity is not None and self.left_validity is not None:
            lv = int(self.left_validity.sum())
            out = f"{lv}/{self.n_runs} left the validity region, " + out
        div = f", {int(self.diverged.sum())} diverged" if self.diverged.any() else ""
        hd = ""
        if self.hdot_max is not None:
            hd = f", max|hdot|={float(self.hdot_max.max()):.3g}/s"
        return (
            f"SimulationResult(plant={self.plant!r}, N={self.n_runs}, T={self.t[-1]:g}, {kind}, "
            f"method={self.method!r}, {out}{div}{hd})"
        )


def _weight(M: Any, shape: tuple[int, int], name: str) -> np.ndarray:
    W = as_finite_array(M, name, ndim=2)
    if W.shape != shape:
        raise InvalidInputError(f"{name} must have shape {shape}; received {W.shape}.")
    return W


# --------------------------------------------------------------------------- internals
class _Box:
    """The tracked premise box: premise values of plant states, bounds, memberships."""

    def __init__(
        self,
        parts: list[tuple[Callable[[np.ndarray], np.ndarray], np.ndarray, tuple[str, ...]]],
        memberships: Callable[[np.ndarray], np.ndarray] | None,
        tol: float,
    ) -> None:
        self.parts = parts
        self.bounds = (
            np.concatenate([b for _, b, _ in parts]) if parts else np.zeros((0, 2))
        )
        self.names = tuple(n for _, _, ns in parts for n in ns)
        self.memberships_of = memberships
        width = self.bounds[:, 1] - self.bounds[:, 0]
        self.lo = self.bounds[:, 0] - tol * width
        self.hi = self.bounds[:, 1] + tol * width

    @property
    def p(self) -> int:
        return int(self.bounds.shape[0])

    def premises(self, x: np.ndarray) -> np.ndarray:
        if not self.parts:
            return np.zeros((x.shape[0], 0))
        return np.concatenate([fn(x) for fn, _, _ in self.parts], axis=-1)

    def inside(self, z: np.ndarray) -> np.ndarray:
        return np.all((z >= self.lo) & (z <= self.hi), axis=-1)


class _ValidityCheck:
    """The validity region ``{x : H x ≤ b}`` checked on (a selection of) the plant state."""

    def __init__(self, region: ValidityRegion, select: Callable[[np.ndarray], np.ndarray],
                 tol: float = 1e-9) -> None:
        self.region, self.select = region, select
        self.H, self.b = region.H, region.b
        self.lim = region.b * (1.0 + tol)  # relative to b: scale-invariant
        nz = self.H != 0
        one = nz.sum(axis=1) == 1
        self.component = np.where(one, np.argmax(nz, axis=1), -1)

    def check(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per run: outside (bool; False for non-finite rows) and the most violated face."""
        with np.errstate(invalid="ignore"):
            s = self.select(x) @ self.H.T
            out = np.any(s > self.lim, axis=1)
            face = np.argmax(np.nan_to_num((s - self.b) / self.b, nan=-np.inf), axis=1)
        return out, face


def _finite_rows(x: np.ndarray) -> np.ndarray:
    if np.isfinite(np.sum(x)):  # fast path: one reduction
        return np.ones(x.shape[0], dtype=bool)
    return np.all(np.isfinite(x), axis=-1)


def _safe(fn: Callable[[np.ndarray], np.ndarray], x: np.ndarray) -> np.ndarray:
    """Evaluate a row-wise function on rows that are finite; NaN for the others."""
    ok = _finite_rows(x)
    if ok.all():
        return fn(x)
    out = fn(np.where(ok[:, None], x, 0.0))
    return np.where(ok.reshape(ok.shape + (1,) * (out.ndim - 1)), out, np.nan)


def _plant_premises(model: TSModel) -> Callable[[np.ndarray], np.ndarray]:
    """The premises of a TS plant from its state ``x`` (N, n [+ n_extra]): the states propagated
    alongside (``extra_states``) are the premises' exogenous signal ``e`` (the pendubot's
    heading), ``func(x[:, :n], x[:, n:])``."""
    n = model.n_states
    xo = _operating_point(model)[0]

    def z_of(x: np.ndarray) -> np.ndarray:
        return model.premise_values(x[:, :n] - xo, x[:, n:] if x.shape[1] > n else None)

    return z_of


def _plant_memberships(model: TSModel) -> Callable[[np.ndarray], np.ndarray]:
    """``h(z(x))`` of a TS plant (membership formula extended beyond the box), rows of ``x``."""
    if model.premises is None:
        return lambda x: np.ones((x.shape[0], 1))
    h_kernel, z_of = _membership_kernel(model), _plant_premises(model)
    return lambda x: h_kernel(z_of(x))


def _ts_step(model: TSModel) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Vectorized ``Σ h_i(z(x)) (A_i x + B_i u)`` (the continuous right-hand side or the
    discrete update) with the membership formula extended beyond the box: the exit is flagged
    by the tracker, not here. ``x`` may hold the states propagated alongside after the model's
    (they reach the premises as ``e``, `_plant_premises`)."""
    _require_premise_funcs(model, "plant")
    A_apply, B_apply = _blend_apply(model.A), _blend_apply(model.B)
    h_of = _plant_memberships(model)
    n = model.n_states
    xo, uo = _operating_point(model)
    a = np.zeros(n) if model.offset is None else model.offset

    def step(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        # in the original units: the model's states and inputs are x - x*, u - u* (issue 28)
        h = _safe(h_of, x)
        d = A_apply(h, x[:, :n] - xo) + B_apply(h, u - uo) + a
        return d + xo if model.is_discrete else d

    return step


def _require_premise_funcs(model: TSModel, what: str) -> None:
    if model.premises is None:
        if model.n_vertices > 1:
            raise InvalidInputError(
                f"the {what} TSModel has r = {model.n_vertices} vertices but no premises, so its "
                "memberships are undefined; build it with sector_nonlinearity()."
            )
        return
    missing = [p.name for p in model.premises if p.func is None]
    if missing:
        raise InvalidInputError(
            f"the {what} TSModel's premises {missing} have no func, so the simulation cannot "
            "compute them from the state: give Premise(..., func=lambda x, e: ...)."
        )


def _held(u_k: np.ndarray, tk: float, actuator: Actuator | None, n: int) -> InputFn:
    """The plant input over one sample: the held command, or what the actuator makes of it
    (given the plant state, the first ``n`` entries of the loop state)."""
    if actuator is None:
        return lambda t, x: u_k
    return lambda t, x: np.asarray(actuator(u_k, t - tk, x[:, :n]), dtype=float)


def _rk4_step(
    f: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
    x: np.ndarray,
    t: float,
    h: float,
    inp: InputFn,
) -> np.ndarray:
    k1 = f(t, x, inp(t, x))
    x1 = x + (0.5 * h) * k1
    k2 = f(t + 0.5 * h, x1, inp(t + 0.5 * h, x1))
    x2 = x + (0.5 * h) * k2
    k3 = f(t + 0.5 * h, x2, inp(t + 0.5 * h, x2))
    x3 = x + h * k3
    k4 = f(t + h, x3, inp(t + h, x3))
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _ivp_step(
    f: Callable[[float, np.ndarray, np.ndarray, np.ndarray], np.ndarray],
    x: np.ndarray,
    active: np.ndarray,
    t: float,
    h: float,
    inp: InputFn,
    rtol: float,
    atol: float,
) -> np.ndarray:
    """One solve_ivp call on the active runs only (stacked as one ODE), so that stopped or
    diverging runs neither shrink the common step nor make the call fail for the others.
    The input function still sees every run (the law's contract); the plant sees the active
    ones."""
    from scipy.integrate import solve_ivp

    idx = np.flatnonzero(active)
    if idx.size == 0:
        return x
    sub = (idx.size, x.shape[1])
    full = x.copy()

    def fun(tt: float, flat: np.ndarray) -> np.ndarray:
        xs = flat.reshape(sub)
        full[idx] = xs
        u = np.asarray(inp(tt, full), dtype=float)[idx]
        return np.asarray(f(tt, xs, u, idx), dtype=float).reshape(-1)

    sol = solve_ivp(fun, (t, t + h), x[idx].reshape(-1), rtol=rtol, atol=atol)
    out = x.copy()
    if sol.status >= 0:
        out[idx] = sol.y[:, -1].reshape(sub)
    elif idx.size == 1:
        out[idx] = np.nan  # this run's integration failed (it is flagged as diverged)
    else:  # one run (blowing up) failed the whole batch: redo the runs one by one
        for i in idx:
            one = np.zeros_like(active)
            one[i] = True
            out[i] = _ivp_step(f, x, one, t, h, inp, rtol, atol)[i]
    return out


def _interval(T: Any, step: float, what: str) -> int:
    T = as_positive_scalar(T, "T")
    k = round(T / step)
    if k < 1 or abs(k * step - T) > 1e-9 * T:
        raise InvalidInputError(
            f"T = {T:g} must be a positive whole multiple of {what} = {step:g} "
            f"(T / {what} = {T / step:.6g})."
        )
    return int(k)


# --------------------------------------------------------------------------- simulate
def _design_alone(plant: Any, controller: Any, x0: Any, T: Any) -> tuple[Any, Any, Any, Any]:
    """``simulate(design, x0, T)`` → ``(design.model, PDCController(design.model, design), x0,
    T)``; any other call as given."""
    if isinstance(plant, TSModel) or callable(plant) or not hasattr(plant, "K"):
        if controller is None:
            raise InvalidInputError(
                f"simulate needs a controller for the plant {type(plant).__name__}: "
                "simulate(plant, controller, x0, T); only a design result (which knows its "
                "model) may come alone, simulate(design, x0, T).")
        return plant, controller, x0, T
    design = plant
    if controller is not None:  # simulate(design, x0, T) or (design, x0, T=...): shift by one
        if x0 is not None and T is not None:
            raise InvalidInputError(
                "simulate(design, x0, T) takes the design alone (its model is the plant and its "
                "gains the controller); received a fourth positional argument: pass "
                "simulate(design, x0, T) or simulate(plant, controller, x0, T).")
        x0, T = controller, (x0 if T is None else T)
    model = getattr(design, "model", None)
    law = getattr(design, "law_model", None)  # a descriptor design: the TS model of its law
    if isinstance(model, TSDescriptorModel) and isinstance(law, TSModel):
        # E(v) x' = A(h) x + B(h) u under u = Σ_j Σ_k h_j v_k K_jk x, the PDC law of law_model
        return model, PDCController(law, design), x0, T
    if not isinstance(model, TSModel):
        if hasattr(type(design), "law_model"):
            raise InvalidInputError(
                f"the {type(design).__name__} does not know its model (loaded from a file that "
                "could not store its premise functions, or built by hand): pass the descriptor "
                "model it was made on and its law, simulate(model, "
                "PDCController(model.law_model(), design), x0, T).")
        raise InvalidInputError(
            f"the {type(design).__name__} does not know its model (loaded from a file that could "
            "not store its premise functions, or built by hand): pass the plant and the "
            "controller, simulate(model, PDCController(model, design), x0, T).")
    if getattr(design, "L", None) is not None:
        raise InvalidInputError(
            f"the {type(design).__name__} is an observer-based loop, whose controller needs the "
            "measured premises z = premise_fn(y): pass simulate(design.model, "
            "ObserverController(design, premise_fn=...), x0, T) (the measurement is the "
            "observer's C).")
    return model, PDCController(model, design), x0, T


def simulate(
    plant: Callable[[np.ndarray, np.ndarray], Any] | TSModel | Any,
    controller: PDCController | ObserverController | Law | Any = None,
    x0: Any = None,
    T: float | None = None,
    *,
    dt: float | None = None,
    output_dt: float | None = None,
    n_sub: int | None = None,
    method: str = "rk4",
    discrete: bool = False,
    actuator: Actuator | None = None,
    on_exit: str = "stop",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    progress: Callable[[int, int], None] | None = None,
    validity: Any = None,
    disturbance: Any = None,
    Bw: Any = None,
    reference: Any = None,
    measurement: Any = None,
    noise: Any = None,
    seed: Any = 0,
    delay: Any = None,
    saturation: Any = None,
    extra_states: Any = None,
) -> SimulationResult:
    """Simulate the closed loop of ``plant`` and ``controller`` from one or many initial states.

    ``simulate(design, x0, T, ...)`` (or ``x0=``, ``T=``) takes a state-feedback design alone:
    the plant is the TS model the design was made on (``design.model``) and the controller
    ``PDCController(design.model, design)``; a descriptor design, its TSDescriptorModel under
    ``PDCController(design.law_model, design)``.

    Parameters
    ----------
    plant : callable, TSModel, TSDescriptorModel or a design result
        ``f(x, u) -> x'`` for a nonlinear continuous-time plant, vectorized over the leading
        axis (``x`` of shape (N, n), ``u`` of shape (N, m), result (N, n)), or a discrete map
        ``f(x[k], u[k]) -> x[k+1]`` with ``discrete=True``; or a TSModel,
        continuous (``x' = Σ h_i (A_i x + B_i u)``) or discrete, whose premises are computed
        from the state by each premise's ``func``; or a
        [TSDescriptorModel][tstoolbox.TSDescriptorModel]: ``x' = E(v)⁻¹ (A(h) x + B(h) u
        [+ Bw(h) w])``, one batched linear solve per evaluation.
    controller : PDCController, ObserverController or callable (omitted for a design alone)
        A [PDCController][tstoolbox.PDCController] measures the plant state (all of it, or the
        entries its ``state_index`` names), or ``measurement``; a discrete one is sampled at its
        model's ``dt``. An [ObserverController][tstoolbox.ObserverController] measures
        ``measurement`` (default its design's ``C``) and estimates the state (``xhat``).
        Any other law is called as ``law(t, x) -> u`` with ``x`` of shape (N, n) (every run,
        including stopped ones, whose rows are frozen and ignored) and is sampled at ``dt`` if
        given, else evaluated in continuous time. A sampled law is called exactly once per
        sample, in order, so it may keep state (a computation delay, measurement noise).
    x0 : array (n,) or (N, n)
        Initial plant states.
    T : float
        Duration [s]; a whole multiple of the sample time (or of ``output_dt``).
    dt : float, optional
        Sample time of the controller (zero-order hold). Defaults to the discrete controller's
        or discrete plant's ``dt``; a continuous controller given ``dt`` is *emulated* (sampled
        and held). A ``dt`` that contradicts the controller's or the plant's is refused.
    output_dt : float, optional
        Record interval of a continuous-feedback loop (default ``T / 1000``). Sampled loops
        record at the samples.
    n_sub : int, optional
        Integration steps per record interval (default 10 for RK4, 1 for solve_ivp): RK4 steps
        of ``dt / n_sub``, and the resolution of the premise-box check and of ``hdot_max``.
        Halve the step to check the accuracy.
    method : {"rk4", "solve_ivp"}
        Fixed-step RK4 vectorized over the batch (each run independent of the others; cost
        and check resolution fixed by ``n_sub``), or ``scipy.integrate.solve_ivp`` (RK45,
        ``rtol``, ``atol``: accuracy controlled) on the active runs stacked as one ODE,
        restarted at every step; a run that makes the call fail is redone alone. Which is
        faster depends on the plant: see docs/performance.md, "Closed-loop simulation".
    discrete : bool
        The callable ``plant`` is a discrete map ``f(x[k], u[k]) -> x[k+1]`` at the sample time
        (a TSModel says this itself through its ``dt``).
    actuator : callable, optional
        ``actuator(u, s, x) -> applied input``: what the plant receives at time ``s`` after the
        sample, given the held command ``u`` (N, m) and the plant state ``x`` (an inner loop or
        actuator model; sampled loops with a continuous plant only). Default: ``u`` itself.
    on_exit : {"stop", "continue", "raise"}
        What a trajectory that leaves the premise box does: stop there (NaN afterwards; its
        guarantee is gone), continue (the membership formula is extended beyond the box; the
        exit is still reported), or raise [OutOfBoundsError][tstoolbox.OutOfBoundsError].
    rtol, atol : float
        Tolerances of ``solve_ivp``.
    progress : callable(k, K), optional
        Called after every record interval.
    validity : ValidityRegion or array (n, 2), optional
        The region of the plant state the runs are checked against (a box of ``(lo, hi)``
        rows, or a [ValidityRegion][tstoolbox.ValidityRegion]). Default: the TS plant's
        ``validity``, else the PDC controller's model's (on the states it measures). Exits are
        reported per run (``left_validity``, ``validity_exit_time``, the face and state
        component); they do not stop a run (``on_exit`` is about the premise box).
    disturbance : callable or array, optional
        Exogenous input ``w``: ``w(t) -> (q,)`` or ``(N, q)``, or samples ``(K, q)`` /
        ``(N, K, q)`` held on the record intervals. A callable plant is then called as
        ``f(x, u, w)``; a TS plant adds ``Σ h_i Bw_i w`` (``Bw`` (n, q) or (r, n, q)).
    reference : callable or array, optional
        ``r(t)`` (or samples) subtracted from the measurement: a PDC controller's gains act on
        ``y − r`` (memberships still from ``y``), a callable law is called as ``law(t, y − r)``.
    measurement : array (p, n) or callable, optional
        What the controller measures: ``y = C x`` or ``measurement(x)`` (default: the state).
        An [ObserverController][tstoolbox.ObserverController] defaults to its design's ``C``.
    noise, seed : float or array (p,) or SensorNoise; int
        Gaussian sensor noise of that standard deviation on every sample of ``y`` (sampled
        loops), from ``numpy.random.default_rng(seed)``.
    delay : float or Delay, optional
        Input delay in samples, whole or fractional ([tstoolbox.closed_loop.blocks.Delay][]; sampled loops;
        a fractional delay needs ``fraction · n_sub`` whole).
    saturation : float, (lo, hi) or Saturation, optional
        Actuator limits on the applied input (after the delay; ``saturated`` says which runs hit
        them).
    extra_states : callable, optional
        ``g(x, u) -> (N, n_extra)``: states propagated alongside a TS plant (``x0`` holds the
        model's ``n`` states, then these): their derivatives, or their next values for a
        discrete plant. The controller sees them all (``state_index``), and the plant's premises
        get them as the exogenous signal, ``func(x[:, :n], x[:, n:])`` (the pendubot's heading
        θ3).

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import PDCController, Premise, TSModel, discretize, simulate
    >>> z = Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    >>> A = np.array([[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]]])
    >>> model = TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[z])
    >>> pdc = PDCController(discretize(model, 0.05), [[[-1.0, -2.0]], [[-3.0, -2.0]]])
    >>> res = simulate(model, pdc, [[0.5, 0.0], [0.9, 2.0]], T=10.0)   # a ZOH loop at 50 ms
    >>> res.x.shape, res.left_box.tolist(), res.exit_time.round(3).tolist()
    ((2, 201, 2), [False, True], [nan, 0.055])
    >>> bool(np.abs(res.x[0, -1]).max() < 1e-3)          # the other one stopped at its exit
    True
    """
    plant, controller, x0, T = _design_alone(plant, controller, x0, T)
    if x0 is None or T is None:
        raise InvalidInputError(
            f"simulate needs {'x0 and T' if x0 is None else 'T'}: simulate(plant, controller, "
            "x0, T) or, for a design that knows its model, simulate(design, x0, T).")
    return _simulate(
        plant, controller, x0, T, dt=dt, output_dt=output_dt, n_sub=n_sub, method=method,
        discrete=discrete, actuator=actuator, on_exit=on_exit, rtol=rtol, atol=atol,
        progress=progress, validity=validity, disturbance=disturbance, Bw=Bw, reference=reference,
        measurement=measurement, noise=noise, seed=seed, delay=delay, saturation=saturation,
        extra_states=extra_states)


def _simulate(plant: Any, controller: Any, x0: Any, T: Any, *, dt: Any, output_dt: Any,
              n_sub: Any, method: str, discrete: Any, actuator: Any, on_exit: str, rtol: Any,
              atol: Any, progress: Any, validity: Any, disturbance: Any, Bw: Any, reference: Any,
              measurement: Any, noise: Any, seed: Any, delay: Any, saturation: Any,
              extra_states: Any) -> SimulationResult:
    """The stages of [simulate][tstoolbox.simulate]."""
    if method not in _METHODS:
        raise InvalidInputError(f"method must be one of {list(_METHODS)}; received {method!r}.")
    if on_exit not in _ON_EXIT:
        raise InvalidInputError(f"on_exit must be one of {list(_ON_EXIT)}; received {on_exit!r}.")
    rtol = as_positive_scalar(rtol, "rtol")
    atol = as_positive_scalar(atol, "atol")
    kind, rhs = _plant_rhs(plant, discrete, disturbance is not None, Bw, extra_states)
    if isinstance(plant, TSDescriptorModel):  # its premises, validity, sizes and names
        plant = plant.law_model()
    X0 = _initial_states(x0, plant, extra_states)
    N, n = X0.shape
    observer = controller if isinstance(controller, ObserverController) else None
    if observer is not None:
        if reference is not None:
            raise InvalidInputError("reference is not supported with an ObserverController.")
        measurement = _wiring.observer_model_checks(observer, n, measurement, plant)
    meas = _wiring.as_measurement(measurement, n)
    p = n if meas is None else _probe_measurement(meas, X0)
    if observer is None:
        pdc, law, pdc_premises, policy = _controller_law(controller, p, X0.shape)
    else:
        pdc, law, pdc_premises, policy = None, None, None, None
        if observer.n_outputs != p:
            raise InvalidInputError(
                f"the ObserverController's observer measures p = {observer.n_outputs} outputs; "
                f"measurement gives {p}.")
    clock = _clock(plant, kind, pdc or observer, dt, T, output_dt, n_sub, method, actuator)
    wiring = _wire(rhs, N, n, disturbance, reference, noise, seed, delay, saturation, clock)
    wiring.law, wiring.meas = law, meas
    if observer is not None:
        wiring.observer, wiring.obs_kernels = observer, observer._kernels()
    box = _tracked_box(pdc, pdc_premises, plant, meas, observer, n)
    S0 = wiring.initial(X0)
    u0 = _trial_call(plant, wiring, S0, actuator, clock)
    if policy is not None:
        policy.reset()  # the trial call is not an evaluation of the run
    if wiring.sat is not None:
        wiring.sat.check(u0.shape[1])
    if wiring.delay is not None:
        wiring.delay.reset(N, u0.shape[1])
    loop = _Loop(box, S0, u0.shape[1], clock, on_exit, n)
    loop.validity = _tracked_validity(validity, plant, pdc, n, meas, observer)
    loop.run(wiring, u0, method, actuator, rtol, atol, progress)
    return SimulationResult(
        t=loop.t_rec,
        x=loop.xs[:, :, :n],
        u=loop.us,
        premises=loop.zs,
        premise_names=box.names,
        bounds=box.bounds,
        left_box=~np.isnan(loop.exit_time),
        exit_time=loop.exit_time,
        hdot_max=loop.hmax,
        diverged=loop.diverged,
        dt=clock.Ts,
        plant=kind,
        method="discrete" if clock.is_map else method,
        n_sub=clock.n_sub,
        on_exit=on_exit,
        **_validity_fields(loop),
        **_signal_fields(loop, wiring, clock),
        **_names(plant, pdc, observer, n, meas),
        controller_outside=_outside_counts(policy, N),
    )


def _outside_counts(policy: Any, N: int) -> np.ndarray | None:
    """The per-run counts of a PDC controller's ``outside`` policy (None for "raise")."""
    if policy is None or policy.pdc.outside == "raise":
        return None
    return np.zeros(N, dtype=np.int64) if policy.rows is None else policy.rows.copy()


def _names(plant: Any, pdc: PDCController | None, observer: ObserverController | None, n: int,
           meas: Any) -> dict[str, Any]:
    """State and input names of the plant state from the models that name them."""
    names: list[str | None] = [None] * n
    inputs = None
    models: list[tuple[TSModel, list[int]]] = []
    if isinstance(plant, TSModel):
        models.append((plant, list(range(plant.n_states))))
    if pdc is not None and meas is None:
        models.append((pdc.model, list(range(n)) if pdc.state_index is None else list(pdc.state_index)))
    if observer is not None and observer.n_states == n:
        models.append((observer.model, list(range(n))))
    for model, where in models:
        if model.state_names is not None and len(where) == model.n_states:
            for j, nm in zip(where, model.state_names, strict=True):
                names[j] = names[j] or nm
        inputs = inputs or model.input_names
    if all(nm is None for nm in names):
        return {"state_names": None, "input_names": inputs}
    return {"state_names": tuple(nm or f"x[{j}]" for j, nm in enumerate(names)),
            "input_names": inputs}


def _probe_measurement(meas: Callable[[np.ndarray], np.ndarray], X0: np.ndarray) -> int:
    """The number of measured signals, with the shape of ``measurement(x)`` checked."""
    y0 = meas(X0)
    if y0.ndim != 2 or y0.shape[0] != X0.shape[0]:
        raise InvalidInputError(
            f"measurement must map x of shape {X0.shape} to y of shape (N, p) = ({X0.shape[0]}, p); "
            f"received shape {y0.shape}.")
    return int(y0.shape[1])


def _wire(rhs: Callable[..., Any], N: int, n: int, disturbance: Any, reference: Any, noise: Any,
          seed: Any, delay: Any, saturation: Any, clock: _Clock) -> _wiring.Wiring:
    """The loop's signals, with what only a sampled loop can have refused otherwise."""
    t_rec = np.arange(clock.K + 1) * clock.step
    wiring = _wiring.Wiring(n, N, rhs, disturbance is not None)
    if disturbance is not None:
        wiring.w_of, wiring.w_held, _ = _wiring.as_signal(disturbance, "disturbance", N, t_rec)
    if reference is not None:
        wiring.ref, _, _ = _wiring.as_signal(reference, "reference", N, t_rec)
    wiring.noise = _wiring.as_noise(noise, seed)
    wiring.delay = _wiring.as_delay(delay)
    wiring.sat = _wiring.as_saturation(saturation)
    for what, v in (("noise", wiring.noise), ("delay", wiring.delay)):
        if v is not None and not clock.sampled:
            raise InvalidInputError(
                f"{what} needs a sampled loop (a discrete controller or dt=): it acts once per "
                "sample.")
    d = wiring.delay
    if d is not None and d.fraction:
        if clock.is_map:
            raise InvalidInputError(
                f"a discrete plant takes whole-sample delays only; received {d.samples:g} samples.")
        j = d.fraction * clock.n_sub
        if abs(j - round(j)) > 1e-9 * clock.n_sub:
            raise InvalidInputError(
                f"a delay of {d.samples:g} samples switches the input at {d.fraction:g} of a "
                f"sample: choose n_sub so that {d.fraction:g} · n_sub is a whole number "
                f"(received n_sub = {clock.n_sub}).")
    if wiring.noise is not None:
        wiring.noise.reset()
    return wiring


def _signal_fields(loop: _Loop, wiring: _wiring.Wiring, clock: _Clock) -> dict[str, Any]:
    """The records of the exogenous signals, measurements, applied input and estimate."""
    K = clock.K
    stopped = np.isnan(loop.us[:, :, :1])
    out: dict[str, Any] = {"u_applied": loop.ua, "u_final": loop.u_end,
                           "saturated": wiring.saturated if wiring.sat is not None else None}
    if wiring.w_of is not None:
        w = np.stack([np.array(wiring.w_of(t, min(k, K - 1)), dtype=float)
                      for k, t in enumerate(loop.t_rec)], axis=1)
        out["w"], out["w_held"] = w, wiring.w_held
    if wiring.ys:
        y = np.stack(wiring.ys[:K], axis=1)
        out["y"] = np.where(stopped, np.nan, y)
    if wiring.continuous_observer:
        out["xhat"] = loop.xs[:, :, wiring.n:]
    elif wiring.observer is not None and wiring.xhats:
        assert wiring.xhat_disc is not None
        xh = np.stack([*wiring.xhats[:K], wiring.xhat_disc], axis=1)
        mask = np.isnan(loop.xs[:, :, :1])
        out["xhat"] = np.where(mask, np.nan, xh)
    if wiring.observer is not None and "xhat" in out:
        out["observer_clipped"] = _clipped_counts(wiring, loop.xs[:, :, : wiring.n], out["xhat"])
    return out


def _clipped_counts(wiring: _wiring.Wiring, x: np.ndarray, xhat: np.ndarray) -> np.ndarray:
    """Per run, the record times at which the observer's premises were outside their bounds
    (and clipped): measured ones from the noiseless measurement of the recorded state."""
    obs = wiring.observer
    assert obs is not None
    N, K1 = x.shape[:2]
    ok = np.all(np.isfinite(x), axis=2) & np.all(np.isfinite(xhat), axis=2)
    counts = np.zeros(N, dtype=int)
    if obs.model.n_vertices == 1 or not ok.any():
        return counts
    xs, xh = x[ok], xhat[ok]
    y = xs if wiring.meas is None else wiring.meas(xs)
    with np.errstate(all="ignore"):
        z = obs.premise_values(y, xh)
    assert z is not None
    lo, hi = _premise_box(obs.model)
    tol = 1e-9 * (hi - lo)
    out = np.any((z < lo - tol) | (z > hi + tol) | ~np.isfinite(z), axis=1)
    flags = np.zeros((N, K1), dtype=bool)
    flags[ok] = out
    return flags.sum(axis=1)


def _validity_fields(loop: _Loop) -> dict[str, Any]:
    """The validity entries of the result from the loop's records."""
    vc = loop.validity
    face = loop.v_face
    state = np.where(face >= 0, vc.component[np.maximum(face, 0)], -1) if vc is not None else face
    return {
        "validity": None if vc is None else vc.region,
        "left_validity": ~np.isnan(loop.v_exit_time),
        "validity_exit_time": loop.v_exit_time,
        "validity_exit_face": face,
        "validity_exit_state": state,
    }


def _tracked_validity(
    validity: Any, plant: Any, pdc: PDCController | None, n: int,
    meas: Callable[[np.ndarray], np.ndarray] | None = None,
    observer: ObserverController | None = None,
) -> _ValidityCheck | None:
    """The validity region to check: the argument, the TS plant's, or the controller model's."""
    if validity is not None:
        if not isinstance(validity, ValidityRegion):
            try:
                validity = as_validity(validity, n)
            except InvalidInputError as exc:
                raise InvalidInputError(f"validity: {exc}") from None
        if validity.n_states != n:
            raise InvalidInputError(
                f"validity must describe the plant's n = {n} states; it has {validity.n_states}.")
        return _ValidityCheck(validity, lambda x: x)
    if isinstance(plant, TSModel) and plant.validity is not None:
        nts, xo = plant.n_states, _operating_point(plant)[0]
        return _ValidityCheck(plant.validity, lambda x: x[:, :nts] - xo)
    if pdc is not None and pdc.model.validity is not None:
        if meas is None:
            return _ValidityCheck(pdc.model.validity, pdc._states)
        mfn = meas
        return _ValidityCheck(pdc.model.validity, lambda x: pdc._states(mfn(x)))
    if observer is not None and observer.model.validity is not None and observer.n_states == n:
        return _ValidityCheck(observer.model.validity, lambda x: x)
    return None


def _plant_rhs(
    plant: Any, discrete: Any, has_w: bool, Bw: Any, extra_states: Any
) -> tuple[str, Callable[..., Any]]:
    """The plant's kind and its right-hand side (or update map) ``rhs(x, u)``, or
    ``rhs(x, u, w)`` with a disturbance."""
    if not isinstance(discrete, bool):
        raise InvalidInputError(f"discrete must be True or False; received {discrete!r}.")
    if Bw is not None and not isinstance(plant, TSModel | TSDescriptorModel):
        raise InvalidInputError("Bw is for a TS plant; a callable plant takes w itself, f(x, u, w).")
    if extra_states is not None and not (isinstance(plant, TSModel) and callable(extra_states)):
        raise InvalidInputError(
            "extra_states must be a callable g(x, u) -> (N, n_extra) and is for a TS plant (a "
            "callable plant propagates any state itself).")
    if isinstance(plant, TSDescriptorModel):
        if discrete:
            raise InvalidInputError(
                "discrete=True, but the descriptor plant E(v) x' = A(h) x + B(h) u is "
                "continuous; leave discrete unset.")
        return "ts-descriptor", _descriptor_rhs(plant, has_w, Bw)
    if isinstance(plant, TSModel):
        if discrete and not plant.is_discrete:
            raise InvalidInputError(
                "discrete=True, but the TS plant is continuous (dt is None); a TSModel says "
                "itself whether it is discrete: discretize it, or leave discrete unset."
            )
        kind = "ts-discrete" if plant.is_discrete else "ts"
        return kind, _ts_rhs(plant, has_w, Bw, extra_states)
    if callable(plant):
        return ("discrete" if discrete else "nonlinear"), plant
    raise InvalidInputError(
        "plant must be a callable f(x, u) -> dx/dt (vectorized over the first axis) or a "
        f"tstoolbox.TSModel; received {type(plant).__name__}."
    )


def _ts_rhs(model: TSModel, has_w: bool, Bw: Any, extra: Any) -> Callable[..., Any]:
    """The TS plant's ``Σ h_i (A_i x + B_i u) [+ Σ h_i Bw_i w]`` on its first n states, and
    ``extra(x, u)`` for the states propagated alongside."""
    step = _ts_step(model)
    n, r = model.n_states, model.n_vertices
    if has_w and Bw is None:
        raise InvalidInputError(
            "a disturbance on a TS plant needs Bw (n, q) or (r, n, q): how w enters x' (or x[k+1]).")
    bw_apply = _disturbance_gain(Bw, has_w, r, n)
    h_of = _plant_memberships(model)

    def rhs(x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        d = step(x, u)
        if w is not None and bw_apply is not None:
            d = d + bw_apply(_safe(h_of, x), np.asarray(w, dtype=float))
        if extra is None:
            return d
        return np.hstack([d, np.asarray(extra(x, u), dtype=float).reshape(x.shape[0], -1)])

    return rhs


def _disturbance_gain(Bw: Any, has_w: bool, r: int, n: int
                      ) -> Callable[[np.ndarray, np.ndarray], np.ndarray] | None:
    """``(h, w) -> Σ h_i Bw_i w`` of a TS plant's ``Bw`` (None without one), checked."""
    if Bw is None:
        return None
    if not has_w:
        raise InvalidInputError("Bw given without a disturbance (disturbance=w).")
    B = as_finite_array(Bw, "Bw", ndim=(2, 3))
    B = np.broadcast_to(B, (r, *B.shape)) if B.ndim == 2 else B
    if B.shape[:2] != (r, n):
        raise InvalidInputError(f"Bw must have shape (n, q) or (r, n, q) = ({r}, {n}, q); "
                                f"received {np.shape(Bw)}.")
    return _blend_apply(np.ascontiguousarray(B))


def _descriptor_rhs(model: TSDescriptorModel, has_w: bool, Bw: Any) -> Callable[..., Any]:
    """``x' = E(v)⁻¹ (A(h) x + B(h) u [+ Bw(h) w])`` of a descriptor plant, vectorized: one
    batched linear solve per evaluation (LAPACK ``gesv``), ``E`` never inverted. ``h`` and
    ``v`` are the memberships of ``premises`` and ``e_premises``, the formula extended beyond
    the box as for a TS plant (the exit is flagged by the tracker, not here); a run whose
    ``E(v)`` is singular there gets NaN (it is flagged as diverged). Where the premises are in
    their bounds ``E(v)`` is proven nonsingular (``model.invertibility``)."""
    n, r = model.n_states, model.n_vertices
    if has_w and Bw is None:
        raise InvalidInputError(
            "a disturbance on a descriptor plant needs Bw (n, q) or (r, n, q): how w enters "
            "E(v) x' = A(h) x + B(h) u + Bw(h) w.")
    bw_apply = _disturbance_gain(Bw, has_w, r, n)
    law = model.law_model()
    _require_premise_funcs(law, "plant")
    z_of, p = _plant_premises(law), len(model.premises or ())
    h_kernel = _membership_kernel(model.rhs)
    left = TSModel(model.E, np.zeros((*model.E.shape[:2], 0)),
                   premises=None if model.e_premises is None else tuple(model.e_premises))
    v_kernel = _membership_kernel(left)
    A_apply, B_apply = _blend_apply(model.A), _blend_apply(model.B)
    E_flat = model.E.reshape(model.E.shape[0], n * n)

    def field(x: np.ndarray, u: np.ndarray, w: np.ndarray | None) -> np.ndarray:
        z = z_of(x) if law.premises else x[:, :0]
        h = h_kernel(z[:, :p]) if p else np.ones((x.shape[0], 1))
        v = v_kernel(z[:, p:]) if model.e_premises else np.ones((x.shape[0], 1))
        b = A_apply(h, x) + B_apply(h, u)
        if w is not None and bw_apply is not None:
            b = b + bw_apply(h, np.asarray(w, dtype=float))
        Ez = (v @ E_flat).reshape(-1, n, n)
        try:
            return np.linalg.solve(Ez, b[..., None])[..., 0]
        except np.linalg.LinAlgError:  # E(v) singular beyond the box: those runs only
            out = np.full_like(b, np.nan)
            for i in range(b.shape[0]):
                try:
                    out[i] = np.linalg.solve(Ez[i], b[i])
                except np.linalg.LinAlgError:
                    pass
            return out

    def rhs(x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        ok = _finite_rows(x) & _finite_rows(u)
        if ok.all():
            return field(x, u, w)
        out = np.full((x.shape[0], n), np.nan)
        if ok.any():
            out[ok] = field(x[ok], u[ok], None if w is None else np.asarray(w)[ok])
        return out

    return rhs


def _initial_states(x0: Any, plant: Any, extra: Any = None) -> np.ndarray:
    """``x0`` as a batch (N, n), checked against the plant."""
    X0 = as_finite_array(x0, "x0", ndim=(1, 2))
    if X0.ndim == 1:
        X0 = X0[None]
    N, n = X0.shape
    if N == 0 or n == 0:
        raise InvalidInputError(f"x0 must have shape (n,) or (N, n) with N, n >= 1; received {X0.shape}.")
    if isinstance(plant, TSModel) and (n != plant.n_states if extra is None else n <= plant.n_states):
        want = f"{plant.n_states}" if extra is None else f"{plant.n_states} + n_extra"
        raise InvalidInputError(
            f"x0 must have shape ({want},) or (N, {want}) for this TS plant"
            f"{'' if extra is None else ' with extra_states'}; received {np.shape(x0)}."
        )
    return X0


def _controller_law(
    controller: Any, p: int, shape: tuple[int, ...]
) -> tuple[PDCController | None, LawR, Callable[[np.ndarray], np.ndarray] | None, Any]:
    """The PDC controller (or None), the law ``law(t, y, r) -> u`` on the measured vector ``y``
    (of ``p`` entries) and reference ``r`` (or None), and the PDC premise kernel."""
    if isinstance(controller, PDCController):
        pdc = controller
        if pdc.n_measured != p:
            raise InvalidInputError(
                f"the controller measures {pdc.n_measured} signals but the measured vector has "
                f"{p} (the plant state, x0 shape {shape}, or measurement=); give the "
                "PDCController state_index/n_measured to pick its states out of the measurement."
            )
        pdc_premises, pdc_law, policy = pdc._policy_kernels()
        h_kernel, apply = _membership_kernel(pdc.model), _blend_apply(pdc.K)

        def tracking(y: np.ndarray, r: np.ndarray) -> np.ndarray:
            # memberships from the measurement, gains on the tracking error
            h = (h_kernel(policy(pdc_premises(y))) if pdc.model.n_premises
                 else np.ones((y.shape[0], 1)))
            xo, uo = _operating_point(pdc.model)  # gains on x - r: _states took x* off
            return uo + apply(h, pdc._states(y - r) + (xo if pdc.model.operating_point else 0.0))

        def law(t: float, y: np.ndarray, r: np.ndarray | None) -> np.ndarray:
            if r is None:
                return _safe(pdc_law, y)
            return _safe(lambda yy: tracking(yy, np.broadcast_to(r, yy.shape)), y)

        return pdc, law, pdc_premises, policy
    if callable(controller):
        user_law = controller

        def user(t: float, y: np.ndarray, r: np.ndarray | None) -> np.ndarray:
            return np.asarray(user_law(t, y if r is None else y - r), dtype=float)

        return None, user, None, None
    raise InvalidInputError(
        "controller must be a tstoolbox.PDCController, a tstoolbox.ObserverController or a "
        f"callable law(t, x) -> u; received {type(controller).__name__}."
    )


@dataclass(frozen=True)
class _Clock:
    """Sample time (None: continuous feedback), record step, record count, integration steps."""

    Ts: float | None
    is_map: bool
    step: float
    K: int
    n_sub: int

    @property
    def sampled(self) -> bool:
        return self.Ts is not None

    @property
    def h_sub(self) -> float:
        return self.step / self.n_sub


def _clock(
    plant: Any,
    kind: str,
    pdc: PDCController | ObserverController | None,
    dt: Any,
    T: Any,
    output_dt: Any,
    n_sub: Any,
    method: str,
    actuator: Any,
) -> _Clock:
    """The sample time (from ``dt``, the controller's and the plant's), record grid and sub-steps."""
    ctrl_dt = pdc.dt if pdc is not None else None
    if dt is not None:
        dt = as_positive_scalar(dt, "dt")
    plant_dt = plant.dt if isinstance(plant, TSModel) else None
    Ts = dt
    for who, d in (("controller", ctrl_dt), ("plant", plant_dt)):
        if d is None:
            continue
        if Ts is not None and abs(Ts - d) > 1e-12 * d:
            raise InvalidInputError(
                f"dt = {Ts:g} contradicts the discrete {who}'s dt = {d:g}: a discrete design holds "
                "only at its own sample time (rediscretize the model at the dt you want)."
            )
        Ts = d
    if plant_dt is not None and pdc is not None and ctrl_dt is None:
        raise InvalidInputError(
            "a continuous-time PDCController cannot drive a discrete TS plant: design the "
            "controller on the discrete model (same dt)."
        )
    sampled = Ts is not None
    is_map = kind in ("ts-discrete", "discrete")
    if is_map and not sampled:
        raise InvalidInputError(
            "a discrete plant needs a sample time: give dt, or a controller designed on a "
            "discrete model."
        )
    if actuator is not None and (not sampled or is_map):
        raise InvalidInputError(
            "actuator applies to sampled loops with a continuous plant only (it shapes the input "
            "between samples)."
        )
    if actuator is not None and not callable(actuator):
        raise InvalidInputError(f"actuator must be callable as actuator(u, s, x); received {actuator!r}.")
    if sampled:
        if output_dt is not None:
            raise InvalidInputError(
                f"output_dt is for continuous-feedback loops; this loop is sampled at dt = {Ts:g} "
                "and records at the samples."
            )
        assert Ts is not None
        step = Ts
        K = _interval(T, step, "dt")
    else:
        step = float(T) / 1000 if output_dt is None else as_positive_scalar(output_dt, "output_dt")
        K = _interval(T, step, "output_dt")
    if is_map:
        n_sub_ = 1
    elif n_sub is None:
        n_sub_ = 10 if method == "rk4" else 1
    else:
        if not isinstance(n_sub, int | np.integer) or int(n_sub) < 1:
            raise InvalidInputError(f"n_sub must be an integer >= 1; received {n_sub!r}.")
        n_sub_ = int(n_sub)
    return _Clock(Ts, is_map, step, K, n_sub_)


def _tracked_box(
    pdc: PDCController | None,
    pdc_premises: Callable[[np.ndarray], np.ndarray] | None,
    plant: Any,
    meas: Callable[[np.ndarray], np.ndarray] | None = None,
    observer: ObserverController | None = None,
    n: int = 0,
) -> _Box:
    """The premise box to track on the plant state: the controller's premises (of the
    noise-free measurement), then the plant's if they differ; for an observer-based loop the
    model's premises of the true state."""
    parts: list[tuple[Callable[[np.ndarray], np.ndarray], np.ndarray, tuple[str, ...]]] = []
    memb: Callable[[np.ndarray], np.ndarray] | None = None
    tol = 1e-9
    if pdc is not None and pdc.model.n_premises:
        assert pdc_premises is not None
        kernel = pdc_premises
        p_ctrl = pdc.model.n_premises
        if meas is None:
            parts.append((lambda x: _safe(kernel, x), pdc.bounds, pdc.premise_names))
        else:
            mfn = meas
            parts.append((lambda x: _safe(kernel, _safe(mfn, x)), pdc.bounds, pdc.premise_names))
        tol = pdc.tol
        ctrl_kernel = _membership_kernel(pdc.model)

        def memb(z: np.ndarray) -> np.ndarray:
            return ctrl_kernel(z[:, :p_ctrl])

    tracked = plant if isinstance(plant, TSModel) else None
    if tracked is None and observer is not None and observer.model.premises is not None:
        om = observer.model
        if om.n_states == n and all(q.func is not None for q in om.premises or ()):
            tracked = om
    if tracked is not None and tracked.premises is not None:
        same = (
            pdc is not None
            and pdc.premise_fn is None
            and pdc.state_index is None
            and meas is None
            and pdc.model.premises == tracked.premises
        )
        if not same:
            pm: TSModel = tracked
            nts = pm.n_states
            prefix = "plant." if parts else ""
            names = tuple(prefix + q.name for q in pm.premises or ())
            bnds = np.array([[q.lo, q.hi] for q in pm.premises or ()])
            z_plant, n_plant = _plant_premises(pm), max(n, nts)  # with the states alongside
            parts.append((lambda x: _safe(z_plant, x[:, :n_plant]), bnds, names))
            if memb is None:
                memb = _membership_kernel(pm)
    return _Box(parts, memb, tol)


def _trial_call(
    plant: Any,
    wiring: _wiring.Wiring,
    S0: np.ndarray,
    actuator: Actuator | None,
    clock: _Clock,
) -> np.ndarray:
    """The first sample ``u0`` (the controller's first call), with the shapes of ``u`` and of
    the plant's ``f(x, u[, w])`` checked."""
    N = S0.shape[0]
    X0 = S0[:, : wiring.n]
    with np.errstate(all="ignore"):
        u0 = np.asarray(wiring.command(0.0, 0, S0, clock.sampled), dtype=float)
    if u0.ndim != 2 or u0.shape[0] != N:
        raise InvalidInputError(
            f"the controller must return u of shape (N, m) = ({N}, m) for x of shape {X0.shape}; "
            f"received shape {u0.shape}."
        )
    m = u0.shape[1]
    if isinstance(plant, TSModel) and m != plant.n_inputs:
        raise InvalidInputError(
            f"the controller returns m = {m} inputs but the TS plant has m = {plant.n_inputs}."
        )
    ua = u0 if actuator is None else np.asarray(actuator(u0, 0.0, X0), dtype=float)
    if wiring.w_of is not None:
        w0 = wiring.w_of(0.0, 0)
        try:
            d0 = np.asarray(wiring.rhs(X0, ua, w0), dtype=float)
        except TypeError as exc:
            raise InvalidInputError(
                f"with a disturbance the plant is called as f(x, u, w) (w of shape {w0.shape}); "
                f"calling it failed: {exc}") from None
    else:
        d0 = np.asarray(wiring.rhs(X0, ua), dtype=float)
    if d0.shape != X0.shape:
        raise InvalidInputError(
            f"plant f(x, u) must return {'x[k+1]' if clock.is_map else 'dx/dt'} of shape (N, n) = "
            f"{X0.shape} for x of shape {X0.shape} and u of shape {ua.shape}; received shape "
            f"{d0.shape}. Write f with x[:, i] / x[..., i] indexing so it works on a batch of states."
        )
    return u0


# --------------------------------------------------------------------------- the loop
class _Loop:
    """The records of a run and the per-trajectory state (active, exits, divergence, |ḣ|)."""

    def __init__(self, box: _Box, X0: np.ndarray, m: int, clock: _Clock, on_exit: str,
                 n_plant: int) -> None:
        N, n = X0.shape
        K = clock.K
        self.box, self.X0, self.clock, self.on_exit = box, X0, clock, on_exit
        self.n = n_plant
        self.ua = np.full((N, K, m), np.nan)
        self.u_end: np.ndarray | None = None
        self.t_rec = np.arange(K + 1) * clock.step
        self.xs = np.full((N, K + 1, n), np.nan)
        self.us = np.full((N, K, m), np.nan)
        self.zs = np.full((N, K + 1, box.p), np.nan) if box.p else None
        self.exit_time = np.full(N, np.nan)
        self.diverged = np.zeros(N, dtype=bool)
        self.active = np.ones(N, dtype=bool)
        self.hmax: np.ndarray | None = None
        self.validity: _ValidityCheck | None = None
        self.v_exit_time = np.full(N, np.nan)
        self.v_face = np.full(N, -1, dtype=int)

    def flag_validity(self, t: float, x: np.ndarray) -> None:
        """Record the first exit from the validity region of the active runs (reported only: the
        premise box, not the validity region, decides whether a run stops)."""
        if self.validity is None:
            return
        out, face = self.validity.check(x)
        new = self.active & out & np.isnan(self.v_exit_time)
        if new.any():
            self.v_exit_time[new] = t
            self.v_face[new] = face[new]

    def flag(self, t: float, z: np.ndarray, inside: np.ndarray) -> None:
        """Record the first exit time of the active runs now outside (or raise)."""
        box, exit_time = self.box, self.exit_time
        new = self.active & ~inside & np.isnan(exit_time)
        if new.any():
            if self.on_exit == "raise":
                i = int(np.flatnonzero(new)[0])
                j = int(np.flatnonzero((z[i] < box.lo) | (z[i] > box.hi))[0])
                raise OutOfBoundsError(
                    f"trajectory {i} (x0 = {self.X0[i].tolist()}) left the premise box at t = {t:.6g}: "
                    f"{box.names[j]!r} = {z[i, j]:.6g} is outside [{box.bounds[j, 0]:g}, "
                    f"{box.bounds[j, 1]:g}]. Pass on_exit='stop' or 'continue' to record exits "
                    "instead of raising."
                )
            exit_time[new] = t

    def run(
        self,
        wiring: _wiring.Wiring,
        u0: np.ndarray,
        method: str,
        actuator: Actuator | None,
        rtol: float,
        atol: float,
        progress: Callable[[int, int], None] | None,
    ) -> None:
        """Integrate every record interval, tracking the box, divergence and membership rates."""
        box, clock, active, n = self.box, self.clock, self.active, self.n
        K, n_sub_, h_sub, is_map = clock.K, clock.n_sub, clock.h_sub, clock.is_map
        sampled = clock.sampled
        switch = 0 if wiring.delay is None else round(wiring.delay.fraction * n_sub_)
        x = self.X0.copy()
        z = box.premises(x[:, :n]) if box.p else np.zeros((x.shape[0], 0))
        inside = box.inside(z)
        h_prev = box.memberships_of(z) if box.memberships_of is not None else None
        if h_prev is not None:
            self.hmax = np.zeros(h_prev.shape[1])
        self.xs[:, 0] = x
        if self.zs is not None:
            self.zs[:, 0] = z
        self.flag(0.0, z, inside)
        self.flag_validity(0.0, x[:, :n])
        if self.on_exit == "stop":
            active &= inside

        def cont_input(t: float, xx: np.ndarray, k: int) -> np.ndarray:
            u = wiring.command(t, k, xx, False)
            if wiring.sat is not None:
                wiring.saturated |= active & wiring.sat.active(u)
                u = wiring.sat(u)
            return u

        with np.errstate(over="ignore", invalid="ignore"):
            for k in range(K):
                tk = float(self.t_rec[k])
                # the trial call was the first sample: a law is called once per sample (so a law
                # with memory, e.g. a delay line or a noise source, sees each sample once)
                u_k = u0 if k == 0 else wiring.command(tk, k, x, sampled)
                self.us[active, k] = u_k[active]
                if sampled:
                    before, after = wiring.applied(u_k)
                    self.ua[active, k] = (before if switch else after)[active]
                else:
                    ua = u_k if wiring.sat is None else wiring.sat(u_k)
                    self.ua[active, k] = ua[active]

                def f(t: float, xx: np.ndarray, uu: np.ndarray, rows: np.ndarray | None = None,
                      k: int = k) -> np.ndarray:
                    return wiring.f(t, k, xx, uu, rows)

                def cont(t: float, xx: np.ndarray, k: int = k) -> np.ndarray:
                    return cont_input(t, xx, k)

                for j in range(n_sub_):
                    t0 = tk + j * h_sub
                    if sampled:
                        inp: InputFn = _held(before if j < switch else after, tk, actuator, n)
                    else:
                        inp = cont
                    if is_map:
                        x_new = f(tk, x, after)
                    elif method == "rk4":
                        x_new = _rk4_step(f, x, t0, h_sub, inp)
                    else:
                        x_new = _ivp_step(f, x, active, t0, h_sub, inp, rtol, atol)
                    bad = active & ~_finite_rows(x_new)
                    if bad.any():
                        self.diverged |= bad
                        active &= ~bad
                    x = np.where(active[:, None], x_new, x)
                    self.flag_validity(t0 + h_sub, x[:, :n])
                    if box.p:
                        z, inside, h_prev = self._track(t0 + h_sub, x[:, :n], inside, h_prev)
                self.xs[active, k + 1] = x[active]
                if self.zs is not None:
                    self.zs[active, k + 1] = z[active]
                if progress is not None:
                    progress(k + 1, K)
            if not sampled:
                u_end = cont_input(float(self.t_rec[K]), x, K)
                self.u_end = np.where(active[:, None], u_end, np.nan)

    def _track(
        self, t1: float, x: np.ndarray, inside: np.ndarray, h_prev: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """After one integration step: premises, exits, membership rates; stop runs that left."""
        box, active = self.box, self.active
        z_new = box.premises(x)
        inside_new = box.inside(z_new)
        self.flag(t1, z_new, inside_new)
        if box.memberships_of is not None and self.hmax is not None and h_prev is not None:
            h_new = box.memberships_of(z_new)
            ok = active & inside & inside_new
            if ok.any():
                rate = np.abs(h_new[ok] - h_prev[ok]) / self.clock.h_sub
                self.hmax = np.maximum(self.hmax, rate.max(axis=0))
            h_prev = h_new
        if self.on_exit == "stop":
            active &= inside_new
        return z_new, inside_new, h_prev
