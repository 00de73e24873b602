"""Discretization of continuous TS models, vertex by vertex, and its error against the plant.

A discrete TS model ``x[k+1] = Σ h_i(z[k]) (A_d,i x[k] + B_d,i u[k])`` evaluates the memberships
once per sample: the premises are **frozen** over the sample, while in the sampled plant they
move with the state. So no vertex discretization is exact for the sampled plant, whatever
``method``; [sampling_error][tstoolbox.model.discretize.sampling_error] measures how far off it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import expm

from .._validation import as_finite_array, as_positive_scalar
from ..errors import InvalidInputError
from .premise import _FirstStates, sector_weights
from .tsmodel import DiscretizationInfo, TSModel, vertex_bits

__all__ = ["SamplingError", "delay_split", "discretize", "sampling_error", "zoh"]


def zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization of (stacks of) ``(A, B)``.

    Uses the matrix exponential of the augmented matrix ``[[A, B], [0, 0]] * Ts``, whose top
    blocks are ``A_d = exp(A Ts)`` and ``B_d = ∫_0^Ts exp(A s) ds B``. Works on arrays of shape
    (..., n, n) and (..., n, m).

    Examples
    --------
    >>> import numpy as np
    >>> Ad, Bd = zoh(np.array([[0.0]]), np.array([[1.0]]), 0.1)
    >>> float(Ad[0, 0]), round(float(Bd[0, 0]), 12)
    (1.0, 0.1)
    """
    A, B = np.asarray(A, float), np.asarray(B, float)
    n, m = A.shape[-1], B.shape[-1]
    lead = np.broadcast_shapes(A.shape[:-2], B.shape[:-2])
    M = np.zeros((*lead, n + m, n + m))
    M[..., :n, :n] = A
    M[..., :n, n:] = B
    E = expm(M * Ts)
    return E[..., :n, :n], E[..., :n, n:]


def _check_sample_time(model: TSModel, Ts: float, Ad: np.ndarray, Bd: np.ndarray) -> None:
    """Refuse a sample time whose discrete matrices are not finite or too large for the LMIs,
    naming ``Ts`` — not the matrices it produced."""
    from .._validation import MAX_ABS

    if np.all(np.isfinite(Ad)) and np.all(np.isfinite(Bd)) and max(
            float(np.abs(Ad).max()), float(np.abs(Bd).max())) <= MAX_ABS:
        return
    ev = np.linalg.eigvals(model.A)
    growth = float(ev.real.max())
    fastest = max(float(np.abs(ev).max()), 1e-300)
    raise InvalidInputError(
        f"Ts = {Ts:g} s is too long for this model: the discrete matrices overflow (exp(A_i Ts) "
        f"with the fastest growing mode Re λ = {growth:.4g} 1/s grows by exp({growth * Ts:.4g}) in "
        f"one sample; entries must stay below {MAX_ABS:.0e}). Choose a shorter sample time, "
        f"typically Ts ≲ {0.1 / fastest:.3g} s (a tenth of the fastest time constant)."
    )


def _check_continuous(model: Any) -> TSModel:
    if not isinstance(model, TSModel):
        raise InvalidInputError(
            f"model must be a tstoolbox.TSModel; received {type(model).__name__}. "
            "Build one with sector_nonlinearity(quasi_lpv) or TSModel.from_vertices."
        )
    if model.is_discrete:
        raise InvalidInputError(
            f"model is already discrete (dt = {model.dt}); discretize needs a continuous model."
        )
    return model


def _vertex_matrices(model: TSModel, Ts: float, method: str) -> tuple[np.ndarray, np.ndarray]:
    if method not in ("zoh", "euler"):
        raise InvalidInputError(f"method must be 'zoh' or 'euler'; received {method!r}.")
    if method == "euler":
        Ad = np.eye(model.n_states) + Ts * model.A
        Bd = Ts * model.B
    else:
        with np.errstate(over="ignore", invalid="ignore"):
            Ad, Bd = zoh(model.A, model.B, Ts)
    _check_sample_time(model, Ts, Ad, Bd)
    return Ad, Bd


