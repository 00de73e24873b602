"""A TS observer with *estimated* premises: memberships of the estimate, Lipschitz constants proven.

**Theorem** (the Lipschitz approach of Ichalal, Marx, Ragot & Maquin, "State estimation of
Takagi–Sugeno systems with unmeasurable premise variables", IET Control Theory & Applications
4(5):897–908, 2010; here with the Lipschitz constants of the memberships *proven* over the
validity region and the mismatch kept in its rows and states). Plant, continuous time, on the
validity box ``𝔅`` where the sector model is exact:

    x' = Σ h_i(z(x)) (A_i x + B_i u),      y = C x       (C common).

Observer (the premises evaluated at the estimate, projected on the premises' box):

    x̂' = Σ h_i(ẑ) (A_i x̂ + B_i u + L_i (y − C x̂)),      ẑ = z(Π(x̂)),

``Π`` clipping each state a premise depends on to its interval of ``𝔅`` (the projection on
that box). The error ``e = x − x̂`` obeys

    e' = Σ_i h_i(ẑ) (A_i − L_i C) e + ω,      ω = (A(z) − A(ẑ)) x + (B(z) − B(ẑ)) u .

*Bound on ω.* ``A(z) = Σ h_i(z) A_i`` is affine in each premise (product of sector weights),
so telescoping premise by premise, ``A(z) − A(ẑ) = Σ_j (z_j − ẑ_j) Ā_j`` with ``Ā_j`` the
derivative in ``z_j`` at a mixed point of the premise box — a convex combination of the
differences ``D_jπ = (A_π¹ − A_π⁰)/(z̄_j − z_j)`` over the vertex pairs ``π`` that differ in
premise ``j`` only (likewise ``B``). With ``x̄_k = sup_𝔅 |x_k|`` and ``‖u‖₂ ≤ ū``:

    ‖Ā_j x + B̄_j u‖ ≤ n̄_j = max_π ( Σ_k ‖D^A_jπ[:, k]‖ x̄_k + ‖D^B_jπ‖ ū ).

``x`` and ``Π(x̂)`` lie in the (convex) box, so by the mean value theorem
``|z_j(x) − z_j(Π x̂)| ≤ Σ_k G_jk |x_k − Π(x̂)_k| ≤ Σ_k G_jk |e_k|`` with
``G_jk ≥ sup_𝔅 |∂z_j/∂x_k|`` (the projection on an interval that contains ``x_k`` does not
increase the distance to it). ``G`` is *proven*: an interval enclosure
(`tstoolbox.model.interval.enclose`) of each component of the symbolic gradient, where each
quotient function ``φ(v)`` of from_sympy (``sinc``, ``tanhc``, ``atanc``, ``exprel``) is
replaced by a symbol over its proven range and its derivative by a symbol over a proven range
(from ``φ(v) = ∫₀¹ g(sv) ds``: ``|sinc'| ≤ min(1/2, |v|/3)``, ``|tanhc'| ≤ min(2/(3√3), 2|v|/3)``,
``|atanc'| ≤ 9/(16√3)``, ``0 < exprel' ≤ max(1, e^v̄)/2``). Hence
``‖ω‖ ≤ Σ_k g_k |e_k|`` with ``g = Σ_j n̄_j G_j``, and by Cauchy–Schwarz

    ‖ω‖² ≤ (Σ_k g_k)(Σ_k g_k e_k²) = eᵀ W e,     W = (Σ g) diag(g),

and ``ω = E ω_R`` with ``E`` the columns of ``I`` of the rows where some ``D`` is non-zero.

*LMI.* ``V = eᵀ P e``. If there are ``P ≻ 0``, ``N_i`` and ``ε > 0`` with, for every vertex i,

    Ψ_i = [[He(P A_i − N_i C) + 2αP + εW,  P E], [Eᵀ P, −ε I]] ≺ 0,       L_i = P⁻¹ N_i,

then, for every ``(e, ω_R) ≠ 0``, ``V' + 2αV = Σ h_i(ẑ) (eᵀ He(P(A_i − L_i C)) e) + 2eᵀPEω_R
+ 2αV < ε(‖ω_R‖² − eᵀWe) ≤ 0`` (S-procedure): ``‖e(t)‖ ≤ √κ(P) e^{−αt} ‖e(0)‖`` for every
``e(0)``, **while the plant's state stays in the validity box and ‖u‖₂ ≤ ū**. ``Ψ_i`` is
homogeneous in ``(P, N, ε)``, so ``P ⪯ I`` normalizes without loss of generality. In scaled
states ``x = T x̃`` the conditions are congruent (``E → T⁻¹E``, ``W = Gwᵀ Gw`` with
``Gw → Gw T``).

Sufficient, not necessary: the bound on ``ω`` is a worst case over the box, so a large box or
steep memberships make it infeasible, which the result then says.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..._lazy import LazyModule
from ..._validation import as_positive_scalar
from ...errors import InvalidInputError
from ...model.regions import HalfPlane, Region
from ...model.tsmodel import TSModel, vertex_bits
from ..blocks.bounds import default_bound_value
from ..blocks.combine import measured_output_stack
from ..blocks.premises import validity_box
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import condition_number, front_end
from ..engine.inputs import check_model
from ..engine.options import SolveOptions, merge_options
from ..engine.pipeline import solve_problem
from ..engine.problem import Problem, StateData
from ..engine.program import Aff, LMIProgram, bmat, kron
from .pdc import pdc_synthesis

#: names of the piecewise functions (tstoolbox.model.piecewise), refused in a premise here
_PIECEWISE_NAMES = ("Piecewise", "Abs", "sign", "Heaviside", "Max", "Min")

if TYPE_CHECKING:
    import sympy as sp

    from ...model import interval
else:  # imported on first use (tstoolbox._lazy): only premises from sympy need them
    sp = LazyModule("sympy")
    interval = LazyModule("tstoolbox.model.interval")

__all__ = ["EstimatedJointProblem", "EstimatedObserverDesign", "EstimatedObserverProblem",
           "EstimatedOutputFeedbackDesign", "estimated_observer_synthesis",
           "estimated_output_feedback_synthesis", "premise_lipschitz"]


def _quotient_bounds(name: str, lo: float, hi: float) -> tuple[float, float] | None:
    """Proven range of ``φ'`` on ``v ∈ [lo, hi]`` for the quotient functions (module docstring)."""
    t = max(abs(lo), abs(hi))
    if name == "sinc":
        b = min(0.5, t / 3.0)
        return -b, b
    if name == "tanhc":
        b = min(2.0 / (3.0 * math.sqrt(3.0)), 2.0 * t / 3.0)
        return -b, b
    if name == "atanc":
        b = 9.0 / (16.0 * math.sqrt(3.0))
        return -b, b
    if name == "exprel":
        return 0.0, max(1.0, math.exp(hi)) / 2.0
    return None


