"""The small-problem fast path (issue 25): each shortcut gives the numbers of the code it
replaces, bit for bit."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from tstoolbox.lmi.backends.base import equilibrate
from tstoolbox.lmi.backends.native import _with_cap_row
from tstoolbox.lmi.engine import svec
from tstoolbox.lmi.engine.program import LMIProgram


def test_cap_row_is_the_stacked_matrix() -> None:
    rng = np.random.default_rng(0)
    for seed in range(60):
        m, n = (int(v) for v in rng.integers(1, 9, 2))
        A = sp.random(m, n, density=0.5, format="csc", random_state=seed)
        t = int(rng.integers(0, n))
        got = _with_cap_row(A, t)
        want = sp.vstack([sp.csc_matrix(([1.0], ([0], [t])), shape=(1, n)), A], format="csc")
        assert got.shape == want.shape
        for a in ("indptr", "indices", "data"):
            assert np.array_equal(getattr(got, a), getattr(want, a)), (seed, a)


def test_equilibration_without_rescaling_keeps_the_numbers() -> None:
    prog = LMIProgram()
    X = prog.symmetric("X", 2)
    prog.add("a", X - np.eye(2))
    prog.add("b", -2.0 * X, "nonstrict")
    sf = prog.standard_form(full=True)
    eq = equilibrate(sf)
    assert np.all(eq.sigma == 1.0)
    assert (eq.A != sf.A).nnz == 0 and np.array_equal(eq.b, sf.b)
    assert (eq.A_full != sf.A_full).nnz == 0 and np.array_equal(eq.b_full, sf.b_full)
    eq.b[:] = 7.0  # the solver's copy: the cached standard form is not touched
    assert not np.any(sf.b == 7.0)


def test_cached_einsum_is_numpys_optimized_einsum() -> None:
    rng = np.random.default_rng(1)
    U, Y, V = (rng.standard_normal(s) for s in ((5, 2, 3, 2), (5, 2, 2), (5, 2, 3, 2)))
    spec = "ktai,kij,ktbj->kab"
    want = np.einsum(spec, U, Y, V, optimize=True)
    assert np.array_equal(svec.einsum(spec, U, Y, V), want)
    n = len(svec._PATHS)
    assert np.array_equal(svec.einsum(spec, U, Y, V), want)
    assert len(svec._PATHS) == n  # the contraction order is found once per shapes


def test_small_problems_have_one_dense_group_per_block_size(monkeypatch) -> None:
    """Liu–Zhang on a 3-rule, 2-state model: dense LMIs of size 2 with 3, 8 and 11 variables
    form one group (padded with zero coefficients), and the answer is the unmerged one up to
    rounding (amplified near the boundary: this design holds by a relative margin of ~3e-7,
    and its gains move by ~1e-5 relative under rounding-level changes of the iterates)."""
    import tstoolbox as ts
    from tstoolbox.lmi.backends import ipm

    A = [[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]], [[-5.0, -4.33], [0.0, 0.05]]]
    B = [[[1.0], [0.0]], [[8.0], [0.0]], [[3.0], [-1.0]]]
    model = ts.TSModel.from_vertices(A, B)
    built: list = []
    build = ipm._build
    monkeypatch.setattr(ipm, "_build", lambda prog, st: built.append(build(prog, st)) or built[-1])
    merged = ts.pdc_synthesis(model, relaxation="liu-zhang", solver="ipm")
    sizes = [g.s for g in built[0][0] if isinstance(g, ipm._Dense)]
    assert len(sizes) == len(set(sizes))
    monkeypatch.setattr(ipm, "MERGE_MAX_VARS", 0)
    plain = ts.pdc_synthesis(model, relaxation="liu-zhang", solver="ipm")
    assert merged.status == plain.status == "feasible"
    assert np.allclose(merged.K, plain.K, rtol=1e-3)
    assert np.isclose(merged.certificate.margin, plain.certificate.margin, rtol=1e-2)


def test_standard_form_csc_is_scipys() -> None:
    from tstoolbox.lmi.engine.program import _csc

    rng = np.random.default_rng(2)
    for seed in range(80):
        m, n = (int(v) for v in rng.integers(1, 12, 2))
        k = int(rng.integers(0, m * n + 1))
        flat = rng.choice(m * n, size=k, replace=False)
        r, c, v = flat % m, flat // m, rng.standard_normal(k)
        parts = np.array_split(np.arange(k), 3)
        got = _csc([v[p] for p in parts], [r[p] for p in parts], [c[p] for p in parts], (m, n))
        want = sp.csc_matrix((v, (r, c)), shape=(m, n))
        for a in ("indptr", "indices", "data"):
            assert np.array_equal(getattr(got, a), getattr(want, a)), (seed, a)
    dup = _csc([np.array([1.0, 2.0])], [np.array([0, 0])], [np.array([1, 1])], (2, 2))
    assert dup.toarray()[0, 1] == 3.0  # duplicates summed, as scipy does
