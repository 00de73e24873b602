"""LMI back ends behind one interface (:class:`Backend`).

========  ==============================  ===========================================
name      solvers                         notes
========  ==============================  ===========================================
native    clarabel, cvxopt                direct to the solver, no modelling layer
cvxpy     clarabel, scs, cvxopt           vectorized cvxpy problem
picos     cvxopt                          vectorized picos problem
========  ==============================  ===========================================

``backend="auto", solver="auto"`` resolves with :func:`resolve`.

>>> from tstoolbox.lmi.backends import resolve
>>> b, s = resolve("auto", "auto", n_rows=2000)
>>> b.name, s
('native', 'clarabel')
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
            n_rows: int = 0) -> tuple[Backend, str]:
    """Pick the back end and solver.

    ``auto`` rules, from measurements (``docs/performance.md``, section "LMI back ends"): the
    native Clarabel path is the fastest at every measured shape (n = 2…12, r = 2…32), because it
    skips the modelling layer's build; cvxopt is chosen when ``solver="cvxopt"``; with a named
    ``backend`` and ``solver="auto"`` the back end's first solver is used (Clarabel for
    cvxpy, CVXOPT for picos). ``n_rows`` (the number of scalar LMI rows) is accepted so that the
    rule can depend on problem size.
    """
    if isinstance(backend, Backend):
        be = backend
    else:
        if not isinstance(backend, str) or (backend != "auto" and backend not in BACKENDS):
            raise InvalidInputError(
                f"backend must be 'auto' or one of {sorted(BACKENDS)}; received {backend!r}."
            )
        if backend == "auto":
            if solver in ("auto", "clarabel", "cvxopt"):
                be = BACKENDS["native"]
            elif solver == "scs":
                be = BACKENDS["cvxpy"]
            else:
                raise InvalidInputError(
                    f"solver must be 'auto', 'clarabel', 'scs' or 'cvxopt'; received {solver!r}."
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
