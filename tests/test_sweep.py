"""feasibility_map: grid sweeps through executors, the result object, the plot, and error paths."""

from __future__ import annotations

import functools
import pickle
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import tstoolbox as ts
from tstoolbox import InvalidInputError, TSModel
from tstoolbox.sweep import FeasibilityMap, feasibility_map, plot_feasibility_map


# --------------------------------------------------------------------------- picklable helpers
@dataclass(frozen=True)
class _Verdict:
    status: str
    solver_time: float | None = None


def scalar_plant(a: float, b: float = 1.0) -> TSModel:
    """x' = h1 (a x + b u) + h2 ((a - 1) x + b u): two vertices, one state."""
    return TSModel.from_vertices([[[a]], [[a - 1.0]]], [[b]])


def open_loop_stable(model: TSModel) -> _Verdict:
    """Exact for one state: a common Lyapunov function exists iff every vertex is stable."""
    eig = np.linalg.eigvals(model.A).real
    return _Verdict("feasible" if np.all(eig < 0) else "infeasible", 0.0)


def failing_method(model: TSModel) -> _Verdict:
    if model.A[0, 0, 0] > 0:
        raise ts.SolverError("the solver crashed (deliberately, for the test)")
    return _Verdict("feasible")


def bad_status_method(model: TSModel) -> _Verdict:
    return _Verdict("optimal")


def not_a_model(a: float) -> str:
    return "not a model"


def integer_plant(k: int) -> TSModel:
    if not isinstance(k, int):
        raise TypeError(f"k must arrive as an int, got {type(k).__name__}")
    return scalar_plant(-1.0 + k)


class _LazyResult:
    """A future-like object that is not a concurrent.futures.Future (computed on .result())."""

    def __init__(self, fn, args):
        self.fn, self.args = fn, args

    def result(self):
        return self.fn(*self.args)


class MinimalExecutor:
    """Only ``submit``: the smallest executor feasibility_map accepts."""

    def __init__(self):
        self.submitted = 0

    def submit(self, fn, *args):
        self.submitted += 1
        return _LazyResult(fn, args)


# --------------------------------------------------------------------------- machinery
GRID_1D = {"a": np.linspace(-2.0, 2.0, 9)}


def test_serial_map_matches_exact_answer_and_shapes() -> None:
    fmap = feasibility_map(
        scalar_plant, GRID_1D, {"open loop": open_loop_stable}, executor="serial", progress=False
    )
    assert isinstance(fmap, FeasibilityMap)
    assert fmap.shape == (9,) and fmap.status.shape == (1, 9)
    assert fmap.methods == ("open loop",)
    # vertices a and a - 1: stable iff a < 0
    np.testing.assert_array_equal(fmap.feasible_mask("open loop"), GRID_1D["a"] < 0)
    assert fmap.counts() == {"open loop": 4}
    assert fmap.solver_time.shape == fmap.total_time.shape == (1, 9)
    assert np.all(fmap.total_time >= 0) and np.all(fmap.model_time >= 0)
    assert fmap.point((3,)) == {"a": -0.5}
    assert not fmap.status.flags.writeable
    assert "open loop 4/9" in repr(fmap)


@pytest.mark.parametrize(
    "executor",
    ["pool", "threads", "minimal"],
)
def test_executors_give_identical_results(executor: str) -> None:
    grid = {"a": np.linspace(-1.5, 1.5, 7), "b": [0.5, 1.0, 2.0]}
    methods = [open_loop_stable, functools.partial(failing_method)]
    serial = feasibility_map(
        scalar_plant, grid, methods, executor="serial", progress=False, on_error="record"
    )
    if executor == "pool":
        with ProcessPoolExecutor(max_workers=2) as pool:
            other = feasibility_map(
                scalar_plant, grid, methods, executor=pool, progress=False, on_error="record",
                chunksize=4,
            )
        assert other.executor.startswith("ProcessPoolExecutor")
    elif executor == "threads":
        with ThreadPoolExecutor(max_workers=2) as pool:
            other = feasibility_map(
                scalar_plant, grid, methods, executor=pool, progress=False, on_error="record"
            )
    else:
        minimal = MinimalExecutor()
        other = feasibility_map(
            scalar_plant, grid, methods, executor=minimal, progress=False, on_error="record",
            chunksize=5,
        )
        assert minimal.submitted == 5 and other.executor == "MinimalExecutor"  # ceil(21 / 5)
    np.testing.assert_array_equal(serial.status, other.status)
    assert serial.errors == other.errors and len(serial.errors) == 3 * 3  # a > 0: 3 values × 3 b
    assert serial.status.shape == (2, 7, 3)


def test_default_process_pool_and_progress_text(capsys: pytest.CaptureFixture[str]) -> None:
    fmap = feasibility_map(scalar_plant, GRID_1D, open_loop_stable, max_workers=2)
    err = capsys.readouterr().err
    assert "9/9" in err
    assert "\r" not in err and err.count("\n") >= 1  # captured stderr is no terminal: plain lines
    assert fmap.executor == "ProcessPoolExecutor(2)"
    np.testing.assert_array_equal(fmap.feasible[0], GRID_1D["a"] < 0)


