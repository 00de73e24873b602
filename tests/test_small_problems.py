"""The small-problem fast path (issue 25): each shortcut gives the numbers of the code it
replaces, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import tstoolbox as ts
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


def _fang_tanaka_wang_duals():
    """The Fang et al. 2006 Example 1 model's Tanaka–Wang point (infeasible): the program and
    the solver's duals that `dual_check` judges."""
    from tstoolbox.lmi.engine import certificate as C

    A = np.array([[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]],
                  [[-5.0, -4.33], [0.0, 0.05]]])
    B = np.array([[[1.0], [0.0]], [[8.0], [0.0]], [[3.0], [-1.0]]])
    seen = []
    real = C.dual_check

    def spy(prog, duals, *a, **k):
        seen.append((prog, duals))
        return real(prog, duals, *a, **k)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(C, "dual_check", spy)
        d = ts.pdc_synthesis(ts.TSModel.from_vertices(A, B), relaxation="tanaka-wang",
                             objective="margin")
    assert d.status == "infeasible" and seen
    return seen[0]


def test_small_farkas_checks_are_dense_and_agree_with_sparse(monkeypatch) -> None:
    """`dual_check` of a small program works on the dense constraint matrix (issue 25: scipy's
    per-call overhead was two thirds of it); the verdict and the bound are those of the sparse
    path, to rounding (the same products, summed in another order)."""
    from tstoolbox.lmi.engine import certificate as C

    prog, duals = _fang_tanaka_wang_duals()
    kinds = []
    real = C._nullspace_projector

    def spy(Ay, rows=None):
        kinds.append(isinstance(Ay, np.ndarray))
        return real(Ay, rows)

    monkeypatch.setattr(C, "_nullspace_projector", spy)
    dense = C.dual_check(prog, duals)
    assert kinds and all(kinds)
    kinds.clear()
    monkeypatch.setattr(C, "DENSE_ENTRIES", 0)
    sparse = C.dual_check(prog, duals)
    assert kinds and not any(kinds)
    assert dense.passed and sparse.passed and dense.support == sparse.support
    assert dense.margin_bound <= 1e-12 and sparse.margin_bound <= 1e-12
    assert np.isclose(dense.min_eig, sparse.min_eig, rtol=1e-9, atol=1e-15)
    # duals that are no certificate are refused by both paths alike
    bad = [-np.asarray(z) for z in duals]
    assert not C.dual_check(prog, bad).passed
    monkeypatch.setattr(C, "DENSE_ENTRIES", 1 << 16)
    assert not C.dual_check(prog, bad).passed


def test_model_memos_follow_the_data() -> None:
    """The memos of the unit choice, the Riccati hint and the vertex LQR reference (issue 25)
    are keyed by the exact data: other data give their own numbers (never the remembered
    ones), and no caller can change what is remembered through the arrays it receives."""
    from tstoolbox.lmi.engine import scaling as S
    from tstoolbox.lmi.engine.problem import StateData
    from tstoolbox.lmi.problems import pdc

    A = np.array([[[0.0, 1.0], [2.0, -1.0]], [[0.0, 1.0], [-1.0, -2.0]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [2.0]]])
    m1 = ts.TSModel.from_vertices(A, B)
    m2 = ts.TSModel.from_vertices(A, B * 1e6)  # inputs in other units
    m3 = ts.TSModel.from_vertices(A * 1e4, B)  # time in other units
    u1 = S.choose_unit_scaling(StateData(m1), inputs=True, time=True)
    u2 = S.choose_unit_scaling(StateData(m2), inputs=True, time=True)
    u3 = S.choose_unit_scaling(StateData(m3), inputs=True, time=True)
    assert u1 is None and u2 is not None and u3 is not None
    assert u2.inputs.tolist() == [1e-6] and u3.time == 1e-4
    assert S.choose_unit_scaling(StateData(m2), inputs=False, time=True) is None  # the flags
    u2.inputs[:] = 5.0
    assert S.choose_unit_scaling(StateData(m2), inputs=True, time=True).inputs.tolist() == [1e-6]

    h1 = S.riccati_hint(A[0], B[0], False)
    h2 = S.riccati_hint(A[1], B[1], False)
    hd = S.riccati_hint(0.5 * A[0], B[0], True)
    assert not np.array_equal(h1, h2) and not np.array_equal(h1, hd)
    h1[:] = 0.0
    assert np.all(np.linalg.eigvalsh(S.riccati_hint(A[0], B[0], False)) > 0)

    k1, k2 = pdc._lqr_norms(m1), pdc._lqr_norms(m2)
    assert np.allclose(k1, pdc._lqr_norms_of(m1), rtol=0, atol=0)
    assert np.allclose(k2, pdc._lqr_norms_of(m2), rtol=0, atol=0) and not np.allclose(k1, k2)
    k1[:] = -1.0
    assert np.all(pdc._lqr_norms(m1) > 0)
