"""Results carry the headline numbers (status, matrices, K, solver, times, margin)."""

import dataclasses

import numpy as np
import pytest

from tstoolbox import TSModel, lqr_then_verify, pdc_synthesis

A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
MODEL = TSModel.from_vertices(A, B, dt=0.1)


def test_pdc_design_headline_numbers_delegate_to_the_certificate():
    d = pdc_synthesis(MODEL)
    c = d.certificate
    assert d.status == c.status == "feasible"
    assert d.solver == c.solver and isinstance(d.solver, str) and d.solver
    assert d.solver_time == c.solver_time > 0
    assert d.total_time == c.total_time >= d.solver_time
    assert d.margin == c.margin >= c.required_margin
    assert set(d.variables) == {"X", "M0", "M1"}
    np.testing.assert_allclose(d.variables["M0"], d.K[0] @ d.X, rtol=1e-9, atol=1e-12)
    with pytest.raises(AttributeError):
        d.margin = 1.0
    assert d.summary.__doc__ and "summary" in d.summary.__doc__
    assert len(repr(d)) < 200 and "\n" not in repr(d)


def test_lqr_result_headline_numbers():
    res = lqr_then_verify(MODEL, np.eye(2), np.eye(1))
    c = res.certificate
    assert res.status == c.status == "feasible"
    assert res.X is c.X and res.P is c.P and res.K.shape == (2, 1, 2)
    np.testing.assert_allclose(res.P @ res.X, np.eye(2), atol=1e-8)
    assert res.solver == c.solver and res.solver_time == c.solver_time > 0
    assert res.margin == c.margin >= c.required_margin
    assert res.variables["X"] is c.variables["X"]
    # end to end: the verification plus the bisection solves
    assert res.total_time > c.total_time > 0 and res.n_solves > 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.total_time = 0.0
    with pytest.raises(AttributeError):
        res.margin = 1.0
    assert len(repr(res)) < 200
