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
    fig = plot_trajectories(res, state_names=["a", "b"])
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["a", "b", "z0", "z1", "z1"]  # 2 states, 2 premises, the premise plane
    assert "1 left the premise box" in fig._suptitle.get_text()
    colours = {ln.get_color() for ln in fig.axes[0].get_lines()}
    assert colours == {"tab:blue", "tab:red"}
    out = tmp_path / "traj.png"
    fig.savefig(out)
    assert out.stat().st_size > 5000
    with pytest.raises(InvalidInputError, match="states must be indices"):
        plot_trajectories(res, states=[5])
    with pytest.raises(InvalidInputError, match="state_names"):
        plot_trajectories(res, state_names=["a"])
    with pytest.raises(InvalidInputError, match="SimulationResult"):
        plot_trajectories("res")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="no premises"):
        plot_memberships(TSModel.from_vertices([np.eye(2)], np.ones((2, 1))))
