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
