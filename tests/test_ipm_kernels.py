"""The built-in IPM's per-block kernels against their plain numpy definitions.

The step length (`_step_length`: Cholesky tests that prune the blocks, eigenvalues only for
the few left) is held to the textbook fraction-to-boundary rule ``min(1, f / max_k λ_max(−L_k⁻¹
dS_k L_k⁻ᵀ))`` computed with ``eigvalsh`` on every block; the triangular inverse to
``np.linalg.inv``; the per-block definiteness mask to ``eigvalsh``; the Schur complement
formed from the Kronecker factors (every Gram-block layout) to the dense path, entry by entry.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from tstoolbox.lmi.backends import ipm as ipm_mod
from tstoolbox.lmi.engine.program import KronAff, LMIProgram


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


def test_tri_inv_and_not_pd() -> None:
    rng = np.random.default_rng(3)
    S = _spd(rng, 50, 17)
    L = np.linalg.cholesky(S)
    np.testing.assert_allclose(ipm_mod._tri_inv(L), np.linalg.inv(L), rtol=1e-10, atol=1e-12)
    T = S - np.linspace(0.0, 2.0, 50)[:, None, None] * np.eye(17) * np.linalg.eigvalsh(S)[:, :1,
                                                                                       None]
    expected = np.linalg.eigvalsh(T)[:, 0] > 0
    assert 0 < expected.sum() < 50
    np.testing.assert_array_equal(ipm_mod._not_pd(T.copy()), ~expected)
    with pytest.raises(np.linalg.LinAlgError):
        ipm_mod._tri_inv(np.zeros((2, 3, 3)))


def test_gufunc_cholesky_and_eigvalsh_are_numpys() -> None:
    """Issue 25's wrapper-free `_chol`/`_eigvalsh`/`_not_pd`: numpy's own results bit for bit,
    ``LinAlgError`` (what `_chol_all` and the solver catch) on a block that fails, no warning,
    and the caller's floating-point state untouched."""
    import warnings

    rng = np.random.default_rng(25)
    S = _spd(rng, 7, 5)
    np.testing.assert_array_equal(ipm_mod._chol(S), np.linalg.cholesky(S))
    np.testing.assert_array_equal(ipm_mod._eigvalsh(S), np.linalg.eigvalsh(S))
    bad = S.copy()
    bad[3] -= 2.0 * np.linalg.eigvalsh(S[3])[-1] * np.eye(5)  # one indefinite block
    nan0, nan_off = S.copy(), S.copy()
    nan0[5, 0, 0] = np.nan  # OpenBLAS's potrf reports success on both: no definiteness test
    nan_off[4, 3, 1] = nan_off[4, 1, 3] = np.nan
    before = np.geterr()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(np.linalg.LinAlgError):
            ipm_mod._chol(bad)
        assert ipm_mod._chol_all([S, bad]) is None
        for T, k in ((bad, 3), (nan0, 5), (nan_off, 4)):
            want = np.arange(7) != k
            np.testing.assert_array_equal(ipm_mod._not_pd(T.copy()), ~want)  # the stack
            for j in (k, (k + 1) % 7):  # one block at a time (potrf itself)
                assert ipm_mod._not_pd(T[j : j + 1].copy())[0] == (not want[j])
        np.testing.assert_array_equal(ipm_mod._not_pd(S.copy()), np.zeros(7, dtype=bool))
    assert np.geterr() == before


