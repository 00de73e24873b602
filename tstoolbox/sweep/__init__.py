"""Feasibility sweeps (one concept per module: `result`, `methods`, `worker`, `progress`,
`runner`, `plot`): which design method is feasible where, over a grid of model parameters.

The picture every paper on TS relaxations draws — a grid of two model parameters, one marker per
method at each point where that method's LMIs are feasible — is one call here:

    fmap = feasibility_map(make_model, {"a": np.linspace(0, 10, 21), "b": np.linspace(0, 1000, 21)},
                           ["tanaka-wang", "tuan"])
    fmap.plot()

Grid points run in parallel through any ``concurrent.futures``-style executor (anything with a
``submit(fn, *args)`` method returning a future): a `ProcessPoolExecutor`
by default, a `ThreadPoolExecutor`, or a ``dask.distributed`` client's
``client.get_executor()`` to spread a large grid over a cluster. ``executor="serial"`` runs
everything in the calling process (no pickling; handy for debugging).

Picklability. A process pool sends ``make_model`` and every method to the workers with
`pickle`, which stores functions *by name*: they must be defined at the top level of an
importable module (or of your script, under ``if __name__ == "__main__":`` when the pool uses the
"spawn" or "forkserver" start method). Lambdas and functions defined inside other functions
cannot be pickled; bind extra parameters with `functools.partial` instead. This is checked
before anything is submitted, and the error says which argument failed. (dask serializes with
cloudpickle, which also accepts lambdas, so no check is made for executors other than the
default process pool.)
"""

from __future__ import annotations

from .plot import plot_feasibility_map
from .result import RESULT_STATUSES, STATUSES, FeasibilityMap, PointError  # noqa: F401
from .runner import feasibility_map

__all__ = ["FeasibilityMap", "PointError", "feasibility_map", "plot_feasibility_map"]
