"""LEGACY plumbing of the LMI front ends (being retired; issue 10).

New theorems use the problem layer instead: a [Problem][tstoolbox.lmi.problem.Problem] subclass
and [solve_problem][tstoolbox.lmi.pipeline.solve_problem] (see docs/adding-a-theorem.md). This
module keeps the former callback-based API (``SolveOptions.parse``, ``solve_and_certify``,
``make_certificate``) working for the modules not yet ported (hinf, observer, decay, domain);
it is deleted when they are.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from .._validation import as_finite_array
from ..errors import InvalidInputError
from ..tsmodel import TSModel
from .backends import resolve
from .backends.base import SolveResult
from .certificate import DEFAULT_MARGIN, Certificate, LMICheck, check_program, verdict
from .program import LMIProgram

__all__ = [
    "SolveOptions",
    "blas_single_thread",
    "check_gains",
    "check_model",
    "make_certificate",
    "reject_unknown",
    "scale_back",
    "solve_and_certify",
    "solve_with_rescaling",
    "state_scaling",
]


from .pipeline import blas_single_thread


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
        from .options import SolveOptions as _Checked

        _Checked(backend=so.backend, solver=so.solver, margin=so.margin, verbose=so.verbose,
                 solver_settings=so.solver_settings)  # the same checks as every front end
        return so, extra


def reject_unknown(func: Any, unknown: dict[str, Any]) -> None:
    """Raise at once for options ``func`` does not take, naming them and listing the valid ones.

    The valid names are read from ``func``'s signature (its keyword parameters), so the list
    cannot drift from what :func:`help` shows; close matches are suggested.
    """
    if not unknown:
        return
    import difflib
    import inspect

    valid = [
        p.name for p in inspect.signature(func).parameters.values()
        if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name != "model"
    ]
    hints = []
    for name in sorted(unknown):
        close = difflib.get_close_matches(name, valid, n=1)
        hints.append(f"{name!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
    raise InvalidInputError(
        f"{func.__name__}() got unknown option(s) {', '.join(hints)}; valid options: "
        f"{', '.join(valid)}."
    )


def state_scaling(model: TSModel, G: np.ndarray | None, option: Any) -> np.ndarray | None:
    """Diagonal state scaling ``T = diag(t)`` for well-conditioned LMIs (``None``: none).

    ``option="auto"``: ``t_k = sqrt(X_kk)`` from a Lyapunov matrix of one representative
    matrix — ``G`` (a closed-loop vertex, for analysis) made stable by a shift, or, for synthesis
    (``G is None``), the inverse Riccati solution of LQR at vertex 1 with ``Q = I, R = I``.
    The LMIs in ``x̃ = T⁻¹ x`` are congruent to the original ones (``X = T X̃ T``), so the
    verdict is the same; only the numbers are better scaled. An (n,) array gives ``t``
    directly; ``None``/``False`` turns scaling off.
    """
    n = model.n_states
    if option is None or option is False:
        return None
    if isinstance(option, str):
        if option != "auto":
            raise InvalidInputError(f"scaling must be 'auto', None or an (n,) array; got {option!r}.")
        import scipy.linalg as sla

        try:
            if G is None:
                from .scaling import riccati_hint

                Xs = riccati_hint(model.A[0], model.B[0], model.is_discrete)
            elif model.is_discrete:
                rho = float(np.abs(np.linalg.eigvals(G)).max())
                Gs = G / (1.01 * rho) if rho >= 1.0 else G
                Xs = sla.solve_discrete_lyapunov(Gs, np.eye(n))
            else:
                shift = float(np.linalg.eigvals(G).real.max())
                Gs = G - (shift + 0.01 * max(1.0, abs(shift))) * np.eye(n) if shift >= 0 else G
                Xs = sla.solve_continuous_lyapunov(Gs, -np.eye(n))
            d = np.diag(Xs)
            if not np.all(np.isfinite(d)) or np.any(d <= 0):
                return None
            t = np.sqrt(d)
        except Exception:  # any failure: no scaling (the problem is still solved)
            return None
    else:
        t = as_finite_array(option, "scaling")
        if t.shape != (n,) or np.any(t <= 0):
            raise InvalidInputError(
                f"scaling must be an ({n},) array of positive numbers; received {t.shape}."
            )
    t = t / np.exp(np.mean(np.log(t)))  # geometric mean 1
    if np.max(t) / np.min(t) < 3.0:
        return None  # already well scaled
    return t


def scale_back(values: dict[str, np.ndarray], t: np.ndarray) -> dict[str, np.ndarray]:
    """Decision matrices of the problem in ``x̃ = T⁻¹ x`` (``T = diag(t)``) → original ones.

    ``X = T X̃ T`` and ``M_j = M̃_j T`` (names ``"M1"``, ``"M2"``, …); other entries unchanged.
    """
    out = dict(values)
    out["X"] = t[:, None] * values["X"] * t[None, :]
    for name, v in values.items():
        if name.startswith("M") and name[1:].isdigit():
            out[name] = v * t[None, :]
    return out


def solve_with_rescaling(solve: Any, option: Any, margin: float) -> Any:
    """Run ``solve(scaling)``; with ``scaling="auto"``, retry once in the scaling of its own X.

    A Lyapunov matrix is the best diagonal scaling of its own problem: when the first answer
    is not comfortably feasible (``"inaccurate"``, or margin below 100× the required one) and
    its ``X`` is available, the problem is solved again with ``t = sqrt(diag(X))`` and the
    better certificate is kept (feasible first, then the larger margin). ``solve`` returns a
    :class:`Certificate` or an object with ``.certificate``.
    """
    first = solve(option)
    if not (isinstance(option, str) and option == "auto"):
        return first
    c = getattr(first, "certificate", first)
    if c.status == "infeasible" or (c.status == "feasible" and c.margin >= 100 * margin):
        return first
    X = c.X
    if X is None:
        return first
    d = np.diag(np.asarray(X))
    if not np.all(np.isfinite(d)) or np.any(d <= 0) or d.max() / d.min() < 9.0:
        return first  # nothing to gain: X is already balanced
    second = solve(np.sqrt(d))
    c2 = getattr(second, "certificate", second)
    better = (c2.status == "feasible" and c.status != "feasible") or (
        c2.status == c.status and c2.margin > c.margin
    )
    keep, other = (c2, c) if better else (c, c2)
    # both solves count: the solver time is the sum, the total runs from the first start
    merged = dataclasses.replace(
        keep,
        solver_time=keep.solver_time + other.solver_time,
        build_time=keep.build_time + other.build_time,
        total_time=max(keep.total_time, other.total_time),
        message=f"{keep.message} (Re-solved once in the scaling of the first answer's X: "
        f"{c.status} with margin {c.margin:.2e} → {c2.status} with margin {c2.margin:.2e}.)",
    )
    result = second if better else first
    if result is keep:
        return merged
    return dataclasses.replace(result, certificate=merged)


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
    transform: Any = None,
    original: Any = None,
) -> Certificate:
    t_build = time.perf_counter() - t_start
    n_rows = sum(lmi.size * (lmi.size + 1) // 2 for lmi in prog.lmis)
    max_block = max((lmi.size for lmi in prog.lmis), default=0)
    be, solver = resolve(so.backend, so.solver, n_rows=n_rows, max_block=max_block)
    args = (so, t_start, problem, conditions, description, region, K, extract_K, message, extra,
            transform, original)
    with blas_single_thread():
        res = be.solve(prog, solver, verbose=so.verbose, settings=so.solver_settings)
        res = dataclasses.replace(res, build_time=res.build_time + t_build)
        cert = _certify(prog, res, *args)
        weights = _relative_weights(cert)
        if weights is None:
            return cert
        # "inaccurate" only because some strict LMIs are negative definite but short of the
        # *relative* margin: the solve maximized the absolute margin t (F_k + t I ⪯ 0), which
        # is free to grow the terms of an LMI faster than its margin. Re-solve once maximizing
        # the relative margin (F_k + t (s_k / max s) I ⪯ 0, s_k the scales at this answer).
        prog.set_margin_weights(weights)
        try:
            res2 = be.solve(prog, solver, verbose=so.verbose, settings=so.solver_settings)
        finally:
            prog.set_margin_weights(np.ones(len(prog.lmis)))
        cert2 = _certify(prog, res2, *args)
        better = (cert2.status == "feasible") or (
            cert2.status == "inaccurate" and cert2.margin > cert.margin)
        keep = cert2 if better else cert
        return dataclasses.replace(
            keep,
            solver_time=cert.solver_time + cert2.solver_time,
            build_time=cert.build_time + cert2.build_time,
            total_time=time.perf_counter() - t_start,
            message=f"{keep.message} (Re-solved once maximizing the relative margin after an "
            f"'inaccurate' answer with margin {cert.margin:.2e}: now {cert2.status} with margin "
            f"{cert2.margin:.2e}; solver times summed.)",
        )


def _relative_weights(cert: Certificate) -> np.ndarray | None:
    """Per-LMI margin weights for the relative-margin re-solve, or None when it cannot help.

    Only for an "inaccurate" verdict whose failing LMIs are all strict and negative definite
    (``λ_max < 0``): the answer is a solution, just not by the required relative margin.
    """
    if cert.status != "inaccurate" or not cert.lmis:
        return None
    bad = [c for c in cert.lmis if not c.satisfied]
    if not bad:  # the final check in the original coordinates failed: not a margin problem
        return None
    if any(c.kind != "strict" or not c.max_eig < 0 for c in bad):
        return None
    sc = np.array([c.scale for c in cert.lmis])
    return np.clip(sc / sc.max(), 1e-6, 1.0)


def _certify(prog, res, so, t_start, problem, conditions, description, region, K, extract_K,
             message, extra, transform, original):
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
        transform=transform,
        original=original,
    )


def make_certificate(
    *,
    prog: LMIProgram,
    result: SolveResult,
    required_margin: float,
    problem: str,
    conditions: str,
    description: str,
    region: Any,
    K: np.ndarray | None,
    t_start: float,
    extract_K: Any = None,
    message: str = "",
    extra: dict | None = None,
    transform: Any = None,
    original: Any = None,
) -> Certificate:
    """Turn a back end's raw result into a checked :class:`Certificate`.

    ``transform`` maps the decision matrices of a state-scaled problem back to the original
    coordinates (``X = T X̃ T``, ``M_j = M̃_j T``); ``lmis`` are the checks of the solved
    problem. ``original = (program, to_values)`` gives the *same* LMIs built from the original
    model matrices and a function ``to_values(variables, K) -> {name: matrix}`` that derives
    that program's decision values from what the user receives (the back-transformed
    variables and the gains). That final check is independent of the scaled one: a wrong
    back-transform (or gain extraction) fails it and turns "feasible" into "inaccurate".
    """
    v = verdict(prog, result, required_margin)
    status, checks, margin, dchk, msg = v.status, v.checks, v.margin, v.dual, v.message
    variables: dict[str, np.ndarray] = {} if result.y is None else prog.values(result.y)
    if message:
        msg = f"{msg} {message}"
    if status != "feasible":
        msg = f"{msg} What to do: docs/design.md, section 'When it is infeasible or inaccurate'."
    if transform is not None and variables:
        variables = transform(variables)
    X = variables.get("X")
    P = None
    if X is not None and status == "feasible":
        P = np.linalg.inv(X)
        P = 0.5 * (P + P.T)
    if extract_K is not None and variables:
        K = extract_K(variables)
    original_checks: tuple[LMICheck, ...] = ()
    original_margin = float("nan")
    if original is not None and variables:
        oprog, to_values = original
        try:
            y_orig = oprog.vector(to_values(variables, K))
            ok_y = bool(np.all(np.isfinite(y_orig)))
        except (np.linalg.LinAlgError, KeyError, ValueError):
            ok_y = False
        if ok_y:
            original_checks, original_margin = check_program(
                oprog, y_orig, required_margin, equilibrate=True)
        if status == "feasible" and not (ok_y and all(c.satisfied for c in original_checks)):
            status = "inaccurate"
            bad = [c for c in original_checks if not c.satisfied]
            msg = (
                "The solved problem passes the margin rule, but the final check in the original "
                "coordinates (LMIs rebuilt from the model, the returned X and K) fails"
                + (f": {len(bad)} LMI(s), worst {max(bad, key=lambda c: c.violation / c.scale)!r}"
                   if bad else " (no finite values)")
                + " — the mapping back from the solved problem is wrong or too inaccurate."
                " What to do: docs/design.md, section 'When it is infeasible or inaccurate'."
                + (f" {message}" if message else "")
            )
            P = None
    for arr in (X, P, K):
        if arr is not None:
            arr.setflags(write=False)
    for val in variables.values():
        val.setflags(write=False)
    total = time.perf_counter() - t_start
    return Certificate(
        status=status,
        problem=problem,
        conditions=conditions,
        description=description,
        region=region,
        X=X,
        P=P,
        K=K,
        variables=MappingProxyType(variables),
        solver=result.solver,
        solver_status=result.raw_status,
        solver_time=result.solver_time,
        build_time=result.build_time,
        total_time=total,
        margin=margin,
        required_margin=required_margin,
        t=result.t,
        lmis=checks,
        message=msg,
        dual=dchk,
        extra=MappingProxyType(dict(extra or {})),
        original_margin=original_margin,
        original_lmis=original_checks,
    )