def test_floating_point_rule_made_once_is_np_errstates() -> None:
    """`_FPState` (the kernels' rule, built once): inside it numpy follows the rule as under
    ``np.errstate`` with the same keywords, nested uses each restore their own caller's
    state, and an exception raised inside leaves the caller's state as it was."""
    rule = dict(invalid="raise", over="ignore", divide="ignore", under="ignore")
    st = ipm_mod._FPState(**rule)
    before = np.geterr()
    with np.errstate(**rule):
        want = np.geterr()
    tok = st.enter()
    try:
        assert np.geterr() == want
        with pytest.raises(FloatingPointError):
            np.sqrt(np.array([-1.0]))
        inner = ipm_mod._FP_IGNORE.enter()
        assert np.geterr()["invalid"] == "ignore"
        assert np.isnan(np.sqrt(np.array([-1.0])))[0]
        ipm_mod._FP_IGNORE.leave(inner)
        assert np.geterr() == want
    finally:
        st.leave(tok)
    assert np.geterr() == before
    with pytest.raises(np.linalg.LinAlgError):  # raised inside `_chol`'s rule
        ipm_mod._chol(-np.eye(3)[None])
    assert np.geterr() == before


def _kron_program(kind: str, m: int = 4) -> LMIProgram:
    """Factored LMIs over X (4×4 symmetric) and M_0..M_{m-1} (2×4), pairs (i, j), i ≤ j.

    ``kind``: "region" (block selectors e_β ⊗ I in contiguous runs, as the region LMIs),
    "permuted" (distinct unit columns, the same for every LMI, rows not in one run) or
    "general" (dense random V).
    Every LMI has X (T = 2) and M_i (T = 1); the off-diagonal ones also M_j: variable pairs
    shared by many LMIs (X–X), by some (X–M_i) and by one LMI each (M_i–M_j). With m = 9 the
    X–M_i and X–M_j pairs of the off-diagonal group are shared too (one product per M), those
    of M_j with its LMIs in another order than the group's (`_Kron.inv_perm`).
    """
    rng = np.random.default_rng({"region": 0, "permuted": 1, "general": 2}[kind])
    prog = LMIProgram()
    prog.symmetric("X", 4)
    Ms = [prog.full(f"M{i}", 2, 4) for i in range(m)]
    del Ms
    vX = prog.variable("X")
    vM = [prog.variable(f"M{i}") for i in range(m)]
    s = 8

    def V_of(T: int, q: int, first: int) -> np.ndarray:
        V = np.zeros((T, s, q))
        if kind == "region":
            for t in range(T):
                V[t, (first + t) * q + np.arange(q), np.arange(q)] = 1.0
        elif kind == "permuted":
            # the same for every LMI (else not a shared selector), rows not in one run
            perm = np.roll(np.arange(s)[::-1], first)[: T * q].reshape(T, q)
            for t in range(T):
                V[t, perm[t], np.arange(q)] = 1.0
        else:
            V = rng.standard_normal((T, s, q))
        return V

    for i in range(m):
        for j in range(i, m):
            factors = {vX: (rng.standard_normal((2, s, 4)), V_of(2, 4, 0)),
                       vM[i]: (rng.standard_normal((1, s, 2)), V_of(1, 4, 1))}
            if j > i:
                factors[vM[j]] = (rng.standard_normal((1, s, 2)), V_of(1, 4, 1))
            C = rng.standard_normal((s, s))
            prog.add(f"L{i}{j}", KronAff(-(C @ C.T) - s * np.eye(s), factors), "strict")
    return prog


def _schur(prog: LMIProgram, structure: str, W: list, Z: list) -> np.ndarray:
    """The Schur matrix as the solver factors it: the lower triangle the groups add
    (`_schur_factor` reads only that; the structured groups do not write the mirror image
    above it), mirrored. The dense groups write both triangles: the callers compare the
    structured matrix with the dense one as written, both triangles."""
    groups, N, n_struct = ipm_mod._build(prog, structure)
    assert (n_struct == len(prog.lmis)) == (structure == "auto")
    M = np.zeros(N * N)
    for g in groups:
        Wg = np.stack([W[i] for i in g.ids])
        Lz = np.linalg.cholesky(np.stack([Z[i] for i in g.ids]))
        Lzi = ipm_mod._tri_inv(Lz)
        g.schur_vars(Wg, np.swapaxes(Lzi, 1, 2) @ Lzi, Lzi, np.linalg.cholesky(Wg), M)
    M = M.reshape(N, N)
    return M if structure == "dense" else np.tril(M) + np.tril(M, -1).T


