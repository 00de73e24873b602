"""Robust PDC with a parameter-dependent Lyapunov function: the extended (slack-matrix) LMIs.

Setting (as [robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis]). A **discrete** TS model
``x⁺ = Σ_i h_i (A_i x + B_i u)`` whose premises split into *scheduled* ones (measured; vertex
index ``a``, memberships ``g_a``) and *unscheduled* ones (uncertain parameters; vertex index
``b``, memberships ``q_b``): vertex ``i = (a, b)``, ``h_(a,b) = g_a q_b``. Law
``u = Σ_c g_c K_c x`` with ``K_c = L_c G⁻¹``: one slack matrix ``G`` for every vertex, so the
gains do not depend on the unscheduled premises.

Lemma (de Oliveira, Bernussou & Geromel, Systems & Control Letters 37, 1999, Theorem 1; the
synthesis form: de Oliveira, Geromel & Bernussou, Int. J. Control 75, 2002). For a matrix
``Ā`` and ``X ≻ 0``: if some ``G`` satisfies

    [[X, Ā G], [(Ā G)ᵀ, G + Gᵀ − X]] ≻ 0,

then ``Āᵀ X⁻¹ Ā ≺ X⁻¹``. Proof (derived here): ``(G − X)ᵀ X⁻¹ (G − X) ⪰ 0`` is
``Gᵀ X⁻¹ G ⪰ G + Gᵀ − X``, so the (2,2) block may be replaced by ``Gᵀ X⁻¹ G``; the (2,2)
block is then ≻ 0, so ``G`` is invertible, and the congruence by ``diag(I, G⁻¹)`` gives
``[[X, Ā], [Āᵀ, X⁻¹]] ≻ 0``, whose two Schur complements are ``X − Ā X Āᵀ ≻ 0`` and
``X⁻¹ − Āᵀ X⁻¹ Ā ≻ 0``. With ``G = X`` the condition *is* ``[[X, Ā X], [X Āᵀ, X]] ≻ 0``
(the quadratic condition with ``X``): the extended LMIs contain the common-quadratic ones.

Conditions. For a disk ``|z − c| < ρ`` take ``Ā = (A_cl − c I)/ρ`` and scale by ``ρ``:

    Υ^b_ac = [[ρ X_b, S^b_ac], [(S^b_ac)ᵀ, ρ (G + Gᵀ − X_b)]] ≻ 0,
    S^b_ac = (A_(a,b) − c I) G + B_(a,b) L_c,

one Lyapunov matrix ``X_b`` per unscheduled vertex. ``Υ^b_ac`` is affine in the pair's
closed-loop data and contains its constant blocks, so ``Σ_a Σ_c g_a g_c Υ^b_ac`` is the same
matrix with ``S^b(g) = (A^b(g) + B^b(g) K(g) − c I) G`` (``K(g) = Σ g_c K_c``), and any PDC
relaxation of the double sum (Tanaka–Wang, Tuan, Pólya: `tstoolbox.lmi.blocks.relaxations`)
makes it ≻ 0 for every ``g``. For unscheduled memberships ``q`` that are **constant in time**
(uncertain physical parameters), ``Σ_b q_b Υ^b(g)`` is the same matrix with
``X(q) = Σ_b q_b X_b`` and the blended loop ``A_cl(q, g)``: the lemma gives

    (A_cl − c I)ᵀ X(q)⁻¹ (A_cl − c I) ≺ ρ² X(q)⁻¹       for every g and every constant q,

so for ``c = 0`` the function ``V_q(x) = xᵀ X(q)⁻¹ x`` decreases by ``ρ²`` per sample along
every scheduled membership signal (``X(q)`` does not depend on ``g``), on every model of the
convex hull of the unscheduled vertices; the frozen loops have their eigenvalues in the disk.
With ``varying=True`` the unscheduled memberships may also change at every sample
(poly-quadratic stability, Daafouz & Bernussou, Systems & Control Letters 43, 2001): the
(1,1) block is ``ρ X_b⁺`` for every next vertex ``b⁺``,
``Σ_b⁺ q⁺_b⁺ Σ_b q_b Υ^(b,b⁺)`` is affine in ``q`` and ``q⁺`` separately, and the lemma with
``X(q⁺)`` in the (1,1) block gives ``V_{q⁺}(x⁺) < ρ² V_q(x)`` (``r_u²`` blocks instead of
``r_u``).

Contains robust PDC. A feasible [robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis] on the
same disk (Chilali–Gahinet ``[[ρX, (A − cI)X + BM], [(·)ᵀ, ρX]] ≻ 0``) gives a feasible point
here: ``X_b = G = X``, ``L_c = M_c``. The converse fails: the test file has a pair of plants
with no common quadratic certificate that this theorem certifies.

Bounds from ``x0``. ``X_b ⪰ S`` (``x0ᵀ S⁻¹ x0 ≤ 1``; a point: ``[[1, x0ᵀ], [x0, X_b]] ⪰ 0``)
for every ``b`` puts ``x0`` in ``{V_q ≤ 1}`` for every ``q``, which is invariant. There
``‖u‖ ≤ μ`` for every gain ``K_c`` iff ``L_cᵀ L_c ⪯ μ² Gᵀ X(q)⁻¹ G``, implied by
``L_cᵀ L_c ⪯ μ² (G + Gᵀ − X(q))`` (the inequality of the lemma), i.e.
``[[G + Gᵀ − X_b, L_cᵀ], [L_c, μ² I]] ⪰ 0`` for every ``b`` and ``c`` (affine in ``X_b``, and
the set of ``L`` that satisfy it is convex, so it holds for ``Σ g_c L_c``).

Units. ``x = T x̃``, ``u = S ũ``: ``X_b = T X̃_b T``, ``G = T G̃ T`` (role "state"),
``L_c = S L̃_c T`` (role "input_state"); ``Υ = diag(T, T) Υ̃ diag(T, T)``, the input bound
``diag(T, S) [[·, L̃ᵀ], [L̃, μ² S⁻²]] diag(T, S)``, ``X_b ⪰ S`` as ``X̃_b ⪰ T⁻¹ S T⁻¹``: every
LMI is congruent to itself in scaled units (discrete models have no time unit).

Normalizations (no part of the theorem, never in a Farkas proof). Without x0: ``X_b ⪯ I``
(without loss of generality), ``‖G‖₂ ≤ g_bound``, ``‖L_c‖₂ ≤ l̄``. With x0, in the first
attempts: ``X_b ⪯ x̄ I``, ``‖G‖₂ ≤ g_bound x̄`` (``x̄ = x_bound · max(1, s_x)``, ``s_x`` the
size of the x0 set) and the L bound of `tstoolbox.lmi.blocks.bounds.default_bound`, stated in
the user's states (role ``"X"``: congruent under a state scaling). In the pipeline's
equivariant coordinates (its units retry, ``d.solved_frame``) they are stated in the solved
states by the rule of [pdc_synthesis][tstoolbox.pdc_synthesis]: ``X̃_b ⪯ x̃ I`` with
``x̃ = x_bound · max(1, s̃_x)`` measured there (`tstoolbox.lmi.blocks.bounds.solved_x_bound`),
``‖G̃‖₂ ≤ g_bound x̃`` and the L bound from the solved data
(`tstoolbox.lmi.blocks.bounds.solved_default_bound`) — the same LMIs in every unit of each
state. Stated in the user's states only, they cut off the solutions of badly scaled states in
every attempt (issue 24: a delayed pendubot robot needs ``λ_max(X_b) ~ 2·10⁶`` against
``x̄ = 10⁴``, and the 10³-fold widened re-solve, at ``x̄ = 10⁷``, was "inaccurate" too: a
wider box is not a bound in the right coordinates).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..._validation import as_finite_array, as_positive_scalar
from ...errors import InvalidInputError
from ...model.regions import Disk, Region, as_region, stabilizing_region
from ...model.tsmodel import TSModel
from ..blocks.bounds import (
    check_x0,
    default_bound,
    norm_bound,
    solved_default_bound,
    solved_x_bound,
    x0_size,
)
from ..blocks.combine import add_relaxed, combos_for
from ..blocks.conditions import region_block
from ..blocks.relaxations import Combination, get_relaxation
from ..blocks.schedule import schedule_indices
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import front_end
from ..engine.inputs import check_model, x0_validity_guard
from ..engine.options import SolveOptions, merge_options
from ..engine.pipeline import Solution, solve_problem
from ..engine.problem import Problem, StateData
from ..engine.program import Aff, LMIProgram, bmat
from ..engine.results import validity_note

__all__ = ["RobustPDLFDesign", "RobustPDLFProblem", "robust_pdlf_synthesis"]


def _vertex_split(model: TSModel, schedule: Any) -> tuple[np.ndarray, np.ndarray,
                                                           tuple[str, ...], tuple[str, ...]]:
    """Scheduled index ``a`` and unscheduled index ``b`` of every vertex
    ([schedule_indices][tstoolbox.lmi.blocks.schedule.schedule_indices]) and the two name
    tuples; refused when no premise is left unscheduled."""
    if model.premises is None:
        raise InvalidInputError(
            "robust_pdlf_synthesis: schedule needs a model with premises (the unscheduled ones "
            "are the uncertain parameters); this TSModel has none: build it with "
            "premises=[Premise(...), ...] or with tstoolbox.with_parameters.")
    a, b = schedule_indices(model, schedule)
    names = [p.name for p in model.premises]
    sched = tuple(nm for nm in names if nm in schedule)
    rest = tuple(nm for nm in names if nm not in schedule)
    if not rest:
        raise InvalidInputError(
            "robust_pdlf_synthesis: schedule names every premise, so there is no unscheduled "
            "premise for the Lyapunov function to depend on; use nonquadratic_synthesis or "
            "pdc_synthesis.")
    return a, b, sched, rest


def _disks(region: Region) -> tuple[Disk, ...]:
    if not all(isinstance(p, Disk) for p in region.parts):
        raise InvalidInputError(
            "region must be a Disk or an intersection of Disks for robust_pdlf_synthesis (the "
            f"extended LMIs are derived for disks); received {region!r}.")
    return tuple(p for p in region.parts if isinstance(p, Disk))


class RobustPDLFProblem(Problem):
    """The extended LMIs ``Υ^b_ac ≻ 0`` with ``X_b`` per unscheduled vertex (module docstring;
    de Oliveira, Bernussou & Geromel 1999)."""

    name = "robust_pdlf_synthesis"
    input_scalable = True

    def __init__(self, model: TSModel, schedule: Sequence[str], region: Region | None = None,
                 relaxation: Any = "tanaka-wang", *, varying: bool = False, x0: Any = None,
                 input_bound: float | None = None, x_bound: float = 1e4,
                 g_bound: float = 2.0) -> None:
        model = check_model(model)
        if not model.is_discrete:
            raise InvalidInputError(
                "robust_pdlf_synthesis needs a discrete-time model (dt set; use "
                "discretize(model, Ts)); for continuous time use robust_pdc_synthesis.")
        self.model = model
        self.sched_idx, self.unsched_idx, self.schedule, self.unscheduled = _vertex_split(
            model, schedule)
        self.r_s, self.r_u = 2 ** len(self.schedule), 2 ** len(self.unscheduled)
        self.index = np.zeros((self.r_u, self.r_s), dtype=np.intp)  # vertex (a, b): index[b, a]
        self.index[self.unsched_idx, self.sched_idx] = np.arange(model.n_vertices)
        if not isinstance(varying, bool):
            raise InvalidInputError(f"varying must be True or False; received {varying!r}.")
        self.varying = varying
        region = as_region(region, True)
        _disks(region)
        self.region, self.region_note = stabilizing_region(region, True)
        self.disks = _disks(self.region)
        self.relaxation = get_relaxation(relaxation)
        if getattr(self.relaxation, "needs_memberships", False):
            raise InvalidInputError(
                f"relaxation={self.relaxation.name!r} bounds the memberships' shape, which "
                "robust_pdlf_synthesis does not use; use 'tanaka-wang', 'tuan' or 'polya'.")
        # the vertex sets of identical unscheduled vertices (a padded robot list) share X_b:
        # their LMIs are the same, so this changes no verdict and saves variables
        seen: dict[bytes, int] = {}
        self.rep = np.zeros(self.r_u, dtype=np.intp)
        for b in range(self.r_u):
            key = model.A[self.index[b]].tobytes() + model.B[self.index[b]].tobytes()
            self.rep[b] = seen.setdefault(key, b)
        self.unique = sorted(set(self.rep.tolist()))
        self.combos_b: dict[int, list[Combination]] = {}
        names: set[str] = set()
        for b in self.unique:
            combos, cond = combos_for(self.relaxation, self.r_s, [model.B[self.index[b]]])
            if combos and combos[0].owner is not None:
                raise InvalidInputError(
                    f"relaxation={self.relaxation.name!r} declares slack variables of its own, "
                    "which robust_pdlf_synthesis does not repeat per unscheduled vertex; use "
                    "'tanaka-wang', 'tuan' or 'polya'.")
            self.combos_b[b] = combos
            names.add(cond)
        self.conditions = "+".join(sorted(names))
        n = model.n_states
        x0 = check_x0(x0, n)
        self.x0 = x0 ** 2 * np.eye(n) if isinstance(x0, float) else x0  # the ball: φ² I
        self.input_bound = None if input_bound is None else as_positive_scalar(
            input_bound, "input_bound")
        if self.input_bound is not None and self.x0 is None:
            raise InvalidInputError(
                "input_bound needs x0 (a ball radius, a point or an ellipsoid of initial "
                "states): the bound holds on the invariant level sets through x0.")
        x0_validity_guard(model, self.x0, self.input_bound is not None)
        self.homogeneous = self.x0 is None
        s_x = (1.0 if self.x0 is None else float(self.x0 @ self.x0) if self.x0.ndim == 1
               else float(np.linalg.eigvalsh(self.x0)[-1]))
        self.x_bound = as_positive_scalar(x_bound, "x_bound")
        self.x_scale = self.x_bound * max(1.0, s_x) if not self.homogeneous else 1.0
        self.g_bound = as_positive_scalar(g_bound, "g_bound")
        self.l_bound, self.l_weight = default_bound(model, None, "l_bound", x_scale=self.x_scale)
        self.state_size = float(np.sqrt(s_x))  # the pipeline solves in states of this size
        x0_data = {} if self.x0 is None else (
            {"x0 point": (self.x0[:, None], "B")} if self.x0.ndim == 1
            else {"x0 set": (self.x0, "X")})
        self._data = StateData(model, **x0_data, I_X=(np.eye(n), "X"))

    def data(self) -> StateData:
        return self._data

    def state_size_in(self, d: StateData) -> float:
        """``√s_x`` of the x0 set in ``d``'s coordinates (`x0_size`; 1 without x0), so that the
        pipeline's equivariant coordinates do not depend on the units of the states."""
        return 1.0 if self.x0 is None else float(np.sqrt(x0_size(d)))

    def build(self, prog: LMIProgram, d: StateData) -> None:
        """Declare ``G``, ``L_c``, ``X_b`` and add every LMI for the data ``d``."""
        n, m = d.n, d.m
        I, I_X = np.eye(n), d["I_X"]
        G = prog.full("G", n, n, role="state")
        Ls = [prog.full(f"L{c}", m, n, role="input_state") for c in range(self.r_s)]
        X = {b: prog.symmetric(f"X{b}", n, role="state") for b in self.unique}
        for b in self.unique:
            prog.add(f"X{b} > 0", -X[b], "strict", f"X_{b} ≻ 0")
        for disk in self.disks:
            c0, rho = disk.center, disk.radius
            for b in self.unique:
                idx = self.index[b]
                for bn in (self.unique if self.varying else [b]):
                    def ups(a: int, c: int, b: int = b, bn: int = bn, idx: Any = idx,
                            c0: float = c0, rho: float = rho) -> Aff:
                        S = (d.A[idx[a]] - c0 * I) @ G + d.B[idx[a]] @ Ls[c]
                        # ≺ 0 form of [[ρ X_b⁺, S], [Sᵀ, ρ (G + Gᵀ − X_b)]] ≻ 0
                        return region_block(-bmat([[rho * X[bn], S],
                                                   [S.T, rho * (G + G.T - X[b])]]), X[b])

                    add_relaxed(prog, f"{disk!r} b={b}" + (f" b+={bn}" if self.varying else ""),
                                self.combos_b[b], ups,
                                f"Υ_ac = −[[ρ X_{bn}, S_ac], [S_acᵀ, ρ(G + Gᵀ − X_{b})]], "
                                f"S_ac = (A_(a,{b}) − cI) G + B_(a,{b}) L_c, c = {c0:g}, "
                                f"ρ = {rho:g}")
        self._bounds(prog, d, G, Ls, X)
        if self.homogeneous:  # X_b ⪯ I without loss of generality; G, L bounded (normalizations)
            for b in self.unique:
                prog.add(f"normalization X{b} <= I", X[b] - I, "normalization", f"X_{b} ⪯ I")
                prog.initial[f"X{b}"] = 0.5 * I
            prog.initial["G"] = 0.5 * I
            I_G, top = I, 1.0
        elif d.solved_frame:  # the pipeline's equivariant coordinates: pdc's rule
            self._solved_frame_bounds(prog, d, G, Ls, X)
            return
        else:
            for b in self.unique:
                prog.add(f"X{b} bound", X[b] - self.x_scale * I_X, "normalization",
                         f"X_{b} ⪯ x_bound max(1, s_x) I")
                prog.initial[f"X{b}"] = 2.0 * self.state_size**2 * I_X
            prog.initial["G"] = 2.0 * self.state_size**2 * I_X
            I_G, top = I_X, self.x_scale
        self._gain_bounds(prog, d, G, Ls, self.g_bound * top, I_G, self.l_bound,
                          self.l_weight * d.input_scale, "")

    @staticmethod
    def _gain_bounds(prog: LMIProgram, d: StateData, G: Aff, Ls: list[Aff], gb: float,
                     I_G: np.ndarray, lb: float, lw: np.ndarray, where: str) -> None:
        """``‖G‖₂ ≤ gb`` and ``‖diag(lw) L_c‖₂ ≤ lb`` (normalizations) with ``I_G`` the
        identity they are stated with."""
        prog.add("G bound", -bmat([[gb * I_G, G], [G.T, gb * I_G]]), "normalization",
                 "‖G‖₂ ≤ g_bound x̄" + where)
        for c, L in enumerate(Ls):
            prog.add(f"L bound L{c}", -norm_bound(L, lb, lw, I_G), "normalization",
                     "‖L_c‖₂ ≤ l̄" + where)

    def _solved_frame_bounds(self, prog: LMIProgram, d: StateData, G: Aff, Ls: list[Aff],
                             X: dict[int, Aff]) -> None:
        """The normalizations of an x0 problem in the pipeline's equivariant coordinates
        (``d.solved_frame``), by pdc_synthesis's rule: ``X̃_b ⪯ x̄ I`` with
        ``x̄ = x_bound · max(1, s̃_x)`` measured there (`solved_x_bound`), ``‖G̃‖₂ ≤ g_bound x̄``
        and the L bound from the solved data (`solved_default_bound`) — the same LMIs in every
        unit of each state. Stated in the user's states (``X_b ⪯ x̄ I``) they cut off the
        solutions of badly scaled states (issue 24: a delayed pendubot robot needs
        ``λ_max(X) ~ 10⁶`` against ``x̄ = 10⁴``), in every coordinates the pipeline tries."""
        n = d.n
        I = np.eye(n)
        xs = solved_x_bound(d, self.x_bound)
        for b in self.unique:
            prog.add(f"X{b} bound", X[b] - xs * I, "normalization",
                     f"X̃_{b} ⪯ x_bound max(1, s̃_x) I in the equivariant solved states")
            prog.initial[f"X{b}"] = 2.0 * x0_size(d) * I
        prog.initial["G"] = 2.0 * x0_size(d) * I
        lb, lw = solved_default_bound(d, xs)
        self._gain_bounds(prog, d, G, Ls, self.g_bound * xs, I, lb, lw,
                          " in the equivariant solved states")

    def _bounds(self, prog: LMIProgram, d: StateData, G: Aff, Ls: list[Aff],
                X: dict[int, Aff]) -> None:
        """The x0 set in every ``{V_b ≤ 1}`` and the input bound (module docstring)."""
        if self.x0 is None:
            return
        for b in self.unique:
            if "x0 set" in d:
                prog.add(f"x0 ellipsoid b={b}", d["x0 set"] - X[b], "nonstrict",
                         f"X_{b} ⪰ S  (x0ᵀ S⁻¹ x0 ≤ 1)")
            else:
                xc = d["x0 point"]
                prog.add(f"x0 point b={b}", -bmat([[np.eye(1), xc.T], [xc, X[b]]]), "nonstrict",
                         f"[[1, x0ᵀ], [x0, X_{b}]] ⪰ 0")
        if self.input_bound is None:
            return
        mu2 = self.input_bound ** 2 / d.input_scale ** 2  # ‖u‖ = ‖S ũ‖ (input units)
        for b in self.unique:
            for c, L in enumerate(Ls):
                prog.add(f"input bound b={b} c={c}",
                         -bmat([[G + G.T - X[b], L.T], [L, np.diag(mu2)]]), "nonstrict",
                         f"[[G + Gᵀ − X_{b}, L_cᵀ], [L_c, μ² I]] ⪰ 0")

    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        G = values["G"]
        Ks = np.stack([np.linalg.solve(G.T, values[f"L{c}"].T).T for c in range(self.r_s)])
        Xs = np.stack([values[f"X{self.rep[b]}"] for b in range(self.r_u)])
        return {"K": Ks[self.sched_idx], "K_scheduled": Ks, "G": G, "X": Xs}

    def check_values(self, values: Any, outputs: Any) -> dict[str, np.ndarray]:
        # L_c = K_c G from the gains the user receives
        G = outputs["G"]
        return {**values, **{f"L{c}": outputs["K_scheduled"][c] @ G for c in range(self.r_s)}}

    def lyapunov(self, values: Any) -> tuple[Any, Any]:
        return None, None  # V_q = xᵀ X(q)⁻¹ x: one matrix per unscheduled vertex

    def description(self) -> str:
        rate = ("constant or time-varying" if self.varying else "constant in time")
        return (
            f"robust PDC with a parameter-dependent Lyapunov function (de Oliveira, Bernussou & "
            f"Geromel 1999) on {self.region!r}, gains K_c = L_c G⁻¹ scheduled on "
            f"{list(self.schedule)}, V_q = xᵀ X(q)⁻¹ x, X(q) = Σ q_b X_b over the unscheduled "
            f"{list(self.unscheduled)} ({rate}): for every unscheduled vertex b, "
            f"{self.conditions} conditions of [[ρ X_b, S], [Sᵀ, ρ(G + Gᵀ − X_b)]] ≻ 0, "
            "S = (A_(a,b) − cI) G + B_(a,b) L_c")

    def extra(self) -> dict[str, Any]:
        return {"schedule": self.schedule, "unscheduled": self.unscheduled,
                "varying": self.varying, "relaxation": self.relaxation.name}


