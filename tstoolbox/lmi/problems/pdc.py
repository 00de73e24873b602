"""PDC synthesis: vertex gains ``K_i = M_i X⁻¹`` from LMIs in ``(X, M_1 … M_r)``.

With ``u = Σ_j h_j K_j x`` and the change of variables ``M_j = K_j X`` the region LMI of the
closed loop becomes ``Σ_i Σ_j h_i h_j Υ_ij ≺ 0`` with

    Υ_ij = L ⊗ X + M ⊗ (A_i X + B_i M_j) + Mᵀ ⊗ (A_i X + B_i M_j)ᵀ,

linear in the decision matrices; a relaxation (`tstoolbox.lmi.blocks.relaxations`) turns this into
finitely many LMIs. Discrete time, unit disk: ``Υ_ij = [[−X, A_i X + B_i M_j], [(·)ᵀ, −X]]``
(Tanaka–Wang discrete design, the Schur complement of ``G_ij X G_ijᵀ ≺ X``); continuous time,
``Re s < −α``: ``Υ_ij = A_i X + X A_iᵀ + B_i M_j + M_jᵀ B_iᵀ + 2αX`` (Tanaka & Wang, *Fuzzy
Control Systems Design and Analysis*, Wiley 2001, Thm 3.2 and §3.4 for the decay rate).

Performance options (Tanaka & Wang 2001, §3.5; invariance of ``E = {x : xᵀ X⁻¹ x ≤ 1}``):

* ``x0``: the initial states. A float ``φ`` means the ball ``‖x0‖ ≤ φ`` (``X ⪰ φ² I``); an
  (n,) vector one point (``[[1, x0ᵀ], [x0, X]] ⪰ 0``); an (n, n) SPD ``S`` the ellipsoid
  ``{x0 : x0ᵀ S⁻¹ x0 ≤ 1}`` (``X ⪰ S``).
* ``input_bound=μ``: ``‖u(t)‖₂ ≤ μ`` for all t ≥ 0: ``[[X, M_iᵀ], [M_i, μ² I]] ⪰ 0`` for all i
  (``‖K_i x‖ ≤ μ`` on ``E`` ⇔ ``K_i X K_iᵀ ⪯ μ² I``; ``‖Σ h_i K_i x‖ ≤ max_i ‖K_i x‖``).
* ``output_bound=λ``: ``‖y(t)‖₂ ≤ λ``: ``[[X, X C_iᵀ], [C_i X, λ² I]] ⪰ 0`` for all i.
  Both need ``x0`` and the closed loop's stability LMIs (added automatically when ``region``
  is not inside the stability region), so that ``E`` is invariant.
* ``max_gain=k̄``: ``‖K_i‖₂ ≤ k̄`` through ``X ⪰ I`` and ``[[k̄ I, M_i], [M_iᵀ, k̄ I]] ⪰ 0``
  (``‖K_i‖ ≤ ‖M_i‖ ‖X⁻¹‖ ≤ k̄``); conservative but keeps gains implementable.

Invariant ellipsoid (issue 24). With ``x0`` on a model with a validity region (a polytope
``{x : h_kᵀ x ≤ b_k}``) the ellipsoid ``E = {xᵀX⁻¹x ≤ 1}`` is kept inside it by default
(``invariant_ellipsoid="inside-validity"``: ``h_kᵀ X h_k ≤ b_k²``,
[ellipsoid_in_polytope_lmis][tstoolbox.lmi.blocks.conditions.ellipsoid_in_polytope_lmis]), so a
trajectory from x0 never leaves where the TS model is the plant and the bounds hold for the
plant. ``invariant_ellipsoid="unconstrained"`` drops those LMIs (the x0 set itself must still
lie in the region) when keeping ``E`` inside is too much to ask (the pendubot's Figure 3 state:
a checked Farkas certificate). The guarantee is then weaker, and the certificate's "where"
sentence (``summary()``) says so: ``V`` decreases for every membership signal (the region
LMIs do not use the validity region), so the bounds hold for the TS closed loop from x0; for
the plant they hold from every state of a level set ``{xᵀX⁻¹x ≤ c}`` with ``c ≤ 1`` that lies
inside the validity region — the plant is the TS model there, ``V`` decreases, so the state
stays in that level set, which is inside ``E`` where ``‖K_i x‖ ≤ μ`` (and ``‖C_i x‖ ≤ λ``).

Well-posedness. Without performance bounds the conditions are homogeneous in ``(X, M)``, so
``X ⪯ I`` is imposed without loss of generality; ``‖M_j‖₂ ≤ m̄`` (one LMI per j) keeps the
decision variables bounded. The default ``m̄ = 1e3 · max(1, ‖A‖/‖B‖) · x̄``
(`tstoolbox.lmi.blocks.bounds.default_bound`) is stated in the model's canonical input units
``S₀`` — ``‖S₀⁻¹ M_j‖₂ ≤ m̄`` with ``‖B S₀‖``, ``S₀ = I`` for data of ordinary size, see
docs/verdicts.md "Units" — so that it does not depend on the units of ``u``, and in the units
of the bound ``x̄`` of ``X``: ``x̄ = 1`` under ``X ⪯ I``; with an x0 set of size ``s_x``
(``φ²``, ``‖x0‖²``, ``λ_max(S)``) ``X ⪯ x̄ I`` with ``x̄ = x_bound · max(1, s_x)``. Both are
*normalization* LMIs: reported, not required by "feasible", and never part of a Farkas proof,
so an "infeasible" holds for the conditions without them — homogeneous or not (issue 30). The
problem is solved in states of size ``√s_x`` (``state_size``: ``X̃ ~ 1``). A ``m_bound`` you
give is part of the problem (a checked non-strict LMI on the user's ``M_j = K_j X``, whatever the state scaling of
the solve; an "infeasible" that uses it is "infeasible within ‖M_j‖₂ ≤ …"). With ``max_gain``
``X ⪰ I`` and ``‖M_i‖₂ ≤ k̄`` are part of the problem (named the same way) and the
normalization is ``X̃ ⪯ x_bound · max(1, s_x) · λ_max(T⁻²) I`` in the solved states
``x = T x̃`` (``X ⪯ x_bound · max(1, s_x) I`` unscaled): a band ``I ⪯ X ⪯ x̄ I`` in the user's
states would cut every ``X`` of condition number above ``x̄``, which badly scaled states need.

Equivariant coordinates (issue "units"). The normalizations above are stated in the user's
states, so with one state in units 10⁻⁶ (``X₂₂`` needs ~10¹²) they cut every solution. When
an answer is still "inaccurate", the pipeline solves once more in coordinates that are the
same for every unit (``tstoolbox.lmi.engine.pipeline.equivariant_scaling``; the data say so:
``d.solved_frame``); there the default bounds of an x0 problem are stated in the solved states
(``X̃ ⪯ x_bound · max(1, s̃_x) I`` with the size ``s̃_x`` of the x0 set measured there, the M
bound from the solved data, `tstoolbox.lmi.blocks.bounds.solved_default_bound`) and the input
bound in its balanced form ``[[X̃, (S M̃/μ)ᵀ], [S M̃/μ, I]] ⪰ 0``
(`tstoolbox.lmi.blocks.bounds.input_bound_lmi`, congruent to the plain one). A given
``m_bound`` stays on the user's ``M_j``. The first attempts keep the forms above, so designs
they settle (the pendubot case's firmware) are unchanged.

Units. The problem declares input units (``u = S ũ``: ``M_j = S M̃_j T``, every bound imposed
on the original ``M_j``) and time units (continuous: ``A, B → c A, c B``, regions ``L → c L``,
the same ``X``, ``M_j``; a slack-matrix relaxation's slack is ``c`` times as large in the solve,
law ``("T", "T", -1)``), so the pipeline solves it in canonical units.

State scaling. Every condition is written with data that carry their scaling role
([StateData][tstoolbox.lmi.engine.problem.StateData]): the x0 set ``S`` and the ``I`` of ``X ⪯ x̄ I``,
``X ⪰ I`` and of ``‖M_j‖ ≤ m̄`` (``[[m̄ I, M_j], [M_jᵀ, m̄ I]] ⪰ 0``) have role ``"X"``
(``T⁻¹ S T⁻¹``), a point x0 role ``"B"``, the validity normals role ``"C"`` (``H T``). In scaled
states ``x = T x̃`` each LMI is then congruent to the original one, so problems with x0 and
bounds are solved scaled too (only the homogeneous normalization ``X ⪯ I`` is stated in the
solved coordinates, without loss of generality).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
from scipy import linalg

from ..._exports import deprecated_names
from ..._validation import as_positive_scalar
from ...errors import InvalidInputError
from ...model.regions import Region, as_region, decay_region, stabilizing_region
from ...model.tsmodel import TSModel
from ..blocks.bounds import (
    check_x0,
    default_bound,
    input_bound_lmi,
    norm_bound_lmis,
    solved_default_bound,
    solved_x_bound,
    user_bounds,
    x0_size,
)
from ..blocks.combine import combos_for
from ..blocks.conditions import add_combination_lmis, ellipsoid_in_polytope_lmis
from ..blocks.relaxations import Combination, get_relaxation
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import front_end
from ..engine.inputs import check_model, x0_validity_guard
from ..engine.memo import DataMemo
from ..engine.optimize import Objective, optimize
from ..engine.options import SolveOptions, merge_options
from ..engine.pipeline import Solution, blas_single_thread, solve_problem
from ..engine.problem import Problem, StateData
from ..engine.program import Aff, LMIProgram, bmat
from ..engine.riccati import care_small as _care_small
from ..engine.riccati import dlqr_small as _dlqr_small
from ..engine.scaling import choose_unit_scaling
from .sampled import SampledDesign, sampled_pdc_synthesis

__all__ = ["PDCDesign", "PDCProblem", "pdc_synthesis"]

#: the values of ``invariant_ellipsoid=``: the invariant ellipsoid of x0 kept inside the model's
#: validity region (the default), or not constrained by it (a weaker guarantee, module docstring)
INVARIANT_ELLIPSOID = ("inside-validity", "unconstrained")


@dataclass(frozen=True, repr=False)
class PDCDesign(CertificateFields):
    """Result of [pdc_synthesis][tstoolbox.pdc_synthesis].

    Attributes
    ----------
    K : array (r, m, n) or None
        Vertex gains ``K_i = M_i X⁻¹`` (``u = Σ_j h_j K_j x``); None unless feasible.
    status : str
        ``certificate.status``.
    certificate : Certificate
        The checked certificate (decision matrices ``X``, ``M0`` … ``M{r-1}``).
    X, P : arrays or None
        ``X`` and ``P = X⁻¹`` (``V(x) = xᵀ P x``).
    region : Region
    relaxation : str
        The relaxation asked for (its name). ``certificate.conditions`` says which conditions
        were used: the relaxation's, or ``"diagonal"`` when all ``B_i`` are equal.
    closed_loop_poles : array (r, n) or None
        Eigenvalues of ``A_i + B_i K_i``.
    gain_norms : array (r,) or None
        ``‖K_i‖₂``.
    objective : str
        ``"gain"`` (the default of [pdc_synthesis][tstoolbox.pdc_synthesis]: the gain bound
        minimized in a second certified phase) or ``"margin"`` (the first phase alone).
    gain_bound : float
        With ``objective="gain"``: the certified ``k̄`` (``X ⪰ I``, ``‖M_i‖₂ ≤ k̄``, so
        ``‖K_i‖₂ ≤ k̄``); ``nan`` when the phase-one design is returned.
    phase_one_margin : float
        The relative margin the first (margin) phase achieved; the second phase required
        ``margin_share`` of it.
    gain_note : str
        What the second phase did (or why the phase-one design is returned); empty with
        ``objective="margin"``.
    model_scale : float
        ``max_i ‖A_i‖₂ / ‖B_i‖₂``, the size of gain the model itself suggests.
    lqr_gain_norms : array (r,) or None
        ``‖K_lqr,i‖₂`` of the vertex LQR gains with ``Q = I``, ``R = I`` (a reference for the
        size of implementable gains; None where a Riccati equation has no stabilizing solution,
        and for a design without gains).
    variables, solver, solver_time, total_time, margin
        Read-only, from the certificate (decision matrices by name, solver name, the solver's
        own and the end-to-end time in seconds, achieved relative margin).
    """

    K: np.ndarray | None
    status: str
    certificate: Certificate
    X: np.ndarray | None
    P: np.ndarray | None
    region: Region
    relaxation: str
    closed_loop_poles: np.ndarray | None
    gain_norms: np.ndarray | None
    objective: str = "margin"
    gain_bound: float = float("nan")
    phase_one_margin: float = float("nan")
    gain_note: str = ""
    model_scale: float = float("nan")
    lqr_gain_norms: np.ndarray | None = None

    @property
    def total_time(self) -> float:
        """End-to-end time, seconds (``certificate.total_time``)."""
        return self.certificate.total_time

    @property
    def conditions(self) -> str:
        """The conditions used (``certificate.conditions``)."""
        return self.certificate.conditions

    def _summary_lines(self) -> list[str]:
        """Human-readable lines: the certificate's summary and the largest gain norm.

        Examples
        --------
        >>> import numpy as np
        >>> from tstoolbox import TSModel, pdc_synthesis
        >>> A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
        >>> B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
        >>> print(pdc_synthesis(TSModel.from_vertices(A, B, dt=0.1)).summary())  # doctest: +ELLIPSIS
        pdc_synthesis: FEASIBLE, certified margin ... — tanaka-wang conditions, ... LMIs, region Disk(center=0, radius=1)
        ...
        """
        lines = [self.certificate.summary()]
        if self.K is not None and self.gain_norms is not None:
            scale = f"model scale max ‖A_i‖/‖B_i‖ {self.model_scale:.4g}"
            if self.lqr_gain_norms is not None:
                scale += f", vertex LQR (Q = I, R = I) max ‖K‖ {self.lqr_gain_norms.max():.4g}"
            lines.append(f"gain norms ‖K_i‖: max {self.gain_norms.max():.4g} ({scale})")
        if self.gain_note:
            lines.append(self.gain_note)
        return lines

    def _repr_body(self) -> str:
        kn = "" if self.gain_norms is None else f", max_gain_norm={self.gain_norms.max():.4g}"
        return (
            f"status={self.status!r}, relaxation={self.relaxation!r}, "
            f"conditions={self.conditions!r}, region={self.region!r}, "
            f"n_lmis={len(self.certificate.lmis)}{kn}"
        )

    @classmethod
    def from_solution(cls, sol: Solution, problem: PDCProblem) -> PDCDesign:
        """The design from a pipeline [Solution][tstoolbox.lmi.engine.pipeline.Solution]."""
        return cls.from_certificate(sol.certificate, problem)

    @classmethod
    def from_certificate(cls, cert: Certificate, problem: PDCProblem) -> PDCDesign:
        """The design from a checked [Certificate][tstoolbox.Certificate] of ``problem``."""
        K = cert.K if cert.status == "feasible" else None
        poles = norms = None
        if K is not None:
            A, B = problem.model.A, problem.model.B
            poles = np.linalg.eigvals(A + B @ K)
            norms = np.linalg.norm(K, 2, axis=(1, 2))
        A, B = problem.model.A, problem.model.B
        # the vertex LQR gains are a reference beside a design's own gains: only for a design
        # that has gains (r Riccati equations on every infeasible point of a map were waste)
        return cls(K=K, status=cert.status, certificate=cert, X=cert.X, P=cert.P,
                   region=problem.region, relaxation=problem.relaxation.name,
                   closed_loop_poles=poles, gain_norms=norms, model_scale=_model_scale(A, B),
                   lqr_gain_norms=None if K is None else _lqr_norms(problem.model))


def _model_scale(A: np.ndarray, B: np.ndarray) -> float:
    """``max_i ‖A_i‖₂ / ‖B_i‖₂`` over the vertices with ``B_i ≠ 0`` (``nan`` when none)."""
    a = np.linalg.norm(A, 2, axis=(1, 2))
    b = np.linalg.norm(B, 2, axis=(1, 2))
    ok = b > 0
    return float(np.max(a[ok] / b[ok])) if np.any(ok) else float("nan")


#: `_lqr_norms` by the exact data it reads (issue 25: r Riccati solves, a twentieth of a warm
#: call on the Fang model, for every design of the same model)
_LQR_MEMO = DataMemo()


def _lqr_norms(model: TSModel) -> np.ndarray | None:
    """``‖K_lqr,i‖₂`` of the vertex LQR gains, ``Q = I``, ``R = I`` (continuous or discrete
    Riccati equation); None when a vertex has no stabilizing solution (a reference only).
    Small dense solves: with one BLAS thread, like the LMI solves (``blas_single_thread``).
    Remembered per exact data (`_LQR_MEMO`); every call returns its own array."""
    key = DataMemo.key(np.asarray(model.A, dtype=float), np.asarray(model.B, dtype=float),
                       bool(model.is_discrete))
    out = _LQR_MEMO.get(key, lambda: _lqr_norms_of(model))
    return None if out is None else np.array(out)


def _lqr_norms_of(model: TSModel) -> np.ndarray | None:
    """`_lqr_norms` computed (no memo)."""
    n, m = model.n_states, model.n_inputs
    if m == 0:
        return None
    out = []
    try:
        with blas_single_thread():
            r = len(model.A)
            Kd, ok = (_dlqr_small(model.A, model.B) if model.is_discrete
                      else (np.zeros((r, m, n)), np.full(r, False)))
            for i, (A, B) in enumerate(zip(model.A, model.B, strict=True)):
                if ok[i]:
                    K = Kd[i]
                elif model.is_discrete:
                    P = linalg.solve_discrete_are(A, B, np.eye(n), np.eye(m))
                    K = np.linalg.solve(np.eye(m) + B.T @ P @ B, B.T @ P @ A)
                else:
                    P = _care_small(A, B)
                    K = B.T @ P
                if not np.all(np.isfinite(K)):
                    return None
                out.append(float(np.linalg.norm(K, 2)))
    except (np.linalg.LinAlgError, ValueError):
        return None
    return np.asarray(out)


def _x0_lmi(prog: LMIProgram, X: Any, x0: Any, d: StateData) -> str:
    # stated with the data in d's coordinates, so that a state scaling is a congruence:
    # X ⪰ S ⇔ X̃ ⪰ T⁻¹ S T⁻¹ (role "X"), [[1, x0ᵀ], [x0, X]] ⪰ 0 ⇔ the same with T⁻¹ x0 (role "B")
    if np.isscalar(x0):
        phi = float(np.asarray(x0))
        prog.add("x0 ball", d["x0 set"] - X, "nonstrict", "X ⪰ φ² I  (‖x0‖ ≤ φ)")
        return f"‖x0‖ ≤ {phi:g}"
    if x0.ndim == 1:
        xc = d["x0 point"]
        F = -bmat([[np.ones((1, 1)), xc.T], [xc, X]])
        prog.add("x0 point", F, "nonstrict", "[[1, x0ᵀ], [x0, X]] ⪰ 0")
        return "x0 given"
    prog.add("x0 ellipsoid", d["x0 set"] - X, "nonstrict", "X ⪰ S  (x0ᵀ S⁻¹ x0 ≤ 1)")
    return "x0 in ellipsoid"


def _x0_data(x0: Any, n: int) -> dict[str, tuple[Any, str | None]]:
    """The x0 set as problem data with its scaling role (see `_x0_lmi`)."""
    if x0 is None:
        return {}
    if np.isscalar(x0):
        return {"x0 set": (float(np.asarray(x0)) ** 2 * np.eye(n), "X")}
    if x0.ndim == 1:
        return {"x0 point": (x0[:, None], "B")}
    return {"x0 set": (x0, "X")}


def _check_invariant_ellipsoid(value: Any, x0: Any) -> str:
    """``value`` if it is one of `INVARIANT_ELLIPSOID` (``"unconstrained"`` only with an x0),
    else a clear error."""
    if not (isinstance(value, str) and value in INVARIANT_ELLIPSOID):
        raise InvalidInputError(
            f"invariant_ellipsoid must be one of {INVARIANT_ELLIPSOID}; received {value!r}.")
    if value == "unconstrained" and x0 is None:
        raise InvalidInputError(
            "invariant_ellipsoid='unconstrained' concerns the invariant ellipsoid of the initial "
            "states x0 (and of input_bound/output_bound); received x0=None: give x0, or leave "
            "invariant_ellipsoid at its default 'inside-validity'.")
    return value


def _x0_scale(x0: Any) -> float:
    if x0 is None:
        return 1.0
    if isinstance(x0, int | float):
        return float(x0) ** 2
    if x0.ndim == 1:
        return float(x0 @ x0)
    return float(np.linalg.eigvalsh(x0)[-1])




class PDCProblem(Problem):
    """PDC synthesis ``K_i = M_i X⁻¹`` (Tanaka & Wang 2001, Thm 3.2 and §3.4–3.5)."""

    name = "pdc_synthesis"

    def __init__(self, model: TSModel, region: Region | None = None,
                 relaxation: Any = "tanaka-wang", *, decay_rate: float | None = None,
                 x0: Any = None, input_bound: float | None = None,
                 output_bound: float | None = None, max_gain: float | None = None,
                 m_bound: float | None = None, x_bound: float = 1e4,
                 gain_weight: Any = None, invariant_ellipsoid: str = "inside-validity") -> None:
        self.model = model = check_model(model)
        self.relaxation = get_relaxation(relaxation)
        region = as_region(region, model.is_discrete, closed_loop=True)
        if decay_rate is not None:
            region = region & decay_region(decay_rate, model.dt)
        # a controller is meant to stabilize: a region reaching outside the stability region is
        # intersected with it, and the certificate's message says so (issue 9)
        region, self.region_note = stabilizing_region(region, model.is_discrete)
        self.region = region
        n, r = model.n_states, model.n_vertices
        self.x0 = check_x0(x0, n)
        self.input_bound = None if input_bound is None else as_positive_scalar(
            input_bound, "input_bound")
        self.output_bound = None if output_bound is None else as_positive_scalar(
            output_bound, "output_bound")
        self.bounds = self.input_bound is not None or self.output_bound is not None
        if self.bounds and self.x0 is None:
            raise InvalidInputError(
                "input_bound/output_bound need x0 (a ball radius, a point or an ellipsoid of "
                "initial states) — the bound holds for trajectories starting there."
            )
        if self.output_bound is not None and model.C is None:
            raise InvalidInputError("output_bound needs an output matrix: build the model with C.")
        # where the guarantee holds (issue 11): an x0 set outside the model's validity region is
        # refused, and the invariant ellipsoid {xᵀX⁻¹x ≤ 1} is kept inside that region unless
        # invariant_ellipsoid="unconstrained" (then where_note states the weaker guarantee)
        self.invariant_ellipsoid = _check_invariant_ellipsoid(invariant_ellipsoid, self.x0)
        guarded = x0_validity_guard(model, self.x0, self.bounds)
        self.keep_in_validity = guarded and invariant_ellipsoid == "inside-validity"
        self.ellipsoid_free = guarded and not self.keep_in_validity
        self.max_gain = None if max_gain is None else as_positive_scalar(max_gain, "max_gain")
        # the gain bound on ‖diag(w) K_i‖ (w = 1: max_gain as given; the gain phase states it
        # in the model's canonical input units, w = S₀⁻¹, so that input units do not change it)
        self.gain_weight = (np.ones(model.n_inputs) if gain_weight is None
                            else np.asarray(gain_weight, dtype=float))
        self.x_bound = as_positive_scalar(x_bound, "x_bound")
        # the default bound (`default_bound`) is stated in the model's canonical input units
        # u = S₀ ũ (powers of ten, `choose_unit_scaling`; S₀ = I for data of ordinary size):
        # ‖S₀⁻¹ M_j‖₂ ≤ 1e3 · max(1, ‖A‖/‖B S₀‖) · x̄, so B × 10^k with M_j × 10^−k is the
        # same constraint; x̄ = 1 under X ⪯ I (homogeneous), else the bound of X ⪯ x̄ I
        # (x̄ = x_bound · max(1, s_x): in the units of X ~ |x0|², so x0 → c x0 scales both by
        # c², and never below x_bound — an X bound of 10⁴ s_x is too tight for the pendubot's
        # flat x0 ellipsoid, s_x = 0.046, whose invariant ellipsoid needs X ~ 10³). The
        # default is a "normalization" LMI (never part of a Farkas proof); a given m_bound is
        # part of the problem (checked, and named by an "infeasible" that uses it).
        self.homogeneous = self.x0 is None and self.max_gain is None
        self.x_scale = (self.x_bound * max(1.0, _x0_scale(self.x0)) if self.x0 is not None
                        else 1.0)
        self.m_given = m_bound is not None
        self.m_bound, self.m_weight = default_bound(
            model, m_bound, "m_bound",
            x_scale=self.x_scale if (self.max_gain is None and not self.homogeneous) else 1.0)
        self.user_bounds = user_bounds(r, self.max_gain, m_bound)
        # the size of the states the conditions speak of (X ~ |x0|²): the pipeline solves in
        # states of that size, so that X̃ ~ 1 for any units of x0 (a congruence of every LMI)
        s_x = _x0_scale(self.x0) if self.x0 is not None else 1.0
        self.state_size = float(np.sqrt(s_x if self.max_gain is None else max(1.0, s_x)))
        B = model.B
        # only identical B_i drop a pair; all identical: the r diagonal conditions ("diagonal")
        self.combos: list[Combination]
        self.combos, self.conditions = self.combinations(r, B)
        # Every condition is stated with data that transform by their role (StateData), so a
        # state scaling x = T x̃ turns each LMI into a congruent one (same verdict): X ⪰ S into
        # X̃ ⪰ T⁻¹ S T⁻¹, the validity faces h_kᵀ X h_k into (T h_k)ᵀ X̃ (T h_k), ‖M_j‖ ≤ m̄ into
        # [[m̄ I, M̃_j], [M̃_jᵀ, m̄ T⁻²]] ⪰ 0 (M_j = M̃_j T) and X ⪯ x̄ I into X̃ ⪯ x̄ T⁻².
        # Only the homogeneous normalization (X ⪯ I, ‖M̃_j‖ ≤ m̄, no x0, no max_gain) is stated
        # in the solved coordinates: without loss of generality there.
        validity = model.validity if self.keep_in_validity else None
        self._data = StateData(
            model, **_x0_data(self.x0, n), **{"I_X": (np.eye(n), "X")},
            **({} if validity is None else {"H": (validity.H, "C")}))
        # input units: every bound on M_j is stated for the original M_j = S M̃_j (exactly);
        # time units: the LMIs are c times themselves at the same (X, M_j), a relaxation's
        # slack matrices (Liu–Zhang) map back as ("T", "T", -1)
        self.input_scalable = True
        self.time_scalable = True
        self._notes: list[str] = []
        self._dropped = 0

    def data(self) -> StateData:
        return self._data

    def state_size_in(self, d: StateData) -> float:
        """``√s_x`` of the x0 set in ``d``'s coordinates (`x0_size`; with ``max_gain``, whose
        ``X ⪰ I`` is stated in the user's states, and without x0: ``state_size``)."""
        if self.x0 is None or self.max_gain is not None:
            return self.state_size
        return float(np.sqrt(x0_size(d)))

    def build(self, prog: LMIProgram, d: StateData) -> None:
        n, m, r = d.n, d.m, d.r
        notes: list[str] = []
        X = prog.symmetric("X", n, role="state")
        Ms: list[Aff] = [prog.full(f"M{j}", m, n, role="input_state")
                         for j in range(self.n_gains(r))]
        prog.add("X > 0", -X, "strict", "X ≻ 0")
        self._dropped = self.closed_loop_lmis(prog, self.region, X, Ms, d)
        if self.x0 is not None:
            notes.append(_x0_lmi(prog, X, self.x0, d))
            if self.keep_in_validity:
                ellipsoid_in_polytope_lmis(prog, X, self.model.validity, H=d["H"])
                notes.append("invariant ellipsoid kept inside the validity region "
                             f"{self.model.validity!r} (h_kᵀ X h_k ≤ b_k²)")
            # invariance needs V to decrease: self.region is inside the stability region
            # (stabilizing_region in __init__), so its LMIs already say so
        if self.input_bound is not None:
            mu = self.input_bound
            for j, Mj in enumerate(Ms):
                prog.add(f"input bound M{j}", -input_bound_lmi(X, Mj, mu, d.input_scale,
                                                               balanced=d.solved_frame),
                         "nonstrict", "[[X, M_iᵀ], [M_i, μ² I]] ⪰ 0")
            notes.append(f"‖u‖ ≤ {mu:g}")
        if self.output_bound is not None:
            lam = self.output_bound
            C = d.C
            assert C is not None
            for i in range(r):
                Ci = C[i]
                F = -bmat([[X, X @ Ci.T], [Ci @ X, lam**2 * np.eye(Ci.shape[0])]])
                prog.add(f"output bound C{i}", F, "nonstrict", "[[X, X C_iᵀ], [C_i X, λ² I]] ⪰ 0")
            notes.append(f"‖y‖ ≤ {lam:g}")
        I_X = d["I_X"]  # I in d's coordinates: T⁻² when scaled (role "X")
        if self.max_gain is not None:
            kb = self.max_gain
            prog.add("normalization X >= I", I_X - X, "nonstrict", "X ⪰ I")
            # (a normalization: above the x0 set, whose size the gain bound does not fix)
            xg = self.x_bound * max(1.0, _x0_scale(self.x0))
            # stated in the solved coordinates, above the largest entry of X ⪰ I there (T⁻²):
            # X̃ ⪯ x̄ λ_max(T⁻²) I, i.e. X ⪯ x̄ λ_max(T⁻²) T² — the same as X ⪯ x̄ I unscaled. A
            # band I ⪯ X ⪯ x̄ I in the user's coordinates cuts every X of condition number
            # above x̄, which badly scaled states need (κ(X) ~ κ(T)²): the solver's dual then
            # leans on this normalization, which no Farkas proof may use ("inaccurate")
            top = xg * float(np.max(np.diag(I_X)))
            prog.add("X bound", X - top * np.eye(n), "normalization",
                     "X ⪯ x_bound max(1, s_x) I in the solved states")
            for j, F in enumerate(norm_bound_lmis(Ms, kb, self.gain_weight * d.input_scale,
                                                  I_X)):
                prog.add(f"gain bound M{j}", F, "nonstrict", "[[k̄ I, M_i], [M_iᵀ, k̄ I]] ⪰ 0",
                         symmetric=True)
            if self.m_given:  # a given m_bound is part of the problem here too (on M = K X)
                for j, F in enumerate(norm_bound_lmis(Ms, self.m_bound,
                                                      self.m_weight * d.input_scale, I_X)):
                    prog.add(f"M bound M{j}", F, "nonstrict", "‖M_j‖₂ ≤ m_bound", symmetric=True)
            prog.initial["X"] = 2.0 * I_X
            notes.append(f"‖K_i‖ ≤ {kb:g} via X ⪰ I, ‖M_i‖ ≤ k̄")
        else:
            if self.homogeneous:  # X ⪯ I without loss of generality
                prog.add("normalization X <= I", X - np.eye(n), "normalization", "X ⪯ I")
                prog.initial["X"] = 0.5 * np.eye(n)
                # the default bound is a normalization, stated in the solved states; a given
                # m_bound is part of the problem, ‖M_j‖₂ ≤ m̄ on the user's M_j = K_j X: with
                # I of role "X" (T⁻² when scaled). Stated in the solved states it bounded
                # S M̃_j instead of S M̃_j T, and the final check failed it by up to κ(T)
                I_M = I_X if self.m_given else np.eye(n)
            elif d.solved_frame:  # the pipeline's equivariant coordinates (units retry)
                self._solved_frame_bounds(prog, X, Ms, d)
                self._notes = notes
                return
            else:
                xs = self.x_scale  # x_bound · max(1, s_x): in the units of X ~ |x0|²
                prog.add("X bound", X - xs * I_X, "normalization", "X ⪯ x_bound max(1, s_x) I")
                prog.initial["X"] = 2.0 * _x0_scale(self.x0) * I_X
                I_M = I_X
            # one small LMI per vertex (a stacked one would couple all r·m·n gain variables
            # in one block: k² s² ≈ 31 GFlop per IPM iteration at n = 12, r = 32); the
            # default is a normalization (no part of the theorem, never in a Farkas proof)
            kind = "nonstrict" if self.m_given else "normalization"
            what = ("‖M_j‖₂ ≤ m_bound" if not np.any(self.m_weight != 1.0)
                    else "‖S₀⁻¹ M_j‖₂ ≤ m_bound (canonical input units S₀)")
            for j, F in enumerate(norm_bound_lmis(Ms, self.m_bound,
                                                  self.m_weight * d.input_scale, I_M)):
                prog.add(f"M bound M{j}", F, kind, what, symmetric=True)
        self._notes = notes

    def _solved_frame_bounds(self, prog: LMIProgram, X: Aff, Ms: list[Aff],
                             d: StateData) -> None:
        """The default normalizations of an x0 problem in the pipeline's equivariant
        coordinates (``d.solved_frame``): ``X̃ ⪯ x_bound · max(1, s̃_x) I`` with the size
        ``s̃_x`` of the x0 set measured there, and the default M bound computed from the
        solved data on the solve's own ``M̃`` (`solved_default_bound`) — the same LMIs in
        every unit of each state (issue "units": stated as ``X ⪯ x̄ I`` in the user's states,
        a state in units 10⁻⁶ needed ``X₂₂ ~ 10¹² ≫ x̄``). A given ``m_bound`` stays on the
        user's ``M_j`` (part of the problem). Normalizations only: never required by
        "feasible", never part of a Farkas proof."""
        n = d.n
        sx = x0_size(d)
        xs = solved_x_bound(d, self.x_bound)
        prog.add("X bound", X - xs * np.eye(n), "normalization",
                 "X̃ ⪯ x_bound max(1, s̃_x) I in the equivariant solved states")
        prog.initial["X"] = 2.0 * sx * np.eye(n)
        if self.m_given:
            mb, mw, R = self.m_bound, self.m_weight * d.input_scale, d["I_X"]
            kind, what = "nonstrict", "‖M_j‖₂ ≤ m_bound"
        else:
            (mb, mw), R = solved_default_bound(d, xs), np.eye(n)
            kind, what = "normalization", "‖S̃₀⁻¹ M̃_j‖₂ ≤ m̄ in the equivariant solved states"
        for j, F in enumerate(norm_bound_lmis(Ms, mb, mw, R)):
            prog.add(f"M bound M{j}", F, kind, what, symmetric=True)

    def combinations(self, r: int, B: np.ndarray) -> tuple[list[Combination], str]:
        """The relaxation's combinations for the ``r`` vertices and the conditions' name."""
        return combos_for(self.relaxation, r, [B], model=self.model)

    def n_gains(self, r: int) -> int:
        """How many gain matrices ``M_j`` the design has (the vertex gains: ``r``)."""
        return r

    def closed_loop_lmis(self, prog: LMIProgram, region: Region, X: Aff, Ms: list[Aff],
                         d: StateData) -> int:
        """The relaxed closed-loop region LMIs ``Σ w_ij Υ_ij ≺ 0``; the duplicates dropped."""
        return add_combination_lmis(prog, region, X, self.combos, d.A, d.B, Ms=Ms,
                                    region_scale=d.region_scale)

    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        Xv = values["X"]
        K = np.stack([np.linalg.solve(Xv.T, values[f"M{j}"].T).T for j in range(d.r)])
        return {"K": K}

    def check_values(self, values: Any, outputs: Any) -> dict[str, np.ndarray]:
        # what the user receives: X and K; M_j = K_j X (not the solver's M_j)
        Xv = values["X"]
        K = outputs["K"]
        # (a relaxation's own slack matrices, e.g. Liu–Zhang's, pass as received)
        return {**values, "X": Xv, **{f"M{j}": K[j] @ Xv for j in range(K.shape[0])}}

    def notes(self) -> list[str]:
        dup = [f"{self._dropped} duplicate LMIs dropped"] if self._dropped else []
        return self._notes + dup

    def description(self) -> str:
        source = (self.relaxation.reference if self.conditions != "diagonal"
                  else "common B: closed loop Σ h_i (A_i + B K_i)")
        return (
            f"PDC synthesis on {self.region!r} with {self.conditions} conditions ({source}): "
            "X ≻ 0, Σ w_ij Υ_ij ≺ 0, Υ_ij = L⊗X + M⊗(A_i X + B_i M_j) + Mᵀ⊗(·)ᵀ, K_i = M_i X⁻¹"
        )

    def extra(self) -> dict[str, Any]:
        return {"relaxation": self.relaxation.name, "n_duplicates": self._dropped}

    def where_note(self) -> str:
        """With ``invariant_ellipsoid="unconstrained"`` on a model with a validity region: what
        the certificate then guarantees for the plant (module docstring, "Invariant ellipsoid")."""
        if not self.ellipsoid_free:
            return ""
        bounds = " and ".join(b for b, v in (("input bound", self.input_bound),
                                              ("output bound", self.output_bound))
                              if v is not None)
        if bounds:
            verb = "hold" if " and " in bounds else "holds"
            what = (f"the {bounds} {verb} for the TS closed loop from x0, and for the plant "
                    "from the states of each level set {xᵀX⁻¹x ≤ c}, c ≤ 1, that lies inside "
                    "the validity region (it stays there and inside the ellipsoid)")
        else:
            what = ("trajectories from x0 are certified for the TS closed loop, and for the "
                    "plant from the states of each level set {xᵀX⁻¹x ≤ c} that lies inside "
                    "the validity region")
        return (
            "The invariant ellipsoid {xᵀX⁻¹x ≤ 1} of x0 was not kept inside the validity region "
            "(invariant_ellipsoid=\"unconstrained\"): the decay of V = xᵀX⁻¹x is certified for "
            f"every membership signal; {what}.")


