"""Scalings as reductions: ``apply`` to the data, ``invert`` on the decision matrices.

Three diagonal changes of units, each leaving the verdict unchanged:

* **states** ``x = T x̃`` (``T = diag(t)``): the LMIs of the scaled problem are congruent to the
  original ones; chosen from a Lyapunov-like hint matrix (`choose_scaling`) — which matters for
  plants whose states span decades (the pendubot's span six);
* **inputs** ``u = S ũ`` (``S = diag(s)``): ``B → B S``, ``K → S⁻¹ K``, ``M_j = K_j X → S⁻¹ M_j``;
  the LMIs are the same matrices at the mapped decision values;
* **time** (continuous models) ``A, B → c A, c B`` with every region ``s → c s``
  (``L → c L``): each region LMI becomes ``c`` times itself at the *same* decision values.

Input and time scales are powers of ten chosen from the data norms (`choose_unit_scaling`):
``c = 10^(−k)`` with ``k = round(log10 max_i ‖A_i‖₂)`` and, per input column ``l``,
``s_l = 10^(−k_l)`` with ``k_l = round(log10(max_i ‖B_i e_l‖₂ / max_i ‖A_i‖₂))``, each used only
when ``|k| ≥ DECADES``, the norms taken on the diagonally balanced data (``D⁻¹ A_i D``, so that
the units of the states do not set them). Rounding ``log10`` makes the choice *canonical*: data
rescaled by any power of ten (``B × 10¹⁰``, ``A, B × 10⁻¹⁰``) are mapped to the very numbers of
the unscaled problem, so the solver sees the same problem and gives the same verdict. They apply
only to problems that declare the laws (``Problem.input_scalable``, ``Problem.time_scalable``);
a decision matrix whose value changes with the time unit declares powers of ``c`` in its law
(``τ = c τ̃``: ``(None, None, 1)``, see ``tstoolbox.lmi.engine.program.ScaleLaw``).

Equivariant coordinates (issue "units"): `balanced_states` (Osborne balancing, `osborne`)
gives state units in which the model is balanced and which follow any change of the units
of a state exactly — unlike LAPACK ``gebal`` (used above for the first attempt's input and
time units), which stops at a factor 2 and counts the diagonal. The pipeline's last retry of
an "inaccurate" answer solves in them (``StateScaling(equivariant=True)``).

The data transform by their role ([StateData][tstoolbox.lmi.engine.problem.StateData]); each decision
matrix maps back by the law it was declared with (``value = left · scaled · right``, see
[ScaleLaw][tstoolbox.lmi.engine.program.ScaleLaw]), so no front end handles the transform itself.

Examples
--------
>>> import numpy as np
>>> from tstoolbox.lmi.engine.program import LMIProgram
>>> from tstoolbox.lmi.engine.scaling import StateScaling
>>> prog = LMIProgram()
>>> _ = prog.symmetric("X", 2, scale=("T", "T")); _ = prog.full("M0", 1, 2, scale=("S", "T"))
>>> sc = StateScaling(np.array([2.0, 0.5]), inputs=np.array([10.0]))
>>> out = sc.invert({"X": np.eye(2), "M0": np.ones((1, 2))}, prog)
>>> out["X"], out["M0"]
(array([[4.  , 0.  ],
       [0.  , 0.25]]), array([[20.,  5.]]))
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..._validation import as_finite_array
from ...errors import InvalidInputError
from .memo import DataMemo
from .problem import StateData
from .program import LMIProgram, law_power, side_diagonal
from .riccati import care_small

__all__ = [
    "DECADES", "StateScaling", "balanced_states", "choose_scaling", "choose_unit_scaling",
    "lyapunov_hint", "osborne", "riccati_hint", "scaling_from_values"
]

#: A scaling is applied only when the states' scales differ by more than this factor.
MIN_SPREAD = 3.0
#: The re-solve in the scaling of the answer's own Lyapunov matrix needs at least this spread.
RESOLVE_SPREAD = 9.0
#: Input and time scales are applied only when the data are this many decades (rounded) off
#: unit size: ordinary problems reach the solver exactly as built.
DECADES = 3


@dataclass(frozen=True)
class StateScaling:
    """``x = T x̃`` with ``T = diag(t)`` (``t`` normalized to geometric mean 1, or None), and
    optionally ``u = S ũ`` with ``S = diag(s)`` and the time scale ``c`` (see the module
    docstring)."""

    state: np.ndarray | None
    inputs: np.ndarray | None = None
    time: float = 1.0
    #: True for the *equivariant* coordinates of the pipeline's units retry
    #: (``tstoolbox.lmi.engine.pipeline``): the same solved problem in every unit of each
    #: state, of the inputs and of time; a problem then states its normalizations in them
    #: (``StateData.solved_frame``)
    equivariant: bool = False

    def apply(self, d: StateData) -> StateData:
        """The data in scaled coordinates."""
        out = d.scaled(self.state, self.inputs, self.time)
        return out.in_solved_frame() if self.equivariant else out

    def with_state(self, other: StateScaling | None) -> StateScaling | None:
        """This input/time scaling with the state scaling of ``other`` (None: this one)."""
        if other is None:
            return self
        return StateScaling(other.state, self.inputs, self.time, self.equivariant)

    def invert(self, values: Mapping[str, np.ndarray], prog: LMIProgram) -> dict[str, np.ndarray]:
        """Decision matrices of the scaled problem → original coordinates, by declared law."""
        return self._map(values, prog, 1.0)

    def forward(self, values: Mapping[str, np.ndarray], prog: LMIProgram) -> dict[str, np.ndarray]:
        """Decision matrices in original coordinates → those of the scaled problem ``prog``
        (the inverse of `invert`, by the same declared laws)."""
        return self._map(values, prog, -1.0)

    def _map(self, values: Mapping[str, np.ndarray], prog: LMIProgram,
             power: float) -> dict[str, np.ndarray]:
        """Each variable times its law's left and right diagonals and time factor, raised to
        ``power`` (+1: back to the original coordinates, −1: into the scaled ones)."""
        t, sv, c = self.state, self.inputs, float(self.time)
        out = dict(values)
        for v in prog.variables:
            if v.name not in values:
                continue
            val = np.asarray(values[v.name], dtype=float)
            left, right = v.scale[:2]
            # a block variable (a relaxation's slack over a q-row region LMI, or over a
            # bounded-real-lemma block) maps blockwise by its declared law; time units by the
            # law's powers of c (blocks (block, p), overall p)
            dl = side_diagonal(left, t, val.shape[0], sv, c)
            dr = side_diagonal(right, t, val.shape[1], sv, c)
            if dl is not None:
                val = dl[:, None] ** power * val
            if dr is not None:
                val = val * dr[None, :] ** power
            p = law_power(v.scale)
            if p and c != 1.0:
                val = val * c ** (p * power)
            out[v.name] = val
        return out

    def describe(self) -> str:
        """A note for the certificate's description."""
        parts = []
        if self.state is not None:
            parts.append(
                f"solved in scaled states x̃ = T⁻¹x, T = diag(t), t ∈ [{self.state.min():.3g}, "
                f"{self.state.max():.3g}] (congruent LMIs; decision matrices mapped back by their "
                "declared laws, e.g. X = T X̃ T)")
        if self.inputs is not None:
            parts.append(
                f"inputs scaled u = S ũ, S = diag(s), s ∈ [{self.inputs.min():.3g}, "
                f"{self.inputs.max():.3g}] (B → B S, M_j = S M̃_j)")
        if self.time != 1.0:
            parts.append(f"time scaled by c = {self.time:.3g} (A, B → c A, c B, regions s → c s)")
        if self.equivariant:
            parts.append("in the equivariant coordinates of the units retry (balanced states, "
                         "normalizations stated there)")
        return "; ".join(parts)


