"""Descriptor PDC: gains for ``E(v) x' = A(h) x + B(h) u`` without inverting ``E``.

Taniguchi, Tanaka, Ohtake & Wang 2001 ("Fuzzy descriptor systems and nonlinear model following
control", IEEE TFS 9(4):525–538, the stabilization theorem of §III, written with the augmented
state) — the derivation below is ours and is what the code implements.

**Plant and law.** ``Σ_k v_k E_k x' = Σ_i h_i (A_i x + B_i u)`` (a
[TSDescriptorModel][tstoolbox.TSDescriptorModel]: ``E(v)`` proven nonsingular on the hull of the
``E_k``), under the descriptor PDC law scheduled on both membership sets,

    u = Σ_j Σ_k h_j v_k K_jk x = K(h, v) x.

**Augmented state.** With ``x* = (x, x')`` the closed loop is the singular system

    E* x*' = Ā x*,    E* = diag(I, 0),    Ā = [[0, I], [G, −E]],    G = A(h) + B(h) K(h, v),

whose first row is ``x' = x'`` and second ``0 = G x − E x'`` (the plant). Take
``V = xᵀ P₁ x``, ``P₁ ≻ 0``, and any ``P = [[P₁, 0], [P₃, P₄]]``: then ``Pᵀ E* = diag(P₁, 0)``
and ``x*ᵀ Pᵀ Ā x* = x*ᵀ Pᵀ E* x*' = xᵀ P₁ x'``, so

    V' = 2 xᵀ P₁ x' = x*ᵀ (Pᵀ Ā + Āᵀ P) x*.

If ``Pᵀ Ā + Āᵀ P ≺ 0`` for every ``(h, v)``, then ``V' < 0`` for ``x ≠ 0`` (``x* ≠ 0``), and on
the compact set of memberships ``V' ≤ −ε |x*|² ≤ −ε |x|²``: the origin is asymptotically
stable for every membership signal (while the premises stay in their bounds).

**LMIs.** ``P`` is nonsingular (below), and the congruence by ``X = P⁻¹ = [[X₁, 0], [X₃, X₄]]``
(``X₁ = P₁⁻¹``; ``Xᵀ Pᵀ = I``) turns the condition into ``Ā X + Xᵀ Āᵀ ≺ 0``. With
``M(h, v) = K(h, v) X₁``,

    Ā X = [[X₃, X₄], [A X₁ + B M − E X₃, −E X₄]],

    Υ = [[X₃ + X₃ᵀ,                 X₄ + (A X₁ + B M − E X₃)ᵀ],
         [A X₁ + B M − E X₃ + X₄ᵀ,  −E X₄ − X₄ᵀ Eᵀ          ]] ≺ 0.

Every term is affine in one of ``A(h) X₁``, ``B(h) M(h, v)`` or ``E(v)``, and
``B(h) M(h, v) = Σ_i Σ_j Σ_k h_i h_j v_k B_i M_jk``, so ``Υ = Σ_i Σ_j Σ_k h_i h_j v_k Υ_ijk``
with ``Υ_ijk`` the block of ``(A_i X₁ + B_i M_jk, E_k)`` (the constant parts carried by
``Σ h_i Σ h_j Σ v_k = 1``). For each ``k`` the double sum in ``h`` is relaxed by any relaxation
of `tstoolbox.lmi.blocks.relaxations` (Tanaka–Wang: ``Υ_iik ≺ 0``,
``Υ_ijk + Υ_jik ≺ 0``), and ``Σ_k v_k (·) ≺ 0`` follows. Conversely ``X₁ ≻ 0`` and the (2,2)
block ``E_k X₄ + X₄ᵀ E_kᵀ ≻ 0`` make ``X₄`` nonsingular, so ``X`` (block lower triangular) is
nonsingular and ``P = X⁻¹`` exists: the LMIs imply the Lyapunov condition. The gains are
``K_jk = M_jk X₁⁻¹`` and ``V = xᵀ X₁⁻¹ x``.

The standard-form PDC of the same plant would need ``E(v)⁻¹``, which is not a convex
combination of the ``E_k⁻¹``: the standard TS model of ``M(q)⁻¹ f`` needs premises for the
cofactors over ``det M`` (far more rules, docs/catalog.md "Descriptor models").

**The equation's own units.** The same plant is ``S E x' = S A x + S B u`` for any constant
nonsingular ``S``, and the conditions of the two are congruent: ``diag(I, S) Υ diag(I, Sᵀ)``
is the ``Υ`` of ``(S E_k, S A_i, S B_i)`` at ``X₄ Sᵀ``. The problem is posed with
``S = Ē⁻¹`` (``Ē`` the mean vertex, in the hull, so nonsingular by the model's proof; ``S = I``
if ``κ(D⁻¹ Ē D) > 10⁶``, ``D`` the diagonal balancing of ``Ē``): the verdict is then the same whatever units the equations are written
in (``E, A, B × c``, states ``T⁻¹ E T``), and ``E_k`` is near ``I``. The products ``S E_k``,
``S A_i``, ``S B_i`` are rounded: the plant they state differs from the model by a relative
``O(n ε κ(Ē)) ≤ 10⁻⁹``, two orders below the relative margin every strict LMI must keep
(10⁻⁷). The certificate (its ``X₄``) is for that form. Time units: the
decision matrices are ``X₃ = ρ Y₃``, ``X₄ = ρ Y₄`` with ``ρ`` a power of two near the rate
``max_i ‖Ē⁻¹ A_i‖`` (a change of variables), and the LMI stated is ``Υ / ρ ≺ 0``: every
block is then of the size of ``X₁`` whatever the time unit (``A, B × c``), and the margin the
strict LMIs share means the same for all of them.

**Decay rate.** ``V' + 2α V < 0`` is ``x*ᵀ (Pᵀ Ā + Āᵀ P + 2α diag(P₁, 0)) x* < 0``, and
``Xᵀ diag(P₁, 0) X = diag(X₁, 0)``: ``2α diag(X₁, 0)`` is added to every ``Υ_ijk``.

**Verification** (``K`` given: [verify_descriptor_pdc][tstoolbox.verify_descriptor_pdc]): the
same ``Υ_ijk`` with ``M_jk = K_jk X₁``, affine in ``(X₁, X₃, X₄)``.

**Units.** States ``x = T x̃`` (the equation premultiplied by ``T⁻¹``): ``E, A → T⁻¹ E T,
T⁻¹ A T`` (role "A"), ``B → T⁻¹ B``; with ``x* = diag(T, T) x̃*`` the augmented matrix is
``Ā = D Ā̃ D⁻¹`` (``D = I₂ ⊗ T``), and ``X₁, X₃, X₄ = T X̃ T``, ``M_jk = M̃_jk T`` give
``Υ = D Υ̃ D``: a congruence (the blocks' law ``(T, T)``). Inputs ``u = S ũ``: ``B → B S``,
``K → S⁻¹ K``, ``M_jk = S M̃_jk``, the same blocks (the bounds on ``M_jk`` are stated for the
original values). Time units are not used (``E`` does not scale with time).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..._validation import as_finite_array, as_positive_scalar
from ...errors import InvalidInputError
from ...model.descriptor import TSDescriptorModel
from ...model.tsmodel import TSModel
from ..blocks.bounds import default_bound, norm_bound
from ..blocks.combine import add_relaxed, combos_for
from ..blocks.descriptor import check_descriptor_model, plant_rate, premultiplier
from ..blocks.relaxations import Combination, get_relaxation
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import front_end
from ..engine.options import SolveOptions, merge_options
from ..engine.pipeline import Solution, solve_problem
from ..engine.problem import Problem, StateData
from ..engine.program import Aff, LMIProgram, bmat, with_law
from ..engine.scaling import lyapunov_hint

__all__ = ["DescriptorPDCDesign", "DescriptorPDCProblem", "VerifyDescriptorPDCProblem",
           "descriptor_pdc_synthesis", "verify_descriptor_pdc"]


# --8<-- [start:problem]
class DescriptorPDCProblem(Problem):
    """Descriptor PDC (Taniguchi, Tanaka, Ohtake & Wang 2001): ``X₁ ≻ 0`` and, for every
    ``k``, the relaxed double sum of ``Υ_ijk ≺ 0`` (module docstring); ``K`` given:
    verification."""

    name = "descriptor_pdc_synthesis"
    input_scalable = True  # B role "Bu", K role "K", M_jk = S M̃_jk T, bounds on original M

    def __init__(self, model: Any, relaxation: Any = "tanaka-wang", *, K: Any = None,
                 decay_rate: float | None = None, max_gain: float | None = None,
                 m_bound: float | None = None) -> None:
        model = check_descriptor_model(model)
        self.model = model
        r, re, n, m = model.n_vertices, model.n_e_vertices, model.n_states, model.n_inputs
        self.relaxation = get_relaxation(relaxation)
        if K is not None:
            K = as_finite_array(getattr(K, "K", K), "K")
            if K.shape != (r * re, m, n):
                raise InvalidInputError(
                    f"K must have shape (r·r_e, m, n) = ({r * re}, {m}, {n}) (gain j·r_e + k "
                    f"multiplies h_j v_k); received shape {K.shape}.")
        self.K = K
        self.alpha = 0.0 if decay_rate is None else as_positive_scalar(decay_rate, "decay_rate",
                                                                       allow_zero=True)
        self.max_gain = None if max_gain is None or K is not None else as_positive_scalar(
            max_gain, "max_gain")
        self.user_bounds = {} if self.max_gain is None else {
            "normalization X >= I": f"‖K_jk‖₂ ≤ {self.max_gain:g} through X₁ ⪰ I and "
                                    f"‖M_jk‖₂ ≤ {self.max_gain:g} (max_gain)",
            **{f"gain bound M{j}_{k}": f"‖M_jk‖₂ ≤ {self.max_gain:g} (max_gain)"
               for j in range(r) for k in range(re)}}
        # the pairs implied for every M_jk (synthesis) hold for M_jk = K_jk X₁ too
        self.combos: list[Combination]
        self.combos, self.conditions = combos_for(self.relaxation, r, [model.B],
                                                  model=model.rhs)
        self.region = None
        # the same plant written S E x' = S A x + S B u, S = Ē⁻¹: a congruence (module
        # docstring); X₃ = ρ Y₃, X₄ = ρ Y₄ (a change of variables) and Υ/ρ with ρ the plant's
        # rate make every block of Υ of one size whatever the time unit
        S = premultiplier(model)
        self.rate = plant_rate(model)
        arrays: dict[str, Any] = {"E": (S @ model.E, "A"), "I_X": (np.eye(n), "X")}
        if K is not None:
            arrays["K"] = (K, "K")
        self.m_bound, self.m_weight = default_bound(model.rhs, m_bound, "m_bound")
        self._data = StateData(model.rhs.replace(A=S @ model.A, B=S @ model.B), **arrays)

    def data(self) -> StateData:
        return self._data
# --8<-- [end:problem]

# --8<-- [start:build]
    def build(self, prog: LMIProgram, d: StateData) -> None:
        """``X₁ ≻ 0``, ``X₁ ⪯ I``, the relaxed ``Υ_ijk ≺ 0`` for every k and the bounds on
        ``M_jk``."""
        A, B, E = d.A, d.B, d["E"]
        r, n, m, re = A.shape[0], A.shape[1], B.shape[2], E.shape[0]
        X1 = prog.symmetric("X", n, role="state")
        X3 = self.rate * prog.full("Y3", n, n, role="state")
        X4 = self.rate * prog.full("Y4", n, n, role="state")
        if self.K is None:
            Ms = [[prog.full(f"M{j}_{k}", m, n, role="input_state") for k in range(re)]
                  for j in range(r)]
        else:
            Kd = d["K"].reshape(r, re, m, n)
            Ms = [[Kd[j, k] @ X1 for k in range(re)] for j in range(r)]
        I_X = d["I_X"]  # I in d's coordinates (role "X": T⁻² when scaled)
        prog.add("X > 0", -X1, "strict", "X₁ ≻ 0")
        if self.max_gain is None:
            prog.add("normalization X <= I", X1 - np.eye(n), "normalization", "X₁ ⪯ I")
        else:  # ‖K_jk‖ = ‖M_jk X₁⁻¹‖ ≤ ‖M_jk‖ ≤ k̄ (as pdc_synthesis's max_gain)
            prog.add("normalization X >= I", I_X - X1, "nonstrict", "X₁ ⪰ I")
            prog.add("X bound", X1 - 1e3 * float(np.max(np.diag(I_X))) * np.eye(n),
                     "normalization", "X₁ ⪯ 10³ max(T⁻²) I in the solved states")
        two_a = 2.0 * self.alpha
        for k in range(re):
            def ups(i: int, j: int, k: int = k) -> Aff:
                G = A[i] @ X1 + B[i] @ Ms[j][k] - E[k] @ X3
                F = bmat([[X3 + X3.T + two_a * X1, X4 + G.T],
                          [G + X4.T, -(E[k] @ X4) - (E[k] @ X4).T]])
                # Υ/ρ ≺ 0 (⇔ Υ ≺ 0): of the size of X₁ ≻ 0, whose margin is shared
                return with_law(F * (1.0 / self.rate), ("T", "T"))  # (I₂ ⊗ T) Υ̃ (I₂ ⊗ T)
            add_relaxed(prog, f"descriptor E{k}", self.combos, ups,
                        f"Υ_ij{k} = [[X₃ + X₃ᵀ, X₄ + (A_i X₁ + B_i M_j{k} − E_{k} X₃)ᵀ], "
                        f"[·, −E_{k} X₄ − X₄ᵀ E_{k}ᵀ]]")
        if self.K is None:
            w = self.m_weight * d.input_scale
            for j in range(r):
                for k in range(re):
                    if self.max_gain is None:
                        prog.add(f"M bound M{j}_{k}", -norm_bound(Ms[j][k], self.m_bound, w,
                                                                  I_X),
                                 "normalization", "‖M_jk‖₂ ≤ m_bound")
                    else:
                        prog.add(f"gain bound M{j}_{k}", -norm_bound(
                            Ms[j][k], self.max_gain, d.input_scale, I_X), "nonstrict",
                            "[[k̄ I, M_jk], [M_jkᵀ, k̄ I]] ⪰ 0")
        prog.initial["X"] = (2.0 * I_X) if self.max_gain is not None else 0.5 * np.eye(n)
# --8<-- [end:build]

    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        """``{"K": (r·r_e, m, n)}``: ``K_jk = M_jk X₁⁻¹`` at index ``j·r_e + k``."""
        if self.K is not None:
            return {"K": np.array(self.K)}
        X = values["X"]
        re = self.model.n_e_vertices
        return {"K": np.stack([np.linalg.solve(X.T, values[f"M{i // re}_{i % re}"].T).T
                               for i in range(d.r * re)])}

    def check_values(self, values: Any, outputs: Any) -> dict[str, np.ndarray]:
        if self.K is not None:
            return dict(values)
        re = self.model.n_e_vertices
        K = np.asarray(outputs["K"])  # M_jk rebuilt from the gains the user receives
        return {**values, **{f"M{i // re}_{i % re}": K[i] @ values["X"]
                             for i in range(K.shape[0])}}

    def description(self) -> str:
        what = "given gains K_jk" if self.K is not None else "gains K_jk = M_jk X₁⁻¹"
        return (f"descriptor PDC u = Σ_j Σ_k h_j v_k K_jk x ({what}; Taniguchi, Tanaka, Ohtake "
                f"& Wang 2001, augmented state x* = (x, x')): X₁ ≻ 0 and Σ w Υ_ijk ≺ 0 for "
                f"every k ({self.conditions} conditions, {len(self.combos)} combinations × "
                f"{self.model.n_e_vertices} E vertices): V = xᵀ X₁⁻¹ x decreases along "
                "E(v) x' = A(h) x + B(h) u for every membership")

    def extra(self) -> dict[str, Any]:
        return {"relaxation": self.relaxation.name, "rules": self.model.n_rules}

    def scaling_hint(self, d: StateData) -> np.ndarray | None:
        """With given gains, the Lyapunov matrix of the first vertex's closed loop
        ``x' = Ē⁻¹ (A_0 + B_0 K_0) x`` (as `verify_pdc`); without, the engine's Riccati hint."""
        if self.K is None:
            return None
        G = np.linalg.solve(d["E"].mean(axis=0), d.A[0] + d.B[0] @ d["K"][0])
        return lyapunov_hint(G, discrete=False)


class VerifyDescriptorPDCProblem(DescriptorPDCProblem):
    """The conditions of `DescriptorPDCProblem` at given gains ``K`` (``M_jk = K_jk X₁``)."""

    name = "verify_descriptor_pdc"


@dataclass(frozen=True, repr=False)
class DescriptorPDCDesign(CertificateFields):
    """Result of [descriptor_pdc_synthesis][tstoolbox.descriptor_pdc_synthesis] and
    [verify_descriptor_pdc][tstoolbox.verify_descriptor_pdc].

    Attributes
    ----------
    K : array (r·r_e, m, n) or None
        Gains ``K_jk`` at index ``j·r_e + k``: ``u = Σ_j Σ_k h_j v_k K_jk x``, the PDC law of
        ``model.law_model()`` (`PDCController`, `export_c_header` run it; see ``law_model``).
    X, P : arrays (n, n) or None
        ``X₁`` and ``P₁ = X₁⁻¹``: ``V = xᵀ P₁ x`` decreases along the descriptor closed loop.
    X3, X4 : arrays (n, n) or None
        The other blocks of the augmented ``X = [[X₁, 0], [X₃, X₄]]``.
    status : str
    certificate : Certificate
    relaxation : str
    conditions : str
    rules : (int, int)
        ``(r, r_e)``: the rules of the right-hand side and of ``E`` the design was made on.
    total_time : float
    """

    K: np.ndarray | None
    X: np.ndarray | None
    P: np.ndarray | None
    X3: np.ndarray | None
    X4: np.ndarray | None
    status: str
    certificate: Certificate
    relaxation: str
    conditions: str
    rules: tuple[int, int]
    total_time: float

    _repr_fields: ClassVar[tuple[str, ...]] = ("status", "relaxation", "conditions")

    @classmethod
    def from_solution(cls, sol: Solution, problem: DescriptorPDCProblem,
                      t0: float) -> DescriptorPDCDesign:
        """The design from a pipeline [Solution][tstoolbox.lmi.engine.pipeline.Solution]."""
        cert = sol.certificate
        K = X = P = X3 = X4 = None
        if cert.status == "feasible":
            K = np.array(sol.outputs["K"])
            X = np.array(sol.values["X"])
            X3, X4 = (problem.rate * np.array(sol.values[k]) for k in ("Y3", "Y4"))
            P = np.linalg.inv(X)
            P = 0.5 * (P + P.T)
            for a in (K, X, P, X3, X4):
                a.setflags(write=False)
        return cls(K=K, X=X, P=P, X3=X3, X4=X4, status=cert.status, certificate=cert,
                   relaxation=problem.relaxation.name, conditions=problem.conditions,
                   rules=(problem.model.n_vertices, problem.model.n_e_vertices),
                   total_time=time.perf_counter() - t0)

    @property
    def law_model(self) -> TSModel | None:
        """``model.law_model()``: the TS model on all premises whose PDC law with ``K`` is the
        descriptor law (``PDCController(design.law_model, design)``,
        ``export_c_header(design, path)``); None when the design does not know its model."""
        model = getattr(self, "model", None)
        return model.law_model() if isinstance(model, TSDescriptorModel) else None

    def _summary_lines(self) -> list[str]:
        r, re = self.rules
        return [f"{self.certificate.problem}: {self.status.upper()} ({self.conditions} "
                f"conditions, {r} + {re} descriptor rules)", self.certificate.summary()]


@front_end
def descriptor_pdc_synthesis(
    model: TSDescriptorModel,
    relaxation: Any = "tanaka-wang",
    *,
    decay_rate: float | None = None,
    max_gain: float | None = None,
    m_bound: float | None = None,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> DescriptorPDCDesign:
    """Descriptor PDC gains ``u = Σ_j Σ_k h_j v_k K_jk x`` for ``E(v) x' = A(h) x + B(h) u``.

    Conditions (module docstring; Taniguchi, Tanaka, Ohtake & Wang 2001 with the augmented
    state ``(x, x')``): ``X₁ ≻ 0`` and, for every vertex ``E_k``, the relaxed double sum of

        Υ_ijk = [[X₃ + X₃ᵀ, X₄ + (A_i X₁ + B_i M_jk − E_k X₃)ᵀ], [·, −E_k X₄ − X₄ᵀ E_kᵀ]] ≺ 0;

    then ``V = xᵀ X₁⁻¹ x`` decreases along every closed loop while the premises stay in their
    bounds, with ``K_jk = M_jk X₁⁻¹``. No ``E⁻¹`` is needed.

    Parameters
    ----------
    model : TSDescriptorModel
    relaxation : {"tanaka-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
        Of the double sum in ``h`` (for each ``E_k``).
    decay_rate : float, optional
        ``α ≥ 0``: ``V' ≤ −2α V`` (``2α diag(X₁, 0)`` added to every ``Υ_ijk``, module
        docstring).
    max_gain : float, optional
        ``‖K_jk‖₂ ≤ k̄`` through ``X₁ ⪰ I`` and ``‖M_jk‖₂ ≤ k̄`` (as in
        [pdc_synthesis][tstoolbox.pdc_synthesis]); an "infeasible" whose proof uses it names it.
    m_bound : float, optional
        Bound on ``‖M_jk‖₂`` (default: the toolbox's normalization, as in
        [pdc_synthesis][tstoolbox.pdc_synthesis]).
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

    Returns
    -------
    DescriptorPDCDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise, TSDescriptorModel
    >>> c = Premise("c", (0.5, 1.0), func=lambda x, e: np.cos(x[..., 0]))
    >>> E = [[[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 2.0]]]
    >>> m = TSDescriptorModel(E, [[[0.0, 1.0], [1.0, 0.0]]], [[0.0], [1.0]], e_premises=[c],
    ...                       validity=[(-1.0, 1.0), (-2.0, 2.0)])
    >>> d = descriptor_pdc_synthesis(m)
    >>> d.status, d.K.shape
    ('feasible', (2, 1, 2))
    """
    t0 = time.perf_counter()
    opts = merge_options(descriptor_pdc_synthesis, options, solve_options)
    problem = DescriptorPDCProblem(model, relaxation, decay_rate=decay_rate,
                                   max_gain=max_gain, m_bound=m_bound)
    return DescriptorPDCDesign.from_solution(solve_problem(problem, opts, t_start=t0), problem,
                                             t0)


@front_end
def verify_descriptor_pdc(
    model: TSDescriptorModel,
    K: Any,
    relaxation: Any = "tanaka-wang",
    *,
    decay_rate: float | None = None,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> DescriptorPDCDesign:
    """Certify given descriptor PDC gains: the conditions of
    [descriptor_pdc_synthesis][tstoolbox.descriptor_pdc_synthesis] with ``M_jk = K_jk X₁``
    (affine in ``X₁, X₃, X₄``). "infeasible" carries a checked Farkas proof that no quadratic
    ``V = xᵀ P₁ x`` of this form certifies these gains.

    Parameters
    ----------
    model : TSDescriptorModel
    K : array (r·r_e, m, n) or a DescriptorPDCDesign
        Gain ``j·r_e + k`` multiplies ``h_j v_k``.
    relaxation : str or Relaxation
    decay_rate : float, optional
        Certify ``V' ≤ −2α V`` as well.
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields.

    Returns
    -------
    DescriptorPDCDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise, TSDescriptorModel
    >>> c = Premise("c", (0.5, 1.0), func=lambda x, e: np.cos(x[..., 0]))
    >>> E = [[[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 2.0]]]
    >>> m = TSDescriptorModel(E, [[[0.0, 1.0], [1.0, 0.0]]], [[0.0], [1.0]], e_premises=[c],
    ...                       validity=[(-1.0, 1.0), (-2.0, 2.0)])
    >>> verify_descriptor_pdc(m, [[[-3.0, -3.0]], [[-5.0, -4.0]]]).status
    'feasible'
    >>> verify_descriptor_pdc(m, np.zeros((2, 1, 2))).status     # x1'' = x1: unstable
    'infeasible'
    """
    t0 = time.perf_counter()
    opts = merge_options(verify_descriptor_pdc, options, solve_options)
    if K is None:
        raise InvalidInputError("K is required: the gains to verify (shape (r·r_e, m, n)).")
    problem = VerifyDescriptorPDCProblem(model, relaxation, K=K, decay_rate=decay_rate)
    return DescriptorPDCDesign.from_solution(solve_problem(problem, opts, t_start=t0), problem,
                                             t0)