#: the objectives of `pdc_synthesis`: the margin phase alone, or then the gain bound minimized
OBJECTIVES = ("gain", "margin")
#: default share of phase one's margin that the gain phase keeps
MARGIN_SHARE = 0.5


def _weighted_norms(K: np.ndarray, w: np.ndarray, X: np.ndarray | None = None) -> np.ndarray:
    """``‖diag(w) K_j X‖₂`` (``X = I`` when None) for every j."""
    KX = np.asarray(K) if X is None else np.asarray(K) @ np.asarray(X)
    return np.linalg.norm(w[None, :, None] * KX, 2, axis=(1, 2))


def _gain_weight(model: TSModel) -> np.ndarray:
    """``w = S₀⁻¹``: the model's canonical input units (`choose_unit_scaling`, ``S₀ = I`` for
    data of ordinary size), in which the gain phase states its bound."""
    unit = choose_unit_scaling(StateData(model), inputs=True, time=False)
    s0 = np.ones(model.n_inputs) if unit is None or unit.inputs is None else unit.inputs
    return 1.0 / np.asarray(s0, dtype=float)


def _gain_start(design: PDCDesign, w: np.ndarray) -> float:
    """Where the gain search starts: the ``k̄`` of phase one's ``(X, M_j)`` scaled to
    ``λ_min(X) = 1`` (a certificate of the homogeneous conditions at that ``k̄``; with x0 or
    bounds only a first guess, the search expands from it)."""
    assert design.X is not None and design.K is not None
    X = np.asarray(design.X) / float(np.linalg.eigvalsh(design.X)[0])
    return 1.01 * float(_weighted_norms(design.K, w, X).max())


