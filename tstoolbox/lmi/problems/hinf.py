"""H∞ performance (L2 gain) of TS closed loops: analysis of given PDC gains and PDC synthesis.

The plant (continuous ``x' = …`` or discrete ``x⁺ = …``), with a disturbance ``w`` and a
performance output ``z``:

    x' = Σ_i h_i (A_i x + B_i u + Bw_i w),     z = Σ_i h_i (Cz_i x + Dzu_i u + Dzw_i w),

under the PDC law ``u = Σ_j h_j K_j x``. The closed loop is ``ΣΣ h_i h_j`` of the vertex
systems ``(A_i + B_i K_j, Bw_i, Cz_i + Dzu_i K_j, Dzw_i)`` (``Σ_j h_j = 1`` puts ``Bw_i`` and
``Dzw_i`` into the double sum).

**Bounded real lemma** (Boyd, El Ghaoui, Feron & Balakrishnan 1994, §6.3.2 / §7.5; for TS
models Tanaka & Wang 2001, ch. 8 and Chen, Tseng & Uang, IEEE TFS 8(3), 2000). With
``P = X⁻¹`` and the storage function ``V = xᵀ P x``, the dissipation inequality
``V' + zᵀz/γ − γ wᵀw < 0`` (discrete: ``V(x⁺) − V(x) + …``) for all ``(x, w) ≠ 0`` gives,
integrated (summed) from ``x(0) = 0``, ``‖z‖₂ ≤ γ ‖w‖₂``. By Schur complements and the
congruence ``diag(X, I, I)`` it is, for a closed loop ``(G, Bw, Cc, D)``,

continuous:

    Υ = [[G X + X Gᵀ,  Bw,    X Ccᵀ],
         [Bwᵀ,         −γ I,  Dᵀ   ],
         [Cc X,        D,     −γ I ]] ≺ 0

discrete (Schur of ``[G Bw; Cc D]ᵀ diag(P, I/γ) [G Bw; Cc D] ≺ diag(P, γ I)``):

    Υ = [[−X,    0,     X Gᵀ,  X Ccᵀ],
         [0,     −γ I,  Bwᵀ,   Dᵀ   ],
         [G X,   Bw,    −X,    0    ],
         [Cc X,  D,     0,     −γ I ]] ≺ 0

``Υ`` is **affine in the closed-loop data** ``(G X, Bw, Cc X, D)`` for fixed ``X``; with
``M_j = K_j X`` the pair ``(i, j)`` has ``G X = A_i X + B_i M_j`` and
``Cc X = Cz_i X + Dzu_i M_j``, so ``Υ(blended) = ΣΣ h_i h_j Υ_ij`` (the ``−γ I`` and ``−X``
blocks are carried by ``ΣΣ h_i h_j = 1``) and every relaxation of
[tstoolbox.lmi.blocks.relaxations][] applies to the ``Υ_ij`` exactly as it does to the region LMIs.
A pole region may be added on the same ``X`` (multi-objective, Chilali & Gahinet 1996 §4).

**Liu–Zhang** (``relaxation="liu-zhang"``; Liu & Zhang, IEEE TFS 11(6):830–839, 2003, the
slack-matrix relaxation of the double sum, which they also use for H∞ design). With the
``Υ_ij`` above (size ``s = n + nw + nz``, discrete ``2n + nw + nz``): slack ``X_ii = X_iiᵀ``,
``X_ij`` (``i < j``, ``X_ji := X_ijᵀ``), all ``s × s``, with ``Υ_ii ≺ X_ii``,
``Υ_ij + Υ_ji ≺ X_ij + X_ijᵀ`` and ``𝕏 = [X_ij] ≺ 0``. For ``ζ ≠ 0`` and any memberships,
``ζᵀ(ΣΣ h_i h_j Υ_ij)ζ = Σ_i h_i² ζᵀΥ_iiζ + Σ_{i<j} h_i h_j ζᵀ(Υ_ij + Υ_ji)ζ
≤ (h ⊗ ζ)ᵀ 𝕏 (h ⊗ ζ) < 0``, so the blended bounded real lemma holds. The conditions stay
homogeneous in ``(X, M, τ, X_ij)``. Under the state scaling ``x = T x̃`` the blocks transform
as ``Υ_ij = D Υ̃_ij D`` with ``D = diag(T, I_nw, I_nz)`` (discrete ``diag(T, I_nw, T, I_nz)``):
``G X = T (G̃ X̃) T``, ``Bw = T B̃w``, ``Cc X = (C̃c X̃) T``; the slack blocks are declared with
that block-diagonal law (``X_ij = D X̃_ij D``, ``𝕏 = (I_r ⊗ D) 𝕏̃ (I_r ⊗ D)``), so a scaled solve
maps back to a solution of the original conditions (checked by the final check in the original
coordinates).

**Minimizing γ.** For fixed γ the conditions are a checked feasibility problem, monotone in γ
(a larger γ only adds ``−(γ' − γ) I`` to the diagonal). γ is the problem's declared objective
(``HinfProblem.objective``), found by the engine's certified routine
([optimize][tstoolbox.lmi.engine.optimize.optimize]); after every feasible solve the exact
γ its ``(X, M)`` certifies is computed by a Schur complement (``γ ≥ λ_max(F_bb − F_ba F_aa⁻¹
F_ab) / W`` on the γ-blocks ``b``) and re-checked with the margin rule, so ``.gamma`` is
always a checked certificate. The lower end of the bracket is the largest H∞ norm of the
frozen closed loops at the vertices (and pair mid-points) — necessary, because the
certificate covers every constant membership — raised by Farkas-certified infeasible solves.
Well-posedness: the constant blocks (``Bw``, ``D``, ``−γ I``) are multiplied by a scalar
variable ``τ > 0`` — ``Ῡ(X, M, τ) = τ Υ(X/τ, M/τ)``, the same condition, but homogeneous —
so ``X ⪯ I`` normalizes without loss of generality (the returned ``X`` is ``X/τ``) and an
"infeasible" step proves that *no* X exists; synthesis adds ``‖M_j‖ ≤ m_bound`` as
[pdc_synthesis][tstoolbox.pdc_synthesis] does (the default a normalization, never in a Farkas
proof; a given ``m_bound`` or ``max_gain`` is named by the "infeasible" steps that use it). (With a fixed bound ``X ⪯ x̄ I`` instead, the
margin-maximizing solve inflates X towards x̄ and the relative margin collapses near the
optimal γ.) A Farkas certificate whose value is negative proves only "no solution with a
margin above |value|"; such a step counts as inaccurate and does not move the proved end.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._exports import deprecated_names
from ..._validation import as_positive_scalar
from ...errors import InvalidInputError
from ...model.regions import Region, as_region
from ...model.tsmodel import TSModel
from ..blocks.bounds import default_bound, norm_bound
from ..blocks.combine import add_relaxed, as_vertex_stack, combos_for
from ..blocks.conditions import add_combination_lmis
from ..blocks.lemmas import bounded_real_lmi
from ..blocks.relaxations import Combination, get_relaxation
from ..engine.bisect import BisectionResult
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import front_end
from ..engine.inputs import check_gains, check_model
from ..engine.optimize import Objective, optimize
from ..engine.options import SolveOptions, merge_options
from ..engine.problem import Problem, StateData
from ..engine.program import Aff, LMIProgram
from ..engine.results import validity_note
from ..engine.scaling import lyapunov_hint

__all__ = [
    "HinfAnalysisProblem",
    "HinfDesign",
    "HinfProblem",
    "frozen_hinf_norms",
    "hinf_analysis",
    "hinf_norm",
    "hinf_synthesis"
]


# ----------------------------------------------------------------------------- the theorem


# ----------------------------------------------------------------------------- data
@dataclass(frozen=True)
class _Data:
    model: TSModel
    Bw: np.ndarray   # (r, n, nw)   role "B"
    Cz: np.ndarray   # (r, nz, n)   role "C"
    Dzu: np.ndarray  # (r, nz, m)   role None
    Dzw: np.ndarray  # (r, nz, nw)  role None


def _data(model: TSModel, Bw: Any, Cz: Any, Dzu: Any, Dzw: Any) -> _Data:
    r, n, m = model.n_vertices, model.n_states, model.n_inputs
    Bw_ = as_vertex_stack(Bw, "Bw", r, n, None)
    Cz_ = as_vertex_stack(Cz, "Cz", r, None, n)
    nw, nz = Bw_.shape[2], Cz_.shape[1]
    if nw == 0 or nz == 0:
        raise InvalidInputError(f"Bw needs >= 1 column and Cz >= 1 row; received nw={nw}, nz={nz}.")
    Dzu_ = as_vertex_stack(Dzu, "Dzu", r, nz, m, default_zero=(nz, m))
    Dzw_ = as_vertex_stack(Dzw, "Dzw", r, nz, nw, default_zero=(nz, nw))
    return _Data(model, Bw_, Cz_, Dzu_, Dzw_)


def hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
              dt: float | None = None) -> float:
    """H∞ norm of one stable LTI system (continuous, or discrete with sample time ``dt``).

    python-control's ``control.norm(sys, p="inf")`` (Hamiltonian bisection to 1e-6 relative;
    without slycot it needs a square D, so zero inputs/outputs are appended — they do not
    change the norm). Where it cannot run (a discrete pole at z = 0 without slycot) a dense
    frequency sweep is used instead, which can only *under*estimate the norm.

    Examples
    --------
    >>> import numpy as np
    >>> round(hinf_norm(np.array([[-1.0]]), np.ones((1, 2)), np.ones((1, 1)), np.zeros((1, 2))), 4)
    1.4142
    """
    import control

    if dt is None:
        # time units: ‖C (sI − cA)⁻¹ cB + D‖∞ = ‖C (sI − A)⁻¹ B + D‖∞ (s → c s), so the norm is
        # computed for A, B brought to unit size by a power of ten — python-control's
        # Hamiltonian bisection returned 3e-30 for a loop with A × 1e10 (issue 9)
        a = float(np.linalg.norm(A, 2)) if A.size else 0.0
        if a > 0 and np.isfinite(a):
            c = 10.0 ** -round(np.log10(a))
            A, B = A * c, B * c
    nw, nz = B.shape[1], C.shape[0]
    k = max(nw, nz)
    Bp = np.hstack([B, np.zeros((B.shape[0], k - nw))])
    Cp = np.vstack([C, np.zeros((k - nz, C.shape[1]))])
    Dp = np.zeros((k, k))
    Dp[:nz, :nw] = D
    try:
        sys = control.ss(A, Bp, Cp, Dp, dt if dt is not None else 0)
        val = float(control.norm(sys, p="inf", print_warning=False))
        if np.isfinite(val):
            return val
    except Exception:  # python-control refuses some discrete systems without slycot
        pass
    return _sweep_norm(A, B, C, D, dt)


def _sweep_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                dt: float | None, n: int = 2000) -> float:
    """max σ_max(G(jω)) over a dense grid (a lower bound of the H∞ norm)."""
    nA = A.shape[0]
    if dt is not None:
        s = np.exp(1j * np.linspace(0.0, np.pi, n))
    else:
        ev = np.abs(np.linalg.eigvals(A))
        lo, hi = max(ev.min(), 1e-300) / 1e3, max(ev.max(), 1e-300) * 1e3
        s = 1j * np.concatenate([[0.0], np.logspace(np.log10(lo), np.log10(hi), n)])
    G = C[None] @ np.linalg.solve(s[:, None, None] * np.eye(nA) - A[None], B[None]) + D[None]
    return float(np.linalg.svd(G, compute_uv=False)[:, 0].max())


def frozen_hinf_norms(model: TSModel, K: Any, *, Bw: Any, Cz: Any, Dzu: Any = None,
                      Dzw: Any = None, midpoints: bool = True) -> np.ndarray:
    """H∞ norms of the frozen closed loops (``h`` constant): at each vertex (and pair mid-point).

    Computed by [hinf_norm][tstoolbox.lmi.problems.hinf.hinf_norm]; ``inf`` for an unstable frozen loop.
    Every certified L2-gain bound of the TS closed loop is at least the largest of these (a
    constant membership is one admissible trajectory).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> m = TSModel.from_vertices([[[-1.0]], [[-2.0]]], [[1.0]])
    >>> frozen_hinf_norms(m, np.zeros((2, 1, 1)), Bw=[[1.0]], Cz=[[1.0]], midpoints=False).round(3)
    array([1. , 0.5])
    """
    d = _data(check_model(model), Bw, Cz, Dzu, Dzw)
    K = check_gains(model, K)
    r = model.n_vertices
    pts: list[np.ndarray] = [np.eye(r)[i] for i in range(r)]
    if midpoints:
        pts += [0.5 * (np.eye(r)[i] + np.eye(r)[j]) for i in range(r) for j in range(i + 1, r)]
    out = np.empty(len(pts))
    for k, h in enumerate(pts):
        A = np.einsum("i,j,ijab->ab", h, h, model.A[:, None] + model.B[:, None] @ K[None])
        C = np.einsum("i,j,ijab->ab", h, h, d.Cz[:, None] + d.Dzu[:, None] @ K[None])
        Bw_, D = np.tensordot(h, d.Bw, 1), np.tensordot(h, d.Dzw, 1)
        ev = np.linalg.eigvals(A)
        unstable = np.abs(ev).max() >= 1.0 if model.is_discrete else ev.real.max() >= 0.0
        out[k] = np.inf if unstable else hinf_norm(A, Bw_, C, D, model.dt)
    return out


# ----------------------------------------------------------------------------- the problem
class HinfProblem(Problem):
    """Common ``X ≻ 0`` and the bounded real lemma ``Σ w Υ_ij ≺ 0`` at a fixed γ (τ-form).

    Synthesis (``K is None``: ``M_j = K_j X`` are decision matrices); the subclass
    [HinfAnalysisProblem][tstoolbox.lmi.problems.hinf.HinfAnalysisProblem] has given gains.

    Units (issue 9). **Inputs** ``u = S ũ``: ``B → B S``, ``Dzu → Dzu S`` (role ``"Du"``),
    given gains ``K → S⁻¹ K`` (role ``"K"``), ``M_j = S M̃_j T``: every ``Υ_ij`` is the same
    matrix at the mapped values; the bound on ``M_j`` is imposed on the original ``M_j``
    (congruence by ``S⁻¹``), the default in canonical input units ``S₀`` as in
    [pdc_synthesis][tstoolbox.pdc_synthesis]. **Time** (continuous, ``A, B, Bw → c A, c B,
    c Bw``, ``Bw`` role ``"Bw"``; ``Cz``, ``Dzu``, ``Dzw`` and γ unchanged — the L2 gain of
    ``G(s/c)`` is that of ``G``): at the same ``X``, ``M_j`` and ``τ̃ = τ / c`` the scaled
    block is ``Υ̃ = c⁻¹ E Υ E`` with ``E = diag(c I_n, I_nw, I_nz)`` — a congruence, so the
    law of ``τ`` is ``τ = c τ̃`` (``(None, None, 1)``) and a Liu–Zhang slack block maps back as
    ``X_ij = c E⁻¹ X̃_ij E⁻¹ = diag(T/c, I, I) X̃_ij diag(T, c I, c I)``; the region LMIs are
    ``c`` times themselves at the same ``X``, ``M_j`` (slack ``("T", "T", -1)``), ``X ≻ 0`` and
    ``X ⪯ I`` unchanged. Both laws are exact, so the problem declares ``input_scalable`` and
    ``time_scalable`` (discrete models have no time unit).
    """

    name = "hinf_synthesis"
    input_scalable = True
    time_scalable = True

    def __init__(self, d: _Data, K: np.ndarray | None, combos: list[Combination],
                 conditions: str, region: Region | None, m_bound: float | None,
                 gamma: float, max_gain: float | None = None, x_bound: float = 1e4,
                 m_weight: np.ndarray | None = None, m_given: bool = False) -> None:
        self.d, self.K, self.combos, self.conditions = d, K, combos, conditions
        self.region, self.m_bound, self.gamma = region, m_bound, float(gamma)
        self.max_gain, self.x_bound = max_gain, x_bound
        # the default m_bound is a normalization (homogeneous conditions: without loss of
        # generality, never in a Farkas proof); a given m_bound or max_gain is part of the
        # problem, checked, and named by an "infeasible" whose proof uses it
        self.m_given = bool(m_given)
        self.user_bounds: dict[str, str] = {}
        if K is None and max_gain is not None:
            gb = f"‖K_j‖₂ ≤ {max_gain:g} through X ⪰ I and ‖M_j‖₂ ≤ {max_gain:g} (max_gain)"
            self.user_bounds["normalization X >= I"] = gb
            self.user_bounds.update({f"M bound M{j}": gb for j in range(d.model.n_vertices)})
        elif K is None and self.m_given:
            self.user_bounds.update({f"M bound M{j}": f"‖M_j‖₂ ≤ {m_bound:g} (m_bound)"
                                     for j in range(d.model.n_vertices)})
        self.m_weight = (np.ones(d.model.n_inputs) if m_weight is None
                         else np.asarray(m_weight, dtype=float))
        arrays: dict[str, tuple[Any, str | None]] = {
            "Bw": (d.Bw, "Bw"), "Cz": (d.Cz, "C"), "Dzu": (d.Dzu, "Du"), "Dzw": (d.Dzw, None)}
        if K is not None:
            arrays["K"] = (K, "K")
        # I in the user's states (T⁻² when scaled): the bounds that are part of the problem
        # (X ⪰ I of max_gain, a given m_bound) are stated on the user's X and M_j = K_j X
        arrays["I_X"] = (np.eye(d.model.n_states), "X")
        self._data = StateData(d.model, **arrays)
        # the necessary end of γ's bracket and the first γ tried (set by the front end)
        self.gamma_bound: tuple[float, str, float | None] = (0.0, "γ > 0", None)

    def at(self, gamma: float) -> HinfProblem:
        """The same problem at another γ."""
        out = type(self)(self.d, self.K, self.combos, self.conditions, self.region,
                         self.m_bound, gamma, self.max_gain, self.x_bound, self.m_weight,
                         self.m_given)
        out.gamma_bound = self.gamma_bound
        return out

    def objective(self) -> Objective:
        """Minimize γ: the exact γ of a feasible (X, M, τ) by a Schur complement
        (`_gamma_of`); the bracket's proved end starts at ``gamma_bound`` (the frozen loops)."""
        lower, reason, start = self.gamma_bound
        return Objective("γ", "minimize", self.at, bound=lower, bound_reason=reason,
                         certifies=lambda values, _out: _gamma_of(self, dict(values)), start=start)

    def data(self) -> StateData:
        return self._data

    def build(self, prog: LMIProgram, d: StateData) -> None:
        n, m, r = d.n, d.m, d.r
        A, B = d.A, d.B
        Bw, Cz, Dzu, Dzw = d["Bw"], d["Cz"], d["Dzu"], d["Dzw"]
        X = prog.symmetric("X", n, role="state")
        tau = prog.symmetric("tau", 1, role="scalar", time=1)  # τ = c τ̃ (time units)
        K = d.get("K")
        Ms = None if K is not None else [
            prog.full(f"M{j}", m, n, role="input_state") for j in range(r)]
        prog.add("X > 0", -X, "strict", "X ≻ 0")
        prog.add("tau > 0", -tau, "strict", "τ ≻ 0")
        discrete = d.is_discrete
        gamma = self.gamma

        def ups(i: int, j: int) -> Aff:
            if K is not None:
                GX = (A[i] + B[i] @ K[j]) @ X
                CX = (Cz[i] + Dzu[i] @ K[j]) @ X
            else:
                assert Ms is not None
                GX = A[i] @ X + B[i] @ Ms[j]
                CX = Cz[i] @ X + Dzu[i] @ Ms[j]
            return bounded_real_lmi(GX, Bw[i], CX, Dzw[i], X, gamma, discrete, tau=tau)

        # a relaxation's slack blocks take the law of the bounded-real-lemma block, derived
        # from the laws of X and τ (bounded_real_law; the class docstring has the units)
        add_relaxed(prog, "hinf", self.combos, ups,
                    "Υ_ij = τ·(bounded real lemma of (A_i + B_i K_j, Bw_i, Cz_i + Dzu_i K_j, "
                    "Dzw_i) at X/τ)")
        if self.region is not None:
            add_combination_lmis(prog, self.region, X, self.combos, A, B, K=K, Ms=Ms,
                                 region_scale=d.region_scale)
        prog.initial["tau"] = np.eye(1)
        if self.max_gain is None:
            # homogeneous in (X, M, τ): X ⪯ I without loss of generality
            prog.add("normalization X <= I", X - np.eye(n), "normalization", "X ⪯ I")
            prog.initial["X"] = 0.5 * np.eye(n)
        else:
            # X ⪰ I (still WLOG, by homogeneity) and ‖M_j‖ ≤ k̄ give ‖K_j‖ ≤ ‖M_j‖‖X⁻¹‖ ≤ k̄,
            # on the user's X (I_X = T⁻² when scaled); the X bound, a normalization, in the
            # solved states above it (as in pdc_synthesis: a band I ⪯ X ⪯ x_bound I in the
            # user's states cuts every X of κ(X) > x_bound)
            I_X = d["I_X"]
            prog.add("normalization X >= I", I_X - X, "nonstrict", "X ⪰ I")
            prog.add("X bound", X - self.x_bound * float(np.max(np.diag(I_X))) * np.eye(n),
                     "normalization", "X ⪯ x_bound I in the solved states")
            prog.initial["X"] = 2.0 * I_X
        if Ms is not None:
            assert self.m_bound is not None
            # on the original M_j = S M̃_j (the default m_bound in canonical input units S₀:
            # ‖S₀⁻¹ M_j‖ ≤ m̄); the state side of the default (a normalization) in the solved
            # coordinates, as X ⪯ I; a given m_bound or max_gain on the user's M_j = K_j X
            # (R = I_X: stated in the solved states the final check failed it by up to κ(T))
            R = np.eye(n)
            if self.max_gain is None:
                mb, w = self.m_bound, self.m_weight * d.input_scale
                kind = "nonstrict" if self.m_given else "normalization"
                if self.m_given:
                    R = d["I_X"]
            else:
                mb, w, kind = self.max_gain, d.input_scale, "nonstrict"
                R = d["I_X"]
            for j, Mj in enumerate(Ms):
                F = -norm_bound(Mj, mb, w, R)
                prog.add(f"M bound M{j}", F, kind, "‖M_j‖₂ ≤ m_bound")

    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        if self.K is not None:
            return {"K": np.array(self.K)}
        X = values["X"]
        return {"K": np.stack([np.linalg.solve(X.T, values[f"M{j}"].T).T
                               for j in range(d.r)])}

    def check_values(self, values: Any, outputs: Any) -> dict[str, np.ndarray]:
        out = {**values, "X": values["X"], "tau": values["tau"]}  # (+ a relaxation's slack)
        if self.K is None:
            K = outputs["K"]
            for j in range(K.shape[0]):
                out[f"M{j}"] = K[j] @ values["X"]
        return out

    def description(self) -> str:
        return (f"{self.name} at γ = {self.gamma:.6g}: X ≻ 0 and the bounded real lemma "
                f"Σ w Υ_ij ≺ 0 ({self.conditions} conditions, {len(self.combos)} combinations) "
                f"for the {'discrete' if self.d.model.is_discrete else 'continuous'} TS closed "
                "loop; Υ is affine in the closed-loop data, so the blended inequality holds for "
                "every membership")

    def extra(self) -> dict[str, Any]:
        return {"gamma": self.gamma}

    @property
    def scalable(self) -> bool:  # type: ignore[override]
        """``‖K_j‖ ≤ k̄`` via ``X ⪰ I`` is stated in the original coordinates."""
        return self.max_gain is None

    def scaling_hint(self, d: StateData) -> np.ndarray | None:
        K = d.get("K")
        if K is None:
            return None
        return lyapunov_hint(d.A[0] + d.B[0] @ K[0], d.is_discrete)


