"""sector_nonlinearity: exactness, ordering, and the multi-affine check."""

import numpy as np
import pytest

from tstoolbox import InvalidInputError, NotMultiAffineError, Premise, QuasiLPV, sector_nonlinearity


def pendulum_like():
    z1 = Premise("z1", (-0.5, 1.5))
    z2 = Premise("z2", (2.0, 4.0))
    z3 = Premise("z3", (-1.0, 1.0))

    def A(z):
        return np.array(
            [[0.0, 1.0, z[2]], [z[0] * z[1], -z[1], 1.0], [z[0] * z[1] * z[2], 0.0, -2.0]]
        )

    def B(z):
        return np.array([[0.0], [1.0 + z[0]], [z[2]]])

    def C(z):
        return np.array([[1.0, z[1], 0.0]])

    return QuasiLPV(A, B, [z1, z2, z3], C=C, state_names=["p", "v", "q"], input_names=["u"])


def test_exact_reconstruction_at_random_points():
    lpv = pendulum_like()
    ts = sector_nonlinearity(lpv)
    assert ts.A.shape == (8, 3, 3) and ts.B.shape == (8, 3, 1) and ts.C.shape == (8, 1, 3)
    assert ts.state_names == ("p", "v", "q")
    rng = np.random.default_rng(123)
    z = rng.uniform(lpv.lower, lpv.upper, size=(200, 3))
    A, B = ts.blend(z)
    h = ts.memberships(z)
    C = np.tensordot(h, ts.C, axes=(1, 0))
    for k in range(len(z)):
        np.testing.assert_allclose(A[k], lpv.A(z[k]), atol=1e-12, rtol=0)
        np.testing.assert_allclose(B[k], lpv.B(z[k]), atol=1e-12, rtol=0)
        np.testing.assert_allclose(C[k], lpv.C(z[k]), atol=1e-12, rtol=0)


def test_vertices_are_the_box_corners_in_paper_order():
    lpv = pendulum_like()
    ts = sector_nonlinearity(lpv)
    # vertex 6 (0-based) = binary 110: z1 upper, z2 upper, z3 lower
    np.testing.assert_array_equal(ts.A[6], lpv.A(np.array([1.5, 4.0, -1.0])))
    np.testing.assert_array_equal(ts.A[1], lpv.A(np.array([-0.5, 2.0, 1.0])))


def test_not_multi_affine_names_premise_and_entry():
    z1, z2 = Premise("alpha", (0.0, 1.0)), Premise("beta", (0.0, 1.0))
    lpv = QuasiLPV(lambda z: [[0.0, 1.0], [z[0], np.sin(z[1])]], np.array([[0.0], [1.0]]), [z1, z2])
    with pytest.raises(NotMultiAffineError, match=r"premise 'beta'.*A\[1, 1\]"):
        sector_nonlinearity(lpv)
    lpvb = QuasiLPV(np.eye(2), lambda z: [[z[0] ** 2], [1.0]], [z1])
    with pytest.raises(NotMultiAffineError, match=r"B\(z\).*'alpha'.*B\[0, 0\]"):
        sector_nonlinearity(lpvb)


def test_quasilpv_validation():
    z = Premise("z", (0.0, 1.0))
    with pytest.raises(InvalidInputError, match="at least one"):
        QuasiLPV(np.eye(2), np.ones((2, 1)), [])
    with pytest.raises(InvalidInputError, match="square"):
        QuasiLPV(np.ones((2, 3)), np.ones((2, 1)), [z])
    with pytest.raises(InvalidInputError, match=r"\(n, m\) = \(2, m\)"):
        QuasiLPV(np.eye(2), np.ones((3, 1)), [z])
    with pytest.raises(InvalidInputError, match="finite"):
        QuasiLPV(lambda q: [[np.nan, 0], [0, 0]], np.ones((2, 1)), [z])
    with pytest.raises(InvalidInputError, match="raised ZeroDivisionError"):
        QuasiLPV(lambda q: 1 / 0, np.ones((2, 1)), [z])
    with pytest.raises(InvalidInputError, match="QuasiLPV"):
        sector_nonlinearity("not a model")
    with pytest.raises(InvalidInputError, match="Premise"):
        QuasiLPV(np.eye(2), np.ones((2, 1)), [(0, 1)])
