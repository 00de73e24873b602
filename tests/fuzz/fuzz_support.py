"""Shared pieces of the fuzz suite (tests/fuzz/, issue 27 item 6): random TS models in random
units, the call wrapper that lets only toolbox errors out, and an independent check of every
"feasible".

The independent check does not use the certificate code: it blends the closed loop
``A(h) = Σ_i Σ_j h_i h_j (A_i + B_i K_j)`` (open loop ``Σ_i h_i A_i`` without gains) at the
vertices and at memberships of random premise values, forms the region's LMI of Chilali &
Gahinet (IEEE TAC 41(3), 1996, Theorem 2.2) ``L ⊗ X + M ⊗ (A X) + Mᵀ ⊗ (A X)ᵀ`` with the
returned ``X`` (affine in ``A``, so for the double sum it is the h-weighted sum of the vertex-pair
LMIs the theorem relaxes), equilibrates it by its diagonal (a congruence: the sign is kept) and
asks numpy's ``eigvalsh`` for a negative largest eigenvalue. For a region inside the stability
region this is the Lyapunov derivative (decrease) of ``V = xᵀ X⁻¹ x``.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

import tstoolbox as ts

__all__ = ["FUZZ", "ScaledModel", "independent_region_check", "scaled_models", "toolbox_call"]


def FUZZ(max_examples: int) -> Any:
    """Deterministic hypothesis settings of the suite (derandomized, no database, no deadline).

    ``TSTOOLBOX_FUZZ_SCALE=k`` (environment) runs ``k`` times as many examples — a longer,
    still deterministic fuzz for a local hunt; CI runs the default (k = 1, ≤ 60 s in all).
    """
    k = float(os.environ.get("TSTOOLBOX_FUZZ_SCALE", "1"))
    return settings(derandomize=True, database=None, deadline=None,
                    max_examples=max(1, round(max_examples * k)),
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
                    print_blob=False)


@dataclass(frozen=True)
class ScaledModel:
    """A random model (``base``) and the same plant in other units (``scaled``):
    ``x = T x̃`` (``T = diag(tx)``), ``u = S ũ`` (``S = diag(su)``), time ``t̃ = t / c``
    (continuous: ``Ã = c T⁻¹ A T``, ``B̃ = c T⁻¹ B S``; discrete: no time factor)."""

    base: ts.TSModel
    scaled: ts.TSModel
    tx: np.ndarray
    su: np.ndarray
    c: float
    seed: int


@st.composite
def scaled_models(draw: Any, max_states: int = 4, max_inputs: int = 2, max_premises: int = 2,
                  decades: float = 4.0) -> ScaledModel:
    """Small TS models, continuous or discrete, common or vertex-dependent B, with premises of
    random bounds, and their copy in random state, input and time units (±``decades``)."""
    n = draw(st.integers(1, max_states))
    m = draw(st.integers(1, max_inputs))
    p = draw(st.integers(1, max_premises))
    discrete = draw(st.booleans())
    common_b = draw(st.booleans())
    seed = draw(st.integers(0, 2**32 - 1))
    lx = np.array(draw(st.lists(st.floats(-decades, decades), min_size=n, max_size=n)))
    lu = np.array(draw(st.lists(st.floats(-decades, decades), min_size=m, max_size=m)))
    lt = 0.0 if discrete else draw(st.floats(-decades, decades))
    rng = np.random.default_rng(seed)
    r = 2**p
    A = rng.normal(size=(r, n, n))
    B = rng.normal(size=(r, n, m))
    if common_b:
        B[:] = B[0]
    if discrete:  # spectral radii around 1: some stable, some not
        rho = max(float(np.abs(np.linalg.eigvals(Ai)).max()) for Ai in A)
        A *= rng.uniform(0.5, 1.5) / max(rho, 1e-12)
    else:  # shifted left by up to twice the largest real part: some stable, some not
        re = max(float(np.linalg.eigvals(Ai).real.max()) for Ai in A)
        A -= rng.uniform(0.0, 2.0) * max(re, 0.0) * np.eye(n)
    lo = rng.uniform(-3.0, 2.0, size=p)
    hi = lo + rng.uniform(0.1, 4.0, size=p)
    premises = tuple(ts.Premise(f"z{j}", (float(lo[j]), float(hi[j]))) for j in range(p))
    dt = 0.1 if discrete else None
    base = ts.TSModel(A, B, dt=dt, premises=premises)
    tx, su, c = 10.0**lx, 10.0**lu, 10.0**lt
    As = c * A * tx[None, None, :] / tx[None, :, None]
    Bs = c * B / tx[None, :, None] * su[None, None, :]
    scaled = ts.TSModel(As, Bs, dt=dt, premises=premises)
    return ScaledModel(base, scaled, tx, su, c, seed)


def toolbox_call(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)``; a toolbox error comes back as the exception object, anything
    else (a raw numpy/scipy/cvxpy/sympy error, a TypeError, …) fails the test, naming the call."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return fn(*args, **kwargs)
    except ts.TSToolboxError as err:
        return err
    except Exception as err:  # the invariant: nothing else escapes a public function
        raise AssertionError(
            f"{getattr(fn, '__name__', fn)} let a raw {type(err).__module__}.{type(err).__name__} "
            f"escape: {err!r}\nargs={args!r}\nkwargs={kwargs!r}") from err


def _memberships(model: ts.TSModel, n_samples: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.array([q.lo for q in model.premises])
    hi = np.array([q.hi for q in model.premises])
    z = rng.uniform(lo, hi, size=(n_samples, lo.size))
    return np.vstack([np.eye(model.n_vertices), model.memberships(z)])


def _equilibrated_max_eig(F: np.ndarray) -> np.ndarray:
    """Largest eigenvalue of ``D F D``, ``D = diag(|F_ii|)^(-1/2)`` (batched)."""
    F = 0.5 * (F + np.swapaxes(F, -1, -2))
    d = np.sqrt(np.abs(np.diagonal(F, axis1=-2, axis2=-1)))
    d = np.where(d > 0, d, 1.0)
    return np.linalg.eigvalsh(F / (d[..., :, None] * d[..., None, :]))[..., -1]


def independent_region_check(model: ts.TSModel, X: np.ndarray, K: np.ndarray | None,
                             region: Any, n_samples: int = 40, seed: int = 0) -> float:
    """Largest equilibrated eigenvalue of the region LMI of the blended loop over the vertices
    and ``n_samples`` sampled memberships (negative: the certificate's claim holds there); a
    non-positive-definite ``X`` gives ``+inf``."""
    X = 0.5 * (np.asarray(X, float) + np.asarray(X, float).T)
    if _equilibrated_max_eig(-X[None])[0] >= 0:
        return float("inf")
    H = _memberships(model, n_samples, seed)
    if K is None:
        Acl = np.einsum("si,inm->snm", H, model.A)
    else:
        G = model.A[:, None] + np.einsum("inm,jmk->ijnk", model.B, np.asarray(K, float))
        Acl = np.einsum("si,sj,ijnk->snk", H, H, G)
    L, M = region.characteristic_matrices()
    AX = Acl @ X
    F = _region_lmi(L, M, X, AX)
    return float(_equilibrated_max_eig(F).max())


def _region_lmi(L: np.ndarray, M: np.ndarray, X: np.ndarray, AX: np.ndarray) -> np.ndarray:
    """``L ⊗ X + M ⊗ AX + Mᵀ ⊗ (AX)ᵀ`` for a batch of ``AX`` (s, n, n)."""
    s, n = AX.shape[0], X.shape[0]
    k = L.shape[0]
    F = np.kron(L, X)[None].repeat(s, axis=0)
    XA = np.swapaxes(AX, 1, 2)
    for a in range(k):
        for b in range(k):
            blk = M[a, b] * AX + M[b, a] * XA
            F[:, a * n:(a + 1) * n, b * n:(b + 1) * n] += blk
    return F
