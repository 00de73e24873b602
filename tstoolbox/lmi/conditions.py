"""The generic region LMI and the PDC condition builders (internal).

Region LMI (Chilali & Gahinet 1996), built once from the characteristic matrices ``(L, M)``::

    M_D(A, X) = L ⊗ X + M ⊗ (A X) + Mᵀ ⊗ (A X)ᵀ ≺ 0,    X ≻ 0.

For a weighted combination ``Σ w_ij Υ_ij`` (see :mod:`tstoolbox.lmi.relaxations`) the LMI is
``(Σ w_ij) L ⊗ X + M ⊗ S + Mᵀ ⊗ Sᵀ ≺ 0`` with ``S = Σ w_ij (A_i X + B_i M_j)``
(synthesis, ``M_j = K_j X``) or ``S = Σ w_ij (A_i + B_i K_j) X`` (analysis with given gains).
"""

from __future__ import annotations

import numpy as np

from ..regions import Region
from .program import Aff, LMIProgram, kron
from .relaxations import Combination

__all__ = ["add_combination_lmis", "region_lmi"]


def region_lmi(L: np.ndarray, M: np.ndarray, X: Aff, AX: Aff, weight: float = 1.0) -> Aff:
    """``weight · L ⊗ X + M ⊗ AX + Mᵀ ⊗ AXᵀ`` (the Chilali–Gahinet region LMI, ``≺ 0``)."""
    return kron(weight * L, X) + kron(M, AX) + kron(M.T, AX.T)


def _key(*arrays: np.ndarray) -> bytes:
    return b"".join(np.round(np.asarray(a, float), 12).tobytes() for a in arrays)


def add_combination_lmis(
    prog: LMIProgram,
    region: Region,
    X: Aff,
    combos: list[Combination],
    A: np.ndarray,
    B: np.ndarray,
    *,
    K: np.ndarray | None = None,
    Ms: list[Aff] | None = None,
) -> int:
    """Add one strict LMI per (combination, region part); return how many duplicates were dropped.

    Give ``K`` (r, m, n) for analysis with fixed gains (``S = Σ w (A_i + B_i K_j) X``) or ``Ms``
    (list of r affine m×n expressions) for synthesis (``S = Σ w (A_i X + B_i M_j)``); with
    neither, ``S = Σ w A_i X`` (open loop, diagonal combinations).
    """
    seen: set[bytes] = set()
    dropped = 0
    parts = [(p, *p.characteristic_matrices()) for p in region.parts]
    for combo in combos:
        W = combo.total
        if Ms is None:
            G = np.zeros_like(A[0])
            for i, j, w in combo.weights:
                G = G + w * (A[i] if K is None else A[i] + B[i] @ K[j])
            key = _key([W], G)
            if key in seen:
                dropped += 1
                continue
            seen.add(key)
            S = G @ X
        else:
            Aw = np.zeros_like(A[0])
            Bj: dict[int, np.ndarray] = {}
            for i, j, w in combo.weights:
                Aw = Aw + w * A[i]
                Bj[j] = Bj.get(j, 0.0) + w * B[i]
            key = _key([W], Aw, *[np.concatenate([[j], Bj[j].ravel()]) for j in sorted(Bj)])
            if key in seen:
                dropped += 1
                continue
            seen.add(key)
            S = Aw @ X
            for j in sorted(Bj):
                S = S + Bj[j] @ Ms[j]
        for part, L, Mc in parts:
            prog.add(
                f"region {part!r} {combo.label}",
                region_lmi(L, Mc, X, S, W),
                "strict",
                f"{combo.formula}  with Υ_ij = L⊗X + M⊗(G_ij X) + Mᵀ⊗(G_ij X)ᵀ for {part!r}",
            )
    return dropped