@pytest.mark.parametrize("structure", ["auto", "dense"])
@pytest.mark.parametrize("keep", [True, False])
def test_raised_margin_slack_is_the_rebuilt_slack_bit_for_bit(structure: str, keep: bool,
                                                              monkeypatch) -> None:
    """`_lifted`'s slacks at a raised ``t`` (`_raised`: the iterate's slack with its diagonal
    redone from the kept diagonal of ``A(y)``, or rebuilt below `RAISE_MIN_SIZE`) are the
    numbers `_slack` gives at that point, bit for bit — strict groups (with ``t``) and a
    non-strict one (without: the same array back)."""
    monkeypatch.setattr(ipm_mod, "RAISE_MIN_SIZE", 0 if keep else 10**9)
    prog = _kron_program("region", 5)
    prog.add("P ⪰ I", np.eye(3) - prog.symmetric("P", 3), "nonstrict")  # a group without t
    groups, N, _ = ipm_mod._build(prog, structure)
    t_idx = N - 2
    rng = np.random.default_rng(7)
    y = rng.standard_normal(N)
    y2 = y.copy()
    y2[t_idx] += 0.37
    kept = 0
    for g in groups:
        Z, hd = ipm_mod._slack_hd(g, y, t_idx, False)
        np.testing.assert_array_equal(Z, ipm_mod._slack(g, y, t_idx, False))
        raised = ipm_mod._raised(g, Z, hd, y2, t_idx)
        np.testing.assert_array_equal(raised, ipm_mod._slack(g, y2, t_idx, False))
        if g._any_wt:
            assert raised is not Z and not np.array_equal(raised, Z)
            kept += hd is not None
        else:
            assert raised is Z and hd is None
    assert kept == (sum(g._any_wt for g in groups) if keep else 0)
    assert any(not g._any_wt for g in groups)


@pytest.mark.parametrize("kind", ["region", "permuted", "general"])
@pytest.mark.parametrize(("m", "half"), [(4, False), (9, False), (9, True)])
def test_structured_schur_complement_matches_the_dense_one(kind: str, m: int, half: bool,
                                                           monkeypatch) -> None:
    """``half``: the Schur size is above `MIXED_MIN_N`, and a diagonal slot pair's C/D
    product is formed on half its rows (`_half_cd`)."""
    monkeypatch.setattr(ipm_mod, "MIXED_MIN_N", 1 if half else 10**9)
    prog = _kron_program(kind, m)
    groups, _, _ = ipm_mod._build(prog, "auto")
    kron = [g for g in groups if isinstance(g, ipm_mod._Kron)]
    assert kron and all((g.rows is not None) == (kind == "region") for g in kron)
    assert all((g.sel is not None) == (kind != "general") for g in kron)
    # m = 9: shared pairs whose LMIs are permuted into their slices (scattered by inv_perm)
    assert any(g.inv_perm for g in kron) == (m == 9)
    rng = np.random.default_rng(5)
    W = list(_spd(rng, len(prog.lmis), 8, cond=1e2))
    Z = list(_spd(rng, len(prog.lmis), 8, cond=1e2))
    Ms, Md = _schur(prog, "auto", W, Z), _schur(prog, "dense", W, Z)
    assert np.abs(Md).max() > 0
    np.testing.assert_allclose(Ms, Md, rtol=0, atol=1e-12 * np.abs(Md).max())


def _schur_on(groups: list, N: int, prog: LMIProgram, W: list, Z: list) -> np.ndarray:
    """`_schur`'s lower triangle from the given groups (made once: their kept work arrays
    carry over between calls), mirrored."""
    M = np.zeros(N * N)
    for g in groups:
        Wg = np.stack([W[i] for i in g.ids])
        Lzi = ipm_mod._tri_inv(np.linalg.cholesky(np.stack([Z[i] for i in g.ids])))
        g.schur_vars(Wg, np.swapaxes(Lzi, 1, 2) @ Lzi, Lzi, np.linalg.cholesky(Wg), M)
    M = np.tril(M.reshape(N, N))
    return M + np.tril(M, -1).T


