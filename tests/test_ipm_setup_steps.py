"""The built-in IPM's set-up and iteration shortcuts against the plain computations they replace.

`_min_eig` (the start's smallest eigenvalues by Cholesky screening) against ``eigvalsh`` of
every block, bit for bit, also with ties, weights and extreme units; `_start` against the
same start computed from every block's eigenvalues; `_build`'s shared selectors and deferred
``F`` against a program whose selectors are copies; `_newton_step`'s mixed path (from
`MIXED_MIN_N` on) against the exact one, equal to rounding.
"""

from __future__ import annotations

import numpy as np
import pytest

from tstoolbox.lmi.backends import ipm as ipm_mod
from tstoolbox.lmi.engine.program import KronAff, LMIProgram


def _spd(rng: np.random.Generator, K: int, s: int, lo: float, hi: float) -> np.ndarray:
    """K symmetric blocks with eigenvalues in [lo, hi] (any sign)."""
    Q = np.linalg.qr(rng.standard_normal((K, s, s)))[0]
    ev = rng.uniform(lo, hi, (K, s))
    return (Q * ev[:, None, :]) @ np.swapaxes(Q, 1, 2)


def _stack(S: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return S, np.abs(S).sum(axis=2).max(axis=1), w


def _ref_min(stacks: list) -> float:
    return min(float((np.linalg.eigvalsh(S)[:, 0] / w).min()) for S, _, w in stacks)


@pytest.mark.parametrize("unit", [1e-150, 1e-3, 1.0, 1e150])
@pytest.mark.parametrize("case", ["generic", "near ties", "equal blocks", "weights"])
def test_min_eig_is_the_eigenvalue_minimum_bit_for_bit(case: str, unit: float) -> None:
    rng = np.random.default_rng(["generic", "near ties", "equal blocks", "weights"].index(case))
    K, s = 120, 12
    S = _spd(rng, K, s, -2.0, 3.0)
    w = np.ones(K)
    if case == "near ties":  # λ_min moved to within a few ulps of one value in 40 blocks
        lam, V = np.linalg.eigh(S[:40])
        lam[:, 0] = -2.5 * (1.0 + 4e-16 * rng.integers(-3, 4, 40))
        S[:40] = (V * lam[:, None, :]) @ np.swapaxes(V, 1, 2)
    elif case == "equal blocks":  # the same block many times: every test fails alike
        S[10:90] = S[10]
    elif case == "weights":  # strict LMIs of a relative-margin re-solve
        w = rng.uniform(0.01, 10.0, K)
    S = S * unit
    stacks = [_stack(S[:70], w[:70]), _stack(S[70:], w[70:])]
    calls: list[int] = []
    real = ipm_mod._eigvalsh

    def spy(T: np.ndarray) -> np.ndarray:
        calls.append(T.shape[0])
        return real(T)

    ipm_mod._eigvalsh = spy
    try:
        got = ipm_mod._min_eig(stacks, np.inf)
        below = ipm_mod._min_eig(stacks, -np.inf)  # an m given below every block: kept
        known = ipm_mod._min_eig(stacks, 2.0 * unit)  # one above: not
    finally:
        ipm_mod._eigvalsh = real
    want = _ref_min(stacks)
    assert got == want and known == want and below == -np.inf
    if case == "generic":  # the screening computes a few blocks' eigenvalues, not all
        assert sum(calls) < K / 2


def test_min_eig_needs_the_margin() -> None:
    """Blocks whose λ_min lies a rounding error below the first value found are not ruled
    out: without the margin δ_k (SCREEN_ERR = 0 and a test at exactly c = w m) some
    eigenvalues would be missed; with it the answer is the minimum in every trial."""
    rng = np.random.default_rng(11)
    missed = 0
    for trial in range(40):
        S = _spd(rng, 60, 8, 0.5, 2.0)
        lam, V = np.linalg.eigh(S)
        lam[:, 0] = 0.1 * (1.0 + 2e-16 * rng.integers(-4, 5, 60))  # ties to a few ulps
        S = (V * lam[:, None, :]) @ np.swapaxes(V, 1, 2)
        stacks = [_stack(S, np.ones(60))]
        assert ipm_mod._min_eig(stacks, np.inf) == _ref_min(stacks), trial
        real = ipm_mod.SCREEN_ERR
        ipm_mod.SCREEN_ERR = 0.0
        try:
            missed += ipm_mod._min_eig(stacks, np.inf) != _ref_min(stacks)
        finally:
            ipm_mod.SCREEN_ERR = real
    assert missed > 0  # the margin is what makes it exact


def _region_program(m: int, shared: bool, nonstrict: int = 0, shift: float = 0.0):
    """Factored region-like LMIs over X (4×4) and M_0..M_{m-1} (2×4), as `_kron_program` of
    tests/test_ipm_kernels.py; ``shared``: one selector array for all LMIs (as the condition
    builders give), else a copy per LMI. ``nonstrict`` LMIs ``P ⪰ c_k I − D_k`` over a 3×3
    ``P``, ``D_k`` = ``shift`` I + a small spread: at ``P = 0`` definite (shift > 0), singular
    at the largest (shift = 0) or indefinite (shift < 0)."""
    rng = np.random.default_rng(4)
    prog = LMIProgram()
    prog.symmetric("X", 4)
    for i in range(m):
        prog.full(f"M{i}", 2, 4)
    P = prog.symmetric("P", 3) if nonstrict else None
    vX = prog.variable("X")
    vM = [prog.variable(f"M{i}") for i in range(m)]
    s = 8
    VX = np.zeros((2, s, 4))
    VM = np.zeros((1, s, 4))
    for t in range(2):
        VX[t, t * 4 + np.arange(4), np.arange(4)] = 1.0
    VM[0, 4 + np.arange(4), np.arange(4)] = 1.0
    for i in range(m):
        for j in range(i, m):
            vx, vm = (VX, VM) if shared else (VX.copy(), VM.copy())
            factors = {vX: (rng.standard_normal((2, s, 4)), vx),
                       vM[i]: (rng.standard_normal((1, s, 2)), vm)}
            if j > i:
                factors[vM[j]] = (rng.standard_normal((1, s, 2)), vm if shared else VM.copy())
            C = rng.standard_normal((s, s))
            prog.add(f"L{i}{j}", KronAff(-(C @ C.T) - s * np.eye(s), factors), "strict")
    for k in range(nonstrict):
        C = rng.standard_normal((3, 3))
        D = (shift + 0.01 * k) * np.eye(3) + 1e-3 * (C @ C.T) * (k > 0)
        prog.add(f"N{k}", -D - P, kind="nonstrict")  # S_k = P + D_k ⪰ 0
    return prog


def _ref_start(prog: LMIProgram, groups: list, N: int, y0):
    """`_start` from the eigenvalues of every block (the code before the screening)."""
    t_idx = N - 2
    y = np.zeros(N)
    if y0 is not None:
        y[: prog.n_vars] = y0[: prog.n_vars]
    S0 = [g.C - g.adj(y, t_idx, False) for g in groups]
    lam = [np.linalg.eigvalsh(S)[:, 0] for S in S0]
    scales = [np.abs(S).sum(axis=2).max(axis=1) for S in S0]
    strict = [g.wt > 0 for g in groups]
    lam_s = np.concatenate([lm[m] / g.wt[m] for lm, m, g in zip(lam, strict, groups,
                                                                  strict=True)])
    lam_n = np.concatenate([lm[~m] for lm, m in zip(lam, strict, strict=True)])
    sc_n = np.concatenate([sc[~m] for sc, m in zip(scales, strict, strict=True)])
    return (float(lam_s.min()) if lam_s.size else 0.0,
            float(lam_n.min()) if lam_n.size else 0.0,
            bool(lam_n.size and np.any(lam_n <= ipm_mod.INTERIOR_REL * sc_n)))


@pytest.mark.parametrize("shift", [-1.0, 0.0, 1.0])
def test_start_is_the_start_of_every_blocks_eigenvalues(shift: float) -> None:
    """Groups above `SCREEN_MIN_BLOCKS` (the 36 pair LMIs, 20 non-strict blocks): the start
    margin (from the smallest strict eigenvalue), the phase-1 verdict and its start value
    are those of the eigenvalues of every block; shift −1 / 0 / 1: the non-strict blocks
    indefinite, singular at their largest, definite."""
    prog = _region_program(8, True, nonstrict=20, shift=shift)
    groups, N, _ = ipm_mod._build(prog, "auto")
    assert max(g.K for g in groups) > ipm_mod.SCREEN_MIN_BLOCKS
    rng = np.random.default_rng(3)
    for y0 in (None, 0.1 * rng.standard_normal(prog.n_vars)):
        st = ipm_mod._start(prog, groups, N, y0, None)
        lmin, lmin_n, phase1 = _ref_start(prog, groups, N, y0)
        t_init = lmin - max(0.5 * abs(lmin), ipm_mod.START_SHIFT_REL * st.sbar,
                            ipm_mod.START_SHIFT_ABS)
        assert st.y[N - 2] == min(t_init, prog.t_cap - 1.0)
        assert (st.lmin_n, st.need_phase1) == (lmin_n, phase1)
    assert phase1 == (shift < 1.0)


def test_build_keeps_a_shared_selector_once_and_makes_f_when_used() -> None:
    """One selector array for every LMI: a broadcast view in the group (not K copies), F,
    Fᵀ, V̂ᵀ not made by a solve; the groups, A(y), A*(X), the Schur complement and the solve
    are those of the same program with a copy of the selectors per LMI, bit for bit."""
    progs = {sh: _region_program(6, sh) for sh in (True, False)}
    built = {sh: ipm_mod._build(p, "auto")[0] for sh, p in progs.items()}
    kron = {sh: [g for g in gs if isinstance(g, ipm_mod._Kron)] for sh, gs in built.items()}
    assert all(sl.V.strides[0] == 0 for g in kron[True] for sl in g.slots)
    assert not any(sl.V.strides[0] == 0 for g in kron[False] for sl in g.slots)
    rng = np.random.default_rng(9)
    N = progs[True].n_vars + 2
    y = rng.standard_normal(N)
    for ga, gb in zip(kron[True], kron[False], strict=True):
        assert ga.rows == gb.rows and np.array_equal(ga.sel, gb.sel)
        np.testing.assert_array_equal(ga.adj(y, N - 2, False), gb.adj(y, N - 2, False))
        X = rng.standard_normal(ga.C.shape)
        X = X + np.swapaxes(X, 1, 2)
        oa, ob = np.zeros(N), np.zeros(N)
        ga.op(X, oa, N - 2, False)
        gb.op(X, ob, N - 2, False)
        np.testing.assert_array_equal(oa, ob)
        assert ga.nbytes() == gb.nbytes()
    Xs, Zs = [], []
    for g in built[True]:  # a Schur complement and a start with these groups: F is not made
        A, B = rng.standard_normal((2, *g.C.shape))
        Xs.append(A @ np.swapaxes(A, 1, 2) + np.eye(g.s))
        Zs.append(B @ np.swapaxes(B, 1, 2) + np.eye(g.s))
    ipm_mod._schur(built[True], Xs, [np.linalg.cholesky(Z) for Z in Zs],
                   [np.linalg.cholesky(X) for X in Xs], N, N - 2, False)
    ipm_mod._start(progs[True], built[True], N, None, None)
    assert not any(a in g.__dict__ for g in kron[True] for a in ("F", "Ft", "Vt", "Ut"))
    ra, rb = (ipm_mod.ipm_solve(progs[sh], early_stop=False) for sh in (True, False))
    np.testing.assert_array_equal(ra.y, rb.y)
    assert ra.iterations == rb.iterations
    for ga in kron[True]:  # made on first use: the explicit [Û, V̂]
        V = np.concatenate([np.broadcast_to(sl.V, sl.V.shape).transpose(0, 2, 1, 3).reshape(
            ga.K, ga.s, -1) for sl in ga.slots], axis=2)
        np.testing.assert_array_equal(ga.F, np.concatenate([ga.Uf, V], axis=2))
        np.testing.assert_array_equal(ga.Vt, np.swapaxes(V, 1, 2))


def _structured_by_variable(lmi) -> bool:
    """`LMI.structured` by its definition, variable by variable (no identity shortcut)."""
    e, f = lmi.expr, lmi.factors
    return (isinstance(e, KronAff) and f is not None and set(f) == set(e.factors)
            and all(f[v][0] is U and f[v][1] is V for v, (U, V) in e.factors.items()))


def test_lmi_structured_shortcut_is_its_definition() -> None:
    prog = _region_program(3, True)
    lmi = prog.lmis[0]
    assert _structured_by_variable(lmi) and lmi.structured
    f = lmi.factors
    variants = {
        "reordered": dict(reversed(list(f.items()))),
        "other arrays": {v: (U.copy(), V) for v, (U, V) in f.items()},
        "fewer": dict(list(f.items())[:1]),
    }
    for name, g in variants.items():
        other = type(lmi)(lmi.name, lmi.expr, lmi.kind, factors=g)
        assert other.structured == _structured_by_variable(other), name
    assert type(lmi)(lmi.name, lmi.expr, lmi.kind, factors=variants["reordered"]).structured


def test_newton_step_mixed_path_equals_the_exact_one_to_rounding() -> None:
    """One predictor-corrector step at a strictly interior iterate: the mixed path (the
    predictor's dZ Z⁻¹ reused, μ_aff expanded) and the exact one agree to rounding."""
    prog = _region_program(6, True)
    groups, N, _ = ipm_mod._build(prog, "auto")
    st = ipm_mod._start(prog, groups, N, None, None)
    groups = [*groups, ipm_mod._cap(prog.t_cap, 0, N)]
    rng = np.random.default_rng(2)
    t_idx = N - 2
    Zs = [ipm_mod._slack(g, st.y, t_idx, False) for g in groups]
    Xs = []
    for g in groups:
        A = rng.standard_normal(g.C.shape)
        Xs.append(A @ np.swapaxes(A, 1, 2) / g.s + 0.1 * np.eye(g.s))
    Rxs = [np.linalg.cholesky(X) for X in Xs]
    Lzs = [np.linalg.cholesky(Z) for Z in Zs]
    M, Zinv, Lzis = ipm_mod._schur(groups, Xs, Lzs, Rxs, N, t_idx, False)
    b = np.zeros(N)
    b[t_idx] = 1.0
    nu = float(sum(g.s * g.K for g in groups))
    mu = sum(float(np.vdot(X, Z)) for X, Z in zip(Xs, Zs, strict=True)) / nu

    def Aop(blocks):
        out = np.zeros(N)
        for g, X in zip(groups, blocks, strict=True):
            g.op(X, out, t_idx, False)
        return out

    order = ipm_mod._step_order(Zs)
    out = []
    for mixed in (False, True):
        d = np.sqrt(np.diagonal(M).copy())
        cf = ipm_mod._SchurSystem(M.copy(), d, None)
        out.append(ipm_mod._newton_step(groups, Xs, Zs, Rxs, Lzs, Lzis, Zinv, cf, b, Aop, mu,
                                        nu, t_idx, False, order, mixed))
    (dy0, dX0, dZ0, *s0), (dy1, dX1, dZ1, *s1) = out
    assert 0 < s0[0] <= 1 and 0 < s0[1] <= 1 and 0 < s0[2] < 1  # a step, σ in (0, 1)
    np.testing.assert_allclose(s1, s0, rtol=1e-9)
    np.testing.assert_allclose(dy1, dy0, rtol=0, atol=1e-10 * np.abs(dy0).max())
    for a, c in zip(dX1 + dZ1, dX0 + dZ0, strict=True):
        np.testing.assert_allclose(a, c, rtol=0, atol=1e-10 * np.abs(c).max())


def test_selectors_that_differ_between_lmis_are_not_one_selector() -> None:
    """Unit-column selectors, but not the same in every LMI (every other LMI's M block in
    other rows): no shared selector (``sel`` None), and A(y), A*(X) equal the dense path's."""
    rng = np.random.default_rng(12)
    prog = LMIProgram()
    prog.symmetric("X", 4)
    prog.full("M", 2, 4)
    vX, vM = prog.variable("X"), prog.variable("M")
    s = 8
    VX = np.zeros((2, s, 4))
    for t in range(2):
        VX[t, t * 4 + np.arange(4), np.arange(4)] = 1.0
    VMs = [np.zeros((1, s, 4)) for _ in range(2)]
    for b, V in enumerate(VMs):
        V[0, 4 * b + np.arange(4), np.arange(4)] = 1.0
    for k in range(20):
        factors = {vX: (rng.standard_normal((2, s, 4)), VX),
                   vM: (rng.standard_normal((1, s, 2)), VMs[k % 2])}
        C = rng.standard_normal((s, s))
        prog.add(f"L{k}", KronAff(-(C @ C.T) - s * np.eye(s), factors), "strict")
    groups, N, _ = ipm_mod._build(prog, "auto")
    (g,) = [g for g in groups if isinstance(g, ipm_mod._Kron)]
    assert g.sel is None and g.rows is None
    dense = [d for d in ipm_mod._build(prog, "dense")[0] if d.K == g.K]
    assert len(dense) == 1 and np.array_equal(dense[0].ids, g.ids)
    y = rng.standard_normal(N)
    X = rng.standard_normal(g.C.shape)
    X = X + np.swapaxes(X, 1, 2)
    a, d = g.adj_vars(y), dense[0].adj_vars(y)
    np.testing.assert_allclose(a, d, rtol=0, atol=1e-12 * np.abs(d).max())
    oa, od = np.zeros(N), np.zeros(N)
    g.op_vars(X, oa)
    dense[0].op_vars(X, od)
    np.testing.assert_allclose(oa, od, rtol=0, atol=1e-12 * np.abs(od).max())