def _gain_variable(prog: LMIProgram, kb: float) -> tuple[str, ...]:
    """The gain-phase program at ``k̄ = kb`` with the bound a decision variable ``σ``
    (`Objective.as_variable`): each ``[[k̄ D₁, M̃_j], [M̃_jᵀ, k̄ D₂]] ⪰ 0`` (`norm_bound`: its
    constant is ``k̄`` times ``diag(D₁, D₂) ≻ 0``) becomes the same with ``σ`` for ``k̄``, and
    ``σ − k̄ + k̄ t ≤ 0`` makes the margin ``t`` the share by which ``σ`` is below ``k̄``."""
    sigma = prog.symmetric("gain bound σ", 1)
    var = prog.variable("gain bound σ")
    out = []
    for lmi in prog.lmis:
        if lmi.name.startswith("gain bound M"):
            e = lmi.expr  # −norm_bound(M_j, kb, …): −kb D − [[0, M̃_j], [M̃_jᵀ, 0]]
            per_unit = e.const / kb
            terms = {**e.terms, var: per_unit[:, :, None]}
            lmi = dataclasses.replace(lmi, expr=Aff(np.zeros_like(e.const), terms),
                                      factors=None)
        out.append(lmi)
    prog.lmis = out
    prog.add("gain bound σ <= k̄ (1 - t)", sigma - kb * np.eye(1), "strict")
    prog.lmis[-1] = dataclasses.replace(prog.lmis[-1], t_weight=kb)
    return ("gain bound σ",)


