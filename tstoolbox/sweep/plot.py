"""Feasibility maps: plotting (matplotlib)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from .result import FeasibilityMap

__all__ = ["plot_feasibility_map"]

# ----------------------------------------------------------------------------- plotting
_MARKERS = ("o", "s", "D", "^", "v", "p", "h", "8")


def plot_feasibility_map(
    fmap: FeasibilityMap,
    ax: Any = None,
    *,
    methods: Sequence[str] | None = None,
    show_inaccurate: bool = True,
    title: str | None = None,
) -> Any:
    """Plot a [`FeasibilityMap`][tstoolbox.FeasibilityMap]: one marker and colour per method at its
    feasible points.

    A 2-D grid gives the classic picture (first parameter on the x axis, second on y); a 1-D grid
    puts one row per method. Markers shrink from the first method to the last so nested feasible
    sets stay visible as concentric hollow markers; points where a method was ``"inaccurate"``
    get a "?" of its colour, and ``"error"`` points a black dot. The legend (outside, right) gives
    each method's count.

    Parameters
    ----------
    fmap : FeasibilityMap
    ax : matplotlib Axes, optional
        Drawn into a new figure when omitted.
    methods : sequence of str, optional
        Subset (and order) of methods to draw; default all.
    show_inaccurate : bool
        Mark ``"inaccurate"`` and ``"error"`` points.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import numpy as np
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from tstoolbox.sweep import FeasibilityMap
    >>> status = np.array([[["feasible", "infeasible"], ["feasible", "feasible"]]])
    >>> t = np.zeros((1, 2, 2))
    >>> fmap = FeasibilityMap(("a", "b"), (np.array([0.0, 1.0]), np.array([0.0, 1.0])), ("m",),
    ...                       status, t, t, np.zeros((2, 2)), 0.0, "serial")
    >>> ax = fmap.plot()
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('a', 'b')
    """
    import matplotlib.pyplot as plt

    if not isinstance(fmap, FeasibilityMap):
        raise InvalidInputError(
            f"fmap must be a FeasibilityMap (from feasibility_map); received {type(fmap).__name__}."
        )
    ndim = len(fmap.axes)
    if ndim > 2:
        raise InvalidInputError(
            f"plot_feasibility_map draws 1-D or 2-D grids; this map has {ndim} parameters "
            f"{list(fmap.names)}. Plot a slice, e.g. by building a map over two of them."
        )
    chosen = list(fmap.methods) if methods is None else list(methods)
    idx = [fmap._method_index(m) for m in chosen]
    if ax is None:
        # constrained layout makes room for the legend outside the axes (saved unclipped)
        _, ax = plt.subplots(figsize=(8.4, 4.8) if ndim == 2 else (8.4, 1.4 + 0.5 * len(idx)),
                             layout="constrained")
    colors = plt.rcParams["axes.prop_cycle"].by_key().get("color", ["C0", "C1", "C2", "C3"])
    n_pts = fmap.n_points
    base = 90.0 if n_pts <= 400 else 40.0
    for rank, k in enumerate(idx):
        st = fmap.status[k]
        if ndim == 2:
            X, Y = np.meshgrid(fmap.axes[0], fmap.axes[1], indexing="ij")
        else:
            X = fmap.axes[0]
            Y = np.full(X.shape, float(rank))
        marker = _MARKERS[rank % len(_MARKERS)]
        color = colors[rank % len(colors)]
        size = base * 1.6 * 0.6**rank
        feas = st == "feasible"
        ax.scatter(
            X[feas],
            Y[feas],
            s=size,
            marker=marker,
            facecolors="none",
            edgecolors=color,
            linewidths=1.6,
            label=f"{fmap.methods[k]} ({int(feas.sum())}/{n_pts} feasible)",
            zorder=2 + rank,
        )
        if show_inaccurate:
            inacc = st == "inaccurate"
            if inacc.any():
                ax.scatter(
                    X[inacc],
                    Y[inacc],
                    s=40,
                    marker="$?$",
                    color=color,
                    linewidths=0.5,
                    label=f"{fmap.methods[k]}: inaccurate ({int(inacc.sum())})",
                    zorder=2 + rank,
                )
            err = st == "error"
            if err.any():
                ax.scatter(
                    X[err],
                    Y[err],
                    s=12,
                    marker=".",
                    color="k",
                    label=f"{fmap.methods[k]}: error ({int(err.sum())})",
                    zorder=10,
                )
    ax.set_xlabel(fmap.names[0])
    if ndim == 2:
        ax.set_ylabel(fmap.names[1])
        pad = [0.04 * (a.max() - a.min() or 1.0) for a in fmap.axes]
        ax.set_xlim(fmap.axes[0].min() - pad[0], fmap.axes[0].max() + pad[0])
        ax.set_ylim(fmap.axes[1].min() - pad[1], fmap.axes[1].max() + pad[1])
    else:
        ax.set_yticks(range(len(idx)), [fmap.methods[k] for k in idx])
        ax.set_ylim(-0.6, len(idx) - 0.4)
    ax.set_title(title if title is not None else f"Feasibility over {n_pts} grid points")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small", frameon=False)
    ax.grid(True, alpha=0.3)
    return ax