#: Largest input delay of `discretize`, in samples (each adds m states to the model).
_MAX_DELAY_SAMPLES: int = 1000


def delay_split(Ts: float, input_delay: float) -> tuple[int, float]:
    """``τ = ℓ Ts + τ'`` with ``ℓ`` an integer and ``0 ≤ τ' < Ts``; a ``τ/Ts`` within 10⁻⁹ of
    an integer counts as that integer (``0.3 / 0.1`` is 3 samples, not 2 and a sliver).

    Examples
    --------
    >>> delay_split(0.1, 0.3), delay_split(0.5, 1.25)
    ((3, 0.0), (2, 0.25))
    """
    q = input_delay / Ts
    k = round(q)
    if abs(q - k) <= 1e-9 * max(1.0, q):
        return int(k), 0.0
    ell = int(np.floor(q))
    return ell, float(input_delay - ell * Ts)


def _delay_matrices(A: np.ndarray, B: np.ndarray, Ts: float, tau_f: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``Φ = e^{A Ts}``, ``Γ0 = ∫_0^{Ts−τ'} e^{As} ds B``, ``Γ1 = e^{A(Ts−τ')} ∫_0^{τ'} e^{As} ds B``
    (stacks; module docstring of the delay in `discretize`)."""
    E0, G0 = zoh(A, B, Ts - tau_f)
    if tau_f == 0.0:
        return E0, G0, np.zeros_like(G0)
    E1, G1 = zoh(A, B, tau_f)
    return E0 @ E1, G0, E0 @ G1


def _augment(Phi: np.ndarray, G0: np.ndarray, G1: np.ndarray, ell: int, frac: bool
             ) -> tuple[np.ndarray, np.ndarray]:
    """The augmented vertex matrices of ``ξ_k = (x_k, u_{k−D}, …, u_{k−1})``."""
    r, n, m = G0.shape
    D = ell + (1 if frac else 0)
    N = n + D * m
    Aa = np.zeros((r, N, N))
    Ba = np.zeros((r, N, m))
    Aa[:, :n, :n] = Phi

    def put(lag: int, G: np.ndarray) -> None:  # the term G u_{k−lag}
        if lag == 0:
            Ba[:, :n, :] += G
        else:
            slot = n + (D - lag) * m  # u_{k−D} first, u_{k−1} last
            Aa[:, :n, slot:slot + m] += G

    put(ell, G0)
    if frac:
        put(ell + 1, G1)
    for k in range(D - 1):  # shift: u_{k−D+1+k} moves one slot towards the front
        Aa[:, n + k * m:n + (k + 1) * m, n + (k + 1) * m:n + (k + 2) * m] = np.eye(m)
    if D:
        Ba[:, n + (D - 1) * m:, :] = np.eye(m)
    return Aa, Ba


def _check_memberships(model: TSModel, n_checks: int, seed: int) -> np.ndarray:
    """``n_checks`` random membership rows (n_checks, r) for the frozen-blend checks: from
    premises drawn uniformly in their bounds, or Dirichlet weights without premises."""
    rng = np.random.default_rng(seed)
    if model.premises is not None:
        lo = np.array([p.lo for p in model.premises])
        hi = np.array([p.hi for p in model.premises])
        return model.memberships(rng.uniform(lo, hi, size=(n_checks, len(lo))))
    return rng.dirichlet(np.ones(model.n_vertices), size=n_checks)


def _delayed(model: TSModel, Ts: float, tau: float, n_checks: int, rtol: float,
             seed: int) -> TSModel:
    """``discretize(model, Ts, input_delay=tau)`` (see there)."""
    from dataclasses import replace as dc_replace

    if model.membership is not None:
        raise InvalidInputError(
            "discretize with an input delay is not available for a model with general "
            "memberships of its states: the delay-augmented state has no memberships of its "
            "own (they would have to be written for it).")
    ell, tau_f = delay_split(Ts, tau)
    frac = tau_f > 0.0
    with np.errstate(over="ignore", invalid="ignore"):
        Phi, G0, G1 = _delay_matrices(model.A, model.B, Ts, tau_f)
    _check_sample_time(model, Ts, Phi, G0 + G1)
    Aa, Ba = _augment(Phi, G0, G1, ell, frac)
    n, m = model.n_states, model.n_inputs
    D = ell + (1 if frac else 0)
    # the frozen-blend check on (Φ, Γ0, Γ1)
    h = _check_memberships(model, n_checks, seed)
    Ab, Bb = model.blend_weights(h)
    true = _delay_matrices(Ab, Bb, Ts, tau_f)
    scale = max(1.0, float(np.abs(Aa).max()), float(np.abs(Ba).max()))
    dev = max(float(np.abs(np.tensordot(h, M, axes=(1, 0)) - T).max())
              for M, T in zip((Phi, G0, G1), true, strict=True)) / scale
    bscale = float(np.abs(Ba).max())
    varies = bool(np.any(np.abs(Ba - Ba[0]) > 1e-12 * bscale) or np.any(
        np.abs(Aa[:, :n, n:] - Aa[0, :n, n:]) > 1e-12 * max(bscale, float(np.abs(Aa).max()))))
    info = DiscretizationInfo(
        method="zoh", Ts=Ts, matches_frozen_blend=bool(dev <= rtol), max_deviation=dev, tol=rtol,
        n_points=n_checks, input_matrix_varies=varies, one_step_error=None,
        one_step_note=("not estimated for a delayed model (sampling_error is for the undelayed "
                       "input); the delay itself is exact for each vertex (ZOH split)"),
        input_delay=float(tau))
    names = model.input_names or tuple(f"u{j + 1}" for j in range(m))
    snames = (model.state_names or tuple(f"x{k + 1}" for k in range(n))) + tuple(
        f"{nm}[k-{lag}]" for lag in range(D, 0, -1) for nm in names)
    premises = model.premises
    if premises is not None:
        premises = tuple(dc_replace(p, func=None if p.func is None else _FirstStates(p.func, n))
                         for p in premises)
    validity = None
    if model.validity is not None:
        from .validity import ValidityRegion

        v = model.validity
        validity = ValidityRegion(np.hstack([v.H, np.zeros((v.H.shape[0], D * m))]), v.b,
                                  names=snames)
    C = None if model.C is None else np.concatenate(
        [model.C, np.zeros((*model.C.shape[:-1], D * m))], axis=-1)
    return TSModel(Aa, Ba, C, dt=Ts, premises=premises, state_names=snames,
                   input_names=model.input_names, output_names=model.output_names,
                   discretization=info, validity=validity)


def discretize(
    model: TSModel,
    Ts: float,
    method: str = "zoh",
    *,
    input_delay: float = 0.0,
    n_checks: int = 32,
    rtol: float = 1e-10,
    seed: int = 0,
) -> TSModel:
    """Discretize a continuous TS model vertex by vertex (the premises frozen over each sample).

    ``method="zoh"``: ``A_d,i = exp(A_i Ts)``, ``B_d,i = ∫ exp(A_i s) ds B_i`` (matrix exponential
    of the augmented matrix). ``method="euler"``: ``A_d,i = I + Ts A_i``, ``B_d,i = Ts B_i``.

    **What is not exact.** The discrete model evaluates the memberships at the start of each
    sample and holds them, whereas in the sampled plant the premises move with the state during
    the sample: per-vertex ZOH is the exact discretization of each *vertex*, not of the plant.
    Two errors are reported in the returned model's ``discretization`` (a
    [`DiscretizationInfo`][tstoolbox.DiscretizationInfo]):

    * ``matches_frozen_blend`` / ``max_deviation``: whether ``Σ h_i (A_d,i, B_d,i)`` equals the
      ZOH of the blended model ``Σ h_i (A_i, B_i)`` with ``h`` frozen (the exponential is not
      affine, so in general it does not), compared at ``n_checks`` seeded premise points
      (memberships of random premise values when the model has premises; random convex weights
      otherwise) to ``rtol``;
    * ``one_step_error``: the largest relative one-step error against the sampled plant, from
      [sampling_error][tstoolbox.model.discretize.sampling_error] at ``n_checks`` seeded states of the
      validity region with ``u = 0`` — estimated only when every premise has a ``func`` of the
      state and the model has a bounded validity region (``one_step_note`` says what was done).
      Call ``sampling_error`` yourself for other states or inputs. A certificate on the discrete
      model is a certificate for the discrete TS model; how well that describes the sampled plant
      is this number, and shortening ``Ts`` reduces it (roughly in proportion).

    Note that the B_d,i may differ between vertices even when all continuous B_i are equal;
    ``input_matrix_varies`` reports it (PDC analysis then needs the pairwise conditions).

    Parameters
    ----------
    model : TSModel
        A continuous-time model (``dt is None``).
    Ts : float
        Sample time in seconds, > 0.
    method : {"zoh", "euler"}
    input_delay : float
        Input delay ``τ ≥ 0`` in seconds (e.g. the computation delay, ``τ = Ts`` for one sample)
        between the controller's ``u_k`` and the plant: ``x' = Σ h_i (A_i x + B_i u(t − τ))``
        with ``u`` held (ZOH) over each sample. Exact augmented model (the ZOH split; e.g.
        Åström & Wittenmark, *Computer-Controlled Systems*, §2.3): with ``τ = ℓ Ts + τ'``,
        ``0 ≤ τ' < Ts`` (`delay_split`), the held input seen by the plant in
        ``[k Ts, k Ts + τ')`` is ``u_{k−ℓ−1}`` and in ``[k Ts + τ', (k+1) Ts)`` it is
        ``u_{k−ℓ}``, so the variation-of-constants formula over the sample gives, per vertex,
        ``x_{k+1} = Φ_i x_k + Γ0_i u_{k−ℓ} + Γ1_i u_{k−ℓ−1}`` with ``Φ_i = e^{A_i Ts}``,
        ``Γ0_i = ∫_0^{Ts−τ'} e^{A_i s} ds B_i`` and ``Γ1_i = e^{A_i (Ts−τ')} ∫_0^{τ'} e^{A_i s}
        ds B_i`` (zero for an integer delay). The returned model's state is
        ``ξ_k = (x_k, u_{k−D}, …, u_{k−1})`` (``D = ℓ + 1`` for a fractional delay, ``ℓ`` for an
        integer one; oldest input first), its input ``u_k``: ``ξ_{k+1} = Σ h_i (Ā_i ξ_k + B̄_i
        u_k)``, the past inputs shifted. A PDC ``u_k = Σ h_i K_i ξ_k`` on it includes the
        delay (the controller keeps its last D inputs). The premises read ``x`` from the first
        ``n`` states; the validity region constrains ``x`` only. The premises are frozen over
        the sample as without delay. Only ``method="zoh"``.
    n_checks : int
        Premise points for ``max_deviation`` and states for ``one_step_error``.
    rtol : float
        Relative tolerance of ``matches_frozen_blend``.
    seed : int
        Seed of the sampled points.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, discretize
    >>> m = TSModel.from_vertices([[[0.0, 1.0], [0.0, 0.0]]], [[0.0], [1.0]])
    >>> d = discretize(m, 0.1)
    >>> d.B[0].round(4).tolist(), d.discretization.matches_frozen_blend
    ([[0.005], [0.1]], True)
    >>> d.discretization.one_step_error is None       # no premises: the plant is not known
    True
    >>> dd = discretize(m, 0.1, input_delay=0.15)    # 1.5 samples: ξ = (x, u[k-2], u[k-1])
    >>> dd.state_names, dd.discretization.input_delay
    (('x1', 'x2', 'u1[k-2]', 'u1[k-1]'), 0.15)
    """
    model = _check_continuous(model)
    Ts = as_positive_scalar(Ts, "Ts")
    tau = as_positive_scalar(input_delay, "input_delay", allow_zero=True)
    if tau > 0.0:
        if method != "zoh":
            raise InvalidInputError(f"input_delay needs method='zoh' (the ZOH split is exact); "
                                    f"received method={method!r}.")
        samples = math.ceil(tau / Ts) if math.isfinite(tau / Ts) else math.inf
        if samples > _MAX_DELAY_SAMPLES:
            raise InvalidInputError(
                f"input_delay = {tau:g} is {tau / Ts:.3g} samples of Ts = {Ts:g}: the delayed "
                f"model would have n + m·{samples:.3g} states; at most {_MAX_DELAY_SAMPLES} delay "
                "samples are supported (check the units of input_delay and Ts, or use a larger "
                "Ts).")
        return _delayed(model, Ts, tau, n_checks, rtol, seed)
    Ad, Bd = _vertex_matrices(model, Ts, method)
    if method == "euler":
        matches, dev, npts = True, 0.0, 0
    else:
        h = _check_memberships(model, n_checks, seed)
        Ab, Bb = model.blend_weights(h)
        Ad_true, Bd_true = zoh(Ab, Bb, Ts)
        Ad_ts = np.tensordot(h, Ad, axes=(1, 0))
        Bd_ts = np.tensordot(h, Bd, axes=(1, 0))
        scale = max(1.0, float(np.abs(Ad).max()), float(np.abs(Bd).max()))
        dev = float(max(np.abs(Ad_ts - Ad_true).max(), np.abs(Bd_ts - Bd_true).max()) / scale)
        matches = dev <= rtol
        npts = n_checks
    bscale = float(np.abs(Bd).max())  # relative to B_d's own size (no floor of 1)
    varies = bool(np.any(np.abs(Bd - Bd[0]) > 1e-12 * bscale))
    step, note = _automatic_sampling_error(model, Ts, method, n_checks, seed)
    info = DiscretizationInfo(
        method=method,
        Ts=Ts,
        matches_frozen_blend=bool(matches),
        max_deviation=dev,
        tol=rtol,
        n_points=npts,
        input_matrix_varies=varies,
        one_step_error=step,
        one_step_note=note,
    )
    return model.replace(A=Ad, B=Bd, dt=Ts, discretization=info)


@dataclass(frozen=True)
class SamplingError:
    """One-step error of a vertex discretization against the sampled plant.

    Attributes
    ----------
    max_relative : float
        ``max_k ‖D (x̂⁺_k − x⁺_k)‖₂ / ‖D x⁺_k‖₂`` over the states tested, with ``x⁺_k`` the
        sampled plant after one sample from ``x_k`` (input held), ``x̂⁺_k`` the discrete TS
        model's prediction and ``D`` the diagonal scaling that makes the largest ``|x_j|`` of the
        tested states 1 (so the figure does not depend on the units of the states; ``D_jj = 1``
        for a coordinate that is 0 in every tested state).
    relative : ndarray (N,)
        The relative error at each state tested (``nan`` for excluded ones).
    worst_state, worst_input : ndarray
        Where ``max_relative`` occurs.
    n_points : int
        States used.
    n_excluded : int
        States dropped because a premise left its bounds during the sample (the TS model is the
        plant only inside them).
    method : str
    Ts : float
    note : str
        What was compared, in words.
    """

    max_relative: float
    relative: np.ndarray
    worst_state: np.ndarray
    worst_input: np.ndarray
    n_points: int
    n_excluded: int
    method: str
    Ts: float
    note: str

    def __repr__(self) -> str:
        return (f"SamplingError(method={self.method!r}, Ts={self.Ts:g}, "
                f"max_relative={self.max_relative:.3g}, n_points={self.n_points}, "
                f"n_excluded={self.n_excluded})")


def _sample_validity(model: TSModel, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` seeded states uniform in the model's (bounded) validity region."""
    v = model.validity
    if v is None:
        raise InvalidInputError(
            "states must be given: the model has no validity region (TSModel(validity=...)) "
            "to sample states from.")
    nx = model.n_states
    bbox = v.bounding_box()  # the box itself, else one LP per state and side
    unbounded = np.flatnonzero(~np.isfinite(bbox).all(axis=1))
    if unbounded.size:
        raise InvalidInputError(
            f"states must be given: the validity region {v!r} is unbounded along "
            f"state {int(unbounded[0])}, so no states can be sampled from it.")
    lo, hi = bbox[:, 0], bbox[:, 1]
    picked: list[np.ndarray] = []
    for _ in range(50):
        cand = rng.uniform(lo, hi, size=(4 * n, nx))
        picked.extend(cand[v.contains(cand)])
        if len(picked) >= n:
            break
    if len(picked) < n:
        raise InvalidInputError(
            f"states must be given: rejection sampling found only {len(picked)} of {n} states "
            f"in the validity region {v!r}.")
    return np.array(picked[:n])


def sampling_error(
    model: TSModel,
    Ts: float,
    method: str = "zoh",
    *,
    states: Any = None,
    inputs: Any = None,
    n_samples: int = 32,
    seed: int = 0,
) -> SamplingError:
    """One-step error of the vertex discretization of ``model`` against the sampled plant.

    The plant is the continuous TS model with every premise evaluated along the trajectory,
    ``x' = Σ h_i(z(x(t))) (A_i x + B_i u)``, ``z_j = premise.func(x, None)`` — for an exact
    (sector) TS model this *is* the nonlinear plant inside the premise bounds. From each state
    ``x_k`` with the input ``u_k`` held over the sample (zero-order hold), it is integrated over
    ``[0, Ts]`` (classical Runge–Kutta, step halving until two step sizes agree to 1e-9 of the
    state scale), and compared with the discrete TS model's prediction
    ``x̂⁺ = Σ h_i(z(x_k)) (A_d,i x_k + B_d,i u_k)`` — the premises frozen at ``z(x_k)``. With
    ``method="zoh"`` the difference is the error of freezing the premises over a sample (plus
    the blend mismatch ``max_deviation`` of [discretize][tstoolbox.model.discretize.discretize]); with
    ``"euler"`` it also contains Euler's truncation error.

    Parameters
    ----------
    model : TSModel
        A continuous model whose premises all have a ``func`` of the state alone.
    Ts : float
        Sample time in seconds, > 0.
    method : {"zoh", "euler"}
    states : array (N, n), optional
        Start states; they must have their premises in bounds. Default: ``n_samples`` seeded
        states uniform in the model's validity region (``model.validity``, bounded).
    inputs : array (m,) or (N, m), optional
        Inputs held over the sample; default ``u = 0``.
    n_samples : int
        Number of sampled states when ``states`` is not given.
    seed : int
        Seed of the sampled states.

    Returns
    -------
    SamplingError

    Examples
    --------
    Lateral position ``y' = sin θ = (sin θ / θ) θ`` and heading ``θ' = −2 θ + u``, premise
    ``z = sin θ / θ`` for ``|θ| ≤ 1.4``. ``A(z)`` is nilpotent-like (``exp(A(z) Ts)`` is affine in
    ``z``), so per-vertex ZOH matches the frozen blend to rounding — and still, over a sample of
    0.5 s the heading turns and the frozen premise is off: 13.8 % one-step error (2.3 % at
    0.2 s).

    >>> import numpy as np
    >>> from tstoolbox import Premise, QuasiLPV, discretize, sector_nonlinearity
    >>> z = Premise("sinc", (np.sin(1.4) / 1.4, 1.0), func=lambda x, e: np.sinc(x[..., 1] / np.pi))
    >>> lpv = QuasiLPV(lambda q: [[0.0, q[0]], [0.0, -2.0]], [[0.0], [1.0]], [z])
    >>> m = sector_nonlinearity(lpv).replace(validity=[(-1.0, 1.0), (-1.4, 1.4)])
    >>> discretize(m, 0.5).discretization.matches_frozen_blend
    True
    >>> e = sampling_error(m, 0.5)
    >>> round(e.max_relative, 3), e.n_points
    (0.138, 32)
    """
    model = _check_continuous(model)
    Ts = as_positive_scalar(Ts, "Ts")
    Ad, Bd = _vertex_matrices(model, Ts, method)
    premises = model.premises
    if not premises:
        raise InvalidInputError(
            "model has no premises: the memberships along the trajectory (the plant) are not "
            "known, so no one-step error against the plant can be computed.")
    missing = [p.name for p in premises if p.func is None]
    if missing:
        raise InvalidInputError(
            f"every premise needs a func(x, e) to evaluate it along the trajectory; "
            f"{missing} have none.")
    x0, u, given = _sampling_points(model, states, inputs, n_samples, seed)
    N = x0.shape[0]
    h0, x_fine, left, steps, gap, scale = _integrate_plant(model, Ts, x0, u, given)
    hat = np.einsum("kr,rnj,kj->kn", h0, Ad, x0) + np.einsum("kr,rnm,km->kn", h0, Bd, u)
    num = np.linalg.norm((hat - x_fine) / scale, axis=1)
    den = np.linalg.norm(x_fine / scale, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(den > 0, num / den, np.where(num > 0, np.inf, 0.0))
    rel = np.where(left, np.nan, rel)
    used = int(np.sum(~left))
    if used == 0:
        raise InvalidInputError(
            f"every tested state has a premise leaving its bounds within Ts = {Ts:g} s; the "
            "one-step error against the plant is not defined there. Use a shorter Ts or states "
            "further inside the validity region.")
    k = int(np.nanargmax(rel))
    where = "given states" if given else f"{N} seeded states of the validity region"
    note = (f"{method} vertex discretization against the sampled plant (premises evaluated "
            f"along the trajectory, RK4 with {steps} steps), {where}, "
            f"{'u = 0' if inputs is None else 'given inputs'}"
            + (f"; {N - used} state(s) dropped (a premise left its bounds during the sample)"
               if used < N else "")
            + (f"; integration NOT converged (step halving changed the state by {gap:.1e} of "
               "its scale)" if gap > 1e-9 else ""))
    return SamplingError(max_relative=float(rel[k]), relative=rel, worst_state=x0[k].copy(),
                         worst_input=u[k].copy(), n_points=used, n_excluded=N - used,
                         method=method, Ts=Ts, note=note)


def _sampling_points(model: TSModel, states: Any, inputs: Any, n_samples: Any,
                     seed: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """`sampling_error`'s start states (given or seeded in the validity region) and inputs."""
    rng = np.random.default_rng(seed)
    nx, nu = model.n_states, model.n_inputs
    if states is None:
        if not isinstance(n_samples, (int, np.integer)) or n_samples < 1:
            raise InvalidInputError(f"n_samples must be an int >= 1; received {n_samples!r}.")
        x0 = _sample_validity(model, int(n_samples), rng)
        given = False
    else:
        x0 = as_finite_array(states, "states", ndim=(1, 2))
        x0 = x0[None] if x0.ndim == 1 else x0
        if x0.shape[1] != nx:
            raise InvalidInputError(
                f"states must have shape (N, n) with n = {nx}; received {x0.shape}.")
        given = True
    N = x0.shape[0]
    if inputs is None:
        u = np.zeros((N, nu))
    else:
        u = as_finite_array(inputs, "inputs", ndim=(1, 2))
        u = np.broadcast_to(u, (N, nu)) if u.ndim == 1 and u.shape[0] == nu else u
        if u.shape != (N, nu):
            raise InvalidInputError(
                f"inputs must have shape (m,) = ({nu},) or (N, m) = ({N}, {nu}); received "
                f"{np.shape(inputs)}.")
    return x0, u, given


def _integrate_plant(model: TSModel, Ts: float, x0: np.ndarray, u: np.ndarray, given: bool,
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float, np.ndarray]:
    """The sampled plant over one sample from ``x0`` with ``u`` held (RK4, step halving).

    Returns the memberships at ``x0``, the end states, which runs left the premise bounds,
    the number of RK4 steps, the last step-halving change (relative to the state scale) and
    that scale.
    """
    premises = model.premises
    assert premises is not None  # checked by sampling_error
    lo = np.array([p.lo for p in premises])
    hi = np.array([p.hi for p in premises])
    width = hi - lo
    bits = vertex_bits(len(premises))
    pidx = np.arange(len(premises))

    def memberships(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z = model.premise_values(x)
        out = np.any((z < lo - 1e-9 * width) | (z > hi + 1e-9 * width), axis=-1)
        zc = np.clip(z, lo, hi)
        if model.membership is None and all(q.is_sector for q in premises):
            w = sector_weights(zc, premises)
            return np.prod(w[..., pidx, bits], axis=-1), out
        return model.memberships(zc), out

    h0, out0 = memberships(x0)
    if given and np.any(out0):
        k = int(np.flatnonzero(out0)[0])
        raise InvalidInputError(
            f"states[{k}] = {x0[k].tolist()} has a premise outside its bounds: the TS model is "
            "not the plant there.")
    Bu = np.einsum("rnm,km->krn", model.B, u)  # (N, r, n): B_i u for each state

    def rhs(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h, out = memberships(x)
        dx = np.einsum("kr,rnj,kj->kn", h, model.A, x) + np.einsum("kr,krn->kn", h, Bu)
        return dx, out

    def rk4(steps: int) -> tuple[np.ndarray, np.ndarray]:
        x, left, dt = x0.copy(), out0.copy(), Ts / steps
        for _ in range(steps):
            k1, o1 = rhs(x)
            k2, o2 = rhs(x + 0.5 * dt * k1)
            k3, o3 = rhs(x + 0.5 * dt * k2)
            k4, o4 = rhs(x + dt * k3)
            x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            left |= o1 | o2 | o3 | o4
        return x, left | memberships(x)[1]

    scale = np.max(np.abs(x0), axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    rate = float(max(np.linalg.norm(model.A, 2, axis=(1, 2)).max(), 1e-300)) * Ts
    steps = int(min(max(16, np.ceil(4 * rate)), 1 << 16))
    x_fine, left = rk4(steps)
    gap = np.inf
    for _ in range(8):
        x_coarse, steps = x_fine, 2 * steps
        x_fine, left = rk4(steps)
        inside = ~left  # a state whose premises left their bounds is dropped anyway
        gap = float(np.max(np.abs(x_fine - x_coarse)[inside] / scale)) if np.any(inside) else 0.0
        if gap <= 1e-9:
            break
    return h0, x_fine, left, steps, gap, scale


def _automatic_sampling_error(model: TSModel, Ts: float, method: str, n: int,
                              seed: int) -> tuple[float | None, str]:
    """``sampling_error`` at ``n`` states of the validity region when the plant is known."""
    if not model.premises:
        return None, "not estimated: the model has no premises (the plant is not known)"
    if any(p.func is None for p in model.premises):
        return None, "not estimated: a premise has no func (the plant is not known)"
    if model.validity is None:
        return None, ("not estimated: the model has no validity region to sample states from "
                      "(call sampling_error(model, Ts, states=...))")
    try:
        err = sampling_error(model, Ts, method, n_samples=n, seed=seed)
    except InvalidInputError as exc:
        return None, f"not estimated: {exc}"
    except Exception as exc:  # a premise func that needs exogenous signals (e) or fails
        return None, (f"not estimated: evaluating the premises at states alone failed "
                      f"({type(exc).__name__}: {exc}); call sampling_error(model, Ts, states=...)")
    return err.max_relative, err.note
