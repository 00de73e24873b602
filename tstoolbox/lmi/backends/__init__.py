"""LMI back ends behind one interface (`Backend`).

| name | solvers | notes |
| --- | --- | --- |
| native | ipm, clarabel, cvxopt | built-in block IPM, or direct to the solver |
| cvxpy | clarabel, scs, cvxopt | vectorized cvxpy problem |
| picos | cvxopt | vectorized picos problem |

``backend="auto", solver="auto"`` resolves with `resolve`.

Examples
--------
>>> from tstoolbox.lmi.backends import resolve
>>> b, s = resolve("auto", "auto", n_rows=2000)
>>> b.name, s
('native', 'ipm')
"""

from __future__ import annotations

from ...errors import InvalidInputError
from .base import Backend, SolveResult
from .cvxpy_backend import CvxpyBackend
from .native import NativeBackend
from .picos_backend import PicosBackend

__all__ = ["BACKENDS", "Backend", "CvxpyBackend", "NativeBackend", "PicosBackend", "SolveResult",
           "register_backend", "resolve", "solver_names"]

#: The registered back ends by name, in order of preference: for a named solver with
#: ``backend="auto"`` the first back end offering it is used.
BACKENDS: dict[str, Backend] = {}

#: ``backend="auto", solver="auto"``: the default pair, and the pair for the tiniest problems
#: (blocks of size ≤ 4 and at most 200 scalar LMI rows), where native Clarabel was measured
#: 1–2 ms faster (4.0 vs 6.4 ms for n = 2, r = 2); see ``docs/performance.md``.
AUTO_DEFAULT = ("native", "ipm")
AUTO_TINY = ("native", "clarabel")
TINY_MAX_BLOCK = 4
TINY_MAX_ROWS = 200


def register_backend(backend: Backend) -> Backend:
    """Make ``backend`` (a [Backend][tstoolbox.lmi.backends.base.Backend] with a ``name`` and
    ``solvers``) available by name to every front end; registered last = lowest preference."""
    if not isinstance(backend, Backend) or not backend.name or not backend.solvers:
        raise InvalidInputError(
            f"register_backend needs a Backend instance with a name and solvers; received "
            f"{backend!r}.")
    BACKENDS[backend.name] = backend
    return backend


for _be in (NativeBackend(), CvxpyBackend(), PicosBackend()):
    register_backend(_be)


def solver_names() -> list[str]:
    """Every solver name some registered back end offers (in preference order)."""
    out: list[str] = []
    for be in BACKENDS.values():
        out += [s for s in be.solvers if s not in out]
    return out


def resolve(backend: str | Backend = "auto", solver: str = "auto", *,
            n_rows: int = 0, max_block: int = 0) -> tuple[Backend, str]:
    """Pick the back end and solver, from the registry (`BACKENDS`).

    ``auto`` rules, from measurements (``docs/performance.md``, section "LMI engine"): the
    built-in block interior-point method (``native``/``ipm``) is the fastest on TS-shaped
    problems — many small LMIs over few variables. A named ``solver`` with ``backend="auto"``
    runs on the first registered back end that offers it (natively when it can; ``scs`` and any
    other cvxpy solver through cvxpy); with a named ``backend`` and ``solver="auto"`` the back
    end's first solver is used (Clarabel for cvxpy, CVXOPT for picos). Only for the tiniest
    problems is native Clarabel measurably faster, and ``auto`` picks it there (`AUTO_TINY`).
    """
    if isinstance(backend, Backend):
        be = backend
    elif not isinstance(backend, str) or (backend != "auto" and backend not in BACKENDS):
        raise InvalidInputError(
            f"backend must be 'auto' or one of {sorted(BACKENDS)}; received {backend!r}."
        )
    elif backend == "auto":
        if not isinstance(solver, str):
            raise InvalidInputError(f"solver must be a string; received {solver!r}.")
        if solver == "auto":
            tiny = 0 < max_block <= TINY_MAX_BLOCK and 0 < n_rows <= TINY_MAX_ROWS
            name, solver = AUTO_TINY if tiny else AUTO_DEFAULT
            return BACKENDS[name], solver
        # the first back end offering it, asking no further one: a back end's list may be
        # costly to read (cvxpy's installed solvers: ~3 ms per call, issue 25)
        first = next((b for b in BACKENDS.values() if solver in b.solvers), None)
        if first is None:
            raise InvalidInputError(
                f"solver must be 'auto' or one of {solver_names()}; received {solver!r}."
            )
        be = first
    else:
        be = BACKENDS[backend]
    if solver == "auto":
        solver = be.solvers[0]
    if not isinstance(solver, str) or solver not in be.solvers:
        raise InvalidInputError(
            f"solver {solver!r} is not offered by the {be.name!r} back end; use one of "
            f"{be.solvers} (or 'auto')."
        )
    return be, solver
