"""Quadratic (D-)stability of the open loop ``Σ h_i A_i`` (Chilali & Gahinet 1996).

Conditions — one common ``X ≻ 0`` (``P = X⁻¹``, ``V(x) = xᵀ P x``) with the region LMI at every
vertex:

    X ≻ 0,   L ⊗ X + M ⊗ (A_i X) + Mᵀ ⊗ (A_i X)ᵀ ≺ 0,   i = 0 … r−1

(unit disk: ``[[−X, A_i X], [X A_iᵀ, −X]] ≺ 0`` ⇔ ``A_i X A_iᵀ ≺ X``; left half-plane:
``A_i X + X A_iᵀ ≺ 0``). The LMI is affine in ``A``, so it holds for every convex combination
``Σ h_i A_i``, also time-varying. ``X ⪯ I`` normalizes (the conditions are homogeneous).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..._exports import deprecated_names
from ...model.regions import Region, as_region, stability_note
from ...model.tsmodel import TSModel
from ..blocks.conditions import add_combination_lmis, lyapunov_variable
from ..blocks.relaxations import diagonal
from ..engine.certificate import Certificate
from ..engine.design import front_end
from ..engine.inputs import check_model
from ..engine.options import SolveOptions, merge_options
from ..engine.pipeline import solve_problem
from ..engine.problem import Problem, StateData
from ..engine.program import LMIProgram
from ..engine.scaling import lyapunov_hint

__all__ = ["QuadraticStabilityProblem", "quadratic_stability"]






class QuadraticStabilityProblem(Problem):
    """Common ``X ≻ 0`` with the region LMI at every open-loop vertex."""

    name = "quadratic_stability"

    def __init__(self, model: TSModel, region: Region | None) -> None:
        self.model = check_model(model)
        self.region = as_region(region, self.model.is_discrete)
        # D-stability of any region may be asked; whether it is a stability certificate is
        # stated by the shared rule (issue 30)
        self.region_note = stability_note(self.region, self.model.is_discrete)
        self.conditions = "vertex"
        self.time_scalable = True  # c times the same LMIs at the same X
        self._data = StateData(self.model)
        self._dropped = 0

    def data(self) -> StateData:
        return self._data

    def build(self, prog: LMIProgram, d: StateData) -> None:
        X = lyapunov_variable(prog, d.n)
        self._dropped = add_combination_lmis(prog, self.region, X, diagonal(d.r), d.A, d.B,
                                             region_scale=d.region_scale)

    def description(self) -> str:
        r = self.model.n_vertices
        dup = f" ({self._dropped} duplicate vertices dropped)" if self._dropped else ""
        return (
            f"Common X ≻ 0 with the region LMI L⊗X + M⊗(A_i X) + Mᵀ⊗(A_i X)ᵀ ≺ 0 at the {r} "
            f"vertices{dup}; the LMI is affine in A, so it holds for every convex combination "
            "Σ h_i A_i"
        )

    def scaling_hint(self, d: StateData) -> np.ndarray | None:
        return lyapunov_hint(d.A[0], d.is_discrete)


@front_end(autonomous=True)
def quadratic_stability(
    model: TSModel,
    region: Region | None = None,
    *,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> Certificate:
    """Quadratic D-stability of the open loop ``Σ h_i A_i``: one ``X ≻ 0`` for all vertices.

    Conditions (Chilali & Gahinet 1996; for a polytope the LMI is affine in ``A``):

        X ≻ 0,   L ⊗ X + M ⊗ (A_i X) + Mᵀ ⊗ (A_i X)ᵀ ≺ 0,   i = 0 … r−1

    Feasible ⇒ the eigenvalues of every frozen ``Σ h_i A_i`` lie in ``region``. Only when
    ``region`` is inside the stability region of the model's time domain (decided by
    ``model.dt``; ``tstoolbox.model.regions.stability_note``) is ``V = xᵀ X⁻¹ x`` a
    common Lyapunov function, for every (also time-varying) membership; otherwise the
    certificate proves no stability, and its message says so (e.g. ``Disk(-0.3, 0.5)`` on a
    continuous model reaches ``Re s = 0.2``).

    Parameters
    ----------
    model : TSModel
    region : Region, optional
        Default: ``Disk(0, 1)`` for discrete models, ``HalfPlane(0)`` for continuous ones.
    options : SolveOptions, optional
        How to solve and check (back end, solver, margin, scaling, verbosity, settings).
    **solve_options
        Shorthands for the fields of [SolveOptions][tstoolbox.SolveOptions] (``backend``,
        ``solver``, ``margin``, ``scaling``, ``verbose``, ``solver_settings``); they override
        ``options``. Any other keyword raises ``InvalidInputError`` naming it.

    Returns
    -------
    Certificate
        ``conditions == "vertex"``. ``X``/``P`` are in the original coordinates.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, quadratic_stability, Disk
    >>> m = TSModel.from_vertices([[[0.5, 0.2], [0.0, 0.4]], [[0.6, 0.0], [0.1, 0.3]]],
    ...                           np.zeros((2, 1)), dt=0.1)
    >>> quadratic_stability(m).status
    'feasible'
    >>> quadratic_stability(m, Disk(0, 0.5)).status
    'infeasible'
    """
    t0 = time.perf_counter()
    opts = merge_options(quadratic_stability, options, solve_options)
    return solve_problem(QuadraticStabilityProblem(model, region), opts, t_start=t0).certificate

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {
    "QuadraticStability": ("QuadraticStabilityProblem", QuadraticStabilityProblem),
})