def _decades(x: np.ndarray, least: int = DECADES) -> np.ndarray:
    """``round(log10 x)`` where ``x > 0`` and finite, 0 elsewhere; 0 also below ``least``
    decades (`DECADES`)."""
    x = np.asarray(x, dtype=float)
    ok = (x > 0) & np.isfinite(x)
    k = np.zeros(x.shape, dtype=int)
    k[ok] = np.round(np.log10(x[ok])).astype(int)
    return np.where(np.abs(k) >= least, k, 0)


def osborne(M: np.ndarray, sweeps: int = 500) -> np.ndarray:
    """``d`` with the row and column 2-norms of ``D⁻¹ M D`` equal (Osborne 1960; off the
    diagonal, ``M ≥ 0``): unique up to a scalar for an irreducible ``M``, so a diagonal change
    of units ``M → E⁻¹ M E`` gives ``d → E d``. An index with only a row (or only a column)
    gets the norm of the balanced ones (their geometric mean), which is equivariant too.

    Examples
    --------
    >>> import numpy as np
    >>> d = osborne(np.array([[1.0, 100.0], [1.0, 1.0]]))
    >>> round(float(d[1] / d[0]), 6)          # 100 d₂/d₁ = d₁/d₂
    0.1
    """
    N = M.shape[0]
    W = np.array(M, dtype=float) ** 2
    np.fill_diagonal(W, 0.0)
    t = np.zeros(N)  # log d
    for _ in range(sweeps):
        worst = 0.0
        e = np.exp(2.0 * t)
        rows = W @ e / e           # squared row norms of D⁻¹ M D
        cols = (W.T @ (1.0 / e)) * e
        both = (rows > 0) & (cols > 0)
        target = float(np.exp(0.5 * np.mean(np.log(rows[both])))) if np.any(both) else 1.0
        for i in range(N):
            e = np.exp(2.0 * (t - t[i]))
            r = float(W[i] @ e)          # Σ_j m_ij² d_j² / d_i²
            c = float(W[:, i] @ (1.0 / e))  # Σ_j m_ji² d_i² / d_j²
            if r > 0 and c > 0:
                step = 0.25 * math.log(r / c)
            elif r > 0:
                step = 0.5 * math.log(r / target)
            elif c > 0:
                step = 0.5 * math.log(target / c)
            else:
                continue
            t[i] += step
            worst = max(worst, abs(step))
        if worst < 1e-12:
            break
    return np.exp(t - t.mean())


