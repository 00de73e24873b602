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


def _sin_x0(x: np.ndarray, e: object) -> np.ndarray:
    return np.sin(x[..., 0])


def test_premise_check_memo_is_outside_the_region_and_not_pickled() -> None:
    """check_premise_bounds remembers the premises it passed per region (issue 21 item 3) in a
    cache outside the region: a region checked against a premise with a lambda still pickles,
    and a pickled and loaded region is checked again (no memo travels with it)."""
    import pickle

    import tstoolbox as ts
    from tstoolbox.model.validity import check_premise_bounds

    v = ts.ValidityRegion.box([(-0.5, 0.5)])
    check_premise_bounds(v, [ts.Premise("lam", (-0.5, 0.5), func=lambda x, e: np.sin(x[..., 0]))])
    v2 = pickle.loads(pickle.dumps(v))          # the memo held an unpicklable premise
    assert np.array_equal(v2.H, v.H) and np.array_equal(v2.b, v.b)

    calls = []

    def counted(x: np.ndarray, e: object) -> np.ndarray:
        calls.append(1)
        return _sin_x0(x, e)

    p = ts.Premise("sin_x0", (-0.5, 0.5), func=counted)
    check_premise_bounds(v, [p])
    n = len(calls)
    assert n > 0
    check_premise_bounds(v, [p])                # memo: not evaluated again
    assert len(calls) == n
    w = pickle.loads(pickle.dumps(ts.ValidityRegion.box([(-0.5, 0.5)])))
    check_premise_bounds(w, [p])                # a new (loaded) region: checked
    assert len(calls) > n
    assert not any(isinstance(val, list) for val in vars(v).values())
