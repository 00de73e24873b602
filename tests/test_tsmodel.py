"""TSModel: memberships, blending, vertex ordering and validation."""

import numpy as np
import pytest

from tstoolbox import InvalidInputError, OutOfBoundsError, Premise, TSModel, vertex_bits


def two_premise_model():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(4, 3, 3))
    B = rng.normal(size=(4, 3, 2))
    prem = [Premise("a", (0.0, 2.0)), Premise("b", (-1.0, 3.0))]
    return TSModel(A, B, premises=prem)


def test_vertex_ordering_hand_worked():
    # z = (a, b) = (0.5, 0.0): w_a^0 = (2 - 0.5)/2 = 0.75, w_a^1 = 0.25,
    #                          w_b^0 = (3 - 0)/4 = 0.75,  w_b^1 = 0.25.
    # h1 = w_a^0 w_b^0, h2 = w_a^0 w_b^1, h3 = w_a^1 w_b^0, h4 = w_a^1 w_b^1 (paper ordering).
    m = two_premise_model()
    np.testing.assert_allclose(m.memberships([0.5, 0.0]), [0.5625, 0.1875, 0.1875, 0.0625])
    # at a corner exactly one vertex is active: (a=hi, b=lo) is vertex 3 (index 2)
    np.testing.assert_allclose(m.memberships([2.0, -1.0]), [0, 0, 1, 0])
    assert vertex_bits(3)[5].tolist() == [1, 0, 1]


def test_memberships_vectorized_convex():
    m = two_premise_model()
    rng = np.random.default_rng(2)
    z = rng.uniform([0, -1], [2, 3], size=(500, 2))
    h = m.memberships(z)
    assert h.shape == (500, 4)
    assert np.all(h >= 0)
    np.testing.assert_allclose(h.sum(axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(h[17], m.memberships(z[17]))


def test_blend_matches_weighted_sum():
    m = two_premise_model()
    z = np.array([[1.2, 0.4], [0.1, 2.9]])
    A, B = m.blend(z)
    h = m.memberships(z)
    assert A.shape == (2, 3, 3) and B.shape == (2, 3, 2)
    np.testing.assert_allclose(A[1], np.einsum("i,ijk->jk", h[1], m.A))
    np.testing.assert_allclose(B[0], np.einsum("i,ijk->jk", h[0], m.B))


def test_memberships_reject_outside_and_bad_shape():
    m = two_premise_model()
    with pytest.raises(OutOfBoundsError, match=r"'b' = 3\.5"):
        m.memberships([1.0, 3.5])
    with pytest.raises(InvalidInputError, match=r"shape \(p,\) or \(N, p\)"):
        m.memberships([1.0, 2.0, 3.0])
    with pytest.raises(InvalidInputError, match="finite"):
        m.memberships([np.nan, 0.0])
    with pytest.raises(InvalidInputError, match="no premises"):
        TSModel.from_vertices(m.A, m.B).memberships([0.0, 0.0])


def test_arrays_are_read_only():
    m = two_premise_model()
    with pytest.raises(ValueError):
        m.A[0, 0, 0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"A": np.zeros((2, 3)), "B": np.zeros((2, 3, 1))}, "3-D"),
        ({"A": np.zeros((2, 3, 2)), "B": np.zeros((2, 3, 1))}, r"\(r, n, n\)"),
        (
            {"A": np.zeros((2, 3, 3)), "B": np.zeros((2, 2, 1))},
            r"B must have shape \(r, n, m\) = \(2, 3, m\)",
        ),
        ({"A": np.full((1, 2, 2), np.inf), "B": np.zeros((1, 2, 1))}, "finite"),
        (
            {"A": np.zeros((1, 2, 2)), "B": np.zeros((1, 2, 1)), "dt": 0.0},
            "dt must be a finite number > 0",
        ),
        ({"A": np.zeros((1, 2, 2)), "B": np.zeros((1, 2, 1)), "dt": -1}, "dt"),
        (
            {"A": np.zeros((1, 2, 2)), "B": np.zeros((1, 2, 1)), "C": np.zeros((1, 3))},
            "C must have shape",
        ),
        (
            {
                "A": np.zeros((2, 2, 2)),
                "B": np.zeros((2, 2, 1)),
                "premises": [Premise("a", (0, 1))] * 2,
            },
            r"give 2\*\*2 = 4 vertices",
        ),
        ({"A": np.zeros((2, 2, 2)), "B": np.zeros((2, 2, 1)), "premises": ["a"]}, "Premise"),
        ({"A": np.zeros((1, 2, 2)), "B": np.zeros((1, 2, 1)), "state_names": ["x"]}, "state_names"),
    ],
)
def test_validation_errors(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        TSModel(**kwargs)


def test_from_vertices_shared_B_and_common_B():
    m = TSModel.from_vertices([np.eye(2), -np.eye(2)], [1.0, 0.0], dt=0.1)
    assert m.B.shape == (2, 2, 1) and m.common_B and m.is_discrete
    assert "common B" in repr(m)
    m2 = TSModel.from_vertices([np.eye(2), -np.eye(2)], [[[1.0], [0]], [[2.0], [0]]])
    assert not m2.common_B
    with pytest.raises(InvalidInputError, match=r"\(n, m\) = \(2, m\)"):
        TSModel.from_vertices([np.eye(2)], np.ones((3, 1)))
