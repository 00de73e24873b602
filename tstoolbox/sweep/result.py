"""Feasibility maps: the result types (`FeasibilityMap`, `PointError`)."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._pickling import ResultPickling
from ..errors import InvalidInputError
from ..saving import save as save_result

__all__ = ["RESULT_STATUSES", "STATUSES", "FeasibilityMap", "PointError"]

#: Statuses a method may return; the sweep adds ``"error"`` for a point whose evaluation raised
#: (only with ``on_error="record"``).
RESULT_STATUSES = ("feasible", "infeasible", "inaccurate")
STATUSES = (*RESULT_STATUSES, "error")
_STATUS_DTYPE = "<U10"


# ----------------------------------------------------------------------------- result types
@dataclass(frozen=True)
class PointError:
    """An exception raised while evaluating one method at one grid point.

    Attributes
    ----------
    method : str or None
        Label of the method, or ``None`` when building the model itself failed.
    point : dict
        The grid point, ``{name: value}``.
    index : tuple of int
        Its index in the grid.
    message : str
        ``"ExceptionType: message"``.
    """

    method: str | None
    point: dict[str, float]
    index: tuple[int, ...]
    message: str

    def __repr__(self) -> str:
        where = ", ".join(f"{k}={v:g}" for k, v in self.point.items())
        who = "make_model" if self.method is None else repr(self.method)
        return f"PointError({who} at {where}: {self.message})"


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class FeasibilityMap(ResultPickling):
    """Result of [`feasibility_map`][tstoolbox.feasibility_map]: one verdict per method and grid
    point.

    Attributes
    ----------
    names : tuple of str
        Grid parameter names, in axis order (the keyword arguments given to ``make_model``).
    axes : tuple of ndarray
        The 1-D grid values along each axis (integer axes stay integer, others are float).
    methods : tuple of str
        Method labels, in the order given.
    status : ndarray of str, shape (n_methods, *shape)
        ``"feasible"``, ``"infeasible"``, ``"inaccurate"`` (the method's own verdict: feasible
        only when its certificate was verified) or ``"error"`` (the evaluation raised and
        ``on_error="record"`` was used; see [`errors`][tstoolbox.errors]).
    solver_time : ndarray of float, shape (n_methods, *shape)
        The solver's own time reported by each result (``result.solver_time``), NaN if absent.
    total_time : ndarray of float, shape (n_methods, *shape)
        Wall time of each method call in its worker: build + solve + verification, seconds.
    model_time : ndarray of float, shape (*shape)
        Wall time of ``make_model`` at each point, seconds.
    wall_time : float
        Wall time of the whole sweep in the calling process, seconds.
    executor : str
        Which executor ran it.
    errors : tuple of PointError
        Every recorded failure (empty unless ``on_error="record"``).
    """

    names: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    methods: tuple[str, ...]
    status: np.ndarray
    solver_time: np.ndarray
    total_time: np.ndarray
    model_time: np.ndarray
    wall_time: float
    executor: str
    errors: tuple[PointError, ...] = ()

    # ------------------------------------------------------------------ views
    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape (one entry per parameter)."""
        return tuple(len(a) for a in self.axes)

    @property
    def n_points(self) -> int:
        """Number of grid points."""
        return math.prod(self.shape)

    @property
    def grid(self) -> dict[str, np.ndarray]:
        """The grid as ``{name: values}``."""
        return dict(zip(self.names, self.axes, strict=True))

    @property
    def feasible(self) -> np.ndarray:
        """Boolean array (n_methods, *shape): verified feasible."""
        return self.status == "feasible"

    def _method_index(self, method: str | int) -> int:
        if isinstance(method, int | np.integer) and not isinstance(method, bool):
            if not 0 <= method < len(self.methods):
                raise InvalidInputError(
                    f"method index must be in [0, {len(self.methods)}); received {method}."
                )
            return int(method)
        if method not in self.methods:
            raise InvalidInputError(
                f"method must be one of {list(self.methods)} (or its index); received {method!r}."
            )
        return self.methods.index(method)

    def feasible_mask(self, method: str | int) -> np.ndarray:
        """Boolean array of grid shape: where ``method`` (label or index) is verified feasible."""
        return self.feasible[self._method_index(method)]

    def counts(self, status: str = "feasible") -> dict[str, int]:
        """Number of grid points with the given status, per method."""
        if status not in STATUSES:
            raise InvalidInputError(f"status must be one of {list(STATUSES)}; received {status!r}.")
        return {m: int(np.sum(self.status[k] == status)) for k, m in enumerate(self.methods)}

    def point(self, index: Sequence[int]) -> dict[str, float]:
        """The grid point at ``index`` as ``{name: value}``."""
        index = tuple(int(i) for i in index)
        if len(index) != len(self.axes) or not all(
            0 <= i < n for i, n in zip(index, self.shape, strict=True)
        ):
            raise InvalidInputError(
                f"index must have {len(self.axes)} entries within the grid shape {self.shape}; "
                f"received {index}."
            )
        return {k: a[i].item() for k, a, i in zip(self.names, self.axes, index, strict=True)}

    def __repr__(self) -> str:
        axes = ", ".join(
            f"{k}: {len(a)} values in [{a.min():g}, {a.max():g}]"
            for k, a in zip(self.names, self.axes, strict=True)
        )
        feas = self.counts("feasible")
        inacc = self.counts("inaccurate")
        err = self.counts("error")
        parts = []
        for m in self.methods:
            extra = []
            if inacc[m]:
                extra.append(f"{inacc[m]} inaccurate")
            if err[m]:
                extra.append(f"{err[m]} errors")
            parts.append(
                f"{m} {feas[m]}/{self.n_points}" + (f" ({', '.join(extra)})" if extra else "")
            )
        return (
            f"FeasibilityMap({axes}; feasible: {', '.join(parts)}; "
            f"{self.wall_time:.3g} s on {self.executor})"
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write this result to one ``.npz`` file (see [tstoolbox.save][tstoolbox.save]; read
        it back with [tstoolbox.load][tstoolbox.load])."""
        return save_result(self, path)

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Plot the map with matplotlib; see
        [`plot_feasibility_map`][tstoolbox.plot_feasibility_map]. Returns the Axes."""
        from .plot import plot_feasibility_map

        return plot_feasibility_map(self, ax=ax, **kwargs)
