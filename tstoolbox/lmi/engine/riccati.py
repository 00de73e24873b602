"""Small Riccati equations of the LQR reference and the scaling hint (``Q = I``, ``R = I``).

`care_small` (continuous, one system) and `dlqr_small` (discrete, every vertex at once) are
the fast paths of `tstoolbox.lmi.problems.pdc`'s vertex LQR reference and of
`tstoolbox.lmi.engine.scaling.riccati_hint`; each checks its answer and falls back to scipy
(``solve_continuous_are``) or leaves the vertex to it.

Examples
--------
>>> import numpy as np
>>> P = care_small(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]))
>>> bool(np.allclose(P, [[np.sqrt(3.0), 1.0], [1.0, np.sqrt(3.0)]]))
True
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

__all__ = ["SDA_MAX_STEPS", "care_small", "dlqr_small"]


#: `dlqr_small`: doubling steps at most (quadratic convergence: ~7 on the benchmark models)
SDA_MAX_STEPS = 64


def dlqr_small(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The discrete LQR gains ``K_i = (I + B_iᵀP_iB_i)⁻¹B_iᵀP_iA_i`` of every vertex at once
    (``Q = I``, ``R = I``), and per vertex whether ``P_i`` was found (``ok``): the rest go to
    ``scipy.linalg.solve_discrete_are``.

    ``P_i`` is the stabilizing solution of ``P = AᵀPA − AᵀPB(I + BᵀPB)⁻¹BᵀPA + I`` by the
    structure-preserving doubling algorithm (Chu, Fan & Lin 2005, SDA-1, batched over the
    vertices): ``A₀ = A``, ``G₀ = BBᵀ``, ``H₀ = I``, ``W = I + G_k H_k``,
    ``A_{k+1} = A_k W⁻¹ A_k``, ``G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ``,
    ``H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k → P`` (quadratically, as ``ρ(A − BK)^{2^k}``). A vertex
    is ``ok`` only when its ``P`` is finite, its equation's residual is at rounding level
    against the equation's terms and ``A − BK`` is Schur stable (the stabilizing solution);
    the 16 (32) Riccati equations of the n = 8 (12) benchmark models take 1.0 (3) ms instead
    of scipy's 7.6 (24) ms (issue 25)."""
    r, n, _ = A.shape
    m = B.shape[2]
    eye = np.eye(n)
    Ak, G, H = A.copy(), B @ np.swapaxes(B, 1, 2), np.broadcast_to(eye, A.shape).copy()
    try:
        with np.errstate(all="ignore"):
            for _ in range(SDA_MAX_STEPS):
                W = eye + G @ H
                WiA, WiG = np.linalg.solve(W, Ak), np.linalg.solve(W, G)
                AT = np.swapaxes(Ak, 1, 2)
                Hn = H + AT @ H @ WiA
                G = G + Ak @ WiG @ AT
                Ak = Ak @ WiA
                step = np.abs(Hn - H).sum(axis=(1, 2))
                H = Hn
                if np.all(step <= 4 * np.finfo(float).eps * np.abs(H).sum(axis=(1, 2))):
                    break
            P = 0.5 * (H + np.swapaxes(H, 1, 2))
            BT, AT = np.swapaxes(B, 1, 2), np.swapaxes(A, 1, 2)
            PA, PB = P @ A, P @ B
            K = np.linalg.solve(np.eye(m) + BT @ PB, BT @ PA)
            corr = AT @ PB @ K  # AᵀPB (I + BᵀPB)⁻¹ BᵀPA
            res = np.abs(AT @ PA - P - corr + eye).sum(axis=(1, 2))
            terms = (np.abs(AT @ PA) + np.abs(P) + np.abs(corr)).sum(axis=(1, 2)) + n
            ok = np.isfinite(K).all(axis=(1, 2)) & (res <= 1e-10 * terms)  # NaN: False
            rho = np.full(r, np.inf)
            rho[ok] = np.abs(np.linalg.eigvals((A - B @ K)[ok])).max(axis=1, initial=0.0)
    except np.linalg.LinAlgError:  # a singular W: every vertex to scipy
        return np.zeros((r, m, n)), np.zeros(r, dtype=bool)
    return K, ok & (rho < 1.0)


def care_small(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """The stabilizing solution of ``AᵀP + PA − PBBᵀP + I = 0`` (``Q = I``, ``R = I``).

    From the stable invariant subspace ``[U₁; U₂]`` of the Hamiltonian
    ``H = [[A, −BBᵀ], [−I, −Aᵀ]]`` (ordered real Schur form), ``P = U₂ U₁⁻¹`` (Laub 1979) —
    a tenth of the time of ``scipy.linalg.solve_continuous_are`` on the small vertex models
    here (issue 25), whose answer is taken instead when the subspace has not dimension ``n``
    or the residual is not at rounding level relative to the equation's terms.
    """
    n = A.shape[0]
    H = np.block([[A, -B @ B.T], [-np.eye(n), -A.T]])
    try:
        _, U, sdim = linalg.schur(H, sort="lhp")
        if sdim == n:
            P = np.linalg.solve(U[:n, :n].T, U[n:, :n].T).T
            P = 0.5 * (P + P.T)
            PB = P @ B
            terms = 2 * np.abs(A.T @ P).sum() + np.abs(PB @ PB.T).sum() + n
            res = np.abs(A.T @ P + P @ A - PB @ PB.T + np.eye(n)).sum()
            if np.all(np.isfinite(P)) and res <= 1e-10 * terms:
                return P
    except (np.linalg.LinAlgError, ValueError):
        pass
    return linalg.solve_continuous_are(A, B, np.eye(n), np.eye(B.shape[1]))
