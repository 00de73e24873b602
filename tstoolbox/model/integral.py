"""Tracking with integral action: the TS model augmented with the integral of the tracking error.

For a TS model ``x' = Σ_i h_i (A_i x + B_i u)`` and tracked outputs ``y_t = C x`` (``C`` (q, n),
or one ``C_i`` per vertex: ``y_t = Σ h_i C_i x``) append ``ξ = ∫ (r − y_t)``, the integral of the
tracking error of a reference ``r`` (the classical integral augmentation of state feedback,
e.g. Åström & Murray, *Feedback Systems*, 2008, §7.4 "Integral action", here with a TS model and
PDC gains):

    continuous:  [x; ξ]' = Σ_i h_i ( [[A_i, 0], [−C_i, 0]] [x; ξ] + [[B_i], [0]] u ) + [0; I] r,
    discrete:    ξ[k+1] = ξ[k] + Δt (r − C x[k])   ([[A_i, 0], [−Δt C_i, I]], reference [0; Δt I]),

the discrete integrator scaled by the sample time so that ``ξ`` has the units of the continuous
one. The augmented model (``r = 0``) is a TS model with the same premises (their ``func`` reads
the first ``n`` states) and validity region (unbounded in ``ξ``); a PDC design for it,
``u = Σ_j h_j (K^x_j x + K^ξ_j ξ)``, is any design of the toolbox on the returned model.

What the certificate gives for a constant reference ``r`` (``z = [x; ξ]``, closed loop
``z' = A_cl(h) z + E r`` with ``A_cl(h) = Σ_ij h_i h_j (A_i^a + B_i^a K_j)``, ``E = [0; I]``):

* Frozen memberships: every ``A_cl(h)`` has its eigenvalues in the design's region (inside the
  stability region), hence ``A_cl(h)`` (discrete: ``I − A_cl(h)``) is invertible, so the
  equilibrium ``z* = −A_cl(h)⁻¹ E r`` (discrete: ``(I − A_cl(h))⁻¹ E r``) exists and its last
  ``q`` rows read ``0 = r − C(h) x*``: zero steady-state error (which also proves ``q ≤ m`` and no transmission
  zero at ``s = 0`` of the frozen plants — a design cannot be feasible otherwise).
* Moving memberships that converge (``h(t) → h∞``, e.g. premises of states that settle): with
  the common ``V = zᵀ X⁻¹ z`` the homogeneous loop is uniformly exponentially stable, so
  ``δ = z − z*(h∞)`` obeys ``δ' = A_cl(t) δ + (A_cl(t) − A_cl(h∞)) z*`` with a vanishing input
  and ``δ → 0``: the error tends to zero. Whenever ``z`` converges at all, ``ξ' → 0``, i.e.
  ``C x → r``.
* Any memberships: ``V' ≤ −2α V + 2 zᵀ X⁻¹ E r`` — bounded state for bounded ``r`` (input-to-
  state stability), no claim of zero error.

All of it holds while the premises stay in their bounds (the validity region of the plant),
and the steady state ``x*`` must be an equilibrium of the plant reachable there (``C x* = r``
inside the region).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import as_finite_array
from ..errors import InvalidInputError
from .premise import Premise, _FirstStates
from .tsmodel import TSModel
from .validity import ValidityRegion

__all__ = ["augment_integral"]


def augment_integral(model: TSModel, C_track: Any) -> TSModel:
    """The model with the integral of the tracking error ``ξ = ∫ (r − C_track x)`` appended.

    Parameters
    ----------
    model : TSModel
        Continuous or discrete.
    C_track : array (q, n) or (r, q, n)
        The tracked outputs ``y_t = C_track x`` (one matrix per vertex: ``Σ h_i C_i x``).

    Returns
    -------
    TSModel
        ``n + q`` states ``[x; ξ]``, the same inputs, premises (reading ``x``) and vertices; the
        validity region ``{[x; ξ] : x valid}``; state names ``∫e_k`` (or ``∫(r − y_k)`` with
        named outputs) for ``ξ``. The reference enters as ``[0; I] r`` (continuous) or
        ``[0; Δt I] r`` (discrete), outside the model: a design for the returned model
        (``r = 0``) tracks constant references with zero steady-state error (module
        docstring).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, augment_integral
    >>> m = TSModel.from_vertices([[[0.0, 1.0], [-1.0, -1.0]]], [[0.0], [1.0]])
    >>> aug = augment_integral(m, [[1.0, 0.0]])
    >>> aug.A[0].tolist()
    [[0.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [-1.0, -0.0, 0.0]]
    """
    if not isinstance(model, TSModel):
        raise InvalidInputError(f"model must be a TSModel; received {type(model).__name__}.")
    r, n, m = model.n_vertices, model.n_states, model.n_inputs
    if model.membership is not None:
        raise InvalidInputError(
            "augment_integral is not available for a model with general memberships of its "
            "states: the augmented state (with the integrator states) has no memberships of "
            "its own (they would have to be written for it).")
    C = as_finite_array(C_track, "C_track", ndim=(2, 3))
    if C.ndim == 2:
        C = np.broadcast_to(C, (r, *C.shape))
    if C.shape[0] != r or C.shape[2] != n or C.shape[1] == 0:
        raise InvalidInputError(
            f"C_track must have shape (q, {n}) or ({r}, q, {n}); received {np.shape(C_track)}.")
    q = C.shape[1]
    dt = model.dt
    gain = 1.0 if dt is None else dt
    A = np.zeros((r, n + q, n + q))
    A[:, :n, :n] = model.A
    A[:, n:, :n] = -gain * C
    if dt is not None:
        A[:, n:, n:] = np.eye(q)
    B = np.concatenate([model.B, np.zeros((r, q, m))], axis=1)
    Cm = None if model.C is None else np.concatenate(
        [model.C, np.zeros((r, model.C.shape[1], q))], axis=2)
    premises = None if model.premises is None else tuple(
        Premise(p.name, p.bounds, func=None if p.func is None else _FirstStates(p.func, n),
                estimated=p.estimated,
                note=p.note, levels=p.levels, cores=p.cores) for p in model.premises)
    xi_names = [f"∫e{k}" for k in range(q)]
    names = None if model.state_names is None else (*model.state_names, *xi_names)
    validity = None
    v = model.validity
    if v is not None:
        box = None if v._box is None else np.vstack([v._box, [[-np.inf, np.inf]] * q])
        validity = ValidityRegion(np.hstack([v.H, np.zeros((v.H.shape[0], q))]), v.b,
                                  names=names, _box=box)
    return TSModel(A, B, Cm, dt, premises=premises, state_names=names,
                   input_names=model.input_names, output_names=model.output_names,
                   validity=validity)
