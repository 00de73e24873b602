"""The sampled PDC loop: zero-order hold at ``Ts``, optional computation delay, certified.

**The loop.** The plant is the continuous TS model ``x' = Σ_i h_i(t) (A_i x + B_i u)`` (exact
in its validity region); the controller samples ``x_k = x(t_k)``, ``t_k = k Ts``, computes
``u_k = Σ_j h_j(t_k) K_j x_k`` and the plant receives it, held, from ``t_k + τ`` to
``t_{k+1} + τ`` (``τ ≥ 0`` the computation delay; ``τ = 0``: plain ZOH). Between samples the
memberships ``h(t)`` move with the state; nothing is assumed about how fast.

**The exact discrete part** (Åström & Wittenmark, *Computer-Controlled Systems*, §2.3; the
ZOH split of [discretize][tstoolbox.model.discretize.discretize] with ``input_delay=τ``): with
``τ = ℓ Ts + τ'``, ``0 ≤ τ' < Ts``, the plant sees ``u_old = u_{k−ℓ−1}`` on ``[t_k, t_k + τ')``
and ``u_new = u_{k−ℓ}`` after. For a *constant* membership ``e_i`` the state
``ξ_k = (x_k, u_{k−D}, …, u_{k−1})`` obeys exactly ``ξ_{k+1} = Ā_i ξ_k + B̄_i u_k`` (the
vertex matrices of ``discretize(model, Ts, input_delay=τ)``).

**The inter-sample variation, bounded** (this module; the exact-discretization-with-uncertainty
approach, cf. Hetel, Daafouz & Iung 2006, "Stabilization of arbitrary switched linear systems
with unknown time-varying delays", IEEE TAC 51(10), and Heemels et al. 2010 for NCS: a
polytope plus a norm-bounded remainder). Let ``z = (x, u_old, u_new)`` and
``Â_i(s) = [[A_i, B_i, 0], 0, 0]`` for ``s < τ'``, ``[[A_i, 0, B_i], 0, 0]`` after; the true
transition over one sample is the ordered exponential ``Ψ`` of ``Â(s) = Σ h_i(s) Â_i(s)``.
Write ``h̄ = (1/Ts) ∫ h(s) ds`` (in the simplex) and compare ``Ψ`` with the vertex model at
``h̄``, ``Σ_i h̄_i Ψ_i`` (``Ψ_i`` the transition of ``Â_i(s)``). With any centre
``Â_c(s)`` (the vertex mean), ``D_i = Â_i − Â_c``, ``c₀ = max_s ‖Â_c(s)‖₂``,
``δ = max_i ‖D_i‖₂`` (``= ‖[A_i − A_c, B_i − B_c]‖₂``), the Peano–Baker series gives:

* order 0 and the ``Â_c`` part of order 1 agree; the ``D`` part of order 1 differs only by
  ``[0, E, −E]`` with ``E = τ'(Ts − τ')/Ts · (B(h¹) − B(h²))`` (``h¹, h²`` the mean memberships
  on the two parts of the sample), so ``‖·‖ ≤ ε₁ = √2 τ'(Ts−τ')/Ts · max_ij ‖B_i − B_j‖₂``
  (zero without delay or with a common B);
* the terms of order ``k ≥ 2`` of both sides, less the ``Â_c``-only products (which agree),
  are at most ``(Ts^k/k!)((c₀+δ)^k − c₀^k)`` each, so in all
  ``ε₂ = 2 (e^{(c₀+δ) Ts} − e^{c₀ Ts} − δ Ts) = 2 ((e^{c₀Ts} − 1)(e^{δTs} − 1) + e^{δTs} − 1 − δTs)``.

So ``x_{k+1} = Σ_i h̄_i (Ā_i ξ_k + B̄_i u_k)|_x + w`` with ``‖w‖ ≤ ε ‖(x_k, u_old, u_new)‖``,
``ε = ε₁ + ε₂`` — zero when all vertices are equal (one vertex: the bound vanishes and the
condition below is *exact*), second order in ``Ts`` otherwise. The bound is computed in
balanced coordinates ``x = Dx x̃``, ``u = Du ũ`` (Osborne balancing of a pattern of the
model, `_balancing`: equivariant under changes of state, input and time units, so the verdict
does not depend on them), where it reads
``‖Dx⁻¹ w‖ ≤ ε ‖W (ξ_k, u_k)‖``, ``W = diag(Dx⁻¹, Du⁻¹, …)`` (``(u_old, u_new)`` are entries of
``(ξ_k, u_k)``); it is inflated by ``10⁻¹⁰`` relative for the rounding of its evaluation.

**The LMI** (S-procedure, lossless for one full block; Schur complements, congruence by
``X = P⁻¹``; ``h̄`` of the plant and ``h(t_k)`` of the controller are *different* memberships,
so every pair ``(i, j)`` is imposed, no relaxation): with ``G_ij = Ā_i + B̄_i K_j``,
``M_j = K_j X``, ``F = [Dx; 0]``, ``Cx = ε W_ξ``, ``Cu = ε Du⁻¹``,

    Υ_ij = [[−X,        0,     (G_ij X)ᵀ, (Cx X)ᵀ, (Cu M_j)ᵀ],
            [0,         −μ I,  μ Fᵀ,      0,       0        ],
            [G_ij X,    μ F,   −X,        0,       0        ],
            [Cx X,      0,     0,         −μ I,    0        ],
            [Cu M_j,    0,     0,         0,       −μ I     ]] ≺ 0   for all i, j,

linear in ``(X, M_j, μ)`` and homogeneous (``X ⪯ I`` without loss of generality). It is
``[G F]ᵀ P [G F] − diag(P, 0) + λ diag(ε² CᵀC, −I) ≺ 0`` (``λ = 1/μ``), i.e.
``V(ξ_{k+1}) < V(ξ_k)`` for ``V = ξᵀ P ξ`` and every ``w`` of the bound; it is affine in the
pair data, so ``Σ_ij h̄_i h_j(t_k) Υ_ij ≺ 0`` follows. ``ε = 0`` (one vertex): the rows of ``w``
are dropped and ``Υ = [[−X, (GX)ᵀ], [GX, −X]] ≺ 0`` ⇔ ``G`` Schur — the exact discretization's
verdict. Verification (``K`` given) fixes ``M_j = K_j X``; synthesis leaves ``M_j`` free,
``K_j = M_j X⁻¹``. With a delay the gains act on ``ξ`` (a given ``(r, m, n)`` gain on ``x``
is padded with zeros; a synthesis returns ``(r, m, n + D m)``: the controller keeps its last
``D`` inputs).

**Where it holds.** ``V(ξ_k)`` decreases at every sample while the state stays, between the
samples too, in the model's validity region (there the memberships are those of the plant).

Units: the data carry their roles (``F`` "B", ``Cx`` "C", ``Cu`` "Du", given gains "K"), so a
state or input scaling of the solve is a congruence ``diag(T, I, T, I, I)``; the sample time
and the model's time unit enter only through ``Ā_i, B̄_i`` and the dimensionless ``c₀ Ts``,
``δ Ts``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..._validation import as_positive_scalar
from ...errors import InvalidInputError
from ...model.discretize import delay_split, discretize
from ...model.regions import as_region
from ...model.tsmodel import TSModel
from ..blocks.bounds import default_bound, norm_bound
from ..engine.bisect import BisectionResult
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import front_end
from ..engine.inputs import check_model
from ..engine.optimize import Objective, optimize
from ..engine.options import SolveOptions, merge_options
from ..engine.pipeline import solve_problem
from ..engine.problem import Problem, StateData
from ..engine.program import Aff, LMIProgram, bmat, kron
from ..engine.results import validity_note
from ..engine.scaling import lyapunov_hint, osborne

__all__ = ["IntersampleBound", "MaxSampleTime", "SampledDesign", "SampledProblem",
           "SampledSynthesisProblem",
           "intersample_bound", "max_sample_time", "sampled_pdc_synthesis", "verify_sampled"]

#: relative inflation of ε for the rounding of its evaluation (norms by SVD, exp, sums)
_ROUNDING = 1e-10


@dataclass(frozen=True)
class IntersampleBound:
    """The bound ``‖Dx⁻¹ w‖ ≤ ε ‖W (ξ_k, u_k)‖`` of the module docstring.

    Attributes
    ----------
    eps : float
        ``ε = ε₁ + ε₂`` (inflated by 1e-10 relative).
    eps_delay, eps_series : float
        ``ε₁`` (the delay's first-order term) and ``ε₂`` (the series remainder).
    dx, du : arrays (n,), (m,)
        The balancing ``x = diag(dx) x̃``, ``u = diag(du) ũ`` the norms are taken in.
    c0, delta : float
        ``‖[A_c, B_c]‖₂`` and ``max_i ‖[A_i − A_c, B_i − B_c]‖₂`` (balanced, 1/s).
    """

    eps: float
    eps_delay: float
    eps_series: float
    dx: np.ndarray
    du: np.ndarray
    c0: float
    delta: float


def _balancing(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """``(dx, du)``: Osborne balancing of the pattern ``[[Σ|A_i|, Σ|B_i|], [ω² Σ|B_i|ᵀ⁺, 0]]``
    (``Σ|B_i|ᵀ⁺`` the entrywise reciprocal, zero where B is: a gain times a time;
    ``ω = max_i ρ(A_i)`` a rate, ``1/Ts`` when 0). Equivariant under changes of state, input
    and time units, so ε — and the verdict — do not depend on them; the same for a given
    gain and a synthesis, so a synthesized gain verifies with the same bound."""
    n, m = A.shape[-1], B.shape[-1]
    Ab, Bb = np.abs(A).sum(axis=0), np.abs(B).sum(axis=0)
    w = max(float(np.abs(np.linalg.eigvals(A[i])).max()) for i in range(A.shape[0]))
    w = w if w > 0 and math.isfinite(w) else 1.0 / Ts
    Kb = np.where(Bb.T > 0, 1.0 / np.where(Bb.T > 0, Bb.T, 1.0), 0.0) * w**2
    M = np.block([[Ab, Bb], [Kb, np.zeros((m, m))]])
    d = osborne(M)
    d = d / math.exp(float(np.log(d[:n]).mean()))  # states of geometric mean 1: F ~ I
    return d[:n], d[n:]


def intersample_bound(model: TSModel, Ts: float, delay: float = 0.0) -> IntersampleBound:
    """The bound ε on the inter-sample membership variation (module docstring).

    Parameters
    ----------
    model : TSModel
        Continuous.
    Ts : float
        Sample time, seconds.
    delay : float
        Computation delay ``τ ≥ 0``, seconds.

    Returns
    -------
    IntersampleBound

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> one = TSModel.from_vertices([[[0.0, 1.0], [-1.0, 0.0]]], [[[0.0], [1.0]]])
    >>> intersample_bound(one, 0.1).eps          # one vertex: the discretization is exact
    0.0
    >>> two = TSModel.from_vertices([[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]]],
    ...                             [[[0.0], [1.0]]] * 2)
    >>> b1, b2 = intersample_bound(two, 0.01).eps, intersample_bound(two, 0.02).eps
    >>> bool(3.9 < b2 / b1 < 4.1)                # second order in Ts
    True
    """
    A, B = np.asarray(model.A, float), np.asarray(model.B, float)
    dx, du = _balancing(A, B, Ts)
    eps, e1, e2, c0, delta = _eps(A, B, dx, du, Ts, delay)
    return IntersampleBound(eps=float(eps), eps_delay=float(e1), eps_series=float(e2),
                            dx=dx, du=du, c0=c0, delta=delta)


def _eps(A: np.ndarray, B: np.ndarray, dx: np.ndarray, du: np.ndarray, Ts: float,
         delay: float) -> tuple[float, float, float, float, float]:
    """``(ε, ε₁, ε₂, c₀, δ)`` of the module docstring in the units ``x = Dx x̃``, ``u = Du ũ``
    (ε inflated by 1e-10 relative for rounding); ``inf`` when the exponential overflows."""
    At = A * dx[None, None, :] / dx[None, :, None]
    Bt = B / dx[None, :, None] * du[None, None, :]
    AB = np.concatenate([At, Bt], axis=2)
    ABc = AB.mean(axis=0)
    c0 = float(np.linalg.norm(ABc, 2))
    delta = float(np.linalg.norm(AB - ABc[None], 2, axis=(1, 2)).max())
    _, tau_f = delay_split(Ts, delay) if delay > 0 else (0, 0.0)
    dB = 0.0
    if tau_f > 0:
        r = Bt.shape[0]
        for i in range(r):
            for j in range(i + 1, r):
                dB = max(dB, float(np.linalg.norm(Bt[i] - Bt[j], 2)))
    e1 = math.sqrt(2.0) * tau_f * (Ts - tau_f) / Ts * dB
    dT, cT = delta * Ts, c0 * Ts
    try:
        e2 = max(2.0 * (math.expm1(cT) * math.expm1(dT) + (math.expm1(dT) - dT)), 0.0)
    except OverflowError:
        return math.inf, e1, math.inf, c0, delta
    return (e1 + e2) * (1.0 + _ROUNDING), e1, e2, c0, delta


def _check_continuous(model: Any) -> TSModel:
    model = check_model(model)
    if model.is_discrete:
        raise InvalidInputError(
            f"model must be the continuous TS model of the plant (the sampled loop is certified "
            f"against it); received a discrete model (dt = {model.dt}).")
    return model


def _sampled_gains(model: TSModel, K: Any, N: int) -> np.ndarray:
    """Given gains as (r, m, N): on the augmented state ξ; (r, m, n) on x are padded."""
    K = getattr(K, "K", K)
    if K is None:
        raise InvalidInputError("K is a design without gains (it was not feasible): nothing to "
                                "verify.")
    Ka = np.asarray(K, dtype=float)
    r, m, n = model.n_vertices, model.n_inputs, model.n_states
    if Ka.shape == (r, m, n) and N > n:
        Ka = np.concatenate([Ka, np.zeros((r, m, N - n))], axis=2)
    if Ka.shape != (r, m, N) or not np.all(np.isfinite(Ka)):
        raise InvalidInputError(
            f"K must be finite vertex gains of shape (r, m, n) = ({r}, {m}, {n})"
            + (f" or (r, m, n + D m) = ({r}, {m}, {N}) on the delayed state" if N > n else "")
            + f"; received shape {Ka.shape}.")
    return Ka


class SampledProblem(Problem):
    """The sampled PDC loop at ``Ts`` (delay ``τ``): ``Υ_ij ≺ 0`` for all pairs (module
    docstring); ``K`` given (verification) or ``None`` (synthesis)."""

    name = "verify_sampled"
    input_scalable = True
    time_scalable = False  # the discrete model: Ts is part of the data

    def __init__(self, model: TSModel, Ts: float, delay: float = 0.0, K: Any = None) -> None:
        self.model = model = _check_continuous(model)
        self.Ts = as_positive_scalar(Ts, "Ts")
        self.delay = as_positive_scalar(delay, "delay", allow_zero=True)
        self.discrete = discretize(model, self.Ts, input_delay=self.delay)
        n, m = model.n_states, model.n_inputs
        N = self.discrete.n_states
        self.synthesis = K is None
        self.K = None if K is None else _sampled_gains(model, K, N)
        self.bound = intersample_bound(model, self.Ts, self.delay)
        self.conditions = "all pairs (i, j)"
        self.region = as_region(None, True, closed_loop=True)  # the unit disk of V(ξ_k)
        eps, b = self.bound.eps, self.bound
        W = np.concatenate([1.0 / b.dx, np.tile(1.0 / b.du, (N - n) // m)])
        arrays: dict[str, tuple[Any, str | None]] = {
            "F": (np.vstack([np.diag(b.dx), np.zeros((N - n, n))]), "B"),
            "Cx": (eps * np.diag(W), "C"), "Cu": (eps * np.diag(1.0 / b.du), "Du")}
        if self.K is not None:
            arrays["K"] = (self.K, "K")
        self._data = StateData(self.discrete, **arrays)
        if self.synthesis:
            self.m_bound, self.m_weight = default_bound(self.discrete, None, "m_bound")

    def at(self, Ts: float) -> SampledProblem:
        """The same loop at another sample time."""
        return SampledProblem(self.model, Ts, self.delay, self.K)

    def data(self) -> StateData:
        return self._data

    def build(self, prog: LMIProgram, d: StateData) -> None:
        N, m, r = d.n, d.m, d.r
        nw = self.model.n_states
        X = prog.symmetric("X", N, role="state")
        prog.add("X > 0", -X, "strict", "X ≻ 0")
        prog.add("normalization X <= I", X - np.eye(N), "normalization", "X ⪯ I")
        prog.initial["X"] = 0.5 * np.eye(N)
        if self.synthesis:
            Ms: list[Aff] = [prog.full(f"M{j}", m, N, role="input_state") for j in range(r)]
            for j, Mj in enumerate(Ms):
                prog.add(f"M bound M{j}", -norm_bound(Mj, self.m_bound,
                                                      self.m_weight * d.input_scale, np.eye(N)),
                         "normalization", "‖S₀⁻¹ M_j‖₂ ≤ m_bound")
        else:
            Ms = [d["K"][j] @ X for j in range(r)]
        exact = self.bound.eps == 0.0
        mu = None if exact else prog.symmetric("mu", 1, role="scalar")
        F, Cx, Cu = d["F"], d["Cx"], d["Cu"]
        for i in range(r):
            for j in range(r):
                GX = d.A[i] @ X + d.B[i] @ Ms[j]
                if exact:
                    ups = bmat([[-X, GX.T], [GX, -X]])
                    formula = "[[−X, (G_ij X)ᵀ], [G_ij X, −X]] ≺ 0 (exact: one vertex)"
                else:
                    assert mu is not None
                    ups = bmat([
                        [-X, None, GX.T, (Cx @ X).T, (Cu @ Ms[j]).T],
                        [None, -kron(np.eye(nw), mu), kron(F.T, mu), None, None],
                        [GX, kron(F, mu), -X, None, None],
                        [Cx @ X, None, None, -kron(np.eye(N), mu), None],
                        [Cu @ Ms[j], None, None, None, -kron(np.eye(m), mu)]])
                    formula = "Υ_ij ≺ 0 (module docstring: S-procedure on ‖w‖ ≤ ε‖(ξ, u)‖)"
                prog.add(f"pair {i},{j}", ups, "strict", formula)

    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        if not self.synthesis:
            return {"K": np.array(self.K)}
        Xv = values["X"]
        return {"K": np.stack([np.linalg.solve(Xv.T, values[f"M{j}"].T).T for j in range(d.r)])}

    def check_values(self, values: Any, outputs: Any) -> dict[str, np.ndarray]:
        if not self.synthesis:
            return dict(values)
        K = outputs["K"]
        return {**values, **{f"M{j}": K[j] @ values["X"] for j in range(K.shape[0])}}

    def description(self) -> str:
        what = "gains designed" if self.synthesis else "given gains"
        return (f"sampled PDC loop ({what}) at Ts = {self.Ts:g} s, delay τ = {self.delay:g} s: "
                f"common X ≻ 0 with Υ_ij ≺ 0 for all {self.model.n_vertices ** 2} pairs (plant "
                f"membership averaged over the sample, controller's at the sample), the "
                f"inter-sample variation bounded by ε = {self.bound.eps:.4g} "
                f"(exact discretization of each vertex; tstoolbox.lmi.problems.sampled)")

    def scaling_hint(self, d: StateData) -> np.ndarray | None:
        if self.synthesis:
            return None
        return lyapunov_hint(d.A[0] + d.B[0] @ d["K"][0], True)

    def extra(self) -> dict[str, Any]:
        return {"Ts": self.Ts, "delay": self.delay, "eps": self.bound.eps}


class SampledSynthesisProblem(SampledProblem):
    """[SampledProblem][tstoolbox.lmi.problems.sampled.SampledProblem] with the gains free
    (``M_j`` decision matrices, ``K_j = M_j X⁻¹``)."""

    name = "sampled_pdc_synthesis"

    def __init__(self, model: TSModel, Ts: float, delay: float = 0.0) -> None:
        super().__init__(model, Ts, delay, None)


def _where(model: TSModel, Ts: float, delay: float) -> str:
    base = validity_note(model)
    return (f"Sampled loop at Ts = {Ts:g} s (zero-order hold, computation delay {delay:g} s): "
            "V(ξ_k) = ξ_kᵀ P ξ_k decreases at every sample for every membership variation "
            "between the samples, while the state stays (also between samples) in the region "
            "where the TS model is the plant. " + base)


@dataclass(frozen=True, repr=False)
class SampledDesign(CertificateFields):
    """Result of [verify_sampled][tstoolbox.lmi.problems.sampled.verify_sampled] and
    [sampled_pdc_synthesis][tstoolbox.lmi.problems.sampled.sampled_pdc_synthesis].

    Attributes
    ----------
    K : array (r, m, n) or (r, m, n + D m), or None
        The gains of ``u_k = Σ_j h_j(t_k) K_j ξ_k`` (``ξ = x`` without delay; with a delay the
        last ``D m`` columns act on the controller's last ``D`` inputs, oldest first); None
        when a synthesis is not feasible.
    status : str
        ``certificate.status``: "feasible" (certified at ``Ts``), "infeasible" (with its
        checked Farkas bound) or "inaccurate".
    certificate : Certificate
    X, P : arrays or None
        ``V(ξ) = ξᵀ P ξ``, ``P = X⁻¹``, on the (augmented) sampled state.
    Ts, delay : float
        The sample time and computation delay certified, seconds.
    eps : float
        The inter-sample bound ε (0: exact, one vertex).
    vertex_radius : float
        ``max_i ρ(Ā_i + B̄_i K_i)``: the exact discrete loops of the frozen vertices.
    where : str
        Where the certificate holds.
    """

    K: np.ndarray | None
    status: str
    certificate: Certificate
    X: np.ndarray | None
    P: np.ndarray | None
    Ts: float
    delay: float
    eps: float
    vertex_radius: float
    where: str

    _repr_fields: ClassVar[tuple[str, ...]] = ("status", "Ts", "delay", "eps")

    @property
    def sample_time(self) -> float:
        """``Ts``."""
        return self.Ts

    def certifies(self, Ts: float, delay: float = 0.0) -> bool:
        """Whether this is a feasible certificate of the sampled loop at ``Ts`` and ``delay``
        (equal to 1e-12 relative)."""
        return (self.status == "feasible" and abs(Ts - self.Ts) <= 1e-12 * self.Ts
                and abs(delay - self.delay) <= 1e-12 * max(self.Ts, 1e-300))

    def _summary_lines(self) -> list[str]:
        return [f"sampled loop at Ts = {self.Ts:.6g} s, delay {self.delay:.6g} s: "
                f"{self.status.upper()} (inter-sample bound ε = {self.eps:.4g}; exact frozen "
                f"vertex loops max ρ = {self.vertex_radius:.6g})", self.where,
                self.certificate.summary()]


def _design(sol: Any, problem: SampledProblem) -> SampledDesign:
    cert = sol.certificate
    feasible = cert.status == "feasible"
    K = problem.K if not problem.synthesis else (
        np.asarray(sol.outputs["K"]) if feasible else None)
    rad = math.nan
    if K is not None:
        dm = problem.discrete
        rad = float(max(np.abs(np.linalg.eigvals(dm.A[i] + dm.B[i] @ K[i])).max()
                        for i in range(dm.n_vertices)))
        K = np.array(K)
        K.setflags(write=False)
    return SampledDesign(K=K, status=cert.status, certificate=cert,
                         X=cert.X if feasible else None, P=cert.P if feasible else None,
                         Ts=problem.Ts, delay=problem.delay, eps=problem.bound.eps,
                         vertex_radius=rad, where=_where(problem.model, problem.Ts, problem.delay))


def _design_alone(model: Any, K: Any, Ts: Any, name: str) -> tuple[Any, Any, Any]:
    """``name(design, Ts)``: a design brings its model and gains (``Design.model``, ``.K``);
    the second positional argument is then the sample time."""
    if isinstance(model, TSModel) or not hasattr(model, "K"):
        return model, K, Ts
    own = getattr(model, "model", None)
    if own is None:
        raise InvalidInputError(
            f"{name}: this design does not carry its model (it was loaded from a file that could "
            f"not save the premise functions): pass {name}(model, design, ...).")
    if Ts is None and not hasattr(K, "K") and np.ndim(K) == 0:
        K, Ts = model, K  # name(design, Ts)
    elif K is None:
        K = model
    else:
        raise InvalidInputError(f"{name}(design, Ts): a design brings its gains; received K too.")
    return own, K, Ts


@front_end
def verify_sampled(
    model: TSModel | Any,
    K: Any = None,
    Ts: float | None = None,
    *,
    delay: float = 0.0,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> SampledDesign:
    """Certify continuous-time PDC gains run as a sampled controller (ZOH at ``Ts``).

    Conditions (module docstring): one ``X ≻ 0`` with ``Υ_ij ≺ 0`` for every pair of a plant
    vertex ``i`` (the memberships averaged over the sample) and a controller vertex ``j`` (the
    memberships at the sample), on the exact ZOH discretization of each vertex with the
    inter-sample variation bounded by ε. Feasible ⇒ ``V(ξ_k)`` decreases at every sample for
    every membership variation, while the state stays in the validity region. On a one-vertex
    (linear) model ε = 0 and the condition is exact: feasible iff the exact discrete closed
    loop is Schur (up to the certificate's margin rule). Infeasible: a checked Farkas bound
    proves that *these conditions* have no solution (not that the loop is unstable).

    Parameters
    ----------
    model : TSModel or design
        The continuous model the gains were designed for (the plant between the samples); or
        a design alone, ``verify_sampled(design, Ts)``: it brings its model and gains.
    K : array (r, m, n), (r, m, n + D m), or a design with a ``K`` attribute
        ``u_k = Σ_j h_j(x_k) K_j x_k``; a [PDCDesign][tstoolbox.PDCDesign] may be passed as is.
    Ts : float
        Sample time, seconds.
    delay : float
        Computation delay ``τ ≥ 0``, seconds (typically ``τ ≤ Ts``).
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

    Returns
    -------
    SampledDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> m = TSModel.from_vertices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    >>> K = [[[-1.0, -1.5]]]
    >>> verify_sampled(m, K, 0.1).status, verify_sampled(m, K, 2.0).status
    ('feasible', 'infeasible')
    """
    t0 = time.perf_counter()
    opts = merge_options(verify_sampled, options, solve_options)
    model, K, Ts = _design_alone(model, K, Ts, "verify_sampled")
    if Ts is None:
        raise InvalidInputError("verify_sampled needs the sample time Ts (seconds).")
    if getattr(K, "K", K) is None:
        raise InvalidInputError("K is a design without gains (it was not feasible): nothing to "
                                "verify.")
    problem = SampledProblem(model, Ts, delay, K)
    return _design(solve_problem(problem, opts, t_start=t0), problem)


@front_end
def sampled_pdc_synthesis(
    model: TSModel,
    Ts: float,
    *,
    delay: float = 0.0,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> SampledDesign:
    """Design PDC gains for the sampled controller (ZOH at ``Ts``, delay ``τ``), certified.

    The conditions of [verify_sampled][tstoolbox.lmi.problems.sampled.verify_sampled] with
    ``M_j = K_j X`` free (module docstring): ``K_j = M_j X⁻¹``. Also reached as
    ``pdc_synthesis(model, sample_time=Ts, delay=τ)``. With a delay the gains act on
    ``ξ_k = (x_k, u_{k−D}, …, u_{k−1})``: shape ``(r, m, n + D m)``.

    Parameters
    ----------
    model : TSModel
        Continuous.
    Ts : float
        Sample time, seconds.
    delay : float
        Computation delay ``τ ≥ 0``, seconds.
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

    Returns
    -------
    SampledDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> A = [[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]]]
    >>> m = TSModel.from_vertices(A, [[[0.0], [1.0]]] * 2)
    >>> des = sampled_pdc_synthesis(m, 0.05)
    >>> des.status, des.K.shape, des.certifies(0.05)
    ('feasible', (2, 1, 2), True)
    """
    t0 = time.perf_counter()
    opts = merge_options(sampled_pdc_synthesis, options, solve_options)
    problem = SampledSynthesisProblem(model, Ts, delay)
    return _design(solve_problem(problem, opts, t_start=t0), problem)


@dataclass(frozen=True, repr=False)
class MaxSampleTime(CertificateFields):
    """Result of [max_sample_time][tstoolbox.lmi.problems.sampled.max_sample_time].

    Attributes
    ----------
    Ts : float
        The largest sample time certified by the search (``nan`` when none); ``design`` is
        its certificate.
    Ts_upper : float
        The other end of the search: the conditions are infeasible at ``Ts_upper`` (``inf``
        when no sample time above ``Ts`` failed).
    upper_proved : bool
        Whether every step that moved ``Ts_upper`` was a checked Farkas certificate.
    design : SampledDesign or None
        [verify_sampled][tstoolbox.lmi.problems.sampled.verify_sampled]'s result at ``Ts``.
    certificate : Certificate
    bracket : BisectionResult
        The search, over the sampling rate ``1/Ts`` (minimized).
    delay : float
    status : str
    where : str
    """

    Ts: float
    Ts_upper: float
    upper_proved: bool
    design: SampledDesign | None
    certificate: Certificate
    bracket: BisectionResult
    delay: float
    status: str
    where: str

    _repr_fields: ClassVar[tuple[str, ...]] = ("status", "Ts", "delay")

    def _margin_applies(self) -> bool:
        # the optimized value is tightened until it just holds: the margin says how close it
        # is to this X's limit, not how robust the loop is (Design._margin_applies)
        return self.bracket is None

    def _summary_lines(self) -> list[str]:
        up = ("proved by checked Farkas certificates" if self.upper_proved
              else "NOT proved (an inaccurate step moved it)")
        return [f"max_sample_time: {self.status.upper()}, Ts = {self.Ts:.6g} s certified "
                f"(delay {self.delay:g} s); the conditions fail at Ts = {self.Ts_upper:.6g} s "
                f"({up}); {self.bracket.n_solves} solves"
                f"{'' if self.bracket.converged else ', tolerance NOT reached'}",
                "The conditions are not proven monotone in Ts: the upper end is infeasible at "
                "that very Ts (checked Farkas certificate), certificates below the certified "
                "one are not implied.", self.where, self.certificate.summary()]


@front_end
def max_sample_time(
    model: TSModel | Any,
    K: Any = None,
    *,
    delay: float = 0.0,
    start: float | None = None,
    rtol: float = 1e-2,
    max_solves: int = 24,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> MaxSampleTime:
    """The largest sample time at which [verify_sampled][tstoolbox.lmi.problems.sampled.verify_sampled]
    certifies the gains ``K``, by the engine's certified bisection.

    The certified end of the bracket is a sample time with a checked certificate; the other
    end moves only by checked Farkas certificates of the conditions at that sample time. The
    conditions are not proven monotone in ``Ts`` (sampled loops need not be): the result is
    the largest certified value the search found.

    Parameters
    ----------
    model : TSModel or design
        Continuous; or a design alone, ``max_sample_time(design)`` (its model and gains).
    K : array or design
        As in ``verify_sampled``.
    delay : float
        Computation delay, seconds (the same at every sample time; ``delay ≤ Ts`` is not
        required).
    start : float, optional
        First sample time tried (default ``0.1 / max_i ‖A_i + B_i K_i‖₂``).
    rtol : float
        Relative width of the final bracket.
    max_solves : int
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

    Returns
    -------
    MaxSampleTime

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> m = TSModel.from_vertices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    >>> res = max_sample_time(m, [[[-1.0, -1.5]]], rtol=1e-3)
    >>> res.status, bool(1.0 < res.Ts < 1.5), res.bracket.other_proved
    ('feasible', True, True)
    """
    t0 = time.perf_counter()
    opts = merge_options(max_sample_time, options, solve_options)
    model, K, _ = _design_alone(model, K, 0.0, "max_sample_time")
    model = _check_continuous(model)
    if getattr(K, "K", K) is None:
        raise InvalidInputError("K is a design without gains (it was not feasible).")
    tau = as_positive_scalar(delay, "delay", allow_zero=True)
    rt = as_positive_scalar(rtol, "rtol")
    if not isinstance(max_solves, int) or isinstance(max_solves, bool) or max_solves < 2:
        raise InvalidInputError(f"max_solves must be an int >= 2; received {max_solves!r}.")
    Kx = np.asarray(getattr(K, "K", K), dtype=float)
    if start is None:
        n = model.n_states
        try:
            fast = max(float(np.linalg.norm(model.A[i] + model.B[i] @ Kx[i][:, :n], 2))
                       for i in range(model.n_vertices))
        except (ValueError, IndexError):
            fast = 0.0
        s0 = 0.1 / fast if fast > 0 else 0.1
    else:
        s0 = as_positive_scalar(start, "start")
    base = SampledProblem(model, s0, tau, K)

    def at(rate: float) -> SampledProblem:
        return base.at(1.0 / rate)

    # searched as the sampling rate 1/Ts (minimized): the engine's expansion is geometric
    # for a positive start, and 1/Ts > 0 is the trivial necessary bound
    obj = Objective("1/Ts", "minimize", at, bound=0.0, bound_reason="1/Ts > 0",
                    start=1.0 / s0, scale=1.0 / s0, factor=2.0)
    opt = optimize(obj, opts, rtol=rt, max_solves=max_solves, t_start=t0)
    assert opt.bracket is not None
    br = opt.bracket
    design = _design(opt.solution, opt.problem) if opt.found else None
    Ts = 1.0 / float(opt.value) if opt.found else math.nan
    upper = 1.0 / br.lower if br.lower > 0 else math.inf
    return MaxSampleTime(Ts=Ts, Ts_upper=upper, upper_proved=bool(br.other_proved and br.lower > 0),
                         design=design, certificate=opt.certificate, bracket=br, delay=tau,
                         status="feasible" if opt.found else opt.certificate.status,
                         where=_where(model, Ts, tau))
