"""Plots: memberships over the premise box and trajectories against it (Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from tstoolbox import (
    InvalidInputError,
    PDCController,
    Premise,
    TSModel,
    plot_memberships,
    plot_trajectories,
    simulate,
)


def premises(p: int) -> list[Premise]:
    return [Premise(f"z{j}", (-1.0 - j, 1.0), func=lambda x, e, j=j: x[..., j]) for j in range(p)]


@pytest.mark.parametrize(("p", "n_axes"), [(1, 1), (2, 5), (3, 3)])
def test_plot_memberships_layouts(p: int, n_axes: int, tmp_path: Path) -> None:
    r = 2**p
    m = TSModel(np.zeros((r, 3, 3)), np.ones((r, 3, 1)), premises=premises(p))
    fig = plot_memberships(m, n_points=31)
    assert len(fig.axes) == n_axes
    if p == 1:
        ax = fig.axes[0]
        lines = ax.get_lines()
        assert len(lines) == 2 and ax.get_xlabel() == "z0"
        h = np.array([ln.get_ydata() for ln in lines])  # the drawn curves are the memberships
        np.testing.assert_allclose(h.sum(axis=0), 1.0)
        np.testing.assert_allclose(h[:, 0], [1.0, 0.0])  # lower bound: vertex 0
    if p == 2:
        assert [ax.get_title()[:7] for ax in fig.axes[:4]] == ["$h_{0}$", "$h_{1}$", "$h_{2}$", "$h_{3}$"]
    out = tmp_path / f"m{p}.png"
    fig.savefig(out)
    assert out.stat().st_size > 5000


def test_plot_trajectories_marks_the_box_and_exits(tmp_path: Path) -> None:
    m = TSModel(np.array([np.eye(2)] * 4), np.ones((4, 2, 1)), premises=premises(2))
    pdc = PDCController(m, np.zeros((4, 1, 2)))
    res = simulate(m, pdc, [[0.1, -0.5], [0.5, 0.2]], T=1.0, output_dt=0.01)
    assert res.left_box.tolist() == [False, True]
    fig = plot_trajectories(res, state_names=["a", "b"], units=["m", ""])
    labels = [ax.get_ylabel() for ax in fig.axes]
    # 2 states, the input panel, 2 premises, the premise plane
    assert labels == ["a [m]", "b", "u[0]", "z0", "z1", "z1"]
    assert "1 left the premise box" in fig._suptitle.get_text()
    assert "no validity region known" in fig._suptitle.get_text()
    lines = [ln for ln in fig.axes[0].get_lines() if ln.get_linestyle() == "-"]
    assert len({ln.get_color() for ln in lines}) == 2  # one colour per run
    exits = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "x"]
    assert len(exits) == 1 and exits[0].get_xdata()[0] <= res.exit_time[1]
    out = tmp_path / "traj.png"
    fig.savefig(out)
    assert out.stat().st_size > 5000


def test_plot_trajectories_draws_the_validity_box_with_model_names(tmp_path: Path) -> None:
    z = Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    A = np.array([[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]]])
    model = TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[z],
                    validity=[(-0.5, 0.5), (-2.0, 2.0)], state_names=["angle", "rate"],
                    input_names=["torque"])
    pdc = PDCController(model, np.array([[[-1.0, -2.0]], [[-3.0, -2.0]]]))
    res = simulate(model, pdc, [[0.3, 1.0], [0.1, 0.0]], T=3.0)
    fig = plot_trajectories(res, inputs=True)
    assert [ax.get_ylabel() for ax in fig.axes] == ["angle", "rate", "torque", "x1"]
    dashed = sorted(ln.get_ydata()[0] for ln in fig.axes[0].get_lines() if ln.get_linestyle() == "--")
    assert dashed == [-0.5, 0.5]  # the validity box on the angle
    diamonds = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "D"]
    assert len(diamonds) == 1 and diamonds[0].get_xdata()[0] == res.validity_exit_time[0]
    assert "1 left the validity region" in fig._suptitle.get_text()
    assert "left the validity region" in [t.get_text() for t in fig.legends[0].get_texts()]
    fig.savefig(tmp_path / "valid.png")


def test_plot_trajectories_refuses_bad_arguments() -> None:
    m = TSModel(np.array([np.eye(2)] * 4), np.ones((4, 2, 1)), premises=premises(2))
    res = simulate(m, PDCController(m, np.zeros((4, 1, 2))), [[0.1, -0.5]], T=1.0, output_dt=0.01)
    with pytest.raises(InvalidInputError, match="units"):
        plot_trajectories(res, units=["m"])
    with pytest.raises(InvalidInputError, match="states must be indices"):
        plot_trajectories(res, states=[5])
    with pytest.raises(InvalidInputError, match="state_names"):
        plot_trajectories(res, state_names=["a"])
    with pytest.raises(InvalidInputError, match="SimulationResult"):
        plot_trajectories("res")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="no premises"):
        plot_memberships(TSModel.from_vertices([np.eye(2)], np.ones((2, 1))))