class HinfAnalysisProblem(HinfProblem):
    """The bounded real lemma of the PDC loop with given gains ``K`` (role "C")."""

    name = "hinf_analysis"


def _gamma_of(problem: HinfProblem, values: dict[str, np.ndarray]) -> float:
    """Smallest γ for which the H∞ LMIs hold at these decision matrices (Schur complement)."""
    p0, p1 = LMIProgram(), LMIProgram()
    d = problem.data()
    problem.at(0.0).build(p0, d)
    problem.at(1.0).build(p1, d)
    y = p0.vector(values)
    best = 0.0
    for l0, l1 in zip(p0.lmis, p1.lmis, strict=True):
        if not l0.name.startswith("hinf"):
            continue
        F0, F1 = l0.expr.value(y), l1.expr.value(y)
        E = F0 - F1  # W · diag(selector of the γ-blocks)
        dg = np.diag(E)
        if not np.any(dg > 0):  # no γ in it (a relaxation's own LMI, e.g. Liu–Zhang's 𝕏 ≺ 0);
            continue            # unchanged by γ, and the tightened answer is re-checked whole
        b = dg > 0.5 * dg.max()
        a = ~b
        W = float(dg[b].mean())
        Faa, Fab, Fbb = F0[np.ix_(a, a)], F0[np.ix_(a, b)], F0[np.ix_(b, b)]
        if np.linalg.eigvalsh(Faa)[-1] >= 0:
            return np.inf
        S = Fbb - Fab.T @ np.linalg.solve(Faa, Fab)
        best = max(best, float(np.linalg.eigvalsh(0.5 * (S + S.T))[-1]) / W)
    return best


