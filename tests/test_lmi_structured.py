"""Factored (Kronecker) LMIs in the modelling layer (issue 16).

The region LMIs are kept as `KronAff` (factors only, no dense coefficient arrays); the
certificate rebuilds them from the factors. These tests hold the factored form to independent
references: the dense reference formula ``region_lmi`` (``np.kron``), the dense coefficient
arrays built by einsum from the basis, and the certificate's numbers on the same program with
every LMI materialized as an ordinary dense `Aff`.
"""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.blocks.conditions import add_combination_lmis, region_lmi
from tstoolbox.lmi.blocks.relaxations import TanakaWang, diagonal
from tstoolbox.lmi.engine.certificate import _unit_selectors, _unit_term_sizes, check_program
from tstoolbox.lmi.engine.program import Aff, KronAff, LMIProgram, kron_coefficients

REGIONS = [ts.Disk(0.1, 0.9), ts.HalfPlane(-0.2) & ts.ConicSector(0.7),
           ts.VerticalStrip(-3.0, -0.5)]


def _model(n: int, m: int, r: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.standard_normal((r, n, n)), rng.standard_normal((r, n, m))


def _program(region, mode: str, n=3, m=2, r=3, seed=0):
    A, B = _model(n, m, r, seed)
    prog = LMIProgram()
    X = prog.symmetric("X", n)
    Ms = [prog.full(f"M{j}", m, n) for j in range(r)] if mode == "synthesis" else None
    K = np.random.default_rng(seed + 1).standard_normal((r, m, n)) if mode == "analysis" else None
    combos = TanakaWang().combinations(r) if mode != "open" else diagonal(r)
    add_combination_lmis(prog, region, X, combos, A, B, K=K, Ms=Ms)
    return prog, A, B, K, combos


def _random_point(prog: LMIProgram, seed: int = 3) -> np.ndarray:
    return np.random.default_rng(seed).standard_normal(prog.n_vars + 1)


@pytest.mark.parametrize("mode", ["synthesis", "analysis", "open"])
@pytest.mark.parametrize("region", REGIONS, ids=repr)
def test_factored_region_lmis_equal_the_reference_formula(region, mode: str) -> None:
    prog, A, B, K, combos = _program(region, mode)
    y = _random_point(prog)
    vals = prog.values(y)
    X = vals["X"]
    k = 0
    for part in region.parts:
        L, Mc = part.characteristic_matrices()
        for combo in combos:
            S = np.zeros_like(X)
            for i, j, w in combo.weights:
                if mode == "synthesis":
                    S += w * (A[i] @ X + B[i] @ vals[f"M{j}"])
                elif mode == "analysis":
                    S += w * (A[i] + B[i] @ K[j]) @ X
                else:
                    S += w * A[i] @ X
            ref = region_lmi(L, Mc, Aff(X), Aff(S), combo.total).value(np.zeros(0))
            lmi = prog.lmis[k]
            assert isinstance(lmi.expr, KronAff) and lmi.structured
            got = lmi.expr.value(y)
            assert np.allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
            # the dense coefficients built on demand give the same matrix
            dense = Aff(lmi.expr.const, lmi.expr.terms).value(y)
            assert np.allclose(dense, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
            k += 1
    assert k == len(prog.lmis)


@pytest.mark.parametrize("T", [1, 2, 3])
def test_kron_coefficients_and_unit_term_sizes_match_the_basis(T: int) -> None:
    prog = LMIProgram()
    prog.symmetric("X", 4)
    prog.full("M", 2, 4)
    rng = np.random.default_rng(T)
    for v in prog.variables:
        p, q = v.shape
        Kb, s = 5, 4 * (T + 1)
        U = rng.standard_normal((Kb, T, s, p))
        V = np.zeros((Kb, T, s, q))
        for kk in range(Kb):  # distinct unit columns, like the block selectors e_β ⊗ I
            perm = rng.permutation(s)[: T * q].reshape(T, q)
            for t in range(T):
                V[kk, t, perm[t], np.arange(q)] = 1.0
        ref = np.einsum("ktai,ijz,ktbj->kabz", U, v.basis(), V)
        ref = ref + np.swapaxes(ref, 1, 2)
        assert np.allclose(kron_coefficients(U, V, v), ref, rtol=0, atol=1e-13)
        ya = np.abs(rng.standard_normal((Kb, v.size)))
        want = np.einsum("kabz,kz->kab", np.abs(ref), ya)
        sel = _unit_selectors(V)
        assert sel is not None
        got = _unit_term_sizes(U, sel, v, ya)
        assert np.allclose(got, want, rtol=1e-13, atol=1e-13 * want.max())
        V[0, 0, 0, 0] += 0.5  # not a unit column any more: no shortcut
        assert _unit_selectors(V) is None


@pytest.mark.parametrize("T", [1, 2, 3])
def test_unit_term_sizes_with_the_same_selectors_in_every_lmi(T: int) -> None:
    """The shortcut for selectors shared by every LMI of a stack (the region LMIs' e_β ⊗ I:
    index arrays and scatter built once per structure) gives the basis' numbers, bit for bit
    the per-LMI path's, and is the path taken."""
    from tstoolbox.lmi.engine import certificate as cert

    prog = LMIProgram()
    prog.symmetric("X", 4)
    prog.full("M", 2, 4)
    rng = np.random.default_rng(10 + T)
    for v in prog.variables:
        p, q = v.shape
        Kb, s = 6, 4 * (T + 1)
        U = rng.standard_normal((Kb, T, s, p))
        V = np.zeros((Kb, T, s, q))
        perm = rng.permutation(s)[: T * q].reshape(T, q)
        for t in range(T):
            V[:, t, perm[t], np.arange(q)] = 1.0
        ref = np.einsum("ktai,ijz,ktbj->kabz", U, v.basis(), V)
        ref = ref + np.swapaxes(ref, 1, 2)
        ya = np.abs(rng.standard_normal((Kb, v.size)))
        want = np.einsum("kabz,kz->kab", np.abs(ref), ya)
        sel = _unit_selectors(V)
        assert sel is not None and np.all(sel == sel[:1])
        cert._SCATTERS.clear()
        got = _unit_term_sizes(U, sel, v, ya)
        assert np.allclose(got, want, rtol=1e-13, atol=1e-13 * want.max())
        assert bool(cert._SCATTERS) == (v.kind == "sym" or T > 1)  # the shortcut was taken
        # one more LMI with other selectors: the per-LMI path, the same bits for the others
        other = np.roll(sel[:1], 1, axis=2)
        mixed = _unit_term_sizes(np.concatenate([U, U[:1]]), np.concatenate([sel, other]), v,
                                 np.concatenate([ya, ya[:1]]))
        np.testing.assert_array_equal(mixed[:Kb], got)


def _densified(prog: LMIProgram) -> LMIProgram:
    """The same program with every LMI an ordinary dense `Aff` (no factors)."""
    out = LMIProgram(t_cap=prog.t_cap)
    out.variables, out.n_vars, out.initial = prog.variables, prog.n_vars, prog.initial
    for lmi in prog.lmis:
        out.add(lmi.name, Aff(lmi.expr.const, lmi.expr.terms), lmi.kind, lmi.formula,
                symmetric=True)
    return out


@pytest.mark.parametrize("equilibrate", [False, True])
def test_certificate_of_factored_lmis_equals_the_dense_one(equilibrate: bool) -> None:
    prog, *_ = _program(ts.Disk(0.0, 0.9) & ts.HalfPlane(0.5), "synthesis", n=4, m=2, r=4)
    X = prog.variable("X")
    Xa = Aff(np.zeros((4, 4)), {X: X.basis()})
    prog.add("X > 0", -Xa, "strict")
    # one factored LMI whose V is not made of unit columns: the chunked dense path
    rng = np.random.default_rng(5)
    U, V = rng.standard_normal((2, 6, 4)), rng.standard_normal((2, 6, 4))
    prog.add("general factors", KronAff(rng.standard_normal((6, 6)), {X: (U, V)}), "nonstrict")
    dense = _densified(prog)
    y = _random_point(prog)
    a, ma = check_program(prog, y, 1e-7, equilibrate=equilibrate)
    b, mb = check_program(dense, y, 1e-7, equilibrate=equilibrate)
    assert len(a) == len(b) == len(prog.lmis)
    for ca, cb in zip(a, b, strict=True):
        assert ca.name == cb.name
        assert ca.max_eig == pytest.approx(cb.max_eig, rel=1e-11, abs=1e-12 * cb.scale)
        assert ca.scale == pytest.approx(cb.scale, rel=1e-11)
    assert ma == pytest.approx(mb, rel=1e-9)
    # the standard form (other back ends) is built from the dense coefficients on demand
    sa, sb = prog.standard_form(full=True), dense.standard_form(full=True)
    assert abs(sa.A - sb.A).max() == 0.0 and np.array_equal(sa.b, sb.b)
    assert abs(sa.A_full - sb.A_full).max() == 0.0


def test_synthesis_program_keeps_no_dense_coefficients() -> None:
    """The region LMIs of a synthesis hold only their factors: a few kB, not s²·#variables."""
    from tstoolbox.lmi.backends import native

    captured: dict[str, LMIProgram] = {}
    real = native.NativeBackend.solve

    def spy(self, prog, solver, **kw):
        captured.setdefault("prog", prog)
        return real(self, prog, solver, **kw)

    rng = np.random.default_rng(2)
    n, m, r = 6, 2, 4
    A0 = 0.9 * np.linalg.qr(rng.standard_normal((n, n)))[0]
    A = A0 + 0.02 * rng.standard_normal((r, n, n))
    B = rng.standard_normal((n, m)) + 0.02 * rng.standard_normal((r, n, m))
    model = ts.TSModel.from_vertices(A, B, dt=0.1)
    native.NativeBackend.solve = spy
    try:
        design = ts.pdc_synthesis(model, region=ts.Disk(0.0, 0.95), relaxation="tanaka-wang")
    finally:
        native.NativeBackend.solve = real
    assert design.certificate.status == "feasible"
    prog = captured["prog"]
    region = [lmi for lmi in prog.lmis if lmi.name.startswith("region")]
    assert len(region) == r * (r + 1) // 2
    for lmi in region:
        assert lmi.structured
        held = sum(U.nbytes + V.nbytes for U, V in lmi.expr.factors.values())
        dense = 8 * lmi.size**2 * sum(v.size for v in lmi.expr.variables())
        # the factors may be views of one array shared by all combinations: count them whole
        assert held < dense


def test_batched_duplicate_keys_equal_the_reference_key() -> None:
    from tstoolbox.lmi.blocks.conditions import _key, _key_parts

    rng = np.random.default_rng(4)
    arrs = rng.standard_normal((6, 3, 2)) * np.array([1e-13, 1.0, 1e8, 0.0, 3.0, -2.0])[:, None,
                                                                                        None]
    assert _key_parts(arrs) == [_key(a) for a in arrs]
    A, B = _model(3, 1, 3, 7)
    B[:] = B[0]  # a common B: the pairs duplicate the diagonal combinations' data
    prog = LMIProgram()
    X = prog.symmetric("X", 3)
    Ms = [prog.full(f"M{j}", 1, 3) for j in range(3)]
    A[:] = A[0]
    dropped = add_combination_lmis(prog, ts.Disk(0, 0.9), X, diagonal(3), A, B, Ms=Ms)
    assert dropped == 0  # each diagonal combination has its own M_j
    K = np.zeros((3, 1, 3))
    prog2 = LMIProgram()
    X2 = prog2.symmetric("X", 3)
    assert add_combination_lmis(prog2, ts.Disk(0, 0.9), X2, diagonal(3), A, B, K=K) == 2
