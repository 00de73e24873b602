"""Closed-loop simulation of a plant under a (PDC) controller, vectorized over initial states.

One function, [simulate][tstoolbox.simulate], for three kinds of plant:

- a user's nonlinear right-hand side ``f(x, u)`` (continuous time), integrated by fixed-step
  RK4 (default) or ``scipy.integrate.solve_ivp``;
- a continuous TS model, ``x' = Σ_i h_i(z(x)) (A_i x + B_i u)``;
- a discrete TS model, ``x[k+1] = Σ_i h_i(z[k]) (A_i x[k] + B_i u[k])``.

A discrete controller (one designed on a discrete model, or any law with ``dt``) is sampled
every ``dt`` and its output held (zero-order hold) while the continuous plant is integrated
between samples; a continuous controller is evaluated wherever the integrator needs it.

Along every trajectory the premises are compared with their bounds: the result says which
trajectories left the premise box (the region where the TS model, and so the design's
guarantee, holds) and when, and reports the largest membership rates ``|ḣ_k|`` seen inside the
box (fuzzy Lyapunov conditions need bounds on them).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import as_finite_array, as_positive_scalar
from .controller import PDCController, _blend_apply, _membership_kernel
from .errors import InvalidInputError, OutOfBoundsError
from .tsmodel import TSModel
from .validity import ValidityRegion, as_validity

__all__ = ["SimulationResult", "simulate"]

Law = Callable[[float, np.ndarray], Any]
Actuator = Callable[[np.ndarray, float, np.ndarray], Any]
InputFn = Callable[[float, np.ndarray], np.ndarray]

_ON_EXIT = ("stop", "continue", "raise")
_METHODS = ("rk4", "solve_ivp")


@dataclass(frozen=True, eq=False)
class SimulationResult:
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
    dt : float or None
        Sample time of the controller (None: continuous-time feedback).
    plant : str
        ``"nonlinear"`` (continuous ``f``), ``"discrete"`` (a map ``f``), ``"ts"`` (continuous
        TS model) or ``"ts-discrete"``.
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

    @property
    def stayed_valid(self) -> np.ndarray:
        """Per trajectory: stayed in the validity region (if any), the premise box and finite."""
        assert self.left_validity is not None
        return self.stayed_in_box & ~self.left_validity

    def _state_label(self, j: int) -> str:
        v = self.validity
        if v is not None and v.names is not None and 0 <= j < len(v.names):
            return v.names[j]
        return f"x{j}"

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
            lines.append(f"validity region {self.validity!r}: {lv}/{N} runs left it")
            for i in np.flatnonzero(self.left_validity)[:max_runs]:
                inbox = "" if self.left_box[i] else " (premises still in their box)"
                lines.append(f"  run {i}: left at t={self.validity_exit_time[i]:.4g} through "
                             f"{self._face_text(int(i))}{inbox}")
            if lv > max_runs:
                lines.append(f"  ... and {lv - max_runs} more")
        lb = int(self.left_box.sum())
        lines.append(f"premise box: {lb}/{N} runs left it")
        for i in np.flatnonzero(self.left_box)[:max_runs]:
            lines.append(f"  run {i}: left at t={self.exit_time[i]:.4g}")
        if self.diverged.any():
            lines.append(f"diverged: runs {np.flatnonzero(self.diverged).tolist()[:max_runs]}")
        return "\n".join(lines)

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


def _ts_step(model: TSModel) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Vectorized ``Σ h_i(z(x)) (A_i x + B_i u)`` (the continuous right-hand side or the
    discrete update) with the membership formula extended beyond the box: the exit is flagged
    by the tracker, not here."""
    _require_premise_funcs(model, "plant")
    h_kernel = _membership_kernel(model)
    A_apply, B_apply = _blend_apply(model.A), _blend_apply(model.B)

    def h_of(x: np.ndarray) -> np.ndarray:
        if model.premises is None:
            return np.ones((x.shape[0], 1))
        return h_kernel(model.premise_values(x))

    def step(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        h = _safe(h_of, x)
        return A_apply(h, x) + B_apply(h, u)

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


def _held(u_k: np.ndarray, tk: float, actuator: Actuator | None) -> InputFn:
    """The plant input over one sample: the held command, or what the actuator makes of it."""
    if actuator is None:
        return lambda t, x: u_k
    return lambda t, x: np.asarray(actuator(u_k, t - tk, x), dtype=float)


def _rk4_step(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x: np.ndarray,
    t: float,
    h: float,
    inp: InputFn,
) -> np.ndarray:
    k1 = f(x, inp(t, x))
    x1 = x + (0.5 * h) * k1
    k2 = f(x1, inp(t + 0.5 * h, x1))
    x2 = x + (0.5 * h) * k2
    k3 = f(x2, inp(t + 0.5 * h, x2))
    x3 = x + h * k3
    k4 = f(x3, inp(t + h, x3))
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _ivp_step(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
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
        return np.asarray(f(xs, u), dtype=float).reshape(-1)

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
def simulate(
    plant: Callable[[np.ndarray, np.ndarray], Any] | TSModel,
    controller: PDCController | Law,
    x0: Any,
    T: float,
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
) -> SimulationResult:
    """Simulate the closed loop of ``plant`` and ``controller`` from one or many initial states.

    Parameters
    ----------
    plant : callable or TSModel
        ``f(x, u) -> x'`` for a nonlinear continuous-time plant, vectorized over the leading
        axis (``x`` of shape (N, n), ``u`` of shape (N, m), result (N, n)), or a discrete map
        ``f(x[k], u[k]) -> x[k+1]`` with ``discrete=True``; or a TSModel,
        continuous (``x' = Σ h_i (A_i x + B_i u)``) or discrete, whose premises are computed
        from the state by each premise's ``func``.
    controller : PDCController or callable
        A [PDCController][tstoolbox.PDCController] measures the plant state (all of it, or the
        entries its ``state_index`` names); a discrete one is sampled at its model's ``dt``.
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
    kind, rhs = _plant_rhs(plant, discrete)
    if method not in _METHODS:
        raise InvalidInputError(f"method must be one of {list(_METHODS)}; received {method!r}.")
    if on_exit not in _ON_EXIT:
        raise InvalidInputError(f"on_exit must be one of {list(_ON_EXIT)}; received {on_exit!r}.")
    rtol = as_positive_scalar(rtol, "rtol")
    atol = as_positive_scalar(atol, "atol")
    X0 = _initial_states(x0, plant)
    pdc, law, pdc_premises = _controller_law(controller, X0)
    clock = _clock(plant, kind, pdc, dt, T, output_dt, n_sub, method, actuator)
    box = _tracked_box(pdc, pdc_premises, plant)
    u0 = _trial_call(plant, law, rhs, X0, actuator, clock.is_map)
    loop = _Loop(box, X0, u0.shape[1], clock, on_exit)
    loop.validity = _tracked_validity(validity, plant, pdc, X0.shape[1])
    loop.run(rhs, law, u0, method, actuator, rtol, atol, progress)
    return SimulationResult(
        t=loop.t_rec,
        x=loop.xs,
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
    )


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
    validity: Any, plant: Any, pdc: PDCController | None, n: int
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
        return _ValidityCheck(plant.validity, lambda x: x)
    if pdc is not None and pdc.model.validity is not None:
        return _ValidityCheck(pdc.model.validity, pdc._states)
    return None


# --------------------------------------------------------------------------- set-up stages
def _plant_rhs(
    plant: Any, discrete: Any
) -> tuple[str, Callable[[np.ndarray, np.ndarray], Any]]:
    """The plant's kind and its right-hand side (or update map) ``rhs(x, u)``."""
    if not isinstance(discrete, bool):
        raise InvalidInputError(f"discrete must be True or False; received {discrete!r}.")
    if isinstance(plant, TSModel):
        if discrete and not plant.is_discrete:
            raise InvalidInputError(
                "discrete=True, but the TS plant is continuous (dt is None); a TSModel says "
                "itself whether it is discrete: discretize it, or leave discrete unset."
            )
        return ("ts-discrete" if plant.is_discrete else "ts"), _ts_step(plant)
    if callable(plant):
        return ("discrete" if discrete else "nonlinear"), plant
    raise InvalidInputError(
        "plant must be a callable f(x, u) -> dx/dt (vectorized over the first axis) or a "
        f"tstoolbox.TSModel; received {type(plant).__name__}."
    )


def _initial_states(x0: Any, plant: Any) -> np.ndarray:
    """``x0`` as a batch (N, n), checked against the plant."""
    X0 = as_finite_array(x0, "x0", ndim=(1, 2))
    if X0.ndim == 1:
        X0 = X0[None]
    N, n = X0.shape
    if N == 0 or n == 0:
        raise InvalidInputError(f"x0 must have shape (n,) or (N, n) with N, n >= 1; received {X0.shape}.")
    if isinstance(plant, TSModel) and n != plant.n_states:
        raise InvalidInputError(
            f"x0 must have shape ({plant.n_states},) or (N, {plant.n_states}) for this TS plant; "
            f"received {np.shape(x0)}."
        )
    return X0


def _controller_law(
    controller: Any, X0: np.ndarray
) -> tuple[PDCController | None, Law, Callable[[np.ndarray], np.ndarray] | None]:
    """The PDC controller (or None), the law ``law(t, y) -> u`` and the PDC premise kernel."""
    n = X0.shape[1]
    if isinstance(controller, PDCController):
        pdc = controller
        if pdc.n_measured != n:
            raise InvalidInputError(
                f"the controller measures {pdc.n_measured} signals but the plant state has n = "
                f"{n} (x0 shape {X0.shape}); give the PDCController state_index/n_measured to "
                "pick its states out of the plant state."
            )
        pdc_premises, pdc_law = pdc._kernels()

        def law(t: float, y: np.ndarray) -> np.ndarray:
            return _safe(pdc_law, y)

        return pdc, law, pdc_premises
    if callable(controller):
        user_law = controller

        def user(t: float, y: np.ndarray) -> np.ndarray:
            return np.asarray(user_law(t, y), dtype=float)

        return None, user, None
    raise InvalidInputError(
        "controller must be a tstoolbox.PDCController or a callable law(t, x) -> u; "
        f"received {type(controller).__name__}."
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
    pdc: PDCController | None,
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
) -> _Box:
    """The premise box to track: the controller's premises, then the plant's if they differ."""
    parts: list[tuple[Callable[[np.ndarray], np.ndarray], np.ndarray, tuple[str, ...]]] = []
    memb: Callable[[np.ndarray], np.ndarray] | None = None
    tol = 1e-9
    if pdc is not None and pdc.model.n_premises:
        assert pdc_premises is not None
        kernel = pdc_premises
        p_ctrl = pdc.model.n_premises
        parts.append((lambda x: _safe(kernel, x), pdc.bounds, pdc.premise_names))
        tol = pdc.tol
        ctrl_kernel = _membership_kernel(pdc.model)

        def memb(z: np.ndarray) -> np.ndarray:
            return ctrl_kernel(z[:, :p_ctrl])

    if isinstance(plant, TSModel) and plant.premises is not None:
        same = (
            pdc is not None
            and pdc.premise_fn is None
            and pdc.state_index is None
            and pdc.model.premises == plant.premises
        )
        if not same:
            pm: TSModel = plant
            names = tuple(("plant." + q.name) if parts else q.name for q in pm.premises or ())
            bnds = np.array([[q.lo, q.hi] for q in pm.premises or ()])
            parts.append((lambda x: _safe(pm.premise_values, x), bnds, names))
            if memb is None:
                memb = _membership_kernel(pm)
    return _Box(parts, memb, tol)


def _trial_call(
    plant: Any,
    law: Law,
    rhs: Callable[[np.ndarray, np.ndarray], Any],
    X0: np.ndarray,
    actuator: Actuator | None,
    is_map: bool,
) -> np.ndarray:
    """The first sample ``u0 = law(0, X0)``, with the shapes of ``u`` and ``f(x, u)`` checked."""
    N = X0.shape[0]
    with np.errstate(all="ignore"):
        u0 = law(0.0, X0)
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
    d0 = np.asarray(rhs(X0, ua), dtype=float)
    if d0.shape != X0.shape:
        raise InvalidInputError(
            f"plant f(x, u) must return {'x[k+1]' if is_map else 'dx/dt'} of shape (N, n) = "
            f"{X0.shape} for x of shape {X0.shape} and u of shape {ua.shape}; received shape "
            f"{d0.shape}. Write f with x[:, i] / x[..., i] indexing so it works on a batch of states."
        )
    return u0


# --------------------------------------------------------------------------- the loop
class _Loop:
    """The records of a run and the per-trajectory state (active, exits, divergence, |ḣ|)."""

    def __init__(self, box: _Box, X0: np.ndarray, m: int, clock: _Clock, on_exit: str) -> None:
        N, n = X0.shape
        K = clock.K
        self.box, self.X0, self.clock, self.on_exit = box, X0, clock, on_exit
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
        rhs: Callable[[np.ndarray, np.ndarray], Any],
        law: Law,
        u0: np.ndarray,
        method: str,
        actuator: Actuator | None,
        rtol: float,
        atol: float,
        progress: Callable[[int, int], None] | None,
    ) -> None:
        """Integrate every record interval, tracking the box, divergence and membership rates."""
        box, clock, active = self.box, self.clock, self.active
        K, n_sub_, h_sub, is_map = clock.K, clock.n_sub, clock.h_sub, clock.is_map
        x = self.X0.copy()
        z = box.premises(x) if box.p else np.zeros((x.shape[0], 0))
        inside = box.inside(z)
        h_prev = box.memberships_of(z) if box.memberships_of is not None else None
        if h_prev is not None:
            self.hmax = np.zeros(h_prev.shape[1])
        self.xs[:, 0] = x
        if self.zs is not None:
            self.zs[:, 0] = z
        self.flag(0.0, z, inside)
        self.flag_validity(0.0, x)
        if self.on_exit == "stop":
            active &= inside

        with np.errstate(over="ignore", invalid="ignore"):
            for k in range(K):
                tk = float(self.t_rec[k])
                # the trial call was the first sample: a law is called once per sample (so a law
                # with memory, e.g. a delay line or a noise source, sees each sample once)
                u_k = u0 if k == 0 else law(tk, x)
                inp: InputFn = _held(u_k, tk, actuator) if clock.sampled else law
                self.us[active, k] = u_k[active]
                for j in range(n_sub_):
                    t0 = tk + j * h_sub
                    if is_map:
                        x_new = np.asarray(rhs(x, u_k), dtype=float)
                    elif method == "rk4":
                        x_new = _rk4_step(rhs, x, t0, h_sub, inp)
                    else:
                        x_new = _ivp_step(rhs, x, active, t0, h_sub, inp, rtol, atol)
                    bad = active & ~_finite_rows(x_new)
                    if bad.any():
                        self.diverged |= bad
                        active &= ~bad
                    x = np.where(active[:, None], x_new, x)
                    self.flag_validity(t0 + h_sub, x)
                    if box.p:
                        z, inside, h_prev = self._track(t0 + h_sub, x, inside, h_prev)
                self.xs[active, k + 1] = x[active]
                if self.zs is not None:
                    self.zs[active, k + 1] = z[active]
                if progress is not None:
                    progress(k + 1, K)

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