def _gain_phase(first: PDCDesign, at: Any, opts: SolveOptions, share: float,
                t0: float, w: np.ndarray, cap: float = math.inf,
                minimize: bool = False) -> PDCDesign:
    """Phase two of ``objective="gain"``: the smallest certified gain bound ``k̄`` of the same
    conditions with ``max_gain=k̄`` and the relative margin ``≥ share ×`` phase one's, by the
    engine's certified search ([optimize][tstoolbox.lmi.engine.optimize.optimize]). Returns
    phase one's design, with a note, when the search certifies nothing or gains no smaller."""
    # the margin rule judges both the solved problem and the final check in the original
    # coordinates (SolveOptions.margin): phase one's margin is the smaller of the two
    c1 = first.certificate
    m1 = float(min(c1.margin, c1.certified_margin))
    base = dataclasses.replace(first, objective="gain", phase_one_margin=m1)
    need = max(float(opts.margin), share * m1)
    kept = f"relative margin ≥ {share:g} × phase one's {m1:.2e}"
    if not (math.isfinite(m1) and m1 > 0):
        return dataclasses.replace(base, gain_note=(
            "gain phase skipped: phase one reports no positive margin to share; the "
            "phase-one (margin) design is returned"))
    def certifies(values: Any, outputs: Any) -> float:
        # the k̄ the decision matrices certify: max_j ‖diag(w) M_j‖₂, M_j = K_j X (the
        # gain-bound LMIs hold exactly there; X ⪰ I does not depend on k̄; all re-checked)
        return float(_weighted_norms(outputs["K"], w, values["X"]).max())

    k0 = _gain_start(first, w)
    obj = Objective("k̄", "minimize", at, bound=0.0, bound_reason="k̄ ≥ ‖M_j‖₂ ≥ 0",
                    certifies=certifies, start=0.5 * k0, scale=k0, factor=4.0,
                    as_variable=(lambda prog, kb: _gain_variable(prog, min(kb, cap)))
                    if minimize else None)
    # solved at the run's margin, judged at the share (optimize's margin=): a value whose
    # conditions hold short of it fails in one solve, not in the pipeline's recovery chain
    opt = optimize(obj, opts, rtol=GAIN_RTOL, max_solves=GAIN_SOLVES, t_start=t0,
                   margin=need)
    if not opt.found or opt.certificate.status != "feasible":
        return dataclasses.replace(base, gain_note=(
            f"gain phase certified no gain bound with {kept} (last verdict "
            f"{opt.certificate.status}); the phase-one (margin) design is returned"))
    second = PDCDesign.from_certificate(opt.certificate, at(opt.value))
    assert second.K is not None and first.K is not None and first.gain_norms is not None
    # compared in the units of the bound (canonical input units; the user's for ordinary data)
    if _weighted_norms(second.K, w).max() >= _weighted_norms(first.K, w).max():
        return dataclasses.replace(base, gain_note=(
            f"gain phase: its bound k̄ = {opt.value:.4g} gives no smaller gains than phase "
            f"one's (max ‖K_i‖ {first.gain_norms.max():.4g}); the phase-one (margin) design "
            "is returned"))
    what = ("‖K_i‖" if np.all(w == 1.0) else
            f"‖S₀⁻¹ K_i‖ (canonical input units S₀ = diag({', '.join(f'{v:g}' for v in 1 / w)}))")
    return dataclasses.replace(
        second, objective="gain", gain_bound=float(opt.value), phase_one_margin=m1,
        gain_note=(f"gain phase: {what} ≤ k̄ = {opt.value:.4g} certified with {kept} "
                   f"(phase one's max ‖K_i‖ {first.gain_norms.max():.4g}; objective=\"margin\" "
                   "returns phase one)"))