@pytest.mark.parametrize("kind", ["region", "general"])
def test_kept_work_arrays_and_run_layouts_leave_the_schur_complement_unchanged(
        kind: str, monkeypatch) -> None:
    """Every structured group keeps its work arrays for the solve (`_Kron._scratch`), every
    pair of one LMI each takes the run layout (`_Kron._kron_sum`) and the diagonal pairs
    the half C/D products (`_Kron._half_gather`): the Schur complement of a second iterate,
    built in the first one's buffers, is the dense one, and bit for bit the one fresh groups
    build — no number of the first iterate is left in it — and the buffers are reused."""
    monkeypatch.setattr(ipm_mod, "SCRATCH_MIN_BYTES", 0)
    monkeypatch.setattr(ipm_mod, "RUNS_MIN_SIZE", 1)
    monkeypatch.setattr(ipm_mod, "MIXED_MIN_N", 1)
    prog = _kron_program(kind, 9)
    groups, N, _ = ipm_mod._build(prog, "auto")
    kron = [g for g in groups if isinstance(g, ipm_mod._Kron)]
    assert kron and all(g.keeps_scratch for g in kron)
    assert any(not shared and a != b for g in kron for a, b, shared, *_ in g.pairs)
    rng = np.random.default_rng(11)
    n = len(prog.lmis)
    W1, Z1, W2, Z2 = (list(_spd(rng, n, 8, cond=1e2)) for _ in range(4))
    _schur_on(groups, N, prog, W1, Z1)
    bufs = {id(g): {k: v.ctypes.data for k, v in g._scratch_bufs.items()} for g in kron}
    assert all(bufs.values())
    got = _schur_on(groups, N, prog, W2, Z2)
    assert bufs == {id(g): {k: v.ctypes.data for k, v in g._scratch_bufs.items()} for g in kron}
    fresh = _schur_on(ipm_mod._build(prog, "auto")[0], N, prog, W2, Z2)
    np.testing.assert_array_equal(got, fresh)
    dense = _schur(prog, "dense", W2, Z2)
    np.testing.assert_allclose(got, dense, rtol=0, atol=1e-12 * np.abs(dense).max())


def test_the_schur_solve_reads_only_the_lower_triangle() -> None:
    """The structured groups write each Schur block once, on or below the diagonal
    (`_Kron.schur_vars`); that is sound only because the factorization and the solve read
    nothing above it: NaN there changes no digit of the equilibrated, factored solve."""
    prog = _kron_program("region")
    rng = np.random.default_rng(8)
    n = len(prog.lmis)
    groups, N, _ = ipm_mod._build(prog, "auto")
    Xs = [np.stack(list(_spd(rng, g.K, g.s, cond=1e2))) for g in groups]
    Zs = [np.stack(list(_spd(rng, g.K, g.s, cond=1e2))) for g in groups]
    Lzs = [np.linalg.cholesky(Z) for Z in Zs]
    Rxs = [np.linalg.cholesky(X) for X in Xs]
    M = ipm_mod._schur(groups, Xs, Lzs, Rxs, N, N - 2, False)[0]
    assert n > 0 and np.abs(np.triu(M, 1)).max() > 0  # the dense rows t, τ write above too
    rhs = rng.standard_normal(N)
    out = []
    for above in ("as written", "nan"):
        A = M.copy()
        if above == "nan":
            A[np.triu_indices(N, 1)] = np.nan
        d = np.sqrt(np.diagonal(A).copy())
        A /= d[:, None]
        A /= d[None, :]
        cf = ipm_mod._schur_factor(A)
        x, info = ipm_mod._potrs(cf, rhs / d, lower=0)
        assert info == 0
        out.append(x / d)
    assert np.all(np.isfinite(out[1]))
    np.testing.assert_array_equal(out[0], out[1])
    full = np.tril(M) + np.tril(M, -1).T  # and it is the solve of the symmetric matrix
    np.testing.assert_allclose(full @ out[0], rhs, rtol=0, atol=1e-9 * np.abs(rhs).max())


