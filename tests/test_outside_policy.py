"""The policy for premise values outside their bounds (issue 28): ``memberships(z,
outside="raise" | "clip")`` raises by default; the observer loop clips an estimate that left the
premise box, and ``SimulationResult`` counts the clipped record times next to the validity
exits."""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import InvalidInputError, OutOfBoundsError, Premise, TSModel, simulate


def _model() -> TSModel:
    # x1' = x2, x2' = -(1 + z) x1 - x2 + u with z = x1**2 on |x1| <= 1 (z in [0, 1])
    z = Premise("x1sq", (0.0, 1.0), func=lambda x, e=None: x[..., 0] ** 2)
    A = [[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [-2.0, -1.0]]]
    return TSModel.from_vertices(A, [[0.0], [1.0]], premises=[z], validity=[(-1, 1), (-3, 3)])


def test_memberships_raise_by_default_and_clip_on_request() -> None:
    m = _model()
    with pytest.raises(OutOfBoundsError, match="x1sq"):
        m.memberships(1.5)
    np.testing.assert_array_equal(m.memberships(1.5, outside="clip"), m.memberships(1.0))
    np.testing.assert_array_equal(m.memberships(-0.5, outside="clip"), m.memberships(0.0))
    np.testing.assert_array_equal(m.memberships(0.25, outside="clip"), m.memberships(0.25))
    A, _ = m.blend([[2.0], [0.5]], outside="clip")
    np.testing.assert_allclose(A[0], m.A[1]) and np.testing.assert_allclose(A[1], m.blend(0.5)[0])
    with pytest.raises(InvalidInputError, match=r"outside must be one of \['raise', 'clip'\]; "
                       "received 'extend'"):
        m.memberships(0.5, outside="extend")


def test_observer_loop_clips_an_estimate_outside_the_box_and_counts_it() -> None:
    m = _model()
    C = np.array([[1.0, 0.0]])
    of = ts.output_feedback_synthesis(m, C, controller={"decay_rate": 0.5},
                                      observer={"decay_rate": 2.0})
    assert of.status == "feasible"
    # the estimate starts at x1 = 2.5 (premise 6.25, far outside [0, 1]); the plant in the box
    ctl = ts.ObserverController(of, m, premises="estimated", xhat0=[2.5, 0.0])
    run = simulate(m, ctl, [[0.2, 0.0], [0.0, 0.0]], T=2.5, output_dt=0.05, n_sub=4)
    assert run.observer_clipped is not None and run.observer_clipped.shape == (2,)
    z_hat = run.xhat[..., 0] ** 2
    expected = (z_hat > 1.0 + 1e-9).sum(axis=1)
    np.testing.assert_array_equal(run.observer_clipped, expected)
    assert 0 < run.observer_clipped[0] < len(run.t)  # clipped at the start, not at the end
    text = run.summary()
    assert "observer memberships clipped to the premise box: 2/2 runs" in text
    assert f"run 0: at {int(expected[0])} of {len(run.t)} record times" in text
    err = np.abs(run.x - run.xhat).max(axis=2)
    assert np.all(err[:, -1] < 0.1 * err[:, 0])  # and the estimate converged
    # from the start inside the box: nothing clipped
    inside = simulate(m, ts.ObserverController(of, m, premises="estimated", xhat0=[0.5, 0.0]),
                      [[0.2, 0.0]], T=0.5, output_dt=0.05, n_sub=4)
    assert inside.observer_clipped.tolist() == [0]
    assert "clipped to the premise box: 0/1 runs" in inside.summary()
    # no observer: no count
    pdc = ts.pdc_synthesis(m)
    assert simulate(m, ts.PDCController(m, pdc.K), [[0.2, 0.0]], T=0.5, output_dt=0.05,
                    n_sub=4).observer_clipped is None
