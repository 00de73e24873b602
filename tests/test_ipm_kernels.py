"""The built-in IPM's per-block kernels against their plain numpy definitions.

The step length (`_step_length`: Cholesky tests that prune the blocks, eigenvalues only for
the few left) is held to the textbook fraction-to-boundary rule ``min(1, f / max_k λ_max(−L_k⁻¹
dS_k L_k⁻ᵀ))`` computed with ``eigvalsh`` on every block; the triangular inverse to
``np.linalg.inv``; the per-block definiteness mask to ``eigvalsh``.
"""

from __future__ import annotations

import numpy as np
import pytest

from tstoolbox.lmi.backends import ipm as ipm_mod


def _spd(rng: np.random.Generator, K: int, s: int, cond: float = 1e3) -> np.ndarray:
    Q = np.linalg.qr(rng.standard_normal((K, s, s)))[0]
    ev = np.exp(rng.uniform(0.0, np.log(cond), (K, s)))
    return (Q * ev[:, None, :]) @ np.swapaxes(Q, 1, 2)


def _sym(rng: np.random.Generator, K: int, s: int) -> np.ndarray:
    D = rng.standard_normal((K, s, s))
    return D + np.swapaxes(D, 1, 2)


def _exact(Ss: list, dSs: list, frac: float) -> float:
    lam = 0.0
    for S, dS in zip(Ss, dSs, strict=True):
        Li = np.linalg.inv(np.linalg.cholesky(S))
        B = -(Li @ dS @ np.swapaxes(Li, 1, 2))
        lam = max(lam, float(np.linalg.eigvalsh(0.5 * (B + np.swapaxes(B, 1, 2))).max()))
    return 1.0 if lam <= 0 else min(1.0, frac / lam)


def _blocks(seed: int, scale_d: float, ties: bool):
    rng = np.random.default_rng(seed)
    shapes = [(1, 1), (2, 12), (32, 24), (200, 24)]
    Ss = [_spd(rng, K, s) for K, s in shapes]
    if ties:  # dS = −c S + small: every block's λ within ~1e-4 of c (the "−X" part of dX)
        dSs = [-1.7 * S + 1e-5 * _sym(rng, *S.shape[:2]) for S in Ss]
    else:
        dSs = [scale_d * _sym(rng, K, s) for K, s in shapes]
    return Ss, dSs


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("scale_d", [1e-6, 1e-2, 1.0, 1e3, 1e8])
def test_step_length_matches_the_eigenvalue_rule(seed: int, scale_d: float) -> None:
    Ss, dSs = _blocks(seed, scale_d, ties=False)
    Ls = [np.linalg.cholesky(S) for S in Ss]
    exact = _exact(Ss, dSs, ipm_mod.STEP_FRACTION)
    for Lis in (None, [np.linalg.inv(L) for L in Ls]):
        got = ipm_mod._step_length(Ls, Lis, Ss, dSs, ipm_mod.STEP_FRACTION)
        assert got <= exact * (1 + 1e-12)  # never past the fraction-to-boundary point
        assert got >= exact / (1 + ipm_mod.STEP_REL_TOL) * (1 - 1e-12)
        if exact < 1.0:  # the step stays strictly inside: every block positive definite
            for S, dS in zip(Ss, dSs, strict=True):
                assert np.linalg.eigvalsh(S + got / ipm_mod.STEP_FRACTION * 0.999 * dS).min() > 0


def test_step_length_with_ties_and_no_binding_block() -> None:
    Ss, dSs = _blocks(7, 1.0, ties=True)
    Ls = [np.linalg.cholesky(S) for S in Ss]
    exact = _exact(Ss, dSs, 0.95)
    got = ipm_mod._step_length(Ls, None, Ss, dSs, 0.95)
    assert exact * (1 - 2 * ipm_mod.STEP_REL_TOL) <= got <= exact * (1 + 1e-12)
    # a direction into the cone (dS ⪰ 0) never limits the step; a tiny one neither
    assert ipm_mod._step_length(Ls, None, Ss, [S.copy() for S in Ss], 0.95) == 1.0
    assert ipm_mod._step_length(Ls, None, Ss, [-0.5 * S for S in Ss], 0.95) == 1.0
    assert ipm_mod._step_length(Ls, None, Ss, [-S for S in Ss], 0.95) == pytest.approx(0.95)


def test_tri_inv_and_pd_mask() -> None:
    rng = np.random.default_rng(3)
    S = _spd(rng, 50, 17)
    L = np.linalg.cholesky(S)
    np.testing.assert_allclose(ipm_mod._tri_inv(L), np.linalg.inv(L), rtol=1e-10, atol=1e-12)
    T = S - np.linspace(0.0, 2.0, 50)[:, None, None] * np.eye(17) * np.linalg.eigvalsh(S)[:, :1,
                                                                                       None]
    expected = np.linalg.eigvalsh(T)[:, 0] > 0
    assert 0 < expected.sum() < 50
    np.testing.assert_array_equal(ipm_mod._pd_mask(T.copy()), expected)
    with pytest.raises(np.linalg.LinAlgError):
        ipm_mod._tri_inv(np.zeros((2, 3, 3)))
