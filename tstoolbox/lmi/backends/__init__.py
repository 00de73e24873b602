"""LMI back ends behind one interface (:class:`Backend`).

========  ==============================  ===========================================
name      solvers                         notes
========  ==============================  ===========================================
native    ipm, clarabel, cvxopt           built-in block IPM, or direct to the solver
cvxpy     clarabel, scs, cvxopt           vectorized cvxpy problem
picos     cvxopt                          vectorized picos problem
========  ==============================  ===========================================

``backend="auto", solver="auto"`` resolves with :func:`resolve`.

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
           "resolve"]

BACKENDS: dict[str, Backend] = {
    "native": NativeBackend(),
    "cvxpy": CvxpyBackend(),
    "picos": PicosBackend(),
}


def resolve(backend: str | Backend = "auto", solver: str = "auto", *,
            n_rows: int = 0, max_block: int = 0) -> tuple[Backend, str]:
    """Pick the back end and solver.

    ``auto`` rules, from measurements (``docs/performance.md``, section "LMI engine"): the
    built-in block interior-point method (``native``/``ipm``) is the fastest on TS-shaped
    problems — many small LMIs over few variables — e.g. 136 LMIs of size 16 over 37 variables:
    ipm ≈ 0.4 s, Clarabel ≈ 7 s, CVXOPT ≈ 4 s (30–40 iterations at 0.13–0.2 s each for the two
    general solvers). A named ``solver`` with ``backend="auto"`` runs natively when it can
    (``scs`` only through cvxpy); with a named ``backend`` and ``solver="auto"`` the back end's
    first solver is used (Clarabel for cvxpy, CVXOPT for picos). Only for the tiniest problems
    (blocks of size ≤ 4, i.e. n ≤ 2, and at most 200 scalar LMI rows) is native Clarabel
    measurably faster (by 1–2 ms: 4.0 vs 6.4 ms for n = 2, r = 2), and ``auto`` picks it there.
    """
    if isinstance(backend, Backend):
        be = backend
    else:
        if not isinstance(backend, str) or (backend != "auto" and backend not in BACKENDS):
            raise InvalidInputError(
                f"backend must be 'auto' or one of {sorted(BACKENDS)}; received {backend!r}."
            )
        if backend == "auto":
            if solver == "auto" and 0 < max_block <= 4 and 0 < n_rows <= 200:
                return BACKENDS["native"], "clarabel"
            if solver in ("auto", "ipm", "clarabel", "cvxopt"):
                be = BACKENDS["native"]
            elif solver == "scs":
                be = BACKENDS["cvxpy"]
            else:
                raise InvalidInputError(
                    f"solver must be 'auto', 'ipm', 'clarabel', 'scs' or 'cvxopt'; received {solver!r}."
                )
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