#: relative width and solve budget of the gain phase (a usable bound, not the last digit)
GAIN_RTOL = 0.1
GAIN_SOLVES = 10


def _sampled_only(region: Any, relaxation: Any, *others: Any) -> None:
    """Refuse the options ``sample_time=`` does not support (it has its own conditions)."""
    if region is not None or relaxation != "tanaka-wang" or any(o is not None for o in others):
        raise InvalidInputError(
            "sample_time= designs with the sampled-loop conditions (all vertex pairs, "
            "tstoolbox.lmi.problems.sampled): region, relaxation, decay_rate, x0, input_bound, "
            "output_bound, max_gain, m_bound and invariant_ellipsoid are not supported with it; "
            "received "
            f"region={region!r}, relaxation={relaxation!r} and {others!r}.")


@overload
def pdc_synthesis(
    model: TSModel, region: Region | None = ..., relaxation: Any = ..., *,
    decay_rate: float | None = ..., x0: Any = ..., input_bound: float | None = ...,
    output_bound: float | None = ..., max_gain: float | None = ...,
    m_bound: float | None = ..., x_bound: float = ...,
    objective: str = ..., margin_share: float = ..., invariant_ellipsoid: str = ...,
    sample_time: None = ..., delay: float = ..., options: SolveOptions | None = ...,
    **solve_options: Any,
) -> PDCDesign: ...