def _balancing(A: np.ndarray) -> np.ndarray:
    """The diagonal ``D`` (powers of 2) balancing ``Σ_i |A_i|`` (LAPACK gebal, no
    permutation); ones when balancing fails. Scaling ``A`` by a scalar gives the same ``D``."""
    try:
        _, (sc, _) = sla.matrix_balance(np.abs(A).sum(axis=0), permute=False, separate=True)
    except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - defensive
        return np.ones(A.shape[-1])
    sc = np.asarray(sc, dtype=float)
    return sc if np.all(np.isfinite(sc)) and np.all(sc > 0) else np.ones(A.shape[-1])


def balanced_states(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Units of the states ``x = diag(d) x̃`` (geometric mean 1) in which the model is
    balanced: the state part of the Osborne balancing (`osborne`) of the pattern
    ``[[Σ|A_i|, Σ|B_i|], [ω² Σ|B_i|ᵀ⁺, 0]]`` (``Σ|B_i|ᵀ⁺`` the entrywise reciprocal, zero where
    B is — a gain; ``ω = max_i ρ(A_i)``, 1 when 0), the pattern of
    ``tstoolbox.lmi.problems.sampled``. The input rows make a chain of integrators driven
    by its last state irreducible.

    *Equivariant*: a change of state units ``x → E x`` (``A_i → E A_i E⁻¹``, ``B_i → E B_i``)
    gives ``d → E d / gm(E)``, input units (``B_i → B_i F⁻¹``) and time units (``A, B → c A,
    c B``) leave ``d`` unchanged — to the convergence of the iteration, not only to a power of
    two (LAPACK ``gebal`` stops at a factor 2 and, from LAPACK 3.5, counts the diagonal, so
    that a state in units 10³ was balanced only as far as the diagonal of A allowed: issue
    "units", an input scale 10⁴ chosen from it). Ones when the balancing is not finite.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[[1.0, 0.1], [0.2, 1.0]]]); B = np.array([[[0.0], [0.1]]])
    >>> E = np.array([1.0, 1e3])                       # x₂ in units 10⁻³
    >>> d, d2 = balanced_states(A, B), balanced_states(A * E[:, None] / E, B * E[:, None])
    >>> np.allclose(d2 / d, E / np.sqrt(E.prod()))
    True
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n = A.shape[-1]
    if not (A.size and np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        return np.ones(n)
    Ab = np.abs(A).sum(axis=0)
    if B.size:
        Bb = np.abs(B).sum(axis=0)
        w = max(float(np.abs(np.linalg.eigvals(A[i])).max()) for i in range(A.shape[0]))
        w = w if w > 0 and math.isfinite(w) else 1.0
        Kb = np.where(Bb.T > 0, 1.0 / np.where(Bb.T > 0, Bb.T, 1.0), 0.0) * w**2
        m = Bb.shape[1]
        M = np.block([[Ab, Bb], [Kb, np.zeros((m, m))]])
    else:
        M = Ab
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        d = osborne(M)[:n]
        d = d / math.exp(float(np.log(d).mean()))
    return d if np.all(np.isfinite(d)) and np.all(d > 0) else np.ones(n)


#: `choose_unit_scaling` and `riccati_hint` by the exact data they read (issue 25: a warm call
#: of a small synthesis chose the units of the same model twice, 0.1 ms each, and solved the
#: same Riccati hint); every call gets its own arrays.
_UNIT_MEMO = DataMemo()
_HINT_MEMO = DataMemo()


def choose_unit_scaling(d: StateData, *, inputs: bool, time: bool,
                        least: int = DECADES) -> StateScaling | None:
    """The input and time scaling (no state part) bringing ``d`` to unit size, or None.

    ``c = 10^(−k)``, ``k = round(log10 max_i ‖A_i‖₂)`` (continuous models, ``time``) and
    ``s_l = 10^(−k_l)``, ``k_l = round(log10(max_i ‖B_i e_l‖₂ / max_i ‖A_i‖₂))`` (``inputs``);
    each only when ``|k| ≥ least`` (`DECADES`; ``least=0``: always, so that data rescaled by
    a power of ten get exactly the rescaled units). Powers of ten, so that data rescaled by a power of ten
    map to the numbers of the unscaled problem. The norms are those of the diagonally
    balanced data ``D⁻¹ A_i D``, ``D⁻¹ B_i`` (``D`` balances ``Σ_i |A_i|``, LAPACK ``gebal``,
    powers of 2), so that they depend little on the units of the states (``D = I`` for
    balanced data; ``gebal`` stops at a factor 2 and, from LAPACK 3.5, counts the diagonal,
    so this is not exactly equivariant — the pipeline's equivariant retry calls it on data
    already balanced by `balanced_states`, where ``D = I``).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> from tstoolbox.lmi.engine.problem import StateData
    >>> A = np.array([[[0.0, 1.0], [2.0, -1.0]]]) * 1e-10
    >>> m = TSModel.from_vertices(A, np.array([[[0.0], [1.0]]]) * 1e-20)
    >>> sc = choose_unit_scaling(StateData(m), inputs=True, time=True)
    >>> float(sc.time), sc.inputs.tolist()
    (10000000000.0, [10000000000.0])
    """
    key = DataMemo.key(np.asarray(d.A, dtype=float), np.asarray(d.B, dtype=float),
                       bool(d.is_discrete), int(d.m), bool(inputs), bool(time), int(least))
    hit = _UNIT_MEMO.get(key, lambda: _unit_scaling(d, inputs=inputs, time=time, least=least))
    if hit is None:
        return None
    return StateScaling(None, None if hit.inputs is None else np.array(hit.inputs), hit.time)


def _unit_scaling(d: StateData, *, inputs: bool, time: bool,
                  least: int) -> StateScaling | None:
    """`choose_unit_scaling` computed (no memo)."""
    A = np.asarray(d.A, dtype=float)
    if not (A.size and np.all(np.isfinite(A))):
        return None
    # the norms of the diagonally balanced data (D⁻¹ A_i D, D⁻¹ B_i; LAPACK gebal on Σ|A_i|,
    # powers of 2), so that the choice does not depend on the units of the states: with
    # states in units 10⁴ and 10⁻³, ‖A‖ ≈ 10⁷ comes from one entry, and units chosen from it
    # left the scaled problem at 10⁻⁶ (time) or spoilt the state-scaling hint (inputs)
    bal = _balancing(A)
    Ab = A / bal[None, :, None] * bal[None, None, :]
    a = float(np.linalg.norm(Ab, 2, axis=(1, 2)).max())
    if not (a > 0 and np.isfinite(a)):
        return None
    c = 1.0
    if time and not d.is_discrete:
        c = float(10.0 ** -int(_decades(np.array(a), least)))
    s = None
    if inputs and d.m > 0:
        Bb = np.asarray(d.B, dtype=float) / bal[None, :, None]
        b = np.linalg.norm(Bb, axis=1).max(axis=0)  # (m,)
        k = _decades(b / a, least)
        if np.any(k):
            s = 10.0 ** (-k.astype(float))
    if c == 1.0 and s is None:
        return None
    return StateScaling(None, s, c)


def lyapunov_hint(G: np.ndarray, discrete: bool) -> np.ndarray:
    """``X`` with ``G X Gᵀ − X = −I`` (discrete) or ``G X + X Gᵀ = −I``, after a stabilizing shift."""
    n = G.shape[0]
    if discrete:
        rho = float(np.abs(np.linalg.eigvals(G)).max())
        Gs = G / (1.01 * rho) if rho >= 1.0 else G
        return np.asarray(sla.solve_discrete_lyapunov(Gs, np.eye(n)))
    shift = float(np.linalg.eigvals(G).real.max())
    Gs = G - (shift + 0.01 * max(1.0, abs(shift))) * np.eye(n) if shift >= 0 else G
    return np.asarray(sla.solve_continuous_lyapunov(Gs, -np.eye(n)))


def riccati_hint(A: np.ndarray, B: np.ndarray, discrete: bool) -> np.ndarray:
    """``S⁻¹`` for the LQR Riccati solution ``S`` of ``(A, B)`` with ``Q = I, R = I``: scipy's
    ``solve_discrete_are``, or `care_small` (the Hamiltonian's stable subspace, scipy where it
    does not check; a tenth of scipy's time on a small model — a warm call of a 2-state
    synthesis spent 0.45 ms of its 4.6 ms here)."""
    key = DataMemo.key(np.asarray(A, dtype=float), np.asarray(B, dtype=float), bool(discrete))
    return np.array(_HINT_MEMO.get(key, lambda: _riccati_hint(A, B, discrete)))


def _riccati_hint(A: np.ndarray, B: np.ndarray, discrete: bool) -> np.ndarray:
    """`riccati_hint` computed (no memo)."""
    n, m = B.shape
    if discrete:
        S = sla.solve_discrete_are(A, B, np.eye(n), np.eye(m))
    else:
        S = care_small(A, B)
    return np.asarray(np.linalg.inv(S))


def _from_diag(dg: np.ndarray, spread: float) -> StateScaling | None:
    if not np.all(np.isfinite(dg)) or np.any(dg <= 0):
        return None
    t = np.sqrt(dg)
    t = t / np.exp(np.mean(np.log(t)))
    if np.max(t) / np.min(t) < spread:
        return None
    return StateScaling(t)


def choose_scaling(option: Any, d: StateData, hint: np.ndarray | None) -> StateScaling | None:
    """The state scaling to solve in: from ``option`` (``"auto"``, None/False, or ``t``) and a hint.

    ``"auto"`` uses ``t_k = sqrt(X_kk)`` of the hint matrix (a Lyapunov-like ``X``), and no
    scaling when the spread is below `MIN_SPREAD` or the hint failed; an array gives ``t``.
    """
    if option is None or option is False:
        return None
    if isinstance(option, str):
        if hint is None:
            return None
        return _from_diag(np.diag(hint), MIN_SPREAD)

    t = as_finite_array(option, "scaling")
    if t.shape != (d.n,) or np.any(t <= 0):
        raise InvalidInputError(
            f"scaling must be an ({d.n},) array of positive numbers; received shape {t.shape}.")
    return _from_diag(t**2, MIN_SPREAD)


def scaling_from_values(values: Mapping[str, np.ndarray], prog: LMIProgram) -> StateScaling | None:
    """The scaling of an answer's own Lyapunov matrix (first symmetric variable with law
    ``("T", "T")``: ``t = sqrt(diag X)``, or ``("Tinv", "Tinv")``: ``t = 1/sqrt(diag P)``)."""
    for v in prog.variables:
        if v.kind != "sym" or v.shape[0] < 2 or v.name not in values:
            continue
        dg = np.diag(np.asarray(values[v.name], dtype=float))
        if v.scale == ("T", "T"):
            return _from_diag(dg, RESOLVE_SPREAD)
        if v.scale == ("Tinv", "Tinv"):
            with np.errstate(divide="ignore"):
                return _from_diag(1.0 / dg, RESOLVE_SPREAD) if np.all(dg > 0) else None
    return None
