"""Relaxations as pure algebra: each one's conditions imply Σ_i Σ_j h_i h_j Υ_ij ≺ 0."""

import numpy as np
import pytest

from tstoolbox import InvalidInputError
from tstoolbox.lmi import NoRelaxation, Polya, TanakaWang, Tuan
from tstoolbox.lmi.relaxations import get_relaxation


def _blend(U, h):
    return np.einsum("ki,kj,ijab->kab", h, h, U)


def _combo_value(U, combo):
    return sum(w * U[i, j] for i, j, w in combo.weights)


@pytest.mark.parametrize("relax", [NoRelaxation(), TanakaWang(), Tuan(), Polya(1), Polya(2)])
def test_conditions_imply_negativity_on_the_simplex(relax):
    # random symmetric Υ_ij, shifted until the relaxation's conditions just hold
    rng = np.random.default_rng(0)
    r, s = 3, 3
    for _ in range(5):
        U = rng.normal(size=(r, r, s, s))
        U = U + np.swapaxes(U, 2, 3)
        combos = relax.combinations(r)
        # smallest shift c with Σ w (Υ_ij − c I) ≺ 0 for every combination
        c = max(np.linalg.eigvalsh(_combo_value(U, cb)).max() / cb.total for cb in combos)
        U = U - (c + 1e-9) * np.eye(s)
        for cb in combos:
            assert np.linalg.eigvalsh(_combo_value(U, cb)).max() < 0
        h = rng.dirichlet(np.ones(r), size=2000)
        assert np.linalg.eigvalsh(_blend(U, h)).max() < 0


def test_counts_and_reductions():
    r = 4
    assert len(NoRelaxation().combinations(r)) == r * r
    assert len(TanakaWang().combinations(r)) == r + r * (r - 1) // 2
    assert len(Tuan().combinations(r)) == r * r
    implied = lambda i, j: (i, j) == (0, 1)  # noqa: E731
    assert len(TanakaWang().combinations(r, implied)) == r + r * (r - 1) // 2 - 1
    assert len(Tuan().combinations(r, implied)) == r * r - 2
    # Pólya of degree 0 is Tanaka–Wang: same weighted sums
    tw = sorted(tuple(sorted(c.weights)) for c in TanakaWang().combinations(r))
    p0 = sorted(tuple(sorted(c.weights)) for c in Polya(0).combinations(r))
    assert tw == p0
    assert "Υ_0,1" in TanakaWang().combinations(2)[2].formula  # 0-based, like the arrays
    assert get_relaxation("TUAN").name == "tuan"
    with pytest.raises(InvalidInputError, match="degree"):
        Polya(-1)
    with pytest.raises(InvalidInputError, match="relaxation"):
        get_relaxation(3)
