"""State scaling as a reduction: ``apply`` to the data, ``invert`` on the decision matrices.

The LMIs of a problem in scaled states ``x̃ = T⁻¹ x`` (``T = diag(t)``) are congruent to the
original ones, so the verdict is the same; only the numbers are better conditioned — which
matters for plants whose states span decades (the pendubot's span six). The data transform by
their role ([StateData][tstoolbox.lmi.problem.StateData]); each decision matrix maps back by the
law it was declared with (``value = left · scaled · right``, see
[ScaleLaw][tstoolbox.lmi.program.ScaleLaw]), so no front end handles the transform itself.

Examples
--------
>>> import numpy as np
>>> from tstoolbox.lmi.program import LMIProgram
>>> from tstoolbox.lmi.scaling import StateScaling
>>> prog = LMIProgram()
>>> _ = prog.symmetric("X", 2, scale=("T", "T")); _ = prog.full("M0", 1, 2, scale=(None, "T"))
>>> sc = StateScaling(np.array([2.0, 0.5]))
>>> out = sc.invert({"X": np.eye(2), "M0": np.ones((1, 2))}, prog)
>>> out["X"], out["M0"]
(array([[4.  , 0.  ],
       [0.  , 0.25]]), array([[2. , 0.5]]))
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from .problem import StateData
from .program import LMIProgram, side_diagonal

__all__ = ["StateScaling", "choose_scaling", "lyapunov_hint", "riccati_hint", "scaling_from_values"]

#: A scaling is applied only when the states' scales differ by more than this factor.
MIN_SPREAD = 3.0
#: The re-solve in the scaling of the answer's own Lyapunov matrix needs at least this spread.
RESOLVE_SPREAD = 9.0


@dataclass(frozen=True)
class StateScaling:
    """``x = T x̃`` with ``T = diag(t)``; ``t`` normalized to geometric mean 1."""

    t: np.ndarray

    def apply(self, d: StateData) -> StateData:
        """The data in scaled coordinates."""
        return d.scaled(self.t)

    def invert(self, values: Mapping[str, np.ndarray], prog: LMIProgram) -> dict[str, np.ndarray]:
        """Decision matrices of the scaled problem → original coordinates, by declared law."""
        t = self.t
        out = dict(values)
        for v in prog.variables:
            if v.name not in values:
                continue
            val = np.asarray(values[v.name], dtype=float)
            left, right = v.scale
            # a block variable (a relaxation's slack over a q-row region LMI, or over a
            # bounded-real-lemma block) maps back blockwise by its declared law
            dl = side_diagonal(left, t, val.shape[0])
            dr = side_diagonal(right, t, val.shape[1])
            if dl is not None:
                val = dl[:, None] * val
            if dr is not None:
                val = val * dr[None, :]
            out[v.name] = val
        return out

    def describe(self) -> str:
        """A note for the certificate's description."""
        return (f"solved in scaled states x̃ = T⁻¹x, T = diag(t), t ∈ [{self.t.min():.3g}, "
                f"{self.t.max():.3g}] (congruent LMIs; decision matrices mapped back by their "
                "declared laws, e.g. X = T X̃ T)")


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
    """``S⁻¹`` for the LQR Riccati solution ``S`` of ``(A, B)`` with ``Q = I, R = I`` (scipy)."""
    n, m = B.shape
    if discrete:
        S = sla.solve_discrete_are(A, B, np.eye(n), np.eye(m))
    else:
        S = sla.solve_continuous_are(A, B, np.eye(n), np.eye(m))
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
    """The scaling to solve in: from ``option`` (``"auto"``, None/False, or ``t``) and a hint.

    ``"auto"`` uses ``t_k = sqrt(X_kk)`` of the hint matrix (a Lyapunov-like ``X``), and no
    scaling when the spread is below `MIN_SPREAD` or the hint failed; an array gives ``t``.
    """
    if option is None or option is False:
        return None
    if isinstance(option, str):
        if hint is None:
            return None
        return _from_diag(np.diag(hint), MIN_SPREAD)
    from .._validation import as_finite_array
    from ..errors import InvalidInputError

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
