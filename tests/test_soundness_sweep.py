"""Sweeps keep what they computed when a worker process dies (issue 9, point 5)."""

from __future__ import annotations

import os

import numpy as np

import tstoolbox as ts


def plant(a: float) -> ts.TSModel:
    return ts.TSModel.from_vertices([[[a]], [[a - 1.0]]], [[1.0]])


def dies_at_half(model: ts.TSModel) -> ts.Certificate:
    """Kills its own process (as an out-of-memory kill or a crash in native code would) at a=0.5."""
    if model.A[0, 0, 0] == 0.5:
        os._exit(3)
    return ts.quadratic_stability(model)


def test_dead_worker_turns_its_point_into_an_error_and_keeps_the_rest() -> None:
    grid = {"a": np.array([-2.0, -1.0, 0.5, 0.7, 1.0, -0.5])}
    for on_error in ("record", "raise"):
        fmap = ts.feasibility_map(plant, grid, {"open loop": dies_at_half}, max_workers=2,
                                  progress=False, on_error=on_error)
        st = fmap.status[0].tolist()
        assert st[2] == "error", st
        # every other point is evaluated (rerun once in a fresh pool if it shared the pool)
        assert st[:2] == ["feasible", "feasible"] and st[5] == "feasible"
        assert st[3] == "infeasible" and st[4] == "infeasible"
        (err,) = fmap.errors
        assert err.index == (2,) and err.point == {"a": 0.5}
        assert "worker process died" in err.message and "BrokenProcessPool" in err.message


def test_a_given_executor_is_not_replaced_but_the_map_is_returned() -> None:
    from concurrent.futures import ProcessPoolExecutor

    grid = {"a": np.array([-2.0, 0.5])}
    with ProcessPoolExecutor(max_workers=1) as pool:
        fmap = ts.feasibility_map(plant, grid, {"open loop": dies_at_half}, executor=pool,
                                  progress=False, on_error="record")
    assert fmap.status[0, 1] == "error"
    assert all("not rerun" in e.message for e in fmap.errors)