# ----------------------------------------------------------------------------- result
@dataclass(frozen=True, repr=False)
class HinfDesign(CertificateFields):
    """Result of [hinf_analysis][tstoolbox.hinf_analysis] / [hinf_synthesis][tstoolbox.hinf_synthesis].

    Attributes
    ----------
    gamma : float
        Certified L2-gain bound: ``‖z‖₂ ≤ γ ‖w‖₂`` from ``x(0) = 0`` for every (also
        time-varying) membership; ``nan`` when none was certified.
    gamma_lower : float
        Lower end of the bracket (see ``lower_proved``).
    lower_proved : bool
        True when no γ below ``gamma_lower`` can be certified by these conditions (necessary
        frozen-vertex bound and Farkas certificates); False when an inaccurate solve moved it.
    status : str
        "feasible" when ``gamma`` is certified, else the last solve's verdict.
    certificate : Certificate
        Of the certifying γ (its LMIs re-checked at ``gamma``), or of the last solve.
    K : array (r, m, n) or None
        The gains (given, or ``K_j = M_j X⁻¹``).
    X, P : arrays or None
        ``P = X⁻¹``: ``V = xᵀ P x`` is the storage function.
    frozen_norms : array
        H∞ norms of the frozen closed loops at the vertices and pair mid-points.
    conditions : str
        "diagonal", "pairwise", "tuan", "polya" or "all-terms".
    region : Region or None
        Pole region imposed on the same X, if any.
    bracket : BisectionResult or None
        The γ search (None when γ was given).
    where : str
        Where the certificate holds (the model's validity region).
    """

    gamma: float
    gamma_lower: float
    lower_proved: bool
    status: str
    certificate: Certificate
    K: np.ndarray | None
    X: np.ndarray | None
    P: np.ndarray | None
    frozen_norms: np.ndarray
    conditions: str
    region: Region | None
    bracket: BisectionResult | None
    where: str
    problem: str
    total_time: float

    def _summary_lines(self) -> list[str]:
        """Verdict, γ with its bracket, the frozen-vertex norms and where it holds.

        Examples
        --------
        >>> import numpy as np
        >>> from tstoolbox import TSModel, hinf_analysis
        >>> m = TSModel.from_vertices([[[-1.0]], [[-2.0]]], [[1.0]])
        >>> print(hinf_analysis(m, np.zeros((2, 1, 1)), Bw=[[1.0]], Cz=[[1.0]]).summary())
        ... # doctest: +ELLIPSIS
        hinf_analysis: FEASIBLE, γ = 1.00... (L2 gain ‖z‖₂ ≤ γ‖w‖₂ from x(0) = 0, ...
        ...
        """
        lines = [f"{self.problem}: {self.status.upper()}, γ = {self.gamma:.6g} (L2 gain "
                 f"‖z‖₂ ≤ γ‖w‖₂ from x(0) = 0, every membership; {self.conditions} conditions"
                 f"{'' if self.region is None else f', region {self.region!r}'})"]
        if self.bracket is not None:
            lines.append(self.bracket.describe("γ"))
        if np.all(np.isnan(self.frozen_norms)):
            pass
        elif np.all(np.isfinite(self.frozen_norms)):
            lines.append(f"frozen closed loops: largest H∞ norm {self.frozen_norms.max():.6g} "
                         f"(a lower bound of any certified γ)")
        else:
            lines.append("some frozen closed loop is unstable: no finite γ exists")
        lines.append(self.where)
        lines.append(self.certificate.summary())
        return lines

    def _repr_body(self) -> str:
        return (f"problem={self.problem!r}, status={self.status!r}, "
                f"gamma={self.gamma:.6g}, gamma_lower={self.gamma_lower:.6g}, "
                f"conditions={self.conditions!r}")

    def _margin_applies(self) -> bool:
        return self.bracket is None  # a bisected γ is tightened until it just holds

    def _unproved(self) -> list[str]:
        if self.bracket is None or self.lower_proved or not math.isfinite(self.gamma):
            return []
        return [f"the lower end γ ≥ {self.gamma_lower:.6g} of the bracket is NOT proved (an "
                "\"inaccurate\" solve moved it): a smaller γ may be certifiable — bound the "
                "gains with max_gain= (a bounded problem is one the solver settles) "
                "or try another solver (solver=)."]


