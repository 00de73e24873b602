"""Shared plumbing of the LMI front ends: option checks, model checks, solve + certify."""

from __future__ import annotations

import contextlib
import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import as_finite_array, as_positive_scalar
from ..errors import InvalidInputError
from ..tsmodel import TSModel
from .backends import resolve
from .certificate import DEFAULT_MARGIN, Certificate, make_certificate
from .program import LMIProgram

__all__ = ["SolveOptions", "blas_single_thread", "check_gains", "check_model", "solve_and_certify"]


def blas_single_thread() -> Any:
    """Context limiting BLAS to one thread (via threadpoolctl, when installed).

    The LMI problems here are many *small* dense blocks; multithreaded OpenBLAS on such
    matrices spends its time synchronizing — measured 10× slower on 2 cores (136-LMI synthesis:
    12 s with 2 threads, 1.1 s with 1). Without threadpoolctl this is a no-op.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional dependency
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


@dataclass(frozen=True)
class SolveOptions:
    """``backend``, ``solver``, ``margin`` (required relative margin), ``verbose``,
    ``solver_settings`` (passed to the solver)."""

    backend: Any = "auto"
    solver: str = "auto"
    margin: float = DEFAULT_MARGIN
    verbose: bool = False
    solver_settings: dict | None = None

    @classmethod
    def parse(cls, opts: dict[str, Any], allowed_extra: tuple[str, ...] = ()) -> tuple[
            SolveOptions, dict[str, Any]]:
        known = {"backend", "solver", "margin", "verbose", "solver_settings"}
        unknown = set(opts) - known - set(allowed_extra)
        if unknown:
            raise InvalidInputError(
                f"unknown option(s) {sorted(unknown)}; allowed: {sorted(known | set(allowed_extra))}."
            )
        base = {k: opts[k] for k in known if k in opts}
        extra = {k: opts[k] for k in allowed_extra if k in opts}
        so = cls(**base)
        as_positive_scalar(so.margin, "margin")
        if so.solver_settings is not None and not isinstance(so.solver_settings, dict):
            raise InvalidInputError(
                f"solver_settings must be a dict; received {type(so.solver_settings).__name__}."
            )
        return so, extra


def check_model(model: Any, name: str = "model") -> TSModel:
    if not isinstance(model, TSModel):
        raise InvalidInputError(
            f"{name} must be a tstoolbox.TSModel (e.g. TSModel.from_vertices(A, B, dt=...)); "
            f"received {type(model).__name__}."
        )
    return model


def check_gains(model: TSModel, K: Any) -> np.ndarray:
    K = as_finite_array(K, "K")
    r, m, n = model.n_vertices, model.n_inputs, model.n_states
    if K.shape != (r, m, n):
        raise InvalidInputError(
            f"K must have shape (r, m, n) = ({r}, {m}, {n}) (one m×n gain per vertex, "
            f"u = Σ_j h_j K_j x); received shape {K.shape}. For one common gain use "
            f"np.broadcast_to(K, ({r}, {m}, {n}))."
        )
    return K


def solve_and_certify(
    prog: LMIProgram,
    so: SolveOptions,
    *,
    t_start: float,
    problem: str,
    conditions: str,
    description: str,
    region: Any,
    K: np.ndarray | None = None,
    extract_K: Any = None,
    message: str = "",
    extra: dict | None = None,
) -> Certificate:
    t_build = time.perf_counter() - t_start
    n_rows = sum(lmi.size * (lmi.size + 1) // 2 for lmi in prog.lmis)
    max_block = max((lmi.size for lmi in prog.lmis), default=0)
    be, solver = resolve(so.backend, so.solver, n_rows=n_rows, max_block=max_block)
    with blas_single_thread():
        res = be.solve(prog, solver, verbose=so.verbose, settings=so.solver_settings)
        res = dataclasses.replace(res, build_time=res.build_time + t_build)
        return _certify(prog, res, so, t_start, problem, conditions, description, region, K,
                        extract_K, message, extra)


def _certify(prog, res, so, t_start, problem, conditions, description, region, K, extract_K,
             message, extra):
    return make_certificate(
        prog=prog,
        result=res,
        required_margin=float(so.margin),
        problem=problem,
        conditions=conditions,
        description=description,
        region=region,
        K=K,
        t_start=t_start,
        extract_K=extract_K,
        message=message,
        extra=extra,
    )
