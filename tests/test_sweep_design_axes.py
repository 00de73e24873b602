"""feasibility_map over design parameters (issue 26 item 3): an axis make_model does not take
goes to the methods as a keyword; an axis nobody takes is refused by name."""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import InvalidInputError, TSModel, feasibility_map


def scalar_plant(a: float) -> TSModel:
    """x' = h1 (a x + u) + h2 ((a − 1) x + u)."""
    return TSModel.from_vertices([[[a]], [[a - 1.0]]], [[1.0]])


def open_loop_decay(model: TSModel, *, decay_rate: float) -> object:
    """Exact for one state: every vertex decays at least at ``decay_rate`` without control."""
    ok = np.all(np.linalg.eigvals(model.A).real < -decay_rate)

    class V:
        status = "feasible" if ok else "infeasible"

    return V()


def test_map_over_model_parameter_and_decay_rate_matches_direct_designs():
    grid = {"a": [-2.0, 0.5, 2.0], "decay_rate": [0.5, 3.0]}
    fmap = feasibility_map(scalar_plant, grid, {"PDC": "tanaka-wang", "open loop": open_loop_decay},
                           executor="serial", progress=False, max_gain=2.0)
    assert fmap.status.shape == (2, 3, 2)
    for i, a in enumerate(grid["a"]):
        for j, d in enumerate(grid["decay_rate"]):
            direct = ts.pdc_synthesis(scalar_plant(a), decay_rate=d, max_gain=2.0).status
            assert fmap.status[0, i, j] == direct, (a, d)
            # the open loop decays at rate d iff a − 0 < −d (the slower vertex is a)
            assert fmap.status[1, i, j] == ("feasible" if a < -d else "infeasible")
    # the decay rate matters: with |K| <= 2, a = 0.5 reaches rate 0.5 (K < −1) but not 3 (K < −3.5)
    assert fmap.status[0, 1, 0] == "feasible" and fmap.status[0, 1, 1] == "infeasible"
    assert fmap.status[1, 0, 0] == "feasible" and fmap.status[1, 0, 1] == "infeasible"


def test_unknown_axis_is_refused_by_name_before_anything_runs():
    calls = []

    def plant(a: float) -> TSModel:
        calls.append(a)
        return scalar_plant(a)

    with pytest.raises(InvalidInputError, match="grid axis 'decay' is neither a parameter of make_model"):
        feasibility_map(plant, {"a": [0.0], "decay": [1.0]}, "tanaka-wang", executor="serial",
                        progress=False)
    # an axis one method does not take is refused, naming that method
    with pytest.raises(InvalidInputError, match=r"not taken by \['open loop'\]"):
        feasibility_map(plant, {"a": [0.0], "max_gain": [1.0]},
                        {"PDC": "tanaka-wang", "open loop": open_loop_decay}, executor="serial",
                        progress=False)
    with pytest.raises(InvalidInputError, match="already fixed"):
        feasibility_map(plant, {"a": [0.0], "decay_rate": [1.0]}, "tanaka-wang", executor="serial",
                        progress=False, decay_rate=2.0)
    assert calls == []


def test_make_model_with_kwargs_takes_what_no_method_takes():
    seen = []

    def plant(**kw: float) -> TSModel:
        seen.append(dict(kw))
        return scalar_plant(kw["a"])

    fmap = feasibility_map(plant, {"a": [-1.0], "decay_rate": [0.5], "extra": [7.0]}, "tanaka-wang",
                           executor="serial", progress=False)
    assert seen == [{"a": -1.0, "extra": 7.0}]  # decay_rate went to pdc_synthesis
    assert fmap.status.shape == (1, 1, 1, 1)


def test_map_plot_over_a_design_axis_keeps_its_legend_inside_the_figure(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    fmap = feasibility_map(scalar_plant, {"a": [-2.0, 0.5, 2.0], "decay_rate": [0.5, 3.0]},
                           {"PDC with a long label, |K| <= 2": "tanaka-wang"}, executor="serial",
                           progress=False, max_gain=2.0)
    ax = ts.plot_feasibility_map(fmap)
    fig = ax.figure
    fig.savefig(tmp_path / "map.png")  # draws with the layout
    box = ax.get_legend().get_window_extent()
    assert ax.get_ylabel() == "decay_rate"
    assert box.x0 >= 0 and box.x1 <= fig.bbox.x1 and box.y0 >= 0 and box.y1 <= fig.bbox.y1
