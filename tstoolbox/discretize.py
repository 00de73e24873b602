"""Discretization of continuous TS models, vertex by vertex."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ._validation import as_positive_scalar
from .errors import InvalidInputError
from .tsmodel import DiscretizationInfo, TSModel

__all__ = ["discretize", "zoh"]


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
    from ._validation import MAX_ABS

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


def discretize(
    model: TSModel,
    Ts: float,
    method: str = "zoh",
    *,
    n_checks: int = 32,
    rtol: float = 1e-10,
    seed: int = 0,
) -> TSModel:
    """Discretize a continuous TS model vertex by vertex.

    ``method="zoh"``: ``A_d,i = exp(A_i Ts)``, ``B_d,i = ∫ exp(A_i s) ds B_i`` (matrix exponential
    of the augmented matrix). ``method="euler"``: ``A_d,i = I + Ts A_i``, ``B_d,i = Ts B_i``.

    The discrete TS model ``Σ h_i (A_d,i, B_d,i)`` is in general **not** the ZOH of the blended
    model ``Σ h_i (A_i, B_i)``: the exponential is not affine. The returned model's
    ``discretization`` (a [`DiscretizationInfo`][tstoolbox.DiscretizationInfo]) says whether it is
    exact here, decided by comparing both at ``n_checks`` seeded premise points (memberships of
    random premise values when the model has premises; random convex weights otherwise) to ``rtol``.
    Note that the B_d,i may differ between vertices even when all continuous B_i are equal;
    ``input_matrix_varies`` reports it (PDC analysis then needs the pairwise conditions).

    Parameters
    ----------
    model : TSModel
        A continuous-time model (``dt is None``).
    Ts : float
        Sample time in seconds, > 0.
    method : {"zoh", "euler"}

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, discretize
    >>> m = TSModel.from_vertices([[[0.0, 1.0], [0.0, 0.0]]], [[0.0], [1.0]])
    >>> d = discretize(m, 0.1)
    >>> d.B[0].round(4).tolist(), d.discretization.exact
    ([[0.005], [0.1]], True)
    """
    if not isinstance(model, TSModel):
        raise InvalidInputError(
            f"model must be a tstoolbox.TSModel; received {type(model).__name__}. "
            "Build one with sector_nonlinearity(quasi_lpv) or TSModel.from_vertices."
        )
    if model.is_discrete:
        raise InvalidInputError(
            f"model is already discrete (dt = {model.dt}); discretize needs a continuous model."
        )
    Ts = as_positive_scalar(Ts, "Ts")
    if method not in ("zoh", "euler"):
        raise InvalidInputError(f"method must be 'zoh' or 'euler'; received {method!r}.")
    n = model.n_states
    if method == "euler":
        Ad = np.eye(n) + Ts * model.A
        Bd = Ts * model.B
        _check_sample_time(model, Ts, Ad, Bd)
        exact, dev, npts = True, 0.0, 0
    else:
        with np.errstate(over="ignore", invalid="ignore"):
            Ad, Bd = zoh(model.A, model.B, Ts)
        _check_sample_time(model, Ts, Ad, Bd)
        rng = np.random.default_rng(seed)
        if model.premises is not None:
            lo = np.array([p.lo for p in model.premises])
            hi = np.array([p.hi for p in model.premises])
            h = model.memberships(rng.uniform(lo, hi, size=(n_checks, len(lo))))
        else:
            h = rng.dirichlet(np.ones(model.n_vertices), size=n_checks)
        Ab, Bb = model.blend_weights(h)
        Ad_true, Bd_true = zoh(Ab, Bb, Ts)
        Ad_ts = np.tensordot(h, Ad, axes=(1, 0))
        Bd_ts = np.tensordot(h, Bd, axes=(1, 0))
        scale = max(1.0, float(np.abs(Ad).max()), float(np.abs(Bd).max()))
        dev = float(max(np.abs(Ad_ts - Ad_true).max(), np.abs(Bd_ts - Bd_true).max()) / scale)
        exact = dev <= rtol
        npts = n_checks
    bscale = float(np.abs(Bd).max())  # relative to B_d's own size (no floor of 1)
    varies = bool(np.any(np.abs(Bd - Bd[0]) > 1e-12 * bscale))
    info = DiscretizationInfo(
        method=method,
        Ts=Ts,
        exact=bool(exact),
        max_deviation=dev,
        tol=rtol,
        n_points=npts,
        input_matrix_varies=varies,
    )
    return model.replace(A=Ad, B=Bd, dt=Ts, discretization=info)