# ----------------------------------------------------------------------------- front ends
def _run(problem: HinfProblem, opts: SolveOptions, t0: float, gamma: float | None,
         gamma_rtol: float, max_solves: int, lower: float, lower_reason: str,
         start: float) -> tuple[float, Certificate, BisectionResult | None]:
    """γ by the engine's certified routine ([optimize][tstoolbox.lmi.engine.optimize.optimize])."""
    problem.gamma_bound = (lower, lower_reason, start)
    opt = optimize(problem, opts, rtol=gamma_rtol, max_solves=max_solves, value=gamma,
                   t_start=t0)
    return opt.value, opt.certificate, opt.bracket


def _common(func: Any, model: Any, Bw: Any, Cz: Any, Dzu: Any, Dzw: Any, region: Any,
            relaxation: Any, gamma: Any, gamma_rtol: Any, max_solves: Any, options: Any,
            solve_options: dict[str, Any]) -> tuple[_Data, SolveOptions, Region | None,
                                                    float | None, float, int]:
    opts = merge_options(func, options, solve_options)
    model = check_model(model)
    d = _data(model, Bw, Cz, Dzu, Dzw)
    get_relaxation(relaxation)
    reg = None if region is None else as_region(region, model.is_discrete)
    g = None if gamma is None else as_positive_scalar(gamma, "gamma")
    rt = as_positive_scalar(gamma_rtol, "gamma_rtol")
    if not isinstance(max_solves, int) or isinstance(max_solves, bool) or max_solves < 1:
        raise InvalidInputError(f"max_solves must be an int >= 1; received {max_solves!r}.")
    return d, opts, reg, g, rt, max_solves


