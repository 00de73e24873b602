"""Lemmas used as LMI blocks: the bounded real lemma (moved out of ``hinf``, issue 21).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..engine.program import Aff, bmat, kron

__all__ = ["bounded_real_lmi"]


def bounded_real_lmi(GX: Any, Bw: np.ndarray, CX: Any, D: np.ndarray, X: Any, gamma: float,
                     discrete: bool, tau: Any = None) -> Aff:
    """The bounded-real-lemma block ``Υ`` (``≺ 0`` ⇒ ``‖z‖₂ < γ ‖w‖₂`` from ``x(0) = 0``).

    ``GX`` = closed-loop ``G X`` (``A_i X + B_i M_j``), ``CX`` = ``Cc X``
    (``Cz_i X + Dzu_i M_j``); affine in them, so weighted sums of ``Υ_ij`` are the relaxations'
    combinations. Continuous: ``[[GX + GXᵀ, Bw, CXᵀ], [Bwᵀ, −γI, Dᵀ], [CX, D, −γI]]``;
    discrete: ``[[−X, 0, GXᵀ, CXᵀ], [0, −γI, Bwᵀ, Dᵀ], [GX, Bw, −X, 0], [CX, D, 0, −γI]]``.

    With ``tau`` (a 1×1 decision variable ``τ > 0``) the constant blocks are multiplied by
    ``τ``: ``Ῡ(X, M, τ) = τ Υ(X/τ, M/τ)`` — the same condition (a positive multiple), but
    *homogeneous* in ``(X, M, τ)``, so ``X ⪯ I`` normalizes without loss of generality and an
    infeasibility certificate covers every X (no bound on X is needed).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> prog = LMIProgram(); X = prog.symmetric("X", 1)
    >>> F = bounded_real_lmi(-1.0 * X, np.ones((1, 1)), 1.0 * X, np.zeros((1, 1)), X, 1.0, False)
    >>> F.value(np.array([1.0]))     # G = −1, Bw = Cc = 1: ‖1/(s+1)‖∞ = 1, X = 1 at γ = 1
    array([[-2.,  1.,  1.],
           [ 1., -1.,  0.],
           [ 1.,  0., -1.]])
    """
    nw, nz = Bw.shape[1], D.shape[0]
    Bw_: Any
    D_: Any
    gw: Any
    gz: Any
    if tau is None:
        Bw_, D_, gw, gz = Bw, D, -gamma * np.eye(nw), -gamma * np.eye(nz)
    else:
        Bw_, D_ = kron(Bw, tau), kron(D, tau)
        gw, gz = kron(-gamma * np.eye(nw), tau), kron(-gamma * np.eye(nz), tau)
    if discrete:
        return bmat([[-X, None, GX.T, CX.T],
                     [None, gw, Bw_.T, D_.T],
                     [GX, Bw_, -X, None],
                     [CX, D_, None, gz]])
    return bmat([[GX + GX.T, Bw_, CX.T],
                 [Bw_.T, gw, D_.T],
                 [CX, D_, gz]])
