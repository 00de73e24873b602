"""Observer-based output feedback (split out of ``observer``, issue 21): the PDC gains
and the observer gains designed separately (separation principle), the joint closed
loop re-verified as one TS model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InvalidInputError
from ...model.regions import Region, as_region, stabilizing_region
from ...model.tsmodel import TSModel
from ..blocks.combine import as_vertex_stack
from ..blocks.premises import require_measured_premises
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import front_end
from ..engine.inputs import check_model
from ..engine.options import SolveOptions, merge_options
from ..engine.results import validity_note
from .observer import ObserverDesign, observer_synthesis
from .observer_estimated import EstimatedOutputFeedbackDesign, estimated_output_feedback_synthesis
from .pdc import PDCDesign, pdc_synthesis
from .verify import verify_pdc

__all__ = ["OutputFeedbackDesign", "augmented_model", "output_feedback_synthesis"]


def augmented_model(model: TSModel, K: np.ndarray, L: np.ndarray, C: np.ndarray) -> tuple[
        TSModel, np.ndarray]:
    """Joint closed loop of the observer-based PDC as a TS model with PDC gains, state ``(x, e)``.

    ``Ã_i = diag(A_i, A_i)``, ``B̃_i = [[B_i, 0], [0, −L_i]]``, ``K̃_j = [[K_j, −K_j], [0, C_j]]``:
    ``Ã_i + B̃_i K̃_j = [[A_i + B_i K_j, −B_i K_j], [0, A_i − L_i C_j]]``.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> m = TSModel.from_vertices([[[1.0]]], [[1.0]])
    >>> Ma, Ka = augmented_model(m, np.array([[[-3.0]]]), np.array([[[2.0]]]), np.ones((1, 1, 1)))
    >>> (Ma.A[0] + Ma.B[0] @ Ka[0]).tolist()      # [[A + BK, −BK], [0, A − LC]]
    [[-2.0, 3.0], [0.0, -1.0]]
    """
    r, n, m = model.n_vertices, model.n_states, model.n_inputs
    p = C.shape[1]
    Z = np.zeros
    At = np.stack([np.block([[model.A[i], Z((n, n))], [Z((n, n)), model.A[i]]])
                   for i in range(r)])
    Bt = np.stack([np.block([[model.B[i], Z((n, p))], [Z((n, m)), -L[i]]]) for i in range(r)])
    Kt = np.stack([np.block([[K[j], -K[j]], [Z((p, n)), C[j]]]) for j in range(r)])
    return TSModel(At, Bt, dt=model.dt), Kt


@dataclass(frozen=True, repr=False)
class OutputFeedbackDesign(CertificateFields):
    """Result of [output_feedback_synthesis][tstoolbox.output_feedback_synthesis].

    Attributes
    ----------
    K : array (r, m, n) or None
        Controller gains (``u = Σ_j h_j K_j x̂``).
    L : array (r, n, p) or None
        Observer gains.
    status : str
        The joint certificate's verdict ("feasible" only when both designs and the joint loop
        are certified).
    certificate : Certificate
        [verify_pdc][tstoolbox.verify_pdc] of the joint loop in ``(x, e)`` (``X`` is 2n × 2n).
    controller : PDCDesign
    observer : ObserverDesign
    joint_region : Region
    where : str
    """

    K: np.ndarray | None
    L: np.ndarray | None
    status: str
    certificate: Certificate
    controller: PDCDesign
    observer: ObserverDesign
    joint_region: Region
    where: str

    def _summary_lines(self) -> list[str]:
        """The three verdicts (controller, observer, joint loop) and where they hold."""
        return [
            f"output_feedback_synthesis: {self.status.upper()} — joint loop (x, e) certified "
            f"on {self.joint_region!r} by one quadratic Lyapunov function "
            f"(controller {self.controller.status}, observer {self.observer.status}; separation "
            "for measured premises, Ma, Sun & He 1998)",
            self.where,
            self.certificate.summary(),
        ]

    def _repr_body(self) -> str:
        return (f"status={self.status!r}, controller="
                f"{self.controller.status!r}, observer={self.observer.status!r}, "
                f"joint_region={self.joint_region!r}")

    def _gain_terms(self) -> list[tuple[str, np.ndarray, np.ndarray | None]]:
        out: list[tuple[str, np.ndarray, np.ndarray | None]] = []
        if self.K is not None:
            out.append(("K", self.K, None))
        if self.L is not None:
            out.append(("L", self.L, self.observer.C))
        return out


def _not_a_jacobian_model(model: Any) -> None:
    """The controller and the separation argument need the TS model *of the plant*; the
    vertices of a Jacobian model ([jacobian_model][tstoolbox.jacobian_model]) bound ``∂f/∂x``
    and ``Σ h_i(z(x)) A_i x`` is not ``f(x, u)``."""
    if getattr(model, "is_jacobian_model", False) is True:
        raise InvalidInputError(
            "output_feedback_synthesis: model is a Jacobian model (jacobian_model), whose "
            "vertices bound ∂f/∂x for a mean-value observer; they are not a TS model of the "
            "plant x' = f(x, u), which the controller and the separation argument need. "
            "Build the plant's TS model with from_sympy(rhs, states, inputs, box) for it.")


@front_end
def output_feedback_synthesis(
    model: TSModel,
    C: Any = None,
    *,
    controller: dict[str, Any] | None = None,
    observer: dict[str, Any] | None = None,
    joint_region: Region | None = None,
    premises: str = "auto",
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> OutputFeedbackDesign | EstimatedOutputFeedbackDesign:
    """Observer-based PDC: ``K`` by [pdc_synthesis][tstoolbox.pdc_synthesis], ``L`` by
    [observer_synthesis][tstoolbox.observer_synthesis], then the joint loop verified.

    Two-step separation design for measured premises (Ma, Sun & He 1998; Tanaka & Wang 2001,
    §4.3): the joint loop ``ΣΣ h_i h_j [[A_i + B_i K_j, −B_i K_j], [0, A_i − L_i C_j]]`` is block
    triangular, so it is stable when both steps are. The result's certificate is
    [verify_pdc][tstoolbox.verify_pdc] of that joint loop (a common quadratic Lyapunov
    function in ``(x, e)``, module docstring), not the argument.

    Parameters
    ----------
    model : TSModel
    C : array (p, n) or (r, p, n), optional
        Measured output (default ``model.C``).
    controller, observer : dict, optional
        Options passed to [pdc_synthesis][tstoolbox.pdc_synthesis] and
        [observer_synthesis][tstoolbox.observer_synthesis] (e.g. ``{"decay_rate": 1.0}``).
    joint_region : Region, optional
        Region verified for the joint loop (default: the stability region; a region not inside
        it is intersected with it).
    premises : {"auto", "measured", "estimated"}
        The separation argument needs premises that are functions of ``y = C x``: a premise
        that depends on an unmeasured state is refused, naming it and the state (as in
        [observer_synthesis][tstoolbox.observer_synthesis], `tstoolbox.lmi.blocks.premises`);
        ``"measured"`` accepts the premises that cannot be checked on the caller's word;
        ``"estimated"``: [estimated_output_feedback_synthesis][tstoolbox.estimated_output_feedback_synthesis]
        (controller and observer on ``ẑ = z(clip(x̂))``, joint loop certified).
    options : SolveOptions, optional
    **solve_options
        [SolveOptions][tstoolbox.SolveOptions] shorthands, used by all three steps (a step's
        dict may override them); anything else is refused.

    Returns
    -------
    OutputFeedbackDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, output_feedback_synthesis
    >>> A = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
    >>> m = TSModel.from_vertices(A, [[[0.0], [1.0]], [[0.0], [0.8]]])
    >>> d = output_feedback_synthesis(m, [[1.0, 0.0]], controller={"decay_rate": 0.5},
    ...                               observer={"decay_rate": 2.0})
    >>> d.status, d.K.shape, d.L.shape, d.certificate.X.shape
    ('feasible', (2, 1, 2), (2, 2, 1), (4, 4))
    """
    opts = merge_options(output_feedback_synthesis, options, solve_options)
    model = check_model(model)
    common: dict[str, Any] = {"options": opts}
    for name, step in (("controller", controller), ("observer", observer)):
        if step is not None and not isinstance(step, dict):
            raise InvalidInputError(f"{name} must be a dict of options; received "
                                    f"{type(step).__name__}.")
    _not_a_jacobian_model(model)
    if premises == "estimated" and "premises" not in (observer or {}):
        if joint_region is not None:
            raise InvalidInputError("joint_region: premises=\"estimated\" certifies the joint "
                                    f"loop at a decay rate only; received {joint_region!r}.")
        return estimated_output_feedback_synthesis(model, C, controller=controller,
                                                   observer=observer, options=opts)
    if premises not in ("auto", "measured") or "premises" in (observer or {}):
        raise InvalidInputError(
            "premises must be 'auto', 'measured' or 'estimated' (an argument of "
            "output_feedback_synthesis, not of observer=); received "
            f"{(observer or {}).get('premises', premises)!r}.")
    Cs = as_vertex_stack(model.C if C is None else C, "C", model.n_vertices, None,
                         model.n_states) if (C is not None or model.C is not None) else None
    if Cs is not None:  # (no C: observer_synthesis refuses it by name)
        require_measured_premises(model, Cs, premises, "output_feedback_synthesis")
    ctrl = pdc_synthesis(model, **{**common, **(controller or {})})
    obs = observer_synthesis(model, C, premises=premises, **{**common, **(observer or {})})
    assert isinstance(obs, ObserverDesign)
    jreg, _ = stabilizing_region(as_region(joint_region, model.is_discrete, closed_loop=True),
                                 model.is_discrete)
    if ctrl.status == "feasible" and obs.status == "feasible":
        assert ctrl.K is not None and obs.L is not None
        aug, Kt = augmented_model(model, np.asarray(ctrl.K), np.asarray(obs.L), obs.C)
        cert = verify_pdc(aug, Kt, jreg, options=opts)
        status = cert.status
    else:
        cert = ctrl.certificate if ctrl.status != "feasible" else obs.certificate
        status = cert.status
    ok = status == "feasible"
    return OutputFeedbackDesign(
        K=ctrl.K if ok else None, L=obs.L if ok else None, status=status, certificate=cert,
        controller=ctrl, observer=obs, joint_region=jreg, where=validity_note(model))
