"""Input validators shared by every front end: the model, the gains, the ``x0`` set.

Moved out of the theorem modules (issue 21): ``check_model`` (was ``stability``),
``check_gains`` (was ``verify``), ``x0_validity_guard`` (was ``domain``).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from ..._validation import MAX_ABS, as_finite_array
from ...errors import InvalidInputError
from ...model.tsmodel import TSModel

__all__ = ["check_gains", "check_model", "x0_validity_guard"]


def check_model(model: Any, name: str = "model") -> TSModel:
    """``model`` if it is a TSModel, else a clear error."""
    if not isinstance(model, TSModel):
        raise InvalidInputError(
            f"{name} must be a tstoolbox.TSModel (e.g. TSModel.from_vertices(A, B, dt=...)); "
            f"received {type(model).__name__}."
        )
    return model


def check_gains(model: TSModel, K: Any) -> np.ndarray:
    """``K`` as an (r, m, n) float array, or a clear error."""
    K = as_finite_array(K, "K", max_abs=MAX_ABS)
    r, m, n = model.n_vertices, model.n_inputs, model.n_states
    if K.shape != (r, m, n):
        raise InvalidInputError(
            f"K must have shape (r, m, n) = ({r}, {m}, {n}) (one m×n gain per vertex, "
            f"u = Σ_j h_j K_j x); received shape {K.shape}. For one common gain use "
            f"np.broadcast_to(K, ({r}, {m}, {n}))."
        )
    return K


def x0_validity_guard(model: TSModel, x0: Any, bounds: bool) -> bool:
    """Refuse an ``x0`` set that leaves the validity region; warn when it is unknown.

    Used by [pdc_synthesis][tstoolbox.pdc_synthesis] for ``x0`` / ``input_bound`` /
    ``output_bound``: those bounds hold on the invariant ellipsoid ``{xᵀ X⁻¹ x ≤ 1}`` of the TS
    closed loop, which says something about the plant only inside the validity region. Returns
    True when the model has a validity region (the caller then adds
    [ellipsoid_in_polytope_lmis][tstoolbox.lmi.blocks.conditions.ellipsoid_in_polytope_lmis], keeping the
    ellipsoid inside it, unless asked not to: ``invariant_ellipsoid="unconstrained"``).

    Raises
    ------
    InvalidInputError
        The ball / point / ellipsoid of initial states is not inside ``model.validity``.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> m = TSModel.from_vertices([np.eye(2)], np.ones((2, 1)), validity=[(-1, 1), (-1, 1)])
    >>> x0_validity_guard(m, 0.5, True)
    True
    """
    v = model.validity
    if x0 is None:
        return False
    if v is None:
        if bounds:
            warnings.warn(
                "input_bound/output_bound hold on the invariant ellipsoid of the TS closed loop; "
                "the model has no validity region (TSModel(..., validity=...)), so nothing "
                "checks that this ellipsoid stays where the TS model equals the plant.",
                UserWarning, stacklevel=4)
        return False
    if np.isscalar(x0):
        phi = float(np.asarray(x0, dtype=float))
        inside = phi <= v.scale()
        what = f"the ball ‖x0‖ ≤ {phi:g}"
    else:
        x0 = np.asarray(x0, dtype=float)
        if x0.ndim == 1:
            inside = bool(v.contains(x0))
            what = f"the initial state {np.round(x0, 6).tolist()}"
        else:
            inside = v.ellipsoid_inside(x0)
            what = "the ellipsoid of initial states"
    if not inside:
        raise InvalidInputError(
            f"x0: {what} is not inside the model's validity region {v!r}; the TS model (and any "
            "bound designed on it) says nothing about the plant there. Shrink x0 or enlarge the "
            "validity region (rebuild the model on a larger box).")
    return True