def premise_lipschitz(model: TSModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Proven ``G_jk ≥ sup |∂z_j/∂x_k|`` over each premise's box, with that box.

    Returns ``(G, lo, hi)``: ``G`` (p, n); ``lo, hi`` (n,) the box of the states the premises
    depend on (``∓inf`` for the others). Refuses premises without a sympy expression (a
    ``SymbolicPremise`` of [from_sympy][tstoolbox.from_sympy]) or with exogenous signals.

    Examples
    --------
    >>> import sympy as sp
    >>> import tstoolbox as ts
    >>> x1, x2, u = sp.symbols("x1 x2 u")
    >>> m = ts.from_sympy([x2, -sp.sin(x1) + u], [x1, x2], [u], {x1: (-1, 1), x2: (-1, 1)})
    >>> G, lo, hi = premise_lipschitz(m)
    >>> G.round(3).tolist(), lo.tolist()          # |sinc'| ≤ min(1/2, 1/3) on |x1| ≤ 1
    ([[0.333, 0.0]], [-1.0, -inf])
    """
    if not model.premises:
        raise InvalidInputError("the model has no premises: its memberships are not functions "
                                "of the state, so there is nothing to estimate.")
    n = model.n_states
    G = np.zeros((len(model.premises), n))
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    for j, q in enumerate(model.premises):
        expr, states = getattr(q, "expr", None), tuple(getattr(q, "states", ()) or ())
        box = getattr(q, "box", None)
        if expr is None or len(states) != n or box is None:
            raise InvalidInputError(
                f"premises=\"estimated\" needs the premises' expressions to prove their Lipschitz "
                f"constants; premise {q.name!r} has none. Build the model with ts.from_sympy.")
        if getattr(q, "exogenous", ()):
            raise InvalidInputError(f"premise {q.name!r} depends on exogenous signals; the "
                                    "estimated-premise observer handles functions of the state.")
        expr = sp.sympify(expr)
        if any(type(a).__name__ in _PIECEWISE_NAMES for a in sp.preorder_traversal(expr)):
            # the derivative of a Piecewise is that of its branches: it says nothing about a
            # jump between them (sign(x) would get the Lipschitz constant 0)
            raise InvalidInputError(
                f"premise {q.name!r} = {expr} is piecewise: its Lipschitz constant, which "
                "premises=\"estimated\" needs, is not proven here (a jump between branches "
                "makes it infinite). Measure the states it depends on (add them to C, "
                "premises=\"measured\"), or smooth the term (tanh(v/eps) for sign(v)).")
        used = [k for k, s in enumerate(states) if s in expr.free_symbols]
        ibox: dict[Any, tuple[float, float]] = {}
        for k in used:
            a, b = (float(v) for v in box[states[k]])
            if not (np.isfinite(a) and np.isfinite(b)):
                raise InvalidInputError(f"premise {q.name!r} depends on {states[k]}, unbounded "
                                        "in the box: no Lipschitz constant.")
            ibox[states[k]] = (a, b)
            lo[k], hi[k] = a, b
        # φ(v) → s_k over its proven range, φ'(v) → w_k over the proven range of the derivative
        subs, extra, dargs = {}, {}, []
        quots = sorted({f for f in expr.atoms(sp.Function)
                        if type(f).__name__ in ("sinc", "tanhc", "atanc", "exprel")}, key=str)
        for k, f in enumerate(quots):
            arg = f.args[0]
            if arg.atoms(sp.Function):
                raise InvalidInputError(f"premise {q.name!r}: nested function {f}; no proven "
                                        "Lipschitz constant here.")
            s, w = sp.Dummy(f"s{k}"), sp.Dummy(f"w{k}")
            rv, ra = interval.enclose(f, ibox), interval.enclose(arg, ibox)
            wb = _quotient_bounds(type(f).__name__, ra.lo, ra.hi)
            assert wb is not None
            subs[f] = s
            extra[s], extra[w] = (rv.lo, rv.hi), wb
            dargs.append((s, w, arg))
        zs = expr.xreplace(subs)
        if zs.atoms(sp.Derivative):
            raise InvalidInputError(f"premise {q.name!r}: {expr} is not differentiable here.")
        for k in used:
            x = states[k]
            dz = sp.diff(zs, x) + sp.Add(*[sp.diff(zs, s) * w * sp.diff(arg, x)
                                            for s, w, arg in dargs])
            dz = sp.expand(dz)
            if dz == 0:
                continue
            if not dz.free_symbols:
                G[j, k] = abs(float(dz))
                continue
            rb = interval.enclose(dz, {**ibox, **extra})
            G[j, k] = max(abs(rb.lo), abs(rb.hi))
    return G, lo, hi


def _mismatch(model: TSModel, xbar: np.ndarray, ubar: float) -> tuple[np.ndarray, np.ndarray]:
    """``n̄_j`` (p,) and the rows where ``A(z), B(z)`` vary (module docstring)."""
    premises = model.premises or ()
    model.require_sector("observer design with estimated premises")
    p = len(premises)
    bits = vertex_bits(p)
    nbar = np.zeros(p)
    rows = np.zeros(model.n_states, dtype=bool)
    for j, q in enumerate(premises):
        width = q.hi - q.lo
        for i in np.flatnonzero(bits[:, j] == 0):
            flip = bits[i].copy()
            flip[j] = 1
            i1 = int(np.flatnonzero(np.all(bits == flip, axis=1))[0])
            DA = (model.A[i1] - model.A[i]) / width
            DB = (model.B[i1] - model.B[i]) / width
            cols = np.linalg.norm(DA, axis=0)
            with np.errstate(invalid="ignore"):   # 0 · inf = 0: a column that does not vary
                ax = np.where(cols > 0, cols * xbar, 0.0)
            nb = float(ax.sum() + (np.linalg.norm(DB, 2) * ubar if ubar > 0 else 0.0))
            if not np.isfinite(nb):
                k = int(np.flatnonzero(~np.isfinite(ax))[0])
                raise InvalidInputError(
                    f"premise {q.name!r} multiplies state {k + 1}, unbounded in the validity "
                    "region: the premise mismatch has no bound. Bound it in the box.")
            nbar[j] = max(nbar[j], nb)
            rows |= (np.abs(DA).max(axis=1) > 0) | (np.abs(DB).max(axis=1) > 0)
    return nbar, rows


@dataclass(frozen=True, repr=False)
class EstimatedObserverDesign(CertificateFields):
    """Result of [estimated_observer_synthesis][tstoolbox.estimated_observer_synthesis].

    Attributes
    ----------
    L : array (r, n, p) or None
        Observer gains (memberships of ``ẑ = z(clip(x̂))``).
    P : array (n, n) or None
    status : str
    certificate : Certificate
    decay_rate : float
    lipschitz : array (p, n)
        Proven ``G_jk ≥ sup |∂z_j/∂x_k|`` on the box.
    mismatch : array (p,)
        ``n̄_j``: bound on ``‖∂_{z_j}(A(z) x + B(z) u)‖`` on the box with ``‖u‖₂ ≤ input_bound``.
    W : array (n, n)
        ``‖ω‖² ≤ eᵀ W e``.
    box_lo, box_hi : arrays (n,)
        The observer evaluates the premises at ``clip(x̂, box_lo, box_hi)``.
    input_bound : float
    inputs : str
        The inputs the certificate holds for (every input when the ``B_i`` are equal, else
        ``‖u‖₂ ≤ input_bound``).
    C : array (p, n)
    where : str
    """

    L: np.ndarray | None
    P: np.ndarray | None
    status: str
    certificate: Certificate
    decay_rate: float
    lipschitz: np.ndarray
    mismatch: np.ndarray
    W: np.ndarray
    box_lo: np.ndarray
    box_hi: np.ndarray
    input_bound: float
    inputs: str
    C: np.ndarray
    where: str

    def premise_state(self, xhat: Any) -> np.ndarray:
        """``Π(x̂)``: the state at which the observer evaluates the premises."""
        return np.clip(np.asarray(xhat, dtype=float), self.box_lo, self.box_hi)

    @property
    def condition_number(self) -> float:
        """``κ(P)``: the transient factor is ``√κ(P)``."""
        return condition_number(self.P)

    def summary(self) -> str:
        """Verdict and the hypotheses it holds under.

        Examples
        --------
        >>> import sympy as sp
        >>> import tstoolbox as ts
        >>> x1, x2, u = sp.symbols("x1 x2 u")
        >>> m = ts.from_sympy([x2, -sp.sin(x1) - x2 + u], [x1, x2], [u],
        ...                   {x1: (-1, 1), x2: (-1, 1)})
        >>> d = ts.observer_synthesis(m, [[0.0, 1.0]], premises="estimated")
        >>> print(d.summary())  # doctest: +ELLIPSIS
        estimated_observer_synthesis: FEASIBLE, ‖e(t)‖ ≤ ... e^(−0 t) ‖e(0)‖ ...
        ...
        """
        if self.status == "feasible":
            head = (f"estimated_observer_synthesis: FEASIBLE, ‖e(t)‖ ≤ "
                    f"{math.sqrt(self.condition_number):.3g} e^(−{self.decay_rate:g} t) ‖e(0)‖ "
                    f"with the premises evaluated at the estimate (clipped to the box), while the "
                    f"state stays in the validity region, for {self.inputs} "
                    "(Lipschitz constants of the premises proven by interval arithmetic)")
        else:
            head = f"estimated_observer_synthesis: {self.status.upper()}"
        return "\n".join([head, self.where, self.certificate.summary()])

    def __repr__(self) -> str:
        return (f"EstimatedObserverDesign(status={self.status!r}, decay_rate={self.decay_rate:g}, "
                f"input_bound={self.input_bound:g})")


class EstimatedObserverProblem(Problem):
    """``P ≻ 0``, ``ε > 0`` and ``Ψ_i ≺ 0`` per vertex (module docstring), ``N_i = P L_i``."""

    name = "estimated_observer_synthesis"

    def __init__(self, model: TSModel, C: Any, *, decay_rate: Any = None,
                 input_bound: Any = 0.0, n_bound: Any = None) -> None:
        if model.is_discrete:
            raise InvalidInputError("premises=\"estimated\" is derived for continuous-time "
                                    "models; received a discrete model.")
        self.model = model
        n, r = model.n_states, model.n_vertices
        Cs = measured_output_stack(model, C)
        if np.any(np.abs(Cs - Cs[0]) > 0):
            raise InvalidInputError("premises=\"estimated\" needs one output matrix C for every "
                                    "vertex (y = C x); received C that varies with the vertex.")
        self.Cc = Cs[0]
        self.alpha = 0.0 if decay_rate is None else as_positive_scalar(decay_rate, "decay_rate",
                                                                       allow_zero=True)
        self.input_bound = as_positive_scalar(input_bound, "input_bound", allow_zero=True)
        self.G, self.lo, self.hi = premise_lipschitz(model)
        vb = validity_box(model)
        if vb is None:
            raise InvalidInputError("premises=\"estimated\" needs a bounded validity region (the "
                                    "mismatch of the memberships is bounded on it); the model has "
                                    "none. Build it with from_sympy over a bounded box.")
        self.xbar = np.maximum(np.abs(vb[0]), np.abs(vb[1]))
        # the premises' box must lie inside the validity box: x in the region ⇒ Π fixes x
        used = np.isfinite(self.lo)
        # the mean value bound needs x (in the validity region) inside the box of the proven
        # gradients: refuse a validity region wider than the premises' box
        wider = used & ((vb[0] < self.lo) | (vb[1] > self.hi))
        if np.any(wider):
            k = int(np.flatnonzero(wider)[0])
            raise InvalidInputError(
                f"the validity region reaches [{vb[0][k]:g}, {vb[1][k]:g}] along state {k + 1}, "
                f"beyond the premises' box [{self.lo[k]:g}, {self.hi[k]:g}] over which their "
                "Lipschitz constants are proven; give the model a validity region inside it.")
        self.lo[used] = np.maximum(self.lo[used], vb[0][used])
        self.hi[used] = np.minimum(self.hi[used], vb[1][used])
        self.nbar, rows = _mismatch(model, self.xbar, self.input_bound)
        g = self.nbar @ self.G
        self.W = float(g.sum()) * np.diag(g)
        self.E = np.eye(n)[:, rows]
        self.region: Region = HalfPlane(self.alpha)
        self.conditions = "vertex"
        self.n_bound = (default_bound_value(model.A, Cs) if n_bound is None
                        else as_positive_scalar(n_bound, "n_bound"))
        self.n_given = n_bound is not None
        self.user_bounds: dict[str, str] = (
            {f"N bound N{i + 1}": f"‖N_i‖₂ ≤ {self.n_bound:g} (n_bound)" for i in range(r)}
            if self.n_given else {})
        self._data = StateData(model, Cc=(self.Cc, "C"), E=(self.E, "B"),
                               Gw=(np.sqrt(np.maximum(np.diag(self.W), 0.0))[None, :]
                                   * np.eye(n), "C"))

    def data(self) -> StateData:
        return self._data

    def build(self, prog: LMIProgram, d: StateData) -> None:
        n, r = d.n, d.r
        Cc, E, Gw = d["Cc"], d["E"], d["Gw"]
        p, q = Cc.shape[0], E.shape[1]
        W = Gw.T @ Gw
        P = prog.symmetric("P", n, role="costate")
        Ns = [prog.full(f"N{i + 1}", n, p, role="costate_output") for i in range(r)]
        eps = prog.symmetric("eps", 1)
        prog.add("P > 0", -P, "strict", "P ≻ 0")
        for i in range(r):
            G = P @ d.A[i] - Ns[i] @ Cc
            top: Aff = G + G.T + 2.0 * self.alpha * P + kron(W, eps)
            if q:
                F = bmat([[top, P @ E], [E.T @ P, kron(-np.eye(q), eps)]])
            else:
                F = bmat([[top]])
            prog.add(f"vertex {i + 1}", F, "strict",
                     "[[He(P A_i − N_i C) + 2αP + εW, P E], [Eᵀ P, −ε I]] ≺ 0")
        if q:
            prog.add("eps > 0", -eps, "strict", "ε > 0")
        prog.add("normalization P <= I", P - np.eye(n), "normalization", "P ⪯ I")
        prog.initial["P"] = 0.5 * np.eye(n)
        nb = self.n_bound
        for i, Ni in enumerate(Ns):
            prog.add(f"N bound N{i + 1}", -bmat([[nb * np.eye(n), Ni], [Ni.T, nb * np.eye(p)]]),
                     "nonstrict" if self.n_given else "normalization", "‖N_i‖₂ ≤ n_bound")

    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        return {"L": np.stack([np.linalg.solve(values["P"], values[f"N{i + 1}"])
                               for i in range(d.r)])}

    def check_values(self, values: Any, outputs: Any) -> dict[str, np.ndarray]:
        Lg = outputs["L"]
        out = dict(values)
        out.update({f"N{i + 1}": values["P"] @ Lg[i] for i in range(Lg.shape[0])})
        return out

    def lyapunov(self, values: Any) -> tuple[Any, Any]:
        return self.lyapunov_of_p(values)

    def description(self) -> str:
        return ("Common P ≻ 0, ε > 0 with [[He(P A_i − N_i C) + 2αP + εW, P E], [Eᵀ P, −ε I]] ≺ 0 "
                f"per vertex (α = {self.alpha:g}; ‖ω‖² ≤ eᵀWe from the proven Lipschitz "
                "constants of the premises; Ichalal, Marx, Ragot & Maquin 2010), N_i = P L_i")


@front_end(offset=True)
def estimated_observer_synthesis(
    model: TSModel,
    C: Any = None,
    region: Region | None = None,
    *,
    decay_rate: float | None = None,
    input_bound: float = 0.0,
    n_bound: float | None = None,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> EstimatedObserverDesign:
    """TS observer whose memberships use the *estimated* premises ``ẑ = z(Π(x̂))``.

    The theorem and its derivation are in the module docstring (Lipschitz approach, Ichalal,
    Marx, Ragot & Maquin 2010). Also reached as
    ``observer_synthesis(model, C, premises="estimated")``.

    Parameters
    ----------
    model : TSModel
        Continuous, from [from_sympy][tstoolbox.from_sympy] (the premises' expressions prove
        their Lipschitz constants), with a bounded validity region.
    C : array (p, n), optional
        Common output matrix (default ``model.C``).
    region : None
        Only the decay rate is supported (``HalfPlane(α)``); any other value is refused.
    decay_rate : float, optional
        ``α ≥ 0`` (default 0: exponential convergence at an unstated rate).
    input_bound : float
        ``ū``: the certificate holds for inputs with ``‖u(t)‖₂ ≤ ū`` (default 0: the bound is
        then valid for any input only when the ``B_i`` are equal, else for ``u = 0``).
    n_bound : float, optional
        ``‖N_i‖₂ ≤ n_bound`` with ``P ⪯ I``; default a normalization as in observer_synthesis.
    options : SolveOptions, optional
    **solve_options
        [SolveOptions][tstoolbox.SolveOptions] shorthands.

    Returns
    -------
    EstimatedObserverDesign

    Examples
    --------
    >>> import sympy as sp
    >>> import tstoolbox as ts
    >>> x1, x2, u = sp.symbols("x1 x2 u")
    >>> m = ts.from_sympy([x2, -sp.sin(x1) - x2 + u], [x1, x2], [u], {x1: (-1, 1), x2: (-1, 1)})
    >>> d = ts.estimated_observer_synthesis(m, [[0.0, 1.0]], decay_rate=0.1)
    >>> d.status, d.L.shape, d.lipschitz.round(3).tolist()
    ('feasible', (2, 2, 1), [[0.333, 0.0]])
    """
    t0 = time.perf_counter()
    opts = merge_options(estimated_observer_synthesis, options, solve_options)
    if region is not None:
        raise InvalidInputError(f"region: premises=\"estimated\" supports decay_rate only "
                                f"(HalfPlane(α)); received region={region!r}.")
    problem = EstimatedObserverProblem(check_model(model), C, decay_rate=decay_rate,
                                       input_bound=input_bound, n_bound=n_bound)
    sol = solve_problem(problem, opts, t_start=t0)
    cert = sol.certificate
    feasible = cert.status == "feasible"
    Lg = np.asarray(sol.outputs["L"]) if feasible else None
    Pv = np.asarray(sol.values["P"]) if feasible else None
    arrays = [Lg, Pv, problem.G, problem.nbar, problem.W, problem.lo, problem.hi]
    for arr in arrays:
        if arr is not None:
            arr.setflags(write=False)
    vb = problem.model.validity
    b_varies = bool(np.any(np.abs(problem.model.B - problem.model.B[0]) > 0))
    inputs = (f"‖u(t)‖₂ ≤ {problem.input_bound:g}" if b_varies
              else "every input u (the B_i are equal)")
    where = (f"The certificate holds while the plant's state stays in the validity region {vb!r}, "
             f"for {inputs}; the observer evaluates the premises at "
             "clip(x̂) to the premises' box (EstimatedObserverDesign.premise_state).")
    return EstimatedObserverDesign(
        L=Lg, P=Pv, status=cert.status, certificate=cert, decay_rate=problem.alpha,
        lipschitz=problem.G, mismatch=problem.nbar, W=problem.W, box_lo=problem.lo,
        box_hi=problem.hi, input_bound=problem.input_bound, inputs=inputs, C=problem.Cc,
        where=where)


# ----------------------------------------------------------------------------- output feedback
class EstimatedJointProblem(Problem):
    """The joint loop of the estimated-premise output feedback, given ``K_j`` and ``L_k``.

    Plant ``x' = A(z) x + B u`` (the ``B_i`` equal), ``u = K(ẑ) x̂``, ``x̂ = x − e``, the error
    as in the module docstring: ``x' = Σ_i Σ_j h_i(z) h_j(ẑ) ((A_i + B K_j) x − B K_j e)``,
    ``e' = Σ_k h_k(ẑ) (A_k − L_k C) e + E ω_R`` with ``‖ω_R‖² ≤ eᵀWe``. ``z`` and ``ẑ`` differ, so
    the weights ``h_i(z) h_j(ẑ) h_k(ẑ)`` are treated as independent: with
    ``V = xᵀQ₁x + eᵀQ₂e`` and the S-procedure, for every ``(i, j, k)``

        Ψ_ijk = [[He(Q₁(A_i + BK_j)) + 2αQ₁, −Q₁BK_j, 0],
                 [(·)ᵀ, He(Q₂(A_k − L_kC)) + 2αQ₂ + εW, Q₂E],
                 [0, (·)ᵀ, −εI]] ≺ 0

    gives ``V' + 2αV < ε(‖ω_R‖² − eᵀWe) ≤ 0`` (while ``x`` stays in the validity region).
    Homogeneous in ``(Q₁, Q₂, ε)``: ``Q₁, Q₂ ⪯ I`` normalizes without loss of generality.
    Solved unscaled (the joint state is not the model's).
    """

    name = "estimated_output_feedback_synthesis"
    scalable = False

    def __init__(self, model: TSModel, K: np.ndarray, obs: EstimatedObserverProblem,
                 L: np.ndarray, alpha: float) -> None:
        self.model, self.K, self.L, self.obs, self.alpha = model, K, L, obs, alpha
        self.region: Region = HalfPlane(alpha)
        self.conditions = "all triples (i, j, k)"
        self.user_bounds: dict[str, str] = {}
        self._data = StateData(model)

    def data(self) -> StateData:
        return self._data

    def build(self, prog: LMIProgram, d: StateData) -> None:
        n, r = d.n, d.r
        C, E, W = self.obs.Cc, self.obs.E, self.obs.W
        q = E.shape[1]
        Q1 = prog.symmetric("Q1", n)
        Q2 = prog.symmetric("Q2", n)
        eps = prog.symmetric("eps", 1)
        prog.add("Q1 > 0", -Q1, "strict", "Q₁ ≻ 0")
        prog.add("Q2 > 0", -Q2, "strict", "Q₂ ≻ 0")
        B = d.B[0]
        for i in range(r):
            for j in range(r):
                G = Q1 @ (d.A[i] + B @ self.K[j])
                X12 = -(Q1 @ (B @ self.K[j]))
                for k in range(r):
                    H = Q2 @ (d.A[k] - self.L[k] @ C)
                    e22 = H + H.T + 2.0 * self.alpha * Q2 + kron(W, eps)
                    rows = [[G + G.T + 2.0 * self.alpha * Q1, X12] + ([None] if q else []),
                            [X12.T, e22] + ([Q2 @ E] if q else [])]
                    if q:
                        rows.append([None, E.T @ Q2, kron(-np.eye(q), eps)])
                    prog.add(f"joint ({i + 1},{j + 1},{k + 1})", bmat(rows), "strict",
                             "Ψ_ijk ≺ 0 (z and ẑ independent)")
        if q:
            prog.add("eps > 0", -eps, "strict", "ε > 0")
        prog.add("normalization Q1 <= I", Q1 - np.eye(n), "normalization", "Q₁ ⪯ I")
        prog.add("normalization Q2 <= I", Q2 - np.eye(n), "normalization", "Q₂ ⪯ I")
        prog.initial["Q1"] = 0.5 * np.eye(n)
        prog.initial["Q2"] = 0.5 * np.eye(n)

    def description(self) -> str:
        return ("V = xᵀQ₁x + eᵀQ₂e, Ψ_ijk ≺ 0 for every (i, j, k): the controller's and the "
                "observer's memberships h(ẑ) independent of the plant's h(z); ‖ω‖² ≤ eᵀWe from "
                f"the proven Lipschitz constants (α = {self.alpha:g})")


@dataclass(frozen=True, repr=False)
class EstimatedOutputFeedbackDesign(CertificateFields):
    """Result of [estimated_output_feedback_synthesis][tstoolbox.estimated_output_feedback_synthesis].

    Attributes
    ----------
    K : array (r, m, n) or None
        ``u = Σ_j h_j(ẑ) K_j x̂``.
    L : array (r, n, p) or None
    status : str
        The joint certificate's verdict.
    certificate : Certificate
        Of the joint loop (`EstimatedJointProblem`).
    controller : Any
        The [PDCDesign][tstoolbox.PDCDesign] of the gains.
    observer : EstimatedObserverDesign
    where : str
    """

    K: np.ndarray | None
    L: np.ndarray | None
    status: str
    certificate: Certificate
    controller: Any
    observer: EstimatedObserverDesign
    where: str

    def premise_state(self, xhat: Any) -> np.ndarray:
        """``Π(x̂)``, where the controller and the observer evaluate the premises."""
        return self.observer.premise_state(xhat)

    def summary(self) -> str:
        """The three verdicts and the hypotheses."""
        return "\n".join([
            f"estimated_output_feedback_synthesis: {self.status.upper()} — joint loop (x, e) "
            f"with the premises estimated (controller {self.controller.status}, observer "
            f"{self.observer.status})", self.where, self.certificate.summary()])

    def __repr__(self) -> str:
        return (f"EstimatedOutputFeedbackDesign(status={self.status!r}, controller="
                f"{self.controller.status!r}, observer={self.observer.status!r})")


@front_end
def estimated_output_feedback_synthesis(
    model: TSModel,
    C: Any = None,
    *,
    controller: dict[str, Any] | None = None,
    observer: dict[str, Any] | None = None,
    decay_rate: float = 0.0,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> EstimatedOutputFeedbackDesign:
    """Observer-based PDC with estimated premises: ``u = Σ_j h_j(ẑ) K_j x̂``, ``ẑ = z(Π(x̂))``.

    ``K`` by [pdc_synthesis][tstoolbox.pdc_synthesis] (default ``relaxation="none"``: the
    controller's memberships are not the plant's), ``L`` by
    [estimated_observer_synthesis][tstoolbox.estimated_observer_synthesis], then the joint loop
    certified by `EstimatedJointProblem` (every triple ``(i, j, k)`` of plant, controller and
    observer vertices; the mismatch bounded as in the module docstring). Needs equal ``B_i``
    (the mismatch then does not depend on ``u``, which the loop does not bound a priori).
    The certificate holds while the plant's state stays in the validity region.

    Parameters
    ----------
    model : TSModel
        As for estimated_observer_synthesis, with equal ``B_i``.
    C : array (p, n), optional
    controller, observer : dict, optional
        Options of the two designs.
    decay_rate : float
        ``α ≥ 0`` of the joint certificate.
    options : SolveOptions, optional
    **solve_options
        [SolveOptions][tstoolbox.SolveOptions] shorthands.

    Returns
    -------
    EstimatedOutputFeedbackDesign

    Examples
    --------
    >>> import sympy as sp
    >>> import tstoolbox as ts
    >>> x1, x2, u = sp.symbols("x1 x2 u")
    >>> m = ts.from_sympy([x2, sp.sin(x1) - x2 + u], [x1, x2], [u], {x1: (-1, 1), x2: (-1, 1)})
    >>> d = ts.estimated_output_feedback_synthesis(m, [[0.0, 1.0]],
    ...                                            observer={"decay_rate": 0.5})
    >>> d.status, d.K.shape, d.L.shape
    ('feasible', (2, 1, 2), (2, 2, 1))
    """
    t0 = time.perf_counter()
    opts = merge_options(estimated_output_feedback_synthesis, options, solve_options)
    model = check_model(model)
    for name, step in (("controller", controller), ("observer", observer)):
        if step is not None and not isinstance(step, dict):
            raise InvalidInputError(f"{name} must be a dict of options; received "
                                    f"{type(step).__name__}.")
    if np.any(np.abs(model.B - model.B[0]) > 0):
        raise InvalidInputError("premises=\"estimated\" output feedback needs equal B_i (the "
                                "premise mismatch would depend on the unbounded input); the "
                                "model's B varies with the vertex.")
    alpha = as_positive_scalar(decay_rate, "decay_rate", allow_zero=True)
    ctrl = pdc_synthesis(model, **{"relaxation": "none", "options": opts, **(controller or {})})
    obs = estimated_observer_synthesis(model, C, **{"options": opts, **(observer or {})})
    if ctrl.status == "feasible" and obs.status == "feasible":
        oprob = EstimatedObserverProblem(model, C, decay_rate=(observer or {}).get("decay_rate"))
        joint = EstimatedJointProblem(model, np.asarray(ctrl.K), oprob, np.asarray(obs.L), alpha)
        cert = solve_problem(joint, opts, t_start=t0).certificate
    else:
        cert = ctrl.certificate if ctrl.status != "feasible" else obs.certificate
    ok = cert.status == "feasible"
    return EstimatedOutputFeedbackDesign(
        K=ctrl.K if ok else None, L=obs.L if ok else None, status=cert.status, certificate=cert,
        controller=ctrl, observer=obs, where=obs.where)
