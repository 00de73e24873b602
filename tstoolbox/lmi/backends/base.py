"""The back-end interface: one abstract class, one result type.

Every back end receives the same `LMIProgram` and solves

    maximize t   s.t.   F_k(y) + t I ⪯ 0  (strict LMIs),   G_k(y) ⪯ 0  (the others),   t ≤ t_cap,

returning the stacked decision vector. Verdicts are never taken from the solver: the
certificate ([`tstoolbox.lmi.engine.certificate`][tstoolbox.lmi.engine.certificate]) rebuilds every LMI from the
returned numbers.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..engine.program import LMIProgram, StandardForm
from .settings import validate_settings

__all__ = ["Backend", "Equilibrated", "SolveResult", "equilibrate"]


@dataclass(frozen=True)
class SolveResult:
    """What a back end returns.

    status : {"optimal", "infeasible", "inaccurate", "error"}
        The solver's own claim (mapped to this vocabulary); ``"infeasible"`` means the solver
        reports primal infeasibility (possible only through non-strict constraints, since ``t``
        is free below its cap).
    y : array or None
        Stacked decision vector, the margin variable ``t`` last.
    solver : str
        ``"<backend>/<solver>"``, e.g. ``"native/clarabel"``.
    solver_time : float
        The solver's own reported time (seconds); wall time of the solver call when the
        solver reports none.
    build_time : float
        Time spent turning the program into this back end's input (seconds).
    raw_status : str
        The solver's status string, unmapped.
    duals : tuple of arrays or None
        Dual matrices ``Z_k ⪰ 0`` of the LMIs ``−F_k − tI ⪰ 0`` (same order as the program's
        LMIs), used for the Farkas check of infeasibility verdicts.
    iterations : int
        Solver iterations (−1 when unknown).
    """

    status: str
    y: np.ndarray | None
    solver: str
    solver_time: float
    build_time: float
    raw_status: str = ""
    duals: tuple | None = None
    iterations: int = -1

    @property
    def t(self) -> float:
        return float("nan") if self.y is None else float(self.y[-1])


class Backend(ABC):
    """Abstract LMI back end. Subclasses set ``name`` and ``solvers`` and implement ``solve``."""

    name: str = ""
    solvers: tuple[str, ...] = ()

    @abstractmethod
    def solve(self, program: LMIProgram, solver: str, *, verbose: bool = False,
              settings: dict | None = None) -> SolveResult:
        """Solve ``program`` with ``solver`` (one of `solvers`)."""

    def available(self, solver: str) -> bool:
        """Whether ``solver`` can be used with this back end here."""
        return solver in self.solvers

    def check_settings(self, solver: str, settings: dict) -> None:
        """Raise ``InvalidInputError`` for settings ``solver`` would not accept (before any solve).

        Checked against what the solver accepts (`tstoolbox.lmi.backends.settings`: the IPM's
        keyword parameters, ``clarabel.DefaultSettings`` fields, CVXOPT/SCS options, picos
        option names); back ends for other solvers may override this.
        """
        validate_settings(self.name, solver, settings)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(solvers={self.solvers})"


@dataclass(frozen=True)
class Equilibrated:
    """Standard-form data with every LMI block divided by the size of its own entries.

    ``(F_k + w_k t I) / σ_k ⪯ 0`` is the same constraint as ``F_k + w_k t I ⪯ 0`` (a positive
    scalar congruence), so ``y`` and ``t`` keep their meaning; only the numbers handed to the
    solver are of comparable size in every block. ``σ_k`` is the geometric mean of the
    magnitudes of block ``k``'s nonzero entries (constant and coefficients of the decision
    variables, not of ``t``), applied only when it lies outside ``[1e-3, 1e3]``. Solvers' own
    equilibration is bounded (Clarabel limits its scaling factors to ``[1e-4, 1e4]``), so
    without this a block with entries ``10¹¹`` next to one with entries ``10⁻¹⁰`` — a gain
    bound beside a time-scaled Lyapunov LMI — defeats them. Duals of the scaled blocks are
    ``σ_k Z_k``: `unscale_duals`
    maps them back. The margin ``t`` keeps its absolute meaning (its column is scaled with the rows).
    """

    A: sp.csc_matrix
    b: np.ndarray
    sigma: np.ndarray
    A_full: sp.csc_matrix = field(default_factory=lambda: sp.csc_matrix((0, 0)))
    b_full: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def unscale_duals(self, duals: tuple | None) -> tuple | None:
        """Dual matrices of the scaled blocks → those of the program's own LMIs."""
        if duals is None:
            return None
        return tuple(None if Z is None else np.asarray(Z, dtype=float) / s
                     for Z, s in zip(duals, self.sigma, strict=True))


def equilibrate(sf: StandardForm) -> Equilibrated:
    """Per-LMI scalar equilibration of ``sf`` (see `Equilibrated`).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> prog = LMIProgram(); X = prog.symmetric("X", 1)
    >>> prog.add("big", 1e11 * X); prog.add("small", -1e-10 * X)
    >>> np.log10(equilibrate(prog.standard_form()).sigma).round(6).tolist()
    [11.0, -10.0]
    """
    rows_per = np.array([s * (s + 1) // 2 for s in sf.sizes], dtype=np.intp)
    # σ_k: geometric mean of the magnitudes of the block's nonzero entries (constant and
    # coefficients): the block's typical size. (Its largest entry would do for blocks of one
    # size, but a block that mixes sizes — Bw·τ ~ 1e6 next to A X ~ 1 in a bounded-real LMI —
    # would then push its small terms out of the solver's reach.)
    Ay = sf.A[:, : sf.t_index].tocoo()
    blk = np.repeat(np.arange(len(sf.sizes)), rows_per)
    logs = np.zeros(len(sf.sizes))
    cnt = np.zeros(len(sf.sizes))
    nzA = Ay.data != 0
    np.add.at(logs, blk[Ay.row[nzA]], np.log(np.abs(Ay.data[nzA])))
    np.add.at(cnt, blk[Ay.row[nzA]], 1.0)
    nzb = sf.b != 0
    np.add.at(logs, blk[nzb], np.log(np.abs(sf.b[nzb])))
    np.add.at(cnt, blk[nzb], 1.0)
    sig = np.where(cnt > 0, np.exp(logs / np.maximum(cnt, 1.0)), 1.0)
    sig = np.where((sig > 0) & np.isfinite(sig), sig, 1.0)
    # only blocks outside the range the solvers' own equilibration handles are rescaled, so
    # ordinary problems reach the solver exactly as built
    sig = np.where((sig >= 1e-3) & (sig <= 1e3), 1.0, sig)
    if np.all(sig == 1.0):  # nothing rescaled: the same numbers without a sparse product
        return Equilibrated(sf.A, sf.b.copy(), sig, sf.A_full, sf.b_full.copy())
    rs = np.repeat(1.0 / sig, rows_per)
    A = (sp.diags(rs) @ sf.A).tocsc()
    b = sf.b * rs
    A_full, b_full = sf.A_full, sf.b_full
    if sf.A_full.shape[0] > 0:
        rf = np.repeat(1.0 / sig, np.asarray(sf.sizes, dtype=np.intp) ** 2)
        A_full = (sp.diags(rf) @ sf.A_full).tocsc()
        b_full = sf.b_full * rf
    return Equilibrated(A, b, sig, A_full, b_full)
