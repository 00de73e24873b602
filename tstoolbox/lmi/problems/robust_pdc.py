"""Robust PDC: gains scheduled on the measured premises only, certified for every other premise.

Setting. A TS model ``x' = Σ_i h_i(z) (A_i x + B_i u)`` (or ``x⁺ = …``) whose premises split into
*scheduled* ones ``z_s`` (available to the controller) and *unscheduled* ones ``z_u`` (uncertain
physical parameters, premises of unmeasured states: the robust fuzzy control of Tanaka & Wang,
*Fuzzy Control Systems Design and Analysis*, Wiley 2001, where the uncertainty is not part of the
controller's rules; the "unmeasurable premise variables" case of the TS literature). The
memberships are
products over the premises (`tstoolbox.TSModel`), so with the scheduled premises' memberships
``g_a`` (``a`` over the ``r_s = 2^{p_s}`` scheduled vertices) and the unscheduled ones' ``q_b``
(``b`` over ``r_u = 2^{p_u}`` vertices) every vertex is a pair ``i = (a, b)`` and

    h_(a,b) = g_a · q_b,   Σ_a g_a = Σ_b q_b = 1.

Law and closed loop. ``u = Σ_c g_c K_c x`` — gains on the scheduled vertices only; the controller
never needs ``z_u``. The closed loop is

    x' = Σ_b q_b Σ_a Σ_c g_a g_c (A_(a,b) + B_(a,b) K_c) x.

Conditions. The region LMI ``L ⊗ X + M ⊗ (G X) + Mᵀ ⊗ (G X)ᵀ`` is affine in the closed-loop
matrix ``G`` for a fixed ``X`` and ``Σ_b q_b Σ_ac g_a g_c = 1``, so with ``M_c = K_c X``

    region LMI of the blended loop = Σ_b q_b [ Σ_a Σ_c g_a g_c Υ^b_ac ],
    Υ^b_ac = L ⊗ X + M ⊗ (A_(a,b) X + B_(a,b) M_c) + Mᵀ ⊗ (·)ᵀ.

For each unscheduled vertex ``b`` the bracket is an ordinary PDC double sum over the scheduled
pairs, of the vertex model ``(A_(·,b), B_(·,b))``; any relaxation of ``Σ_a Σ_c g_a g_c Υ_ac ≺ 0``
(Tanaka–Wang, Tuan, Pólya; `tstoolbox.lmi.blocks.relaxations`) applied to it for *every* ``b``
makes each bracket ``≺ 0`` for all ``g``, and a convex combination (``q_b ≥ 0``, ``Σ q_b = 1``)
of negative definite matrices is negative definite. Hence: feasible ⇒ ``V = xᵀ X⁻¹ x`` is a common
quadratic Lyapunov function of the closed loop for every scheduled membership signal and *every*
value (constant or time-varying) of the unscheduled premises inside their bounds; the frozen loops
have their eigenvalues in the region. The number of LMIs is ``r_u`` times the relaxation's count
for ``r_s`` vertices.

Membership-shape relaxations (``"sala-arino"``, ``RegionWise``; Sala & Ariño 2007,
``tstoolbox.lmi.blocks.relaxations.SalaArino``). The double sums are over the *scheduled*
memberships ``g_a`` alone, so the bounds they use are those of ``g`` (the model of the scheduled
premises, ``_scheduled_model``: the products of their sector weights over their box), not of the
model's ``h``; each unscheduled vertex ``b`` gets multipliers (and base slack) of its own. For
each ``b``, ``Σ g_a g_c Υ^b_ac = Σ g_a g_c Υ'^b_ac − Σ_g g(g) S^b_g ≺ 0`` wherever the
scheduled premises are in their bounds, and the convex combination over ``b`` follows as
above. With no premise scheduled they are refused (one gain, no double sum). With no premise scheduled (``schedule=[]``) this is quadratic stabilization
of the polytope ``{Σ h_i (A_i, B_i)}`` by one gain; with all scheduled it is the PDC design.

Gains reported. ``K_scheduled`` (r_s, m, n) are the gains on the scheduled vertices, in the order
of [vertex_bits][tstoolbox.tsmodel.vertex_bits] over the scheduled premises (model order); ``K``
(r, m, n) repeats them over the unscheduled vertices, ``K_(a,b) = K_a``, so that
``Σ_i h_i K_i = Σ_a g_a K_a`` whatever the unscheduled premises' values — the existing controllers
and code generators work unchanged, with any in-bounds value of ``z_u`` (e.g. the nominal one).

Everything else (regions, decay rate, ``x0`` sets, input/output bounds, gain bounds, the bound
normalizations, units and state scaling) is the PDC design's (`tstoolbox.lmi.problems.pdc`): the
input and gain bounds are imposed on the ``r_s`` scheduled ``M_c``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InvalidInputError
from ...model.regions import Region
from ...model.tsmodel import TSModel
from ..blocks.combine import combos_for
from ..blocks.conditions import add_combination_lmis
from ..blocks.relaxations import Combination
from ..blocks.schedule import schedule_indices
from ..engine.design import front_end
from ..engine.options import SolveOptions, merge_options
from ..engine.pipeline import Solution, solve_problem
from ..engine.problem import StateData
from ..engine.program import Aff, LMIProgram
from .pdc import PDCDesign, PDCProblem

__all__ = ["RobustPDCDesign", "RobustPDCProblem", "robust_pdc_synthesis", "schedule_indices"]


def _scheduled_model(model: TSModel, schedule: Sequence[str]) -> TSModel:
    """The TS model of the scheduled premises alone: its memberships are the ``g_a``.

    Its vertices are numbered as the ``a`` of ``schedule_indices`` (the scheduled premises in
    model order, first = most significant bit, ``vertex_bits``); its
    matrices are zero (only its memberships are used: the membership-shape relaxations bound
    them, ``tstoolbox.lmi.blocks.relaxations.SalaArino``).

    Examples
    --------
    >>> from tstoolbox import Premise, TSModel
    >>> ps = [Premise(n, (-1.0, 1.0)) for n in ("z1", "z2")]
    >>> m = TSModel(np.zeros((4, 1, 1)), np.ones((4, 1, 1)), premises=ps)
    >>> [p.name for p in _scheduled_model(m, ["z2"]).premises]
    ['z2']
    """
    premises = [p for p in model.premises or () if p.name in schedule]
    if not premises:
        raise InvalidInputError(
            "a membership-shape relaxation bounds the memberships of the scheduled premises, "
            "and schedule is empty (one gain, no double sum); use relaxation='tanaka-wang'.")
    r_s, n, m = 2 ** len(premises), model.n_states, model.n_inputs
    return TSModel(np.zeros((r_s, n, n)), np.zeros((r_s, n, m)), premises=tuple(premises))


@dataclass(frozen=True, repr=False)
class RobustPDCDesign(PDCDesign):
    """Result of [robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis].

    The fields of [PDCDesign][tstoolbox.PDCDesign] (``K`` is (r, m, n), the scheduled gains
    repeated over the unscheduled vertices; ``closed_loop_poles`` of ``A_i + B_i K_i``), plus:

    Attributes
    ----------
    schedule : tuple of str
        The scheduled premises.
    unscheduled : tuple of str
        The premises the loop is certified for without measuring them.
    K_scheduled : array (r_s, m, n) or None
        The gains on the scheduled vertices (``u = Σ_c g_c(z_s) K_c x``).
    """

    schedule: tuple[str, ...] = ()
    unscheduled: tuple[str, ...] = ()
    K_scheduled: np.ndarray | None = None

    def __repr__(self) -> str:
        return (f"RobustPDCDesign(status={self.status!r}, schedule={list(self.schedule)}, "
                f"unscheduled={list(self.unscheduled)}, conditions={self.conditions!r}, "
                f"n_lmis={len(self.certificate.lmis)})")

    @classmethod
    def from_solution(cls, sol: Solution, problem: PDCProblem) -> RobustPDCDesign:
        """The design from a pipeline [Solution][tstoolbox.lmi.engine.pipeline.Solution]."""
        assert isinstance(problem, RobustPDCProblem)
        base = PDCDesign.from_solution(sol, problem)
        ks = sol.outputs.get("K_scheduled") if base.K is not None else None
        fields = {f: getattr(base, f) for f in (
            "K", "status", "certificate", "X", "P", "region", "relaxation",
            "closed_loop_poles", "gain_norms")}
        if ks is not None:
            ks = np.array(ks, dtype=float)
            ks.setflags(write=False)
            fields["gain_norms"] = np.linalg.norm(ks, 2, axis=(1, 2))
        return cls(**fields, schedule=problem.schedule, unscheduled=problem.unscheduled,
                   K_scheduled=ks)


class RobustPDCProblem(PDCProblem):
    """Robust PDC on the scheduled premises (module docstring; Tanaka & Wang 2001)."""

    name = "robust_pdc_synthesis"

    def __init__(self, model: TSModel, schedule: Sequence[str], region: Region | None = None,
                 relaxation: Any = "tanaka-wang", **kwargs: Any) -> None:
        self._schedule_arg = schedule
        super().__init__(model, region, relaxation, **kwargs)

    def combinations(self, r: int, B: np.ndarray) -> tuple[list[Combination], str]:
        """One set of combinations per unscheduled vertex ``b`` (labelled ``u{b}``), of the
        relaxation for the ``r_s`` scheduled vertices; ``self.combos`` is their union."""
        model, schedule = self.model, self._schedule_arg
        model.require_sector("robust_pdc_synthesis (scheduling on some premises)")
        self.sched_idx, self.unsched_idx = schedule_indices(model, schedule)
        names = [p.name for p in model.premises or ()]
        self.schedule = tuple(nm for nm in names if nm in schedule)
        self.unscheduled = tuple(nm for nm in names if nm not in schedule)
        self.r_s, self.r_u = 2 ** len(self.schedule), 2 ** len(self.unscheduled)
        # vertex (a, b) of the model: index[b, a]
        self.index = np.zeros((self.r_u, self.r_s), dtype=np.intp)
        self.index[self.unsched_idx, self.sched_idx] = np.arange(model.n_vertices)
        # a membership-shape relaxation: bound to the memberships g_a of the scheduled premises
        # (the unscheduled vertices are uncertainty; module docstring)
        sub = _scheduled_model(model, self.schedule) if getattr(
            self.relaxation, "needs_memberships", False) else None
        per_b = [combos_for(self.relaxation, self.r_s, [B[self.index[b]]], shape_model=sub)
                 for b in range(self.r_u)]
        if sub is None and any(c and c[0].owner is not None for c, _ in per_b):
            raise InvalidInputError(
                f"relaxation={self.relaxation.name!r} declares slack variables of its own, which "
                "robust_pdc_synthesis does not repeat per unscheduled vertex; use 'tanaka-wang', "
                "'tuan' or 'polya'.")
        # one set of combinations per unscheduled vertex b, labelled with b
        self.combos_b: list[list[Combination]] = [
            [Combination(f"u{b} {c.label}", c.weights, owner=c.owner) for c in combos]
            for b, (combos, _) in
            enumerate(per_b)]
        conds = sorted({cond for _, cond in per_b})
        return ([c for cs in self.combos_b for c in cs],
                conds[0] if len(conds) == 1 else "+".join(conds))

    def n_gains(self, r: int) -> int:
        return self.r_s

    def closed_loop_lmis(self, prog: LMIProgram, region: Region, X: Aff, Ms: list[Aff],
                         d: StateData) -> int:
        dropped = 0
        for b in range(self.r_u):
            idx = self.index[b]
            dropped += add_combination_lmis(
                prog, region, X, self.combos_b[b], d.A[idx], d.B[idx], Ms=Ms,
                region_scale=d.region_scale, tag=f" u{b}")
        return dropped

    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        Xv = values["X"]
        Ks = np.stack([np.linalg.solve(Xv.T, values[f"M{c}"].T).T for c in range(self.r_s)])
        return {"K": Ks[self.sched_idx], "K_scheduled": Ks}

    def check_values(self, values: Any, outputs: Any) -> dict[str, np.ndarray]:
        # M_c = K_c X from the gains the user receives (the full K is a copy of K_scheduled)
        Xv = values["X"]
        Ks = outputs["K_scheduled"]
        return {**values, "X": Xv, **{f"M{c}": Ks[c] @ Xv for c in range(self.r_s)}}

    def description(self) -> str:
        return (
            f"robust PDC synthesis on {self.region!r}, gains scheduled on {list(self.schedule)}, "
            f"certified for every value of {list(self.unscheduled)} ({self.conditions} "
            f"conditions over the {self.r_s} scheduled vertices, for each of the {self.r_u} "
            "unscheduled vertices b): X ≻ 0, Σ w_ac Υ^b_ac ≺ 0, Υ^b_ac = L⊗X + "
            "M⊗(A_(a,b) X + B_(a,b) M_c) + Mᵀ⊗(·)ᵀ, K_c = M_c X⁻¹")

    def extra(self) -> dict[str, Any]:
        return {**super().extra(), "schedule": self.schedule, "unscheduled": self.unscheduled}


@front_end
def robust_pdc_synthesis(
    model: TSModel,
    schedule: Sequence[str],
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
    invariant_ellipsoid: str = "inside-validity",
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> RobustPDCDesign:
    """PDC gains on the ``schedule``d premises, certified for every value of the other premises.

    Conditions (module docstring): ``X ≻ 0`` and, for every unscheduled vertex ``b``, the
    relaxation's LMIs of ``Σ_a Σ_c g_a g_c Υ^b_ac ≺ 0`` with
    ``Υ^b_ac = L⊗X + M⊗(A_(a,b) X + B_(a,b) M_c) + Mᵀ⊗(·)ᵀ`` (module docstring; robust fuzzy
    control, Tanaka & Wang 2001).
    Feasible ⇒ ``V = xᵀ X⁻¹ x`` decreases (at the region's decay rate) along the loop
    ``u = Σ_c g_c(z_s) K_c x`` for every scheduled membership signal and every value of the
    unscheduled premises in their bounds, also time-varying.

    Parameters
    ----------
    model : TSModel
        With premises (e.g. from [with_parameters][tstoolbox.with_parameters], whose parameter
        premises are the natural unscheduled ones).
    schedule : sequence of str
        Names of the premises the controller measures; ``[]``: one gain for the whole polytope.
    region, relaxation, decay_rate, x0, input_bound, output_bound, max_gain, m_bound, x_bound
        As in [pdc_synthesis][tstoolbox.pdc_synthesis] (bounds on the scheduled ``M_c``).
        ``relaxation`` is "tanaka-wang", "tuan", "polya" or "none" (not one with slack variables
        of its own), or a membership-shape one (``"sala-arino"``, ``RegionWise(cells=k)``, on
        the scheduled premises' memberships; module docstring).
    invariant_ellipsoid : {"inside-validity", "unconstrained"}
        As in [pdc_synthesis][tstoolbox.pdc_synthesis]: whether the invariant ellipsoid of x0
        is kept inside the validity region (default) or not (the certificate then states the
        weaker guarantee).
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields.

    Returns
    -------
    RobustPDCDesign
        ``K`` (r, m, n) with ``K_(a,b) = K_scheduled[a]``, usable by
        [PDCController][tstoolbox.PDCController] with any in-bounds unscheduled premise values.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise, TSModel, robust_pdc_synthesis
    >>> A = np.array([[[0.0, 1.0], [a, -0.5]] for a in (-1.0, -1.0, 1.0, 1.0)])
    >>> B = np.array([[[0.0], [b]] for b in (0.5, 1.5, 0.5, 1.5)])   # b: uncertain gain
    >>> ps = [Premise("z", (-1.0, 1.0)), Premise("b", (0.5, 1.5))]
    >>> d = robust_pdc_synthesis(TSModel(A, B, premises=ps), schedule=["z"])
    >>> d.status, d.K_scheduled.shape, d.K.shape, d.unscheduled
    ('feasible', (2, 1, 2), (4, 1, 2), ('b',))
    """
    t0 = time.perf_counter()
    opts = merge_options(robust_pdc_synthesis, options, solve_options)
    problem = RobustPDCProblem(model, schedule, region, relaxation, decay_rate=decay_rate,
                                 x0=x0, input_bound=input_bound, output_bound=output_bound,
                                 max_gain=max_gain, m_bound=m_bound, x_bound=x_bound,
                                 invariant_ellipsoid=invariant_ellipsoid)
    return RobustPDCDesign.from_solution(solve_problem(problem, opts, t_start=t0), problem)