@dataclass(frozen=True, repr=False)
class RobustPDLFDesign(CertificateFields):
    """Result of [robust_pdlf_synthesis][tstoolbox.robust_pdlf_synthesis].

    Attributes
    ----------
    K : array (r, m, n) or None
        The scheduled gains repeated over the unscheduled vertices (``K_(a,b) = K_scheduled[a]``,
        for [PDCController][tstoolbox.PDCController] with any in-bounds unscheduled values).
    K_scheduled : array (r_s, m, n) or None
        ``K_c = L_c G⁻¹``: ``u = Σ_c g_c K_c x``.
    G : array (n, n) or None
        The common slack matrix.
    X : array (r_u, n, n) or None
        ``X_b`` per unscheduled vertex (vertex order of the unscheduled premises):
        ``V_q(x) = xᵀ X(q)⁻¹ x`` with ``X(q) = Σ_b q_b X_b`` (`lyapunov_matrix`).
    status : str
    certificate : Certificate
    region : Region
    relaxation : str
    schedule, unscheduled : tuple of str
    varying : bool
        Whether the unscheduled premises may vary in time (else: constant, the default).
    radius : float or None
        The radius of a disk about 0 in the region: ``V_q(x⁺) < ρ² V_q(x)``.
    where : str
        Where the guarantee holds.
    """

    K: np.ndarray | None
    K_scheduled: np.ndarray | None
    G: np.ndarray | None
    X: np.ndarray | None
    status: str
    certificate: Certificate
    region: Region
    relaxation: str
    schedule: tuple[str, ...]
    unscheduled: tuple[str, ...]
    varying: bool
    radius: float | None
    where: str

    _repr_fields: ClassVar[tuple[str, ...]] = ("status", "schedule", "unscheduled", "radius")

    @classmethod
    def from_solution(cls, sol: Solution, problem: RobustPDLFProblem) -> RobustPDLFDesign:
        """The design from a pipeline [Solution][tstoolbox.lmi.engine.pipeline.Solution]."""
        cert = sol.certificate
        out = sol.feasible_outputs(("K", "K_scheduled", "G", "X"))
        rates = [dk.radius for dk in problem.disks if dk.center == 0.0]
        rate = "" if problem.varying else (
            " The unscheduled premises are assumed constant in time (varying=True drops this).")
        if problem.x0 is not None:
            rate += (" x0 lies in every level set {V_q ≤ 1}, which is invariant for the TS loop"
                     + (" and on which ‖u‖ ≤ input_bound" if problem.input_bound is not None
                        else "") + "; these level sets are not kept inside the validity "
                     "region, so for the plant this holds while the trajectory stays there.")
        return cls(K=out["K"], K_scheduled=out["K_scheduled"], G=out["G"], X=out["X"],
                   status=cert.status, certificate=cert, region=problem.region,
                   relaxation=problem.relaxation.name, schedule=problem.schedule,
                   unscheduled=problem.unscheduled, varying=problem.varying,
                   radius=min(rates) if rates else None,
                   where=validity_note(problem.model) + rate)

    def lyapunov_matrix(self, q: Any) -> np.ndarray:
        """``X(q)⁻¹`` for unscheduled memberships ``q`` (r_u,), ``q ≥ 0``, ``Σ q = 1``.

        Examples
        --------
        >>> import numpy as np
        >>> from tstoolbox import Premise, TSModel, robust_pdlf_synthesis
        >>> A = np.array([[[1.0, 0.1], [a, 1.0]] for a in (-0.1, 0.3)])
        >>> B = np.array([[[0.0], [0.1]]] * 2)
        >>> m = TSModel(A, B, dt=0.1, premises=[Premise("p", (0.0, 1.0))])
        >>> d = robust_pdlf_synthesis(m, schedule=[])
        >>> d.lyapunov_matrix([0.5, 0.5]).shape
        (2, 2)
        """
        if self.X is None:
            raise InvalidInputError("lyapunov_matrix needs a feasible design; this one is "
                                    f"{self.status!r}.")
        w = as_finite_array(q, "q").reshape(-1)
        if w.shape != (self.X.shape[0],) or np.any(w < 0) or abs(w.sum() - 1) > 1e-9:
            raise InvalidInputError(f"q must be {self.X.shape[0]} nonnegative weights summing to "
                                    f"1; received {np.asarray(q).tolist()!r}.")
        P = np.linalg.inv(np.tensordot(w, self.X, axes=1))
        return 0.5 * (P + P.T)

    def _summary_lines(self) -> list[str]:
        rate = "" if self.radius is None else f", V(x⁺) < {self.radius:g}² V(x)"
        return [f"robust_pdlf_synthesis: {self.status.upper()} ({self.relaxation} conditions, "
                f"region {self.region!r}{rate}), scheduled {list(self.schedule)}, "
                f"Lyapunov matrix depends on {list(self.unscheduled)}",
                self.where, self.certificate.summary()]


