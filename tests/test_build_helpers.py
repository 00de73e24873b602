"""The build helpers of issue 25 give the arrays of the plain path, bit for bit.

A problem is built twice per call (scaled, then in the original coordinates), so the
modelling layer batches what it can: `symmetrized` (the dense, symmetrized blocks of a
relaxation with slack matrices), `shared_basis` (one read-only basis per variable shape) and
`norm_bound_lmis` (the vertices' norm bounds). Each must store exactly what the plain path
stores — the same bytes (signed zeros included) and the same memory layout — so every solver
answer is unchanged.
"""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.blocks.bounds import norm_bound, norm_bound_lmis
from tstoolbox.lmi.blocks.conditions import add_combination_lmis
from tstoolbox.lmi.blocks.relaxations import TanakaWang
from tstoolbox.lmi.engine.program import (
    Aff,
    KronAff,
    LMIProgram,
    shared_basis,
    symmetrized,
)

REGIONS = [ts.Disk(0.1, 0.9), ts.HalfPlane(-0.2) & ts.ConicSector(0.7),
           ts.VerticalStrip(-3.0, -0.5)]


def _region_program(region, n: int = 3, m: int = 2, r: int = 3, seed: int = 5) -> LMIProgram:
    rng = np.random.default_rng(seed)
    A, B = rng.standard_normal((r, n, n)), rng.standard_normal((r, n, m))
    prog = LMIProgram()
    X = prog.symmetric("X", n)
    Ms = [prog.full(f"M{j}", m, n) for j in range(r)]
    add_combination_lmis(prog, region, X, TanakaWang().combinations(r), A, B, Ms=Ms)
    return prog


def _same_array(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit for bit (signed zeros included), the same shape, dtype and memory layout."""
    return (a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
            and a.strides == b.strides)


@pytest.mark.parametrize("region", REGIONS, ids=repr)
def test_symmetrized_in_batches_equals_one_expression_at_a_time(region) -> None:
    """`symmetrized` (issue 25) gives, for every expression, the arrays `LMIProgram.add`
    stores when it symmetrizes that expression alone — the factored region LMIs batched."""
    prog = _region_program(region)
    exprs = [lmi.expr for lmi in prog.lmis]
    assert all(isinstance(e, KronAff) for e in exprs)
    M = prog.full("N", 2, 3)
    exprs.append(np.arange(9.0).reshape(3, 3) + M.T @ np.ones((2, 3)))  # a plain Aff too
    for e, got in zip(exprs, symmetrized(exprs), strict=True):
        alone = LMIProgram()
        alone.add("F", e if not isinstance(e, KronAff) else Aff(e.const, e.terms), "strict")
        want = alone.lmis[0].expr
        assert _same_array(got.const, want.const)
        assert list(got.terms) == list(want.terms)
        for v, c in want.terms.items():
            assert _same_array(got.terms[v], c), v.name


def test_shared_basis_is_read_only_and_the_basis_formula() -> None:
    """The declared variables share one read-only basis per shape (issue 25);
    `Variable.basis` gives a writable copy of the same array."""
    prog = LMIProgram()
    X, Y = prog.symmetric("X", 3), prog.symmetric("Y", 3)
    M = prog.full("M", 2, 3)
    vx, vy, vm = prog.variables
    assert X.terms[vx] is Y.terms[vy] is shared_basis("sym", 3, 3)
    assert not X.terms[vx].flags.writeable and not M.terms[vm].flags.writeable
    with pytest.raises(ValueError):
        X.terms[vx][0, 0, 0] = 2.0
    y = np.random.default_rng(0).standard_normal(prog.n_vars)
    for v, E in ((vx, X.terms[vx]), (vm, M.terms[vm])):
        fresh = v.basis()
        assert fresh.flags.writeable and _same_array(fresh, E)
        assert np.array_equal(E @ y[v.offset:v.offset + v.size], v.value(y))
    assert shared_basis("full", 2, 3) is not shared_basis("full", 3, 2)


@pytest.mark.parametrize("scaled", [False, True])
def test_norm_bound_lmis_equal_the_negated_bound_added_alone(scaled: bool) -> None:
    """`norm_bound_lmis` stores what ``prog.add(−norm_bound(M))`` does, for every ``M``; the
    matrices with the same basis and constant (exact bytes) share the arrays."""
    prog = LMIProgram()
    Ms = [prog.full(f"M{j}", 2, 3) for j in range(3)]
    Ms.append(Aff(-0.0 * np.ones((2, 3)), dict(Ms[0].terms)))  # −0.0: not Ms[0]'s constant
    Ms.append(prog.full("N", 2, 3) + np.arange(6.0).reshape(2, 3))
    s = np.array([10.0, 0.01]) if scaled else np.ones(2)
    R = np.diag([4.0, 0.25, 1e6]) if scaled else np.eye(3)
    got = norm_bound_lmis(Ms, 7.0, s, R)
    for M, G in zip(Ms, got, strict=True):
        alone = LMIProgram()
        alone.add("bound", -norm_bound(M, 7.0, s, R), "nonstrict")
        want = alone.lmis[0].expr
        assert _same_array(G.const, want.const)
        assert list(G.terms) == list(want.terms)
        for v, c in want.terms.items():
            assert _same_array(G.terms[v], c), v.name
    assert got[1].terms[prog.variables[1]] is got[0].terms[prog.variables[0]]
    assert got[3].const is not got[0].const and got[4].const is not got[0].const
