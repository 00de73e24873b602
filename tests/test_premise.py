"""Premise: bounds validation, weights, estimation."""

import numpy as np
import pytest

from tstoolbox import InvalidInputError, OutOfBoundsError, Premise


def test_weights_are_sector_weights():
    p = Premise("z", bounds=(-2.0, 6.0))
    np.testing.assert_allclose(p.weights(-2.0), [1.0, 0.0])
    np.testing.assert_allclose(p.weights(6.0), [0.0, 1.0])
    np.testing.assert_allclose(p.weights(0.0), [0.75, 0.25])
    w = p.weights(np.linspace(-2, 6, 11))
    assert w.shape == (11, 2)
    np.testing.assert_allclose(w.sum(axis=1), 1.0)
    # the weights reproduce z: z = w0 lo + w1 hi
    np.testing.assert_allclose(w @ np.array([-2.0, 6.0]), np.linspace(-2, 6, 11))


@pytest.mark.parametrize(
    ("bounds", "match"),
    [
        ((1.0, 1.0), "zero-width"),
        ((2.0, 1.0), "empty interval"),
        ((0.0, np.inf), "finite"),
        ((np.nan, 1.0), "finite"),
        ((0.0,), "pair"),
        ("ab", "pair"),
        (None, "bounds are required"),
    ],
)
def test_bad_bounds_raise(bounds, match):
    with pytest.raises(InvalidInputError, match=match):
        Premise("z", bounds=bounds)


def test_bad_name_and_func():
    with pytest.raises(InvalidInputError, match="name"):
        Premise("", bounds=(0, 1))
    with pytest.raises(InvalidInputError, match="callable"):
        Premise("z", bounds=(0, 1), func=3)


def test_out_of_bounds_is_rejected_not_clipped():
    p = Premise("speed", bounds=(0.0, 1.0))
    with pytest.raises(OutOfBoundsError, match=r"'speed' = 1\.5"):
        p.weights(1.5)
    # inside the tolerance it is used as is (never clipped)
    w = p.weights(1.0 + 1e-12)
    assert w[1] > 1.0


def test_evaluate_needs_func():
    p = Premise("c", bounds=(-1, 1), func=lambda x, e: np.cos(e[..., 0]))
    np.testing.assert_allclose(p.evaluate(np.zeros((3, 2)), np.zeros((3, 1))), [1, 1, 1])
    with pytest.raises(InvalidInputError, match="no func"):
        Premise("c", bounds=(-1, 1)).evaluate(np.zeros(2))


def test_estimate_widens_and_marks():
    p = Premise.estimate("sq", lambda x, e: x[..., 0] ** 2, state_box=[(-1.0, 2.0)], margin=0.1)
    assert p.estimated
    # true range [0, 4]; corners sampled so the max is seen exactly; widened by 10 % of the range
    assert p.hi == pytest.approx(4.0 + 0.4, rel=1e-6)
    assert p.lo < 0.0 and p.lo > -0.41
    assert "estimated" in p.note


def test_estimate_rejects_empty_box():
    with pytest.raises(InvalidInputError, match="empty"):
        Premise.estimate("z", lambda x, e: x[..., 0], state_box=[(1.0, 0.0)])
    with pytest.raises(InvalidInputError, match="non-finite"):
        Premise.estimate(
            "z", lambda x, e: np.where(x[..., 0] > 0.5, np.nan, 0.0), state_box=[(0.0, 1.0)]
        )