def test_integer_axes_stay_integer() -> None:
    fmap = feasibility_map(
        integer_plant, {"k": np.arange(3)}, open_loop_stable, executor="serial", progress=False
    )
    assert fmap.axes[0].dtype.kind == "i" and fmap.point((2,)) == {"k": 2}
    np.testing.assert_array_equal(fmap.feasible[0], [True, False, False])  # a = -1 + k < 0


def test_errors_raise_with_context_or_are_recorded() -> None:
    with pytest.raises(ts.SolverError, match="deliberately") as info:
        feasibility_map(scalar_plant, GRID_1D, failing_method, executor="serial", progress=False)
    assert any("failing_method" in note and "a=" in note for note in info.value.__notes__)
    fmap = feasibility_map(
        scalar_plant, GRID_1D, failing_method, executor="serial", progress=False,
        on_error="record",
    )
    assert fmap.counts("error") == {"failing_method": 4}
    assert all(e.point["a"] > 0 and "SolverError" in e.message for e in fmap.errors)
    assert "4 errors" in repr(fmap)


def test_bad_method_results_and_models_are_reported() -> None:
    with pytest.raises(InvalidInputError, match=r"\.status is one of"):
        feasibility_map(scalar_plant, GRID_1D, bad_status_method, executor="serial", progress=False)
    with pytest.raises(InvalidInputError, match=r"must return a tstoolbox\.TSModel"):
        feasibility_map(not_a_model, GRID_1D, open_loop_stable, executor="serial", progress=False)


# --------------------------------------------------------------------------- argument errors
@pytest.mark.parametrize(
    ("grid", "match"),
    [
        ([1.0, 2.0], "grid must be a mapping"),
        ({}, "at least one parameter"),
        ({"a": []}, "non-empty 1-D"),
        ({"a": [[1.0, 2.0]]}, "non-empty 1-D"),
        ({"a": [0.0, np.nan]}, "finite"),
        ({"a": ["x", "y"]}, "1-D array of numbers"),
        ({"not valid": [1.0]}, "identifiers"),
    ],
)
def test_bad_grid(grid: object, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        feasibility_map(scalar_plant, grid, open_loop_stable, executor="serial", progress=False)


def test_bad_arguments() -> None:
    kw = {"executor": "serial", "progress": False}
    with pytest.raises(InvalidInputError, match="make_model must be a callable"):
        feasibility_map("plant", GRID_1D, open_loop_stable, **kw)
    with pytest.raises(InvalidInputError, match="at least one method"):
        feasibility_map(scalar_plant, GRID_1D, [], **kw)
    with pytest.raises(InvalidInputError, match=r"methods\[0\] must be"):
        feasibility_map(scalar_plant, GRID_1D, [42], **kw)
    with pytest.raises(InvalidInputError, match="labels must be unique"):
        feasibility_map(scalar_plant, GRID_1D, [open_loop_stable, open_loop_stable], **kw)
    with pytest.raises(InvalidInputError, match="on_error"):
        feasibility_map(scalar_plant, GRID_1D, open_loop_stable, on_error="ignore", **kw)
    with pytest.raises(InvalidInputError, match="chunksize"):
        feasibility_map(scalar_plant, GRID_1D, open_loop_stable, chunksize=0, **kw)
    with pytest.raises(InvalidInputError, match="executor must be"):
        feasibility_map(scalar_plant, GRID_1D, open_loop_stable, executor="threads")
    with pytest.raises(InvalidInputError, match="submit"):
        feasibility_map(scalar_plant, GRID_1D, open_loop_stable, executor=object())
    with pytest.raises(InvalidInputError, match="max_workers"):
        feasibility_map(
            scalar_plant, GRID_1D, open_loop_stable, executor="serial", max_workers=2
        )
    with pytest.raises(InvalidInputError, match="no method is given by name"):
        feasibility_map(scalar_plant, GRID_1D, open_loop_stable, solver="clarabel", **kw)


def test_non_picklable_callables_are_refused_before_submitting() -> None:
    local = lambda a: scalar_plant(a)  # noqa: E731
    with pytest.raises(InvalidInputError, match=r"make_model cannot be pickled.*functools\.partial"):
        feasibility_map(local, GRID_1D, open_loop_stable, progress=False)

    def nested(model: TSModel) -> _Verdict:
        return open_loop_stable(model)

    with pytest.raises(InvalidInputError, match="method 'nested' cannot be pickled"):
        feasibility_map(scalar_plant, GRID_1D, nested, progress=False)
    # the same callables work where nothing is pickled
    fmap = feasibility_map(local, GRID_1D, nested, executor="serial", progress=False)
    assert fmap.counts() == {"nested": 4}
    # and a partial of a top-level function is fine for the pool
    pickle.dumps(functools.partial(scalar_plant, b=2.0))


# --------------------------------------------------------------------------- plot
def test_plot_2d_and_1d(tmp_path) -> None:
    import matplotlib.pyplot as plt

    grid = {"a": np.linspace(-1.5, 1.5, 7), "b": [0.5, 1.0, 2.0]}
    fmap = feasibility_map(
        scalar_plant, grid, [open_loop_stable, failing_method], executor="serial",
        progress=False, on_error="record",
    )
    ax = fmap.plot()
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("a", "b")
    labels = ax.get_legend_handles_labels()[1]
    assert "open_loop_stable (9/21 feasible)" in labels
    assert "failing_method (12/21 feasible)" in labels  # a <= 0
    assert "failing_method: error (9)" in labels
    # one scatter per drawn set: feasible points of each method and the error points
    offsets = [c.get_offsets() for c in ax.collections]
    assert len(offsets[0]) == 9 and len(offsets[1]) == 12
    ax.figure.savefig(tmp_path / "map.png")
    plt.close(ax.figure)

    one = feasibility_map(scalar_plant, GRID_1D, open_loop_stable, executor="serial", progress=False)
    ax1 = plot_feasibility_map(one)
    assert ax1.get_xlabel() == "a"
    plt.close(ax1.figure)

    three = feasibility_map(
        scalar_plant, {"a": [0.0], "b": [1.0]}, open_loop_stable, executor="serial",
        progress=False,
    )
    assert three.shape == (1, 1)
    with pytest.raises(InvalidInputError, match="method must be one of"):
        three.plot(methods=["nope"])
    with pytest.raises(InvalidInputError, match="FeasibilityMap"):
        plot_feasibility_map("not a map")


# --------------------------------------------------------------------------- with the LMI engine
def three_rule(a: float, b: float) -> TSModel:
    """Continuous three-rule example with an (a, b) family of the third vertex."""
    A = [[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]], [[-a, -4.33], [0.0, 0.05]]]
    B = [[[1.0], [0.0]], [[8.0], [0.0]], [[-b + 6.0], [-1.0]]]
    return TSModel.from_vertices(A, B)


