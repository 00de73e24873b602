"""Guaranteed-cost PDC: gains with a certified bound λ on the quadratic cost from ``x0``.

The plant ``x' = Σ_i h_i (A_i x + B_i u)`` (discrete ``x⁺ = …``) under the PDC law
``u = Σ_j h_j K_j x`` and the cost

    J = ∫₀^∞ (xᵀ Q x + uᵀ R u) dt        (discrete: Σ_{k ≥ 0})

with ``Q ⪰ 0`` and ``R ≻ 0`` (Tanaka & Wang 2001, ch. 4, "guaranteed cost / quadratic
performance"; Boyd, El Ghaoui, Feron & Balakrishnan 1994, §10.1 and §7.2.1).

**The bound.** Write ``z = [Q^{1/2} x; R^{1/2} u]``, so that ``zᵀz`` is the integrand. If
``V = xᵀ P x`` satisfies, for every membership and every ``x ≠ 0``,

    V' + zᵀz < 0        (discrete: V(x⁺) − V(x) + zᵀz < 0),

then ``V' < 0`` makes the closed loop asymptotically stable (``V → 0``) and integrating
(summing) gives ``J ≤ V(x0) − V(∞) = x0ᵀ P x0``. With the closed loop
``G_h = ΣΣ h_i h_j (A_i + B_i K_j)``, ``K_h = Σ h_j K_j``, the condition is
``G_hᵀ P + P G_h + Q + K_hᵀ R K_h ≺ 0``; the congruence by ``X = P⁻¹`` and ``M_j = K_j X``
(``M_h = K_h X``) gives ``G_h X + X G_hᵀ + X Q X + M_hᵀ R M_h ≺ 0`` and, by a Schur
complement (``Cq = Q^{1/2}``, ``Rh = R^{1/2}``),

    Υ_h = [[G_h X + X G_hᵀ,  X Cqᵀ,  M_hᵀ Rh],
           [Cq X,            −I,     0      ],
           [Rh M_h,          0,      −I     ]] ≺ 0,

discrete (Schur of ``G_hᵀ P G_h − P + Q + K_hᵀ R K_h ≺ 0``, congruence by X):

    Υ_h = [[−X,      X G_hᵀ,  X Cqᵀ,  M_hᵀ Rh],
           [G_h X,   −X,      0,      0      ],
           [Cq X,    0,       −I,     0      ],
           [Rh M_h,  0,       0,      −I     ]] ≺ 0.

This is the bounded real lemma with no disturbance, ``γ = 1`` and the performance output
``z = Cz x + Dzu u``, ``Cz = [Cq; 0]``, ``Dzu = [0; Rh]``
([bounded_real_lmi][tstoolbox.lmi.blocks.lemmas.bounded_real_lmi]). ``Υ_h`` is affine in
``(G_h X, M_h)``, and ``G_h X = ΣΣ h_i h_j (A_i X + B_i M_j)``, ``M_h = ΣΣ h_i h_j M_j`` (the
constant blocks are carried by ``ΣΣ h_i h_j = 1``): ``Υ_h = ΣΣ h_i h_j Υ_ij`` with ``Υ_ij``
the block of the pair ``(A_i X + B_i M_j, M_j)``, and every relaxation of
[tstoolbox.lmi.blocks.relaxations][] applies to the ``Υ_ij``.

**The cost bound as an LMI.** ``J ≤ x0ᵀ P x0 ≤ λ`` ⇔ ``[[λ, x0ᵀ], [x0, X]] ⪰ 0`` (Schur,
``X ≻ 0``). Without ``x0`` the bound is for every ``‖x0‖ ≤ 1``: ``λ_max(P) ≤ λ`` ⇔
``[[λ I, I], [I, X]] ⪰ 0`` (``J ≤ λ ‖x0‖²`` for every x0). λ is the objective (minimized, the
engine's [optimize][tstoolbox.lmi.engine.optimize.optimize]): a larger λ only relaxes the
last LMI, so feasibility is monotone; a feasible ``X`` certifies exactly
``λ_max(Z0ᵀ X⁻¹ Z0)`` (``Z0`` = x0 as a column, or ``I``). The necessary end of the bracket is
the frozen vertices' LQR cost: a constant membership ``h = e_i`` is admissible, and no gain
of ``(A_i, B_i)`` does better than ``x0ᵀ P_i x0``, ``P_i`` the stabilizing solution of the
algebraic Riccati equation (``scipy.linalg.solve_continuous_are`` / ``solve_discrete_are``).
For one vertex the optimum is that cost.

**Units.** States ``x = T x̃``: ``Cq → Cq T`` (role "C"), ``x0 → T⁻¹ x0`` (role "B"),
``X = T X̃ T``, ``M_j = M̃_j T``; ``Υ_ij = D Υ̃_ij D`` with ``D = diag(T, I, I)`` (discrete
``diag(T, T, I, I)``) and the λ-LMI is ``diag(1, T) [[λ, x̃0ᵀ], [x̃0, X̃]] diag(1, T)``.
Inputs ``u = S ũ``: ``B → B S``, ``R^{1/2} → R^{1/2} S`` (role "Du"), ``M_j = S M̃_j``: the
same blocks. Time (continuous, ``A, B → c A, c B``): the trajectories run ``c`` times faster,
so ``J → J / c``; at ``λ̃ = λ / c``, ``X̃ = c X`` and ``M̃_j = c M_j`` the block is
``Υ̃ = E Υ E`` with ``E = diag(c I, I, I)`` and the λ-LMI
``diag(c^{-1/2}, c^{1/2}) [[λ, x0ᵀ], [x0, X]] diag(c^{-1/2}, c^{1/2})`` — the laws
``X = T X̃ T / c``, ``M_j = S M̃_j T / c`` (a Liu–Zhang slack ``diag(T/c, I, I)`` on both sides,
a region's slack ``c⁻²``, its LMIs ``c²`` times themselves). All are congruences, so a scaled
solve is a solution of the original conditions (checked by the final check).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import scipy.linalg

from ..._validation import as_finite_array, as_positive_scalar
from ...errors import InvalidInputError
from ...model.regions import Region, as_region
from ...model.tsmodel import TSModel
from ..blocks.combine import add_relaxed, combos_for
from ..blocks.conditions import add_combination_lmis
from ..blocks.lemmas import bounded_real_lmi
from ..blocks.relaxations import Combination, get_relaxation
from ..engine.bisect import BisectionResult
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import front_end
from ..engine.inputs import check_model, x0_validity_guard
from ..engine.optimize import Objective, optimize
from ..engine.options import SolveOptions, merge_options
from ..engine.problem import Problem, StateData
from ..engine.program import LMIProgram, bmat
from ..engine.results import validity_note

__all__ = ["GuaranteedCostDesign", "GuaranteedCostProblem", "guaranteed_cost_synthesis"]


# --8<-- [start:problem]
class GuaranteedCostProblem(Problem):
    """PDC gains with ``J ≤ x0ᵀ P x0 ≤ λ`` (Tanaka & Wang 2001, ch. 4): ``Σ w Υ_ij ≺ 0`` and
    ``[[λ I, Z0ᵀ], [Z0, X]] ⪰ 0`` at a fixed λ (module docstring)."""

    name = "guaranteed_cost_synthesis"
    homogeneous = False  # the −I blocks fix the scale of X
    input_scalable = True
    time_scalable = True

    def __init__(self, model: TSModel, Cq: np.ndarray, Rh: np.ndarray, Z0: np.ndarray,
                 combos: list[Combination], conditions: str, region: Region | None,
                 lam: float = 1.0, lower: tuple[float, str] = (0.0, "λ ≥ 0")) -> None:
        self.model, self.Cq, self.Rh, self.Z0 = model, Cq, Rh, Z0
        self.combos, self.conditions, self.region = combos, conditions, region
        self.lam, self.lower = float(lam), lower
        self._data = StateData(model, Cq=(Cq, "C"), Rh=(Rh, "Du"), Z0=(Z0, "B"))

    def at(self, lam: float) -> GuaranteedCostProblem:
        """The same problem for another λ."""
        return GuaranteedCostProblem(self.model, self.Cq, self.Rh, self.Z0, self.combos,
                                     self.conditions, self.region, lam, self.lower)

    def data(self) -> StateData:
        return self._data
# --8<-- [end:problem]

# --8<-- [start:build]
    def build(self, prog: LMIProgram, d: StateData) -> None:
        n, m, r = d.n, d.m, d.r
        Cq, Rh, Z0 = d["Cq"], d["Rh"], d["Z0"]
        nq, k = Cq.shape[0], Z0.shape[1]
        c = d.region_scale  # the time scale (module docstring, "Units")
        X = prog.symmetric("X", n, role="state", time=-1)  # X = T X̃ T / c
        Ms = [prog.full(f"M{j}", m, n, role="input_state", time=-1) for j in range(r)]
        prog.add("X > 0", -X, "strict", "X ≻ 0")
        # z = [Cq x; Rh u]: the bounded real lemma at γ = 1 with no disturbance
        Cz = np.vstack([Cq, np.zeros((m, n))])
        Dzu = np.vstack([np.zeros((nq, m)), Rh])

        def ups(i: int, j: int) -> Any:
            return bounded_real_lmi(d.A[i] @ X + d.B[i] @ Ms[j], np.zeros((n, 0)),
                                    Cz @ X + Dzu @ Ms[j], np.zeros((nq + m, 0)), X, 1.0,
                                    d.is_discrete)

        add_relaxed(prog, "cost", self.combos, ups,
                    "Υ_ij = bounded real lemma of (A_i X + B_i M_j, z = [Q^½ x; R^½ u]) at γ = 1")
        if self.region is not None:
            add_combination_lmis(prog, self.region, X, self.combos, d.A, d.B, Ms=Ms,
                                 region_scale=c)
        prog.add("cost bound", -bmat([[self.lam / c * np.eye(k), Z0.T], [Z0, X]]), "nonstrict",
                 "[[λ I, Z0ᵀ], [Z0, X]] ⪰ 0  (x0ᵀ P x0 ≤ λ)")
# --8<-- [end:build]

# --8<-- [start:objective]
    def objective(self) -> Objective:
        """Minimize λ; a feasible X certifies ``λ_max(Z0ᵀ X⁻¹ Z0)``; the frozen vertices'
        LQR cost is necessary."""
        lower, reason = self.lower

        def certifies(values: Any, _out: Any) -> float:
            S = self.Z0.T @ np.linalg.solve(values["X"], self.Z0)
            return float(np.linalg.eigvalsh(0.5 * (S + S.T))[-1])

        return Objective("λ", "minimize", self.at, bound=lower, bound_reason=reason,
                         certifies=certifies, start=None if lower <= 0 else 1.5 * lower,
                         scale=max(lower, 1.0) if lower > 0 else 1.0)
# --8<-- [end:objective]

# --8<-- [start:readback]
    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        X = values["X"]
        return {"K": np.stack([np.linalg.solve(X.T, values[f"M{j}"].T).T for j in range(d.r)])}

    def check_values(self, values: Any, outputs: Any) -> dict[str, np.ndarray]:
        K = np.asarray(outputs["K"])  # M_j rebuilt from the gains the user receives
        return {**values, **{f"M{j}": K[j] @ values["X"] for j in range(K.shape[0])}}
# --8<-- [end:readback]

    def description(self) -> str:
        kind = "discrete" if self.model.is_discrete else "continuous"
        return (f"{self.name} at λ = {self.lam:.6g}: X ≻ 0, Σ w Υ_ij ≺ 0 ({self.conditions} "
                f"conditions, {len(self.combos)} combinations: V' + xᵀQx + uᵀRu < 0 for the "
                f"{kind} TS closed loop, every membership) and x0ᵀ X⁻¹ x0 ≤ λ, so J ≤ λ")

    def extra(self) -> dict[str, Any]:
        return {"cost_bound": self.lam}


@dataclass(frozen=True, repr=False)
class GuaranteedCostDesign(CertificateFields):
    """Result of [guaranteed_cost_synthesis][tstoolbox.lmi.problems.guaranteed_cost.guaranteed_cost_synthesis].

    Attributes
    ----------
    K : array (r, m, n) or None
        Vertex gains ``K_j = M_j X⁻¹`` (``u = Σ_j h_j K_j x``); None unless feasible.
    P, X : arrays or None
        ``P = X⁻¹``: ``J ≤ x0ᵀ P x0`` for every membership signal.
    cost_bound : float
        The certified λ: ``J ≤ λ`` from ``x0`` (``J ≤ λ ‖x0‖²`` for every x0 without one);
        ``nan`` when none was certified.
    cost_lower : float
        The other end of λ's bracket (see ``bracket``: proved or not).
    status : str
    certificate : Certificate
        Checked at ``cost_bound`` (or the last solve's).
    conditions : str
    region : Region or None
    bracket : BisectionResult or None
    where : str
        Where the bound holds (the model's validity region: the trajectory must stay there).
    total_time : float
    """

    K: np.ndarray | None
    P: np.ndarray | None
    X: np.ndarray | None
    cost_bound: float
    cost_lower: float
    status: str
    certificate: Certificate
    conditions: str
    region: Region | None
    bracket: BisectionResult | None
    where: str
    total_time: float

    _repr_fields: ClassVar[tuple[str, ...]] = ("status", "cost_bound", "conditions")

    def _unchecked(self) -> list[str]:
        """``J ≤ x0ᵀ P x0`` is a bound for the plant only while the trajectory stays where the
        TS model is the plant: V decreases, so it stays in ``{xᵀPx ≤ x0ᵀPx0}``; warned when
        that level set leaves the model's validity region (or no region is known)."""
        model, given = self.model, self.call_options or {}
        x0 = given.get("x0")
        if model is None or x0 is None or self.P is None:
            return []
        v = getattr(model, "validity", None)
        if v is None:
            return []  # fragility() already says that the validity region is not known
        z = np.asarray(x0, dtype=float).reshape(-1)
        c = float(z @ self.P @ z)
        room = v.max_level(self.P)
        if c <= room:
            return []
        return [f"the level set xᵀPx ≤ x0ᵀPx0 = {c:.4g} through x0 leaves the validity region "
                f"(the largest level inside it is {room:.4g}): nothing shows that the plant's "
                "trajectory stays where the TS model holds, so J ≤ λ is proved for the TS model "
                "only — start closer to 0 (a smaller x0) or build the model on a larger "
                "validity region."]

    def _margin_applies(self) -> bool:
        # the optimized value is tightened until it just holds: the margin says how close it
        # is to this X's limit, not how robust the loop is (Design._margin_applies)
        return self.bracket is None

    def _summary_lines(self) -> list[str]:
        """Verdict, λ with its bracket and where it holds."""
        lines = [f"guaranteed_cost_synthesis: {self.status.upper()}, J ≤ λ = "
                 f"{self.cost_bound:.6g} ({self.conditions} conditions"
                 f"{'' if self.region is None else f', region {self.region!r}'})"]
        if self.bracket is not None:
            lines.append(self.bracket.describe("λ"))
        lines += [self.where, self.certificate.summary()]
        return lines


def _weights(model: TSModel, Q: Any, R: Any, x0: Any) -> tuple[np.ndarray, ...]:
    """``Cq = Q^{1/2}``, ``Rh = R^{1/2}`` and ``Z0`` (x0 as a column, or I), checked."""
    n, m = model.n_states, model.n_inputs
    Q = as_finite_array(Q, "Q")
    R = as_finite_array(R, "R")
    if Q.shape != (n, n) or not np.allclose(Q, Q.T, rtol=1e-12, atol=0):
        raise InvalidInputError(f"Q must be a symmetric ({n}, {n}) matrix; received shape "
                                f"{Q.shape}.")
    if R.shape != (m, m) or not np.allclose(R, R.T, rtol=1e-12, atol=0):
        raise InvalidInputError(f"R must be a symmetric ({m}, {m}) matrix; received shape "
                                f"{R.shape}.")
    wq, Vq = np.linalg.eigh(0.5 * (Q + Q.T))
    wr, Vr = np.linalg.eigh(0.5 * (R + R.T))
    if wq[0] < -1e-12 * max(abs(wq[-1]), 1e-300):
        raise InvalidInputError(f"Q must be positive semidefinite; its smallest eigenvalue is "
                                f"{wq[0]:.3g}.")
    if not wr[0] > 0:
        raise InvalidInputError(f"R must be positive definite; its smallest eigenvalue is "
                                f"{wr[0]:.3g}.")
    Cq = np.sqrt(np.clip(wq, 0.0, None))[:, None] * Vq.T  # Cqᵀ Cq = Q
    Rh = (Vr * np.sqrt(wr)) @ Vr.T
    if x0 is None:
        Z0 = np.eye(n)
    else:
        z = as_finite_array(x0, "x0").reshape(-1)
        if z.shape != (n,) or not np.any(z):
            raise InvalidInputError(f"x0 must be a nonzero vector of {n} states; received "
                                    f"{np.asarray(x0).tolist()!r}.")
        # J ≤ x0ᵀ P x0 is a bound for the plant only from a state where the TS model is it
        x0_validity_guard(model, z, False)
        Z0 = z[:, None]
    return Q, R, Cq, Rh, Z0


def _lqr_lower(model: TSModel, Q: np.ndarray, R: np.ndarray, Z0: np.ndarray) -> tuple[float, str]:
    """``max_i λ_max(Z0ᵀ P_i Z0)``, P_i the stabilizing Riccati solution of vertex i (the cost
    of the best gain of one frozen vertex: necessary for every certified λ)."""
    best = 0.0
    for A, B in zip(model.A, model.B, strict=True):
        try:
            if model.is_discrete:
                P = scipy.linalg.solve_discrete_are(A, B, Q, R)
            else:
                P = scipy.linalg.solve_continuous_are(A, B, Q, R)
        except (np.linalg.LinAlgError, ValueError):
            return 0.0, "λ ≥ 0 (a vertex Riccati equation has no stabilizing solution)"
        if not np.all(np.isfinite(P)):
            return 0.0, "λ ≥ 0"
        S = Z0.T @ P @ Z0
        best = max(best, float(np.linalg.eigvalsh(0.5 * (S + S.T))[-1]))
    # the Riccati solvers are backward stable: a relative 1e-6 below covers their error
    return best * (1 - 1e-6), "the frozen vertices' optimal LQR cost (Riccati equations)"


@front_end
def guaranteed_cost_synthesis(
    model: TSModel,
    Q: Any,
    R: Any,
    *,
    x0: Any = None,
    relaxation: Any = "tanaka-wang",
    region: Region | None = None,
    rtol: float = 1e-4,
    max_solves: int = 40,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> GuaranteedCostDesign:
    """PDC gains minimizing a certified bound λ on ``J = ∫ xᵀQx + uᵀRu dt`` (discrete: Σ).

    Conditions (module docstring): ``X ≻ 0``, ``Σ w Υ_ij ≺ 0`` for every combination of the
    relaxation (``V' + xᵀQx + uᵀRu < 0`` along the TS closed loop, every membership) and
    ``[[λ, x0ᵀ], [x0, X]] ⪰ 0``; then ``J ≤ x0ᵀ P x0 ≤ λ`` for every membership signal while
    the premises stay in their bounds, with ``K_j = M_j X⁻¹``, ``P = X⁻¹``. λ is minimized by
    the engine's certified routine; its bracket starts at the frozen vertices' LQR cost.

    Parameters
    ----------
    model : TSModel
        Continuous or discrete.
    Q : array (n, n)
        State weight, symmetric positive semidefinite.
    R : array (m, m)
        Input weight, symmetric positive definite.
    x0 : array (n,), optional
        The initial state; without it the bound is ``J ≤ λ ‖x0‖²`` for every x0.
    relaxation : {"tanaka-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
    region : Region, optional
        A pole region imposed on the same X.
    rtol : float
        Relative width of λ's final bracket.
    max_solves : int
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

    Returns
    -------
    GuaranteedCostDesign

    Examples
    --------
    >>> import numpy as np, scipy.linalg
    >>> from tstoolbox import TSModel
    >>> A, B = np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]])
    >>> m = TSModel.from_vertices([A], [B])
    >>> des = guaranteed_cost_synthesis(m, np.eye(2), np.eye(1), x0=[1.0, 0.0])
    >>> lqr = scipy.linalg.solve_continuous_are(A, B, np.eye(2), np.eye(1))[0, 0]
    >>> des.status, bool(abs(des.cost_bound / lqr - 1) < 1e-3)
    ('feasible', True)
    """
    t0 = time.perf_counter()
    opts = merge_options(guaranteed_cost_synthesis, options, solve_options)
    model = check_model(model)
    Q, R, Cq, Rh, Z0 = _weights(model, Q, R, x0)
    relax = get_relaxation(relaxation)
    reg = None if region is None else as_region(region, model.is_discrete, closed_loop=True)
    rt = as_positive_scalar(rtol, "rtol")
    if not isinstance(max_solves, int) or isinstance(max_solves, bool) or max_solves < 1:
        raise InvalidInputError(f"max_solves must be an int >= 1; received {max_solves!r}.")
# --8<-- [start:solve]
    combos, cond = combos_for(relax, model.n_vertices, [model.B], model=model)
    problem = GuaranteedCostProblem(model, Cq, Rh, Z0, combos, cond, reg,
                                    lower=_lqr_lower(model, Q, R, Z0))
    opt = optimize(problem, opts, rtol=rt, max_solves=max_solves, t_start=t0)
# --8<-- [end:solve]
    cert = opt.certificate
    assert opt.bracket is not None
    feasible = opt.found
    K = X = P = None
    if feasible:
        K, X = np.asarray(cert.K), np.asarray(cert.X)
        P = np.linalg.inv(X)
        P = 0.5 * (P + P.T)
        for a in (K, X, P):
            a.setflags(write=False)
    return GuaranteedCostDesign(
        K=K, P=P, X=X, cost_bound=float(opt.value), cost_lower=float(opt.bracket.lower),
        status="feasible" if feasible else cert.status, certificate=cert, conditions=cond,
        region=reg, bracket=opt.bracket, where=validity_note(model, combos),
        total_time=time.perf_counter() - t0)


