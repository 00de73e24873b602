"""The back-end interface: one abstract class, one result type.

Every back end receives the same `LMIProgram` and solves

    maximize t   s.t.   F_k(y) + t I ⪯ 0  (strict LMIs),   G_k(y) ⪯ 0  (the others),   t ≤ t_cap,

returning the stacked decision vector. Verdicts are never taken from the solver: the
certificate ([`tstoolbox.lmi.certificate`][tstoolbox.lmi.certificate]) rebuilds every LMI from the
returned numbers.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..program import LMIProgram

__all__ = ["Backend", "SolveResult"]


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

        The default accepts any string keys; back ends that can know their solver's options
        override this.
        """
        from ...errors import InvalidInputError

        bad = [k for k in settings if not isinstance(k, str)]
        if bad:
            raise InvalidInputError(
                f"solver_settings keys must be option names (str); received {bad!r}.")

    def __repr__(self) -> str:
        return f"{type(self).__name__}(solvers={self.solvers})"