THREE_RULE_GRID = {"a": np.linspace(-2.0, 4.0, 7), "b": np.linspace(-200.0, 100.0, 7)}


@pytest.fixture(scope="module")
def relaxation_maps() -> tuple[FeasibilityMap, FeasibilityMap]:
    methods = ["none", "tanaka-wang", "tuan"]
    serial = feasibility_map(three_rule, THREE_RULE_GRID, methods, executor="serial", progress=False)
    pooled = feasibility_map(three_rule, THREE_RULE_GRID, methods, max_workers=2, progress=False)
    return serial, pooled


def test_relaxation_maps_serial_equals_pool(relaxation_maps) -> None:
    serial, pooled = relaxation_maps
    np.testing.assert_array_equal(serial.status, pooled.status)
    assert serial.methods == ("none", "tanaka-wang", "tuan")
    assert set(np.unique(serial.status)) <= {"feasible", "infeasible", "inaccurate"}
    # the solver's own time is read from the design's certificate and is part of the total
    assert np.all(np.isfinite(serial.solver_time))
    assert np.all(serial.solver_time <= serial.total_time)


def test_relaxations_are_nested_on_the_map(relaxation_maps) -> None:
    """none ⊆ Tanaka–Wang ⊆ Tuan as sets of LMI-feasible models (each implies the next).

    So wherever the weaker method has a verified certificate, the stronger one can never be
    *proven* infeasible (its "inaccurate" is a numerical non-verdict, not a contradiction);
    and the relaxations really gain points on this grid.
    """
    fmap, _ = relaxation_maps
    none, tw, tuan = (fmap.status[k] for k in range(3))
    assert not np.any((none == "feasible") & (tw == "infeasible"))
    assert not np.any((tw == "feasible") & (tuan == "infeasible"))
    assert np.sum((tw == "feasible") & (none == "infeasible")) >= 1
    assert np.sum((tuan == "feasible") & (tw == "infeasible")) >= 1
    counts = fmap.counts()
    assert counts["none"] < counts["tanaka-wang"] < counts["tuan"]
    # a feasible verdict is a checked design: closed-loop vertex poles in the left half-plane
    i, j = np.argwhere(tuan == "feasible")[0]
    design = ts.pdc_synthesis(three_rule(**fmap.point((i, j))), relaxation="tuan")
    assert design.status == "feasible"
    assert np.all(design.closed_loop_poles.real < 0)


def test_named_methods_options_and_relaxation_objects() -> None:
    from tstoolbox.lmi import Polya

    grid = {"a": [-1.0], "b": [0.0]}
    fmap = feasibility_map(
        three_rule, grid, {"TW": "tanaka-wang", "Pólya d=1": Polya(1)},
        executor="serial", progress=False, solver="clarabel",
    )
    assert fmap.methods == ("TW", "Pólya d=1")
    assert fmap.counts() == {"TW": 1, "Pólya d=1": 1}
    with pytest.raises(InvalidInputError, match="not a known relaxation"):
        feasibility_map(three_rule, grid, ["tanaka-wong"], executor="serial", progress=False)