@pytest.mark.parametrize("kind", ["region", "permuted", "general"])
def test_structured_operator_and_adjoint_match_the_dense_ones(kind: str) -> None:
    prog = _kron_program(kind)
    rng = np.random.default_rng(6)
    X = list(_sym(rng, len(prog.lmis), 8))
    y = rng.standard_normal(prog.n_vars + 2)
    _assert_operator_and_adjoint_match(prog, X, y)


def _assert_operator_and_adjoint_match(prog: LMIProgram, X: list, y: np.ndarray) -> None:
    """``A*(X)`` and ``A(y)`` of the structured groups equal the dense groups'."""
    s = X[0].shape[0]
    out = {}
    for structure in ("auto", "dense"):
        groups, N, _ = ipm_mod._build(prog, structure)
        op = np.zeros(N)
        adj = [np.zeros((s, s))] * len(prog.lmis)
        for g in groups:
            g.op_vars(np.stack([X[i] for i in g.ids]), op)
            for i, A in zip(g.ids, g.adj_vars(y), strict=True):
                adj[i] = A
        out[structure] = (op, np.stack(adj))
    (op_s, adj_s), (op_d, adj_d) = out["auto"], out["dense"]
    np.testing.assert_allclose(op_s, op_d, rtol=0, atol=1e-12 * np.abs(op_d).max())
    np.testing.assert_allclose(adj_s, adj_d, rtol=0, atol=1e-12 * np.abs(adj_d).max())


def test_column_runs_that_cover_part_of_the_block_match_the_dense_path() -> None:
    """`_Kron.runs` (A(y), A*(X) one product per run of V̂'s columns): runs that leave
    columns of the block uncovered (H starts from zeros), two slots sharing a run, a common
    variable — operator, adjoint and Schur complement against the dense path."""
    rng = np.random.default_rng(21)
    prog = LMIProgram()
    prog.symmetric("X", 4)
    for i in range(3):
        prog.full(f"M{i}", 2, 4)
    vX = prog.variable("X")
    vM = [prog.variable(f"M{i}") for i in range(3)]
    s = 12

    def V_of(T: int, first: int) -> np.ndarray:
        V = np.zeros((T, s, 4))
        for t in range(T):
            V[t, (first + t) * 4 + np.arange(4), np.arange(4)] = 1.0
        return V

    for i in range(3):
        for j in range(i + 1, 3):
            factors = {vX: (rng.standard_normal((2, s, 4)), V_of(2, 0)),  # columns 0..7
                       vM[i]: (rng.standard_normal((1, s, 2)), V_of(1, 1)),  # 4..7, shared
                       vM[j]: (rng.standard_normal((1, s, 2)), V_of(1, 1))}
            C = rng.standard_normal((s, s))
            prog.add(f"L{i}{j}", KronAff(-(C @ C.T) - s * np.eye(s), factors), "strict")
    groups, N, _ = ipm_mod._build(prog, "auto")
    kron = [g for g in groups if isinstance(g, ipm_mod._Kron)]
    assert len(kron) == 1 and kron[0].runs and all(
        not (run.start == 0 and run.stop == s) for run, *_ in kron[0].runs)
    assert any(len(members) == 2 for _, _, members, *_ in kron[0].runs)
    assert any(common for _, common, *_ in kron[0].runs)
    _assert_operator_and_adjoint_match(prog, list(_sym(rng, len(prog.lmis), s)),
                                       rng.standard_normal(N))
    W = list(_spd(rng, len(prog.lmis), s, cond=1e2))
    Z = list(_spd(rng, len(prog.lmis), s, cond=1e2))
    Ms, Md = _schur(prog, "auto", W, Z), _schur(prog, "dense", W, Z)
    np.testing.assert_allclose(Ms, Md, rtol=0, atol=1e-12 * np.abs(Md).max())


