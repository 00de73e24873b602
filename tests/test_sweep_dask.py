"""feasibility_map on a real dask.distributed cluster (2 worker processes, loopback only).

The `cluster` extra (`pip install tstoolbox[cluster]`) installs dask.distributed; the `test` extra
does too, so this runs in CI. The map computed by the workers must equal the serial map entry
for entry (same verdicts: the LMI solves are deterministic).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

import tstoolbox as ts

distributed = pytest.importorskip("distributed")


def three_rule(a: float, b: float) -> ts.TSModel:
    """The three-rule family of docs/api/sweeps.md (continuous time, 2 states)."""
    A = [[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]], [[-a, -4.33], [0.0, 0.05]]]
    B = [[[1.0], [0.0]], [[8.0], [0.0]], [[6.0 - b], [-1.0]]]
    return ts.TSModel.from_vertices(A, B)


def test_feasibility_map_on_a_local_dask_cluster_equals_the_serial_map() -> None:
    import cloudpickle

    # the workers are fresh processes that cannot import this test module by name: ship its
    # functions by value (what a user does for functions defined in a notebook or script)
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    grid = {"a": np.array([-2.0, 1.0, 4.0]), "b": np.array([-200.0, 100.0])}
    methods = {"unrelaxed": "none", "Tanaka–Wang": "tanaka-wang"}
    serial = ts.feasibility_map(three_rule, grid, methods, executor="serial", progress=False)
    try:
        with distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, silence_logs=40,
        ) as cluster, distributed.Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            pids = set(client.run(lambda: __import__("os").getpid()).values())
            assert len(pids) == 2 and all(p != __import__("os").getpid() for p in pids)
            remote = ts.feasibility_map(three_rule, grid, methods,
                                        executor=client.get_executor(), progress=False)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    np.testing.assert_array_equal(remote.status, serial.status)
    assert remote.status.shape == (2, 3, 2)
    assert {"feasible", "infeasible"} <= set(serial.status.ravel().tolist())
    assert np.all(np.isfinite(remote.solver_time))
    assert "ClientExecutor" in remote.executor
