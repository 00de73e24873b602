"""Lemmas used as LMI blocks: the bounded real lemma (moved out of ``hinf``, issue 21).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..engine.program import Aff, ScaleLaw, bmat, kron, law_power, variable_law, with_law

__all__ = ["bounded_real_law", "bounded_real_lmi"]


def bounded_real_law(X: Any, tau: Any, nw: int, nz: int, discrete: bool) -> ScaleLaw:
    """The law of the bounded-real-lemma block, derived from the laws of ``X`` and ``τ``.

    With ``X = c^p T X̃ T`` (sides of ``X``'s law), ``τ = c^q τ̃`` (``q = 0`` without ``τ``),
    the data by their roles (``A, B, Bw`` rates: ``c⁻¹``; ``Cz = C̃z T⁻¹``, ``Dzu = D̃zu S⁻¹``)
    and ``M_j`` with the law of ``K_j X``: ``G X = c^(p−1) T (G̃ X̃) T``, ``Cc X = c^p (C̃c X̃) T``,
    ``τ Bw = c^(q−1) T (τ̃ B̃w)``, the γ-blocks ``c^q``. Continuous, block order ``(x, w, z)``:
    the block is ``E_L Υ̃ E_R`` with ``E_L = diag(c⁻¹ T, I_nw, I_nz)``,
    ``E_R = diag(c^p T, c^q I_nw, c^q I_nz)`` exactly when ``p = q − 1`` (every entry
    checks: ``(x, x)``: ``−1 + p``, ``(x, w)``: ``−1 + q``, ``(x, z)``: ``−1 + q = p``, …) — the
    homogeneous H∞ form (``p = 0``, ``q = 1``) and the guaranteed cost (``p = −1``, no ``τ``).
    Any other powers have no such law: then the state part alone (exact when ``c = 1``,
    i.e. for a problem that is not time-scalable). Discrete (no time scaling), order
    ``(x, w, x, z)``: ``diag(T, I_nw, T, I_nz)`` on both sides. Empty ``w``/``z`` blocks are
    left out.

    Examples
    --------
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> prog = LMIProgram()
    >>> X = prog.symmetric("X", 2, role="state"); tau = prog.symmetric("tau", 1, role="scalar", time=1)
    >>> bounded_real_law(X, tau, 1, 2, False)
    ((('T', -1), 1, 2), ('T', (1, 1), (2, 1)))
    >>> bounded_real_law(X, tau, 1, 2, True)
    (('T', 1, 'T', 2), ('T', 1, 'T', 2))
    """
    law = variable_law(X)
    xs, p = law[0], law_power(law)
    q = 0 if tau is None else law_power(variable_law(tau))
    if xs not in ("T", "Tinv") or law[1] != xs:
        raise ValueError(f"the bounded real lemma needs X of a symmetric state law; received {law!r}")

    def blocks(*items: Any) -> tuple[Any, ...]:
        out = []
        for b, k in items:  # b a block, k its power of c
            if not isinstance(b, str) and b == 0:
                continue
            out.append((b, k) if k else b)
        return tuple(out)

    if discrete:
        side = blocks((xs, 0), (nw, 0), (xs, 0), (nz, 0))
        return (side, side)
    if p != q - 1:
        side = blocks((xs, 0), (nw, 0), (nz, 0))
        return (side, side)
    return (blocks((xs, -1), (nw, 0), (nz, 0)), blocks((xs, p), (nw, q), (nz, q)))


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

    The block is marked with its law (`bounded_real_law`, from the laws of ``X`` and ``τ``),
    so a relaxation's slack matrices over it need no law from the theorem.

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
        F = bmat([[-X, None, GX.T, CX.T],
                  [None, gw, Bw_.T, D_.T],
                  [GX, Bw_, -X, None],
                  [CX, D_, None, gz]])
    else:
        F = bmat([[GX + GX.T, Bw_, CX.T],
                  [Bw_.T, gw, D_.T],
                  [CX, D_, gz]])
    try:
        law = bounded_real_law(X, tau, nw, nz, discrete)
    except ValueError:  # X (or τ) is not a plain decision variable: no law to derive
        return F
    return with_law(F, law)