#: run in a fresh interpreter: what glibc gives back depends on where the freed arrays lie in
#: the heap, and in the test process that depends on every test that ran before (the test
#: failed after some orders of the suite: arrays freed below live objects cannot be trimmed)
_KEPT_HEAP_CHILD = r"""
import numpy as np
from tstoolbox.lmi.backends import ipm as ipm_mod


def _rss():
    with open("/proc/self/status", encoding="ascii") as fh:
        return next(int(ln.split()[1]) * 1024 for ln in fh if ln.startswith("VmRSS:"))


def _churn():
    # RSS with 12 arrays of 8 MiB (below the 32 MiB mmap threshold) alive, and after
    arrs = [np.ones(2**20) for _ in range(12)]
    alive = _rss()
    del arrs
    return alive, _rss()


# a large solve's iterations free and re-allocate the same work arrays: inside, the memory
# stays with the process (no zero-filled page faults next iteration) ...
with ipm_mod._kept_heap(2**30):
    alive, freed = _churn()
    assert alive - freed < 0.1 * 96 * 2**20, ("inside", alive - freed)
# ... and after, glibc's own trim rule (2 x the mmap threshold) is back: of the 96 MiB freed,
# all but at most 64 MiB returns to the kernel
alive, freed = _churn()
assert alive - freed >= 24 * 2**20, ("after", alive - freed)
print("ok")
"""


@pytest.mark.skipif(ipm_mod._glibc() is None, reason="glibc's mallopt only")
def test_kept_heap_keeps_freed_memory_during_a_solve_and_gives_it_back_after() -> None:
    out = subprocess.run([sys.executable, "-c", _KEPT_HEAP_CHILD], capture_output=True,
                         text=True, timeout=120, check=False)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stdout + out.stderr
    # below HEAP_MIN_BYTES the context does nothing
    assert ipm_mod._kept_heap(ipm_mod.HEAP_MIN_BYTES - 1).lib is None


# --------------------------------------------------------------------------------------------
# Mixed-precision Schur solves (`_SchurSystem`: spotrf of a float32 copy, refinement in float64)


