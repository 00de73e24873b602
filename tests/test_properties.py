"""Property-based tests (hypothesis) on random multi-affine models."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tstoolbox import Premise, QuasiLPV, sector_nonlinearity, vertex_bits


@st.composite
def multi_affine_models(draw):
    p = draw(st.integers(1, 3))
    n = draw(st.integers(1, 4))
    m = draw(st.integers(1, 2))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-3, 1, size=p)
    hi = lo + rng.uniform(0.1, 4, size=p)
    # A(z) = Σ_S (Π_{j∈S} z_j) A_S over all subsets S: the general multi-affine matrix function.
    subsets = vertex_bits(p)
    coefA = rng.normal(size=(len(subsets), n, n))
    coefB = rng.normal(size=(len(subsets), n, m))

    def mono(z):
        return np.prod(np.where(subsets == 1, z, 1.0), axis=1)

    premises = [Premise(f"z{j}", (lo[j], hi[j])) for j in range(p)]
    lpv = QuasiLPV(
        lambda z: np.tensordot(mono(z), coefA, axes=1),
        lambda z: np.tensordot(mono(z), coefB, axes=1),
        premises,
    )
    pts = rng.uniform(lo, hi, size=(20, p))
    return lpv, pts


@settings(max_examples=40, deadline=None)
@given(multi_affine_models())
def test_random_multi_affine_models_are_reconstructed_exactly(case):
    lpv, pts = case
    ts = sector_nonlinearity(lpv)
    h = ts.memberships(pts)
    assert np.all(h >= -1e-15)
    np.testing.assert_allclose(h.sum(axis=1), 1.0, atol=1e-13)
    A, B = ts.blend(pts)
    for k, z in enumerate(pts):
        scale = max(1.0, np.abs(ts.A).max())
        np.testing.assert_allclose(A[k], lpv.A(z), atol=1e-12 * scale, rtol=0)
        np.testing.assert_allclose(B[k], lpv.B(z), atol=1e-12 * scale, rtol=0)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 5), st.integers(0, 1000))
def test_memberships_convex_over_the_box(p, seed):
    from tstoolbox import TSModel

    rng = np.random.default_rng(seed)
    lo = rng.uniform(-2, 0, size=p)
    hi = lo + rng.uniform(0.5, 3, size=p)
    r = 2**p
    ts = TSModel(
        np.zeros((r, 1, 1)),
        np.zeros((r, 1, 1)),
        premises=[Premise(f"z{j}", (lo[j], hi[j])) for j in range(p)],
    )
    z = rng.uniform(lo, hi, size=(100, p))
    z[0] = lo
    z[1] = hi
    h = ts.memberships(z)
    assert np.all(h >= -1e-15)
    np.testing.assert_allclose(h.sum(axis=1), 1.0, atol=1e-13)
    assert h[0, 0] == 1.0 and h[1, -1] == 1.0