@front_end
def robust_pdlf_synthesis(
    model: TSModel,
    schedule: Sequence[str],
    region: Region | None = None,
    relaxation: Any = "tanaka-wang",
    *,
    varying: bool = False,
    x0: Any = None,
    input_bound: float | None = None,
    x_bound: float = 1e4,
    g_bound: float = 2.0,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> RobustPDLFDesign:
    """Gains on the ``schedule``d premises with a Lyapunov function that depends on the others.

    De Oliveira, Bernussou & Geromel (1999) / de Oliveira, Geromel & Bernussou (2002), derived
    in the module docstring: for every unscheduled vertex ``b`` the relaxation's LMIs of
    ``Σ_a Σ_c g_a g_c Υ^b_ac ≻ 0``, ``Υ^b_ac = [[ρ X_b, S], [Sᵀ, ρ(G + Gᵀ − X_b)]]``,
    ``S = (A_(a,b) − cI) G + B_(a,b) L_c``. Feasible ⇒ with ``K_c = L_c G⁻¹`` the function
    ``V_q = xᵀ X(q)⁻¹ x`` (``X(q) = Σ q_b X_b``) decreases by ``ρ²`` per sample for every
    scheduled membership signal and every *constant* value of the unscheduled premises
    (``varying=True``: also time-varying). Contains
    [robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis] on the same disk (``X_b = G = X``).

    Parameters
    ----------
    model : TSModel
        Discrete-time, with premises (the unscheduled ones are the uncertain parameters, e.g.
        from [with_parameters][tstoolbox.with_parameters]).
    schedule : sequence of str
        The premises the controller measures (``[]``: one gain for the whole polytope).
    region : Disk or intersection of Disks, optional
        Default the unit disk (intersected with it when not inside).
    relaxation : {"tanaka-wang", "tuan", "polya", "none"} or Relaxation
        Of the double sum over the scheduled vertices.
    varying : bool
        Certify time-varying unscheduled premises too (``r_u²`` blocks; default: constant).
    x0 : float, array (n,) or (n, n), optional
        Initial states (ball radius, point, or SPD ``S`` of ``x0ᵀ S⁻¹ x0 ≤ 1``) inside every
        invariant ``{V_q ≤ 1}``.
    input_bound : float, optional
        ``‖u‖₂ ≤ μ`` on those level sets (needs ``x0``).
    x_bound, g_bound : float
        The normalizations ``X_b ⪯ x_bound max(1, |x0|²) I`` and ``‖G‖ ≤ g_bound x̄`` (not
        part of the theorem; never in a Farkas proof; in the pipeline's equivariant retry
        stated in its solved states, as pdc_synthesis's: module docstring).
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

    Returns
    -------
    RobustPDLFDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Disk, Premise, TSModel, robust_pdlf_synthesis
    >>> A = np.array([[[1.0, 0.1], [a, 1.0]] for a in (-0.1, -0.1, 0.3, 0.3)])
    >>> B = np.array([[[0.0], [b]] for b in (0.05, 0.15, 0.05, 0.15)])  # b: uncertain gain
    >>> ps = [Premise("z", (-1.0, 1.0)), Premise("b", (0.05, 0.15))]
    >>> d = robust_pdlf_synthesis(TSModel(A, B, dt=0.1, premises=ps), ["z"], Disk(0, 0.99))
    >>> d.status, d.K_scheduled.shape, d.X.shape, d.unscheduled
    ('feasible', (2, 1, 2), (2, 2, 2), ('b',))
    """
    t0 = time.perf_counter()
    opts = merge_options(robust_pdlf_synthesis, options, solve_options)
    problem = RobustPDLFProblem(model, schedule, region, relaxation, varying=varying, x0=x0,
                                input_bound=input_bound, x_bound=x_bound, g_bound=g_bound)
    return RobustPDLFDesign.from_solution(solve_problem(problem, opts, t_start=t0), problem)