def _raw_schur(seed: int, N: int, cond: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(M, d, S)``: ``M = D S D`` with ``S`` SPD of unit diagonal, about ``cond``
    conditioned, and ``D = diag(d)`` spread over 1e∓3 (a Schur matrix before `_pdip`
    equilibrates it); its upper triangle is garbage, as `_schur` leaves it."""
    rng = np.random.default_rng(seed)
    Q = np.linalg.qr(rng.standard_normal((N, N)))[0]
    S = (Q * np.logspace(-np.log10(cond), 0.0, N)) @ Q.T
    e = np.sqrt(np.diag(S))
    S = S / e[:, None] / e[None, :]
    d = 10.0 ** rng.uniform(-3, 3, N)
    M = np.tril(S * d[:, None] * d[None, :]) + np.triu(rng.standard_normal((N, N)), 1)
    return M, d, S


def _mixed(M: np.ndarray, d: np.ndarray) -> ipm_mod._SchurSystem:
    N = M.shape[0]
    return ipm_mod._SchurSystem(M, d, np.empty((N, N), dtype=np.float32, order="F"))


def test_mixed_precision_solve_meets_lapack_dsposv_rule_in_any_units() -> None:
    N = 300
    M, d, S = _raw_schur(0, N, 1e5)
    h = np.random.default_rng(1).standard_normal(N) * d
    sysm = _mixed(M.copy(), d)
    assert sysm.c32 is not None and sysm.cf is None  # the float32 factor, not dpotrf
    dy = sysm.solve(h)
    assert sysm.c32 is not None  # refined, no fallback
    Sr = S + ipm_mod.SCHUR_REGULARIZATION * np.eye(N)  # the equilibrated system M̂ x = D⁻¹ h
    x = dy * d
    norm = np.abs(Sr).sum(axis=1).max()
    assert np.abs(h / d - Sr @ x).max() <= np.sqrt(N) * np.finfo(float).eps * norm * np.abs(x).max()
    ref = ipm_mod._SchurSystem(M.copy(), d, None).solve(h)  # the float64 path
    assert np.abs(dy - ref).max() <= 1e-9 * np.abs(ref).max()  # κ eps: the float64 accuracy
    # units: right-hand sides beyond float32's range (2^±140 ≈ 1e±42) and the matrix scaled
    # by 2^±120: every scaling is by powers of two, so the same digits, exactly scaled, and
    # no fallback
    for k in (-140, 140):
        dyk = sysm.solve(np.ldexp(h, k))
        assert sysm.c32 is not None
        np.testing.assert_array_equal(dyk, np.ldexp(dy, k))
    for k in (-60, 60):
        sk = _mixed(np.ldexp(M, 2 * k), np.ldexp(d, k))
        np.testing.assert_array_equal(sk.solve(h), np.ldexp(dy, -2 * k))
        assert sk.c32 is not None
    # scales beyond F32_SCALE_MAX: the float64 path, the same numbers as without the buffer
    big = np.ldexp(d, 110)  # ≈ 1e33 · d
    sb = _mixed(np.ldexp(M, 220), big)
    np.testing.assert_array_equal(sb.solve(h), ipm_mod._SchurSystem(np.ldexp(M, 220), big,
                                                                    None).solve(h))
    assert sb.c32 is None


def test_mixed_precision_falls_back_to_the_float64_solve() -> None:
    N = 200
    h = np.random.default_rng(2).standard_normal(N)
    # definite in float64, not (or too ill-conditioned to refine) in float32: spotrf fails or
    # the refinement cannot meet the rule; the answer is then dpotrf's on the intact matrix
    M, d, _ = _raw_schur(3, N, 1e11)
    ref = ipm_mod._SchurSystem(M.copy(), d, None).solve(h)
    sysm = _mixed(M.copy(), d)
    np.testing.assert_array_equal(sysm.solve(h), ref)
    assert sysm.c32 is None and sysm.cf is not None
    # a well-conditioned matrix but no refinement allowed: the rule is not met either
    M, d, _ = _raw_schur(4, N, 1e3)
    ref = ipm_mod._SchurSystem(M.copy(), d, None).solve(h)
    sysm = _mixed(M.copy(), d)
    assert sysm.c32 is not None
    old, ipm_mod.REFINE_MAX_STEPS = ipm_mod.REFINE_MAX_STEPS, 0
    try:
        np.testing.assert_array_equal(sysm.solve(h), ref)
    finally:
        ipm_mod.REFINE_MAX_STEPS = old
    assert sysm.c32 is None


def test_mixed_precision_solve_same_iterations_and_answer(monkeypatch) -> None:
    """The IPM with the mixed-precision solves on a small structured program (threshold
    lowered): the same statuses and iterations, ``y`` equal to rounding; its memory estimate
    counts the float32 copy (N² × 4 bytes)."""
    prog = _kron_program("region", 9)
    ref = ipm_mod.ipm_solve(prog, early_stop=False)  # to the optimum: ill-conditioned Schur
    groups, N, _ = ipm_mod._build(prog, "auto")
    before = ipm_mod.estimate_memory(groups, N)
    monkeypatch.setattr(ipm_mod, "MIXED_MIN_N", 1)
    calls = []
    real = ipm_mod._SchurSystem._refined

    def spy(self, *args):
        x = real(self, *args)
        calls.append(x is not None)
        return x

    monkeypatch.setattr(ipm_mod._SchurSystem, "_refined", spy)
    got = ipm_mod.ipm_solve(prog, early_stop=False)
    assert calls and all(calls)  # every solve refined, none fell back
    assert (got.status, got.reason, got.iterations) == (ref.status, ref.reason, ref.iterations)
    assert ref.status == "optimal" and ref.iterations > 8
    np.testing.assert_allclose(got.y, ref.y, rtol=0, atol=1e-9 * np.abs(ref.y).max())
    assert ipm_mod.estimate_memory(groups, N) == before + 4 * N * N