@overload
def pdc_synthesis(
    model: TSModel, region: Region | None = ..., relaxation: Any = ..., *,
    decay_rate: float | None = ..., x0: Any = ..., input_bound: float | None = ...,
    output_bound: float | None = ..., max_gain: float | None = ...,
    m_bound: float | None = ..., x_bound: float = ...,
    objective: str = ..., margin_share: float = ..., invariant_ellipsoid: str = ...,
    sample_time: float, delay: float = ..., options: SolveOptions | None = ...,
    **solve_options: Any,
) -> SampledDesign: ...


@front_end
def pdc_synthesis(
    model: TSModel,
    region: Region | None = None,
    relaxation: Any = "tanaka-wang",
    *,
    decay_rate: float | None = None,
    x0: Any = None,
    input_bound: float | None = None,
    output_bound: float | None = None,
    max_gain: float | None = None,
    m_bound: float | None = None,
    x_bound: float = 1e4,
    objective: str = "gain",
    margin_share: float = MARGIN_SHARE,
    invariant_ellipsoid: str = "inside-validity",
    sample_time: float | None = None,
    delay: float = 0.0,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> PDCDesign | SampledDesign:
    """Design PDC gains ``K_i = M_i X⁻¹`` placing the closed loop in ``region``.

    Conditions (one LMI per relaxation combination and region part; see the module docstring):

        X ≻ 0,   Σ w_ij Υ_ij ≺ 0,   Υ_ij = L⊗X + M⊗(A_i X + B_i M_j) + Mᵀ⊗(A_i X + B_i M_j)ᵀ

    e.g. discrete Tanaka–Wang on the unit disk: ``[[−X, A_i X + B_i M_i], [(·)ᵀ, −X]] ≺ 0`` and
    ``[[−2X, (A_i X + B_i M_j + A_j X + B_j M_i)], [(·)ᵀ, −2X]] ≺ 0`` for ``i < j``. Pairs with
    ``B_i = B_j`` are implied and dropped; with a common B only the r diagonal LMIs remain.

    Feasible ⇒ every *frozen* closed loop (constant memberships in the premise bounds) has its
    eigenvalues in ``region`` (intersected with the stability region), and ``V = xᵀ X⁻¹ x``
    decreases at the region's decay rate for every membership signal, also time-varying, while
    the premises stay in their bounds; the rest of the region's shape (sector, disk) concerns the
    frozen loops only (docs/verdicts.md, "What a certificate does not say").

    Parameters
    ----------
    model : TSModel
        Continuous or discrete.
    region : Region, optional
        Pole region (default: the stability region).
    relaxation : {"tanaka-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
    decay_rate : float, optional
        ``α > 0``: continuous ``Re s < −α``, discrete ``|z| < exp(−α dt)``; intersected with
        ``region`` (the redundant part of the intersection is dropped).
    x0 : float, array (n,) or array (n, n), optional
        Initial states: ball radius, one point, or an SPD ellipsoid matrix (module docstring).
    input_bound, output_bound : float, optional
        ``‖u(t)‖₂ ≤ μ`` / ``‖y(t)‖₂ ≤ λ`` for trajectories from ``x0`` (need ``x0``).
    max_gain : float, optional
        ``‖K_i‖₂ ≤ k̄``.
    m_bound : float, optional
        Bound on each ``‖M_j‖₂``, part of the problem: a checked LMI, named by an
        "infeasible" whose proof uses it. Default: a normalization (never in a proof),
        ``1e3 · max(1, ‖A‖/‖B‖) · x̄`` in the model's canonical input units and the units of
        the bound ``x̄`` of ``X`` (module docstring).
    x_bound : float
        With x0 (or ``max_gain``): ``X ⪯ x_bound · max(1, s_x) I``, ``s_x`` the size of the x0
        set (``φ²``, ``‖x0‖²``, ``λ_max(S)``); a normalization (default 1e4). With ``max_gain``
        it is stated in the solved (scaled) states, above ``X ⪰ I`` there (module docstring).
    objective : {"gain", "margin"}
        ``"gain"`` (default): after the first phase (the conditions solved for the largest
        relative margin, as ``"margin"`` alone does), a second certified phase finds the
        smallest gain bound ``k̄`` — the conditions with ``max_gain=k̄`` (``X ⪰ I``,
        ``‖M_i‖₂ ≤ k̄``, so ``‖K_i‖₂ ≤ k̄``) whose relative margin is at least
        ``margin_share`` times phase one's — by the engine's certified search
        ([optimize][tstoolbox.lmi.engine.optimize.optimize]; ``max_gain`` given: below it;
        without x0, its first feasible step is improved by one solve that minimizes ``k̄``
        at a fixed margin, re-checked like every step: 4 solves in all on the Fang et al. 2006 Example 1
        model, where the bisection alone took 10). Its design is returned when it certifies smaller gains; otherwise phase one's, with
        a note (``gain_note``): never a worse verdict. ``"margin"``: the first phase alone
        (the behaviour before issue 29; gains can be far larger than the model's scale).
    margin_share : float
        In ``(0, 1]``: the share of phase one's margin the gain phase keeps (default ½).
    invariant_ellipsoid : {"inside-validity", "unconstrained"}
        With ``x0`` and a validity region: ``"inside-validity"`` (default) keeps the ellipsoid
        ``{xᵀX⁻¹x ≤ 1}`` inside the region; ``"unconstrained"`` does not, and the certificate
        states the weaker guarantee (module docstring, "Invariant ellipsoid";
        docs/catalog.md, "Input bounds beyond the validity region").
    sample_time : float, optional
        Design for the controller as it runs: sampled at ``sample_time`` seconds with a
        zero-order hold (continuous model), the inter-sample variation of the memberships
        bounded — [sampled_pdc_synthesis][tstoolbox.lmi.problems.sampled.sampled_pdc_synthesis],
        which returns a [SampledDesign][tstoolbox.lmi.problems.sampled.SampledDesign] certified
        at that sample time. Only with the default region, relaxation and no performance
        options.
    delay : float
        With ``sample_time``: the computation delay τ ≥ 0 in seconds.
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields (``backend``, ``solver``,
        ``margin``, ``scaling``, ``verbose``, ``solver_settings``); anything else is refused.

    Returns
    -------
    PDCDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, pdc_synthesis, Disk
    >>> A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    >>> B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
    >>> d = pdc_synthesis(TSModel.from_vertices(A, B, dt=0.1), Disk(0, 0.9))
    >>> d.status, d.K.shape, bool(np.abs(d.closed_loop_poles).max() < 0.9)
    ('feasible', (2, 1, 2), True)
    """
    if objective not in OBJECTIVES:
        raise InvalidInputError(f"objective must be one of {OBJECTIVES}; received "
                                f"{objective!r}.")
    share = as_positive_scalar(margin_share, "margin_share")
    if share > 1.0:
        raise InvalidInputError(f"margin_share must be in (0, 1]; received {margin_share!r}.")
    if sample_time is not None:  # the sampled controller: its own theorem (issue 29 item 2)
        _sampled_only(region, relaxation, decay_rate, x0, input_bound, output_bound, max_gain,
                      m_bound, None if invariant_ellipsoid == "inside-validity" else
                      invariant_ellipsoid)
        return sampled_pdc_synthesis(model, sample_time, delay=delay, options=options,
                                     **solve_options)
    t0 = time.perf_counter()
    opts = merge_options(pdc_synthesis, options, solve_options)
    problem = PDCProblem(model, region, relaxation, decay_rate=decay_rate, x0=x0,
                         input_bound=input_bound, output_bound=output_bound,
                         max_gain=max_gain, m_bound=m_bound, x_bound=x_bound,
                         invariant_ellipsoid=invariant_ellipsoid)
    first = PDCDesign.from_solution(solve_problem(problem, opts, t_start=t0), problem)
    if objective == "margin" or first.status != "feasible":
        return first
    if m_bound is not None:  # a bound on M = K X of this X's normalization: the gain phase
        # normalizes X ⪰ I instead, where the given m_bound would mean another constraint
        return dataclasses.replace(first, gain_note=(
            "gain phase skipped: m_bound bounds M = K X of the margin design's normalization "
            "(X ⪯ I); bound the gains with max_gain= instead"))
    # the bound in canonical input units (the same design in every input unit); a given
    # max_gain keeps the user's units and is never exceeded (the search stays below it)
    w = _gain_weight(problem.model) if max_gain is None else np.ones(problem.model.n_inputs)
    cap = math.inf if max_gain is None else float(max_gain)

    def at(kb: float) -> PDCProblem:
        return PDCProblem(model, region, relaxation, decay_rate=decay_rate, x0=x0,
                          input_bound=input_bound, output_bound=output_bound,
                          max_gain=min(kb, cap), m_bound=m_bound, x_bound=x_bound,
                          gain_weight=w, invariant_ellipsoid=invariant_ellipsoid)

    # the minimizing solve only without x0 (conditions homogeneous in (X, M_j)): with x0 the
    # X the x0 set sizes makes k̄ a loose proxy of the gains, and its minimum gave larger ones
    # (the Fang model, x0 = (0.1, 0.1): k̄ 2.7e5 with max ‖K_i‖ 6.5 against 1.0e6 with 5.6)
    return _gain_phase(first, at, opts, share, t0, w, cap, minimize=problem.x0 is None)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"PDCSynthesis": ("PDCProblem", PDCProblem)})
