"""Plots users expect: memberships over the premise box, trajectories against the validity box.

Both functions return the matplotlib ``Figure`` (save it with ``fig.savefig(...)``); matplotlib
is imported only when they are called.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import InvalidInputError
from .simulate import SimulationResult
from .tsmodel import TSModel, vertex_bits

__all__ = ["plot_memberships", "plot_trajectories"]


def _vertex_label(model: TSModel, i: int) -> str:
    prem = model.premises or ()
    bits = vertex_bits(len(prem))[i]
    corner = ", ".join(f"{q.name}={'hi' if b else 'lo'}" for q, b in zip(prem, bits, strict=True))
    return f"$h_{{{i}}}$ ({corner})"


def plot_memberships(model: TSModel, *, n_points: int = 201, fig: Any = None) -> Any:
    """Plot the memberships ``h_i(z)`` of a TS model over its premise box.

    One premise: every ``h_i`` against ``z``. Two premises: one panel per vertex with
    ``h_i(z_0, z_1)`` as a colour map over the box (the vertex's own corner, where
    ``h_i = 1``, is marked). More premises: one panel per premise with its two sector weights
    ``w_j^0, w_j^1`` (each ``h_i`` is a product of one weight per premise). Vertex numbers
    are 0-based, in the order of [vertex_bits][tstoolbox.vertex_bits].

    Parameters
    ----------
    model : TSModel
        A model with premises.
    n_points : int
        Grid points per premise axis.
    fig : matplotlib Figure, optional
        Drawn into (cleared first); a new figure by default.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from tstoolbox import Premise, TSModel
    >>> from tstoolbox import plot_memberships
    >>> m = TSModel(np.zeros((4, 1, 1)), np.ones((4, 1, 1)),
    ...             premises=[Premise("a", (0, 1)), Premise("b", (-1, 1))])
    >>> fig = plot_memberships(m)
    >>> len(fig.axes)            # four vertex panels and a colour bar
    5
    """
    import matplotlib.pyplot as plt

    if not isinstance(model, TSModel):
        raise InvalidInputError(f"model must be a tstoolbox.TSModel; received {type(model).__name__}.")
    if not model.premises:
        raise InvalidInputError(
            "model has no premises, so there are no memberships to plot; build it with "
            "sector_nonlinearity() or pass premises=[...]."
        )
    if not isinstance(n_points, int) or n_points < 2:
        raise InvalidInputError(f"n_points must be an integer >= 2; received {n_points!r}.")
    prem = model.premises
    p = len(prem)
    if fig is None:
        fig = plt.figure(figsize=(6.4, 3.8) if p == 1 else (8.0, 6.4) if p == 2 else (8.0, 2.2 * p))
    else:
        fig.clear()
    if p == 1:
        ax = fig.add_subplot(1, 1, 1)
        z = np.linspace(prem[0].lo, prem[0].hi, n_points)
        h = model.memberships(z[:, None])
        for i in range(model.n_vertices):
            ax.plot(z, h[:, i], label=_vertex_label(model, i))
        ax.set_xlabel(prem[0].name)
        ax.set_ylabel("membership")
        ax.set_xlim(prem[0].lo, prem[0].hi)
        ax.set_ylim(-0.02, 1.02)
        ax.legend()
        ax.set_title("Memberships over the premise box")
    elif p == 2:
        z0 = np.linspace(prem[0].lo, prem[0].hi, n_points)
        z1 = np.linspace(prem[1].lo, prem[1].hi, n_points)
        Z0, Z1 = np.meshgrid(z0, z1, indexing="xy")
        h = model.memberships(np.stack([Z0.ravel(), Z1.ravel()], axis=1)).reshape(
            n_points, n_points, 4
        )
        axes = fig.subplots(2, 2, sharex=True, sharey=True)
        bits = vertex_bits(2)
        image = None
        for i, ax in enumerate(axes.ravel()):
            image = ax.pcolormesh(Z0, Z1, h[..., i], vmin=0.0, vmax=1.0, shading="auto", cmap="viridis")
            corner = [prem[j].hi if bits[i, j] else prem[j].lo for j in range(2)]
            ax.plot(*corner, "o", color="white", markeredgecolor="black", clip_on=False, zorder=3)
            ax.set_title(_vertex_label(model, i), fontsize=9)
        for ax in axes[-1]:
            ax.set_xlabel(prem[0].name)
        for ax in axes[:, 0]:
            ax.set_ylabel(prem[1].name)
        fig.colorbar(image, ax=axes.ravel().tolist(), label="membership")
        fig.suptitle("Memberships over the premise box")
    else:
        axes = fig.subplots(p, 1)
        for j, (ax, q) in enumerate(zip(axes, prem, strict=True)):
            z = np.linspace(q.lo, q.hi, n_points)
            w = q.weights(z)
            ax.plot(z, w[:, 0], label=f"$w_{{{j}}}^0$ (lower bound)")
            ax.plot(z, w[:, 1], label=f"$w_{{{j}}}^1$ (upper bound)")
            ax.set_xlabel(q.name)
            ax.set_xlim(q.lo, q.hi)
            ax.legend(fontsize=8)
        fig.suptitle(f"Sector weights of the {p} premises ($h_i$ is a product of one per premise)")
    if p != 2:
        fig.tight_layout()
    return fig


def plot_trajectories(
    result: SimulationResult,
    *,
    states: Sequence[int] | None = None,
    state_names: Sequence[str] | None = None,
    max_runs: int = 50,
    fig: Any = None,
) -> Any:
    """Plot simulated trajectories against the validity (premise) box.

    Left column: the chosen states over time. Right column: each premise over time with its
    bounds (outside shaded), and, for two or more premises, the first two in the premise plane
    with the box drawn. Trajectories that left the box are drawn in red, up to their exit
    (marked ×) when they were stopped there; the others in blue.

    Parameters
    ----------
    result : SimulationResult
        From [tstoolbox.simulate][tstoolbox.simulate].
    states : sequence of int, optional
        Which states to show (default: up to the first four).
    state_names : sequence of str, optional
        Labels of all ``n`` states (default ``x0, x1, ...``).
    max_runs : int
        Draw at most this many trajectories (the first ones).
    fig : matplotlib Figure, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from tstoolbox import PDCController, Premise, TSModel, simulate
    >>> from tstoolbox import plot_trajectories
    >>> z = Premise("x0", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    >>> m = TSModel(np.array([[[-1.0]], [[1.0]]]), np.ones((2, 1, 1)), premises=[z])
    >>> res = simulate(m, PDCController(m, [[[0.0]], [[-2.0]]]), [[0.5], [-0.9]], T=2.0)
    >>> fig = plot_trajectories(res)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['x0', 'x0']
    """
    import matplotlib.pyplot as plt

    if not isinstance(result, SimulationResult):
        raise InvalidInputError(
            f"result must be a tstoolbox.SimulationResult (from simulate); received "
            f"{type(result).__name__}."
        )
    n = result.x.shape[2]
    if states is None:
        idx = list(range(min(n, 4)))
    else:
        idx = [int(i) for i in states]
        bad = [i for i in idx if not 0 <= i < n]
        if bad or not idx:
            raise InvalidInputError(f"states must be indices in [0, {n}); received {list(states)}.")
    if state_names is None:
        names = [f"x{i}" for i in range(n)]
    else:
        names = [str(s) for s in state_names]
        if len(names) != n:
            raise InvalidInputError(f"state_names must have n = {n} entries; received {len(names)}.")
    if not isinstance(max_runs, int) or max_runs < 1:
        raise InvalidInputError(f"max_runs must be an integer >= 1; received {max_runs!r}.")
    p = 0 if result.premises is None else result.premises.shape[2]
    right = p + (1 if p >= 2 else 0)
    rows = max(len(idx), right, 1)
    if fig is None:
        fig = plt.figure(figsize=(10.0 if p else 6.4, 1.9 * rows + 0.8))
    else:
        fig.clear()
    cols = 2 if p else 1
    grid = fig.add_gridspec(rows, cols)
    shown = np.arange(min(result.n_runs, max_runs))
    # the runs that left the box are drawn last, on top
    runs = [int(i) for i in shown[np.argsort(result.left_box[shown] | result.diverged[shown], kind="stable")]]
    t = result.t
    colour = np.where(result.left_box | result.diverged, "tab:red", "tab:blue")
    alpha = 0.9 if len(runs) <= 5 else 0.5
    width = np.where(result.left_box | result.diverged, 1.6, 1.0)

    def exit_index(i: int) -> int | None:
        if not result.left_box[i] or result.on_exit != "stop":
            return None
        return int(np.searchsorted(t, result.exit_time[i], side="left"))

    for row, i_state in enumerate(idx):
        ax = fig.add_subplot(grid[row, 0])
        for i in runs:
            ax.plot(t, result.x[i, :, i_state], color=colour[i], alpha=alpha, lw=width[i])
        ax.set_ylabel(names[i_state])
        if row == len(idx) - 1:
            ax.set_xlabel("t [s]")
    if p:
        assert result.premises is not None
        zs = result.premises
        for j in range(p):
            ax = fig.add_subplot(grid[j, 1])
            lo, hi = result.bounds[j]
            pad = 0.15 * (hi - lo)
            for i in runs:
                ax.plot(t, zs[i, :, j], color=colour[i], alpha=alpha, lw=width[i])
                k = exit_index(i)
                if k is not None and k > 0:
                    ax.plot(t[k - 1], zs[i, k - 1, j], "x", color="tab:red")
            ax.axhline(lo, color="black", lw=0.8)
            ax.axhline(hi, color="black", lw=0.8)
            data_lo = np.nanmin(zs[runs, :, j]) if np.isfinite(zs[runs, :, j]).any() else lo
            data_hi = np.nanmax(zs[runs, :, j]) if np.isfinite(zs[runs, :, j]).any() else hi
            # show up to one box width beyond the bounds (a diverging run would squash the rest)
            y0 = max(min(lo - pad, data_lo), lo - (hi - lo))
            y1 = min(max(hi + pad, data_hi), hi + (hi - lo))
            ax.axhspan(y0, lo, color="tab:red", alpha=0.08)
            ax.axhspan(hi, y1, color="tab:red", alpha=0.08)
            ax.set_ylim(y0, y1)
            ax.set_ylabel(result.premise_names[j])
            if j == p - 1 and p < 2:
                ax.set_xlabel("t [s]")
        if p >= 2:
            ax = fig.add_subplot(grid[p, 1])
            (lo0, hi0), (lo1, hi1) = result.bounds[0], result.bounds[1]
            ax.add_patch(
                plt.Rectangle((lo0, lo1), hi0 - lo0, hi1 - lo1, fill=False, color="black", lw=1.0)
            )
            for i in runs:
                ax.plot(zs[i, :, 0], zs[i, :, 1], color=colour[i], alpha=alpha, lw=width[i])
                ax.plot(zs[i, 0, 0], zs[i, 0, 1], "o", color=colour[i], ms=3)
            ax.set_xlabel(result.premise_names[0])
            ax.set_ylabel(result.premise_names[1])
            ax.set_aspect("auto")
            ax.margins(0.1)
    left = int(result.left_box.sum())
    fig.suptitle(
        f"{result.n_runs} trajectories, {left} left the premise box"
        + (" (red; stopped at the exit ×)" if left and result.on_exit == "stop" else "")
    )
    fig.tight_layout()
    return fig