def _start(d: _Data, lower: float) -> float:
    if np.isfinite(lower) and lower > 0:
        return 1.5 * lower
    A = np.linalg.norm(d.model.A, 2, axis=(1, 2)).max()
    bw = np.linalg.norm(d.Bw, 2, axis=(1, 2)).max()
    cz = np.linalg.norm(d.Cz, 2, axis=(1, 2)).max()
    dz = np.linalg.norm(d.Dzw, 2, axis=(1, 2)).max()
    s = bw * cz / max(A, 1e-300) + dz
    return float(s) if s > 0 else 1.0


def _finish(problem: HinfProblem, gamma: float, cert: Certificate, res: BisectionResult | None,
            lower: float, frozen: np.ndarray, t0: float) -> HinfDesign:
    feasible = np.isfinite(gamma)
    K = None if cert.K is None else np.asarray(cert.K)
    X = None
    P = None
    if feasible and cert.X is not None:
        X = np.asarray(cert.X) / float(np.asarray(cert.variables["tau"]).ravel()[0])
        X.setflags(write=False)
        P = np.linalg.inv(X)
        P = 0.5 * (P + P.T)
        P.setflags(write=False)
    g_lower = res.lower if res is not None else lower
    proved = res.other_proved if res is not None else True
    return HinfDesign(
        gamma=float(gamma), gamma_lower=float(g_lower), lower_proved=bool(proved),
        status="feasible" if feasible else cert.status, certificate=cert,
        K=K if (feasible or problem.K is not None) else None, X=X, P=P,
        frozen_norms=frozen, conditions=problem.conditions, region=problem.region, bracket=res,
        where=validity_note(problem.d.model, problem.combos), problem=problem.name,
        total_time=time.perf_counter() - t0,
    )


