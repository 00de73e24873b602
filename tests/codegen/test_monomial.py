"""The exact monomial rewrite of Σ h_i(z) K_i and its float32-justified pruning."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tstoolbox import InvalidInputError, Premise, TSModel, vertex_bits
from tstoolbox.codegen import (
    FLOAT32_UNIT_ROUNDOFF,
    hadamard_matrix,
    monomial_gains,
    transform_matrix,
)


def _model(bounds: list[tuple[float, float]], m: int, n: int) -> TSModel:
    r = 2 ** len(bounds)
    prem = [Premise(f"z{j}", b) for j, b in enumerate(bounds)]
    return TSModel(np.zeros((r, n, n)), np.zeros((r, n, m)), premises=prem)


@pytest.mark.parametrize("p", [1, 2, 3, 4])
def test_hadamard_inverse(p: int) -> None:
    H = hadamard_matrix(p)
    np.testing.assert_allclose(2**p * H.T @ H, np.eye(2**p), atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(
    p=st.integers(1, 3),
    seed=st.integers(0, 2**31 - 1),
    lo=st.floats(-50, 50),
    width=st.floats(0.01, 100),
)
def test_rewrite_equals_vertex_blend(p: int, seed: int, lo: float, width: float) -> None:
    rng = np.random.default_rng(seed)
    bounds = [(lo + k, lo + k + width * (k + 1)) for k in range(p)]
    K = rng.normal(size=(2**p, 2, 3)) * 10.0
    g = monomial_gains(K, bounds)
    model = _model(bounds, 2, 3)
    lo_a, hi_a = np.array(bounds).T
    z = np.vstack([rng.uniform(lo_a, hi_a, (50, p)), np.where(vertex_bits(p) == 1, hi_a, lo_a)])
    want = np.tensordot(model.memberships(z), K, axes=(1, 0))
    np.testing.assert_allclose(g.gain(z), want, rtol=0, atol=1e-12 * np.abs(K).max())
    # at the vertices the rewrite reproduces the vertex gains
    np.testing.assert_allclose(g.gain(z[-(2**p):]), K, rtol=0, atol=1e-12 * np.abs(K).max())
    # the normalised basis is well conditioned: |C_S| <= max_i |K_i| entrywise
    assert np.all(np.abs(g.coefficients) <= np.abs(K).max(axis=0) * (1 + 1e-12))


@pytest.mark.parametrize("frac", [0.5, 0.1, 0.93, 1.0, -0.2])
def test_any_centre_is_exact(frac: float) -> None:
    rng = np.random.default_rng(7)
    bounds = [(100.0, 100.5), (-4.47, -3.97), (-1.0, 2.0)]
    lo, hi = np.array(bounds).T
    c = lo + frac * (hi - lo)
    K = rng.normal(size=(8, 2, 3))
    g = monomial_gains(K, bounds, center=c)
    rho = np.maximum(np.abs(hi - c), np.abs(c - lo))
    assert np.allclose(g.center, c) and np.allclose(g.half_width, rho)
    z = np.vstack([rng.uniform(lo, hi, (100, 3)), np.where(vertex_bits(3) == 1, hi, lo)])
    assert np.all(np.abs(g.normalised(z)) <= 1 + 1e-12)
    want = np.tensordot(_model(bounds, 2, 3).memberships(z), K, axes=(1, 0))
    np.testing.assert_allclose(g.gain(z), want, rtol=0, atol=1e-11)
    if frac == 0.5:
        np.testing.assert_allclose(transform_matrix(lo, hi, c), hadamard_matrix(3), atol=1e-12)
    with pytest.raises(InvalidInputError, match="center"):
        monomial_gains(K, bounds, center=hi[:2])


def test_known_coefficients() -> None:
    # K(z) on [0, 4]: K_lo = 1, K_hi = 3 -> K = 2 + t, t = (z - 2) / 2
    g = monomial_gains(np.array([[[1.0]], [[3.0]]]), [(0.0, 4.0)])
    assert g.coefficients[:, 0, 0].tolist() == [2.0, 1.0]
    assert g.gain([3.0])[0, 0] == pytest.approx(2.5)
    # two premises on [-1, 1]: vertex order (z1, z2) = (-,-), (-,+), (+,-), (+,+)
    K = np.array([1.0, 2.0, 3.0, 4.0]).reshape(4, 1, 1)
    c = monomial_gains(K, [(-1, 1), (-1, 1)]).coefficients[:, 0, 0]
    # K = 2.5 + 0.5 z2 + 1.0 z1 + 0 z1 z2; index s: bit of premise 1 is the MSB
    np.testing.assert_allclose(c, [2.5, 0.5, 1.0, 0.0], atol=1e-15)


def test_pruning_drops_exact_structure_and_bounds_the_change() -> None:
    rng = np.random.default_rng(3)
    K = rng.normal(size=(4, 2, 5)) * 100
    K[:, :, 2] = K[0, :, 2]  # column independent of z -> 3 zero coefficients per row
    K[:, :, 4] = K[0, :, 4] * (1 + 1e-12 * rng.normal(size=(4, 2)))  # equal up to solver noise
    K[:, 1, 0] = 0.0
    exact = monomial_gains(K, [(-1, 1), (0, 2)])
    pruned = exact.pruned()
    C = pruned.coefficients
    assert np.all(C[1:, :, 2] == 0) and np.all(C[1:, :, 4] == 0) and np.all(C[:, 1, 0] == 0)
    assert np.all(C[0, :, 2] != 0) and np.all(C[0, :, 4] != 0)
    # exact zeros (column 2, entry (1, 0)) were zero already; the 6 noise terms of column 4 go
    assert pruned.n_terms == exact.n_terms - 6
    # the documented bound: |ΔK(z)| <= drop_tol Σ h |K_v| everywhere in the box
    tol = FLOAT32_UNIT_ROUNDOFF / 2
    assert np.all(pruned.dropped_bound <= tol * np.abs(K).min(axis=0) + 1e-300)
    z = np.vstack([rng.uniform([-1, 0], [1, 2], (400, 2)), [[-1, 0], [-1, 2], [1, 0], [1, 2]]])
    h = _model([(-1, 1), (0, 2)], 2, 5).memberships(z)
    delta = np.abs(pruned.gain(z) - np.tensordot(h, K, axes=(1, 0)))
    assert np.all(delta <= pruned.dropped_bound + 1e-13 * np.abs(K).max())
    assert np.all(delta <= tol * np.tensordot(h, np.abs(K), axes=(1, 0)) + 1e-13 * np.abs(K).max())
    # drop_tol = 0 keeps every non-zero coefficient (only the exact zeros go)
    kept = exact.pruned(0.0)
    assert kept.n_terms == np.count_nonzero(exact.coefficients)
    assert np.all(kept.dropped_bound == 0)


def test_pruning_keeps_entries_with_a_zero_vertex_gain() -> None:
    K = np.array([[[0.0]], [[1e-12]]])  # a vertex gain is exactly zero: the budget is zero
    pruned = monomial_gains(K, [(-1, 1)]).pruned()
    assert pruned.n_terms == 2


def test_invalid_inputs() -> None:
    with pytest.raises(InvalidInputError, match="r = 2\\*\\*p = 4"):
        monomial_gains(np.ones((2, 1, 1)), [(-1, 1), (-1, 1)])
    with pytest.raises(InvalidInputError, match="lo < hi"):
        monomial_gains(np.ones((2, 1, 1)), [(1, -1)])
    with pytest.raises(InvalidInputError, match="finite"):
        monomial_gains(np.full((2, 1, 1), np.nan), [(-1, 1)])
    g = monomial_gains(np.ones((2, 1, 1)), [(-1, 1)])
    with pytest.raises(InvalidInputError, match="drop_tol"):
        g.pruned(-1.0)
    with pytest.raises(InvalidInputError, match="shape"):
        g.gain(np.zeros(3))