@front_end
def hinf_analysis(
    model: TSModel,
    K: Any,
    *,
    Bw: Any,
    Cz: Any,
    Dzu: Any = None,
    Dzw: Any = None,
    region: Region | None = None,
    relaxation: Any = "tanaka-wang",
    gamma: float | None = None,
    gamma_rtol: float = 1e-3,
    max_solves: int = 30,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> HinfDesign:
    """Certified L2 gain of the PDC closed loop with given gains (bounded real lemma).

    Conditions (module docstring): a common ``X ≻ 0`` with ``Σ w Υ_ij ≺ 0`` for every
    combination of the relaxation, ``Υ_ij`` the bounded real lemma of the vertex pair
    ``(A_i + B_i K_j, Bw_i, Cz_i + Dzu_i K_j, Dzw_i)``. The smallest γ is found by certified
    bisection (``gamma_rtol``); the lower end of the bracket starts at the largest frozen-loop
    H∞ norm. For one vertex the result is the H∞ norm of the closed loop (to ``gamma_rtol``).

    Parameters
    ----------
    model : TSModel
        Continuous or discrete.
    K : array (r, m, n)
        PDC gains, ``u = Σ_j h_j K_j x``.
    Bw : array (n, nw) or (r, n, nw)
        Disturbance input matrix (common or per vertex).
    Cz : array (nz, n) or (r, nz, n)
        Performance output matrix.
    Dzu, Dzw : arrays (nz, m) / (nz, nw), common or per vertex, optional
        Feedthroughs (default zero).
    region : Region, optional
        A pole region imposed with the same X.
    relaxation : {"tanaka-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
        Used when the B_i or Dzu_i differ (else the r diagonal conditions are exact).
    gamma : float, optional
        Check this γ only (no bisection).
    gamma_rtol : float
        Relative width of the final bracket.
    max_solves : int
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields (``solver=``, ``margin=``,
        ``scaling=`` …); anything else is refused.

    Returns
    -------
    HinfDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, hinf_analysis
    >>> m = TSModel.from_vertices([[[0.0, 1.0], [-2.0, -1.0]]], [[0.0], [1.0]])
    >>> res = hinf_analysis(m, np.zeros((1, 1, 2)), Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0]])
    >>> res.status, round(res.gamma, 3)        # ‖1/(s² + s + 2)‖∞ = 2/√7 = 0.7559
    ('feasible', 0.756)
    """
    t0 = time.perf_counter()
    d, opts, reg, g0, rt, ms = _common(hinf_analysis, model, Bw, Cz, Dzu, Dzw, region,
                                       relaxation, gamma, gamma_rtol, max_solves, options,
                                       solve_options)
    Kc = check_gains(d.model, K)
    # the one exact rule (issue 30): a pair is implied iff (B_i − B_j)(K_i − K_j) = 0 and
    # (Dzu_i − Dzu_j)(K_i − K_j) = 0 exactly
    combos, cond = combos_for(get_relaxation(relaxation), d.model.n_vertices,
                              [d.model.B, d.Dzu], Kc, model=d.model)
    problem = HinfAnalysisProblem(d, Kc, combos, cond, reg, None, 1.0)
    frozen = frozen_hinf_norms(d.model, Kc, Bw=d.Bw, Cz=d.Cz, Dzu=d.Dzu, Dzw=d.Dzw)
    lower = float(frozen.max()) * (1 - 1e-5)  # control.norm is accurate to 1e-6 relative
    reason = "largest H∞ norm of the frozen closed loops (vertices and pair mid-points)"
    if not np.isfinite(lower):
        lower, reason = 0.0, "trivial (a frozen closed loop is unstable: expect no certificate)"
    g, cert, res = _run(problem, opts, t0, g0, rt, ms, lower, reason, _start(d, lower))
    return _finish(problem, g, cert, res, lower, frozen, t0)


@front_end
def hinf_synthesis(
    model: TSModel,
    *,
    Bw: Any,
    Cz: Any,
    Dzu: Any = None,
    Dzw: Any = None,
    region: Region | None = None,
    relaxation: Any = "tanaka-wang",
    gamma: float | None = None,
    gamma_rtol: float = 1e-3,
    max_solves: int = 30,
    max_gain: float | None = None,
    m_bound: float | None = None,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> HinfDesign:
    """PDC gains ``K_j = M_j X⁻¹`` minimizing the certified L2 gain γ (bounded real lemma).

    Conditions: ``X ≻ 0`` and ``Σ w Υ_ij ≺ 0`` per relaxation combination with ``Υ_ij`` the
    bounded real lemma block of ``(A_i X + B_i M_j, Bw_i, Cz_i X + Dzu_i M_j, Dzw_i)`` (module
    docstring), plus the region LMIs on the same X when ``region`` is given. Pairs with
    ``B_i = B_j`` and ``Dzu_i = Dzu_j`` are implied and dropped; with common B and Dzu only the
    r diagonal conditions remain. γ by certified bisection; the lower end of the bracket starts
    at ``max_i ‖Dzw_i‖`` (no stabilizing gain does better at a frozen vertex).

    Parameters
    ----------
    model : TSModel
    Bw, Cz, Dzu, Dzw
        As in [hinf_analysis][tstoolbox.hinf_analysis].
    region : Region, optional
        Pole region on the same X (e.g. ``HalfPlane(α)`` for a decay rate).
    relaxation : {"tanaka-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
    gamma : float, optional
        Design for this γ only (no bisection).
    gamma_rtol, max_solves
        As in [hinf_analysis][tstoolbox.hinf_analysis].
    max_gain : float, optional
        ``‖K_j‖₂ ≤ k̄`` through ``X ⪰ I`` and ``‖M_j‖₂ ≤ k̄`` (conservative, like
        [pdc_synthesis][tstoolbox.pdc_synthesis]'s). Without it the optimal γ is often approached
        with very large gains, whose closed loops are then hard to *analyse* with the required
        relative margin (the terms of ``(A_i + B_i K_j) X`` cancel).
    m_bound : float, optional
        ``‖M_j‖₂ ≤ m_bound`` with ``X ⪯ I``, part of the problem (checked, named by an
        "infeasible" that uses it). Default: a normalization ``1e3 · max(1, ‖A‖/‖B‖)`` in the
        model's canonical input units (`tstoolbox.lmi.blocks.bounds.default_bound`, as in
        [pdc_synthesis][tstoolbox.pdc_synthesis]); the conditions are homogeneous, so it
        bounds nothing but the solve.
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields (``solver=``, ``margin=``,
        ``scaling=`` …); anything else is refused.

    Returns
    -------
    HinfDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, hinf_synthesis
    >>> A = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
    >>> m = TSModel.from_vertices(A, [[0.0], [1.0]])
    >>> des = hinf_synthesis(m, Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0], [0.0, 0.0]],
    ...                      Dzu=[[0.0], [0.1]], gamma_rtol=1e-2)
    >>> des.status, des.K.shape, bool(des.gamma >= des.frozen_norms.max())
    ('feasible', (2, 1, 2), True)
    """
    t0 = time.perf_counter()
    d, opts, reg, g0, rt, ms = _common(hinf_synthesis, model, Bw, Cz, Dzu, Dzw, region,
                                       relaxation, gamma, gamma_rtol, max_solves, options,
                                       solve_options)
    model = d.model
    combos, cond = combos_for(get_relaxation(relaxation), model.n_vertices, [model.B, d.Dzu],
                              model=model)
    # the default bound in the model's canonical input units S₀ (`default_bound`, as
    # pdc_synthesis): ‖S₀⁻¹ M_j‖₂ ≤ 1e3 · max(1, ‖A‖/‖B S₀‖) under X ⪯ I
    mb, mw = default_bound(model, m_bound, "m_bound")
    kb = None if max_gain is None else as_positive_scalar(max_gain, "max_gain")
    problem = HinfProblem(d, None, combos, cond, reg, mb, 1.0, kb, m_weight=mw,
                          m_given=m_bound is not None)
    lower = float(np.linalg.norm(d.Dzw, 2, axis=(1, 2)).max())
    reason = "max_i ‖Dzw_i‖ (the frozen loop's norm at infinite frequency)"
    g, cert, res = _run(problem, opts, t0, g0, rt, ms, lower, reason, _start(d, lower))
    if np.isfinite(g) and cert.K is not None:
        frozen = frozen_hinf_norms(model, np.asarray(cert.K), Bw=d.Bw, Cz=d.Cz, Dzu=d.Dzu,
                                   Dzw=d.Dzw)
    else:
        frozen = np.full(1, np.nan)
    return _finish(problem, g, cert, res, lower, frozen, t0)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"HinfResult": ("HinfDesign", HinfDesign)})
