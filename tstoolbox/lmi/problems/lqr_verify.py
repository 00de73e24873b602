"""LQR-then-verify: discrete LQR at every vertex, then a common-Lyapunov check of the PDC loop.

1. At each vertex ``(A_i, B_i)`` of a *discrete* TS model: ``K_dlqr,i = control.dlqr(A_i, B_i, Q, R)``
   (made for ``u = −K x``), so the PDC gains are ``K_i = −K_dlqr,i`` (``u = Σ_j h_j K_j x``).
   The Riccati equation is solved with ``method="scipy"`` (``scipy.linalg.solve_discrete_are``,
   balanced): python-control would otherwise switch to slycot whenever it is installed, and
   slycot's solver was measured 0.35 % off on the pendubot's badly scaled vertices.
2. [`tstoolbox.verify_pdc`][tstoolbox.verify_pdc] on ``Disk(0, 1 + delta_r)``.
3. ``min_radius``: the smallest ``ρ`` for which the same conditions admit a common ``X`` on
   ``Disk(0, ρ)`` (a generalized eigenvalue problem, solved by bisection to ``radius_tol``).
   Every feasible step tightens the upper end to the radius its ``X`` actually certifies,
   ``max_k ‖X^{-1/2} S_k X^{1/2}‖₂ / W_k`` (``S_k``, ``W_k`` the combined closed-loop matrix and
   weight of condition ``k``), re-checked in numpy with the certificate margin rule.

**Read the radius correctly.** A common X on ``Disk(0, ρ)`` gives ``‖x_k‖ ≤ c ρ^k ‖x_0‖`` for
every membership sequence. Only ``ρ < 1`` certifies asymptotic stability; a certificate on a
disk of radius ``≥ 1`` (for instance ``1 + delta_r``) certifies **no** asymptotic stability —
it bounds the growth rate, nothing more.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._exports import deprecated_names
from ..._validation import as_finite_array
from ...errors import InvalidInputError, UnstabilizableError
from ...model.regions import Disk
from ...model.tsmodel import TSModel
from ..blocks.combine import pdc_conditions
from ..blocks.relaxations import get_relaxation
from ..engine.certificate import Certificate, CertificateFields
from ..engine.design import front_end
from ..engine.inputs import check_model
from ..engine.optimize import Objective, optimize
from ..engine.options import SolveOptions, merge_options
from ..engine.results import bracket_status
from .verify import VerifyPDCProblem, verify_pdc

__all__ = ["LQRVerifyDesign", "lqr_then_verify"]


@dataclass(frozen=True, repr=False)
class LQRVerifyDesign(CertificateFields):
    """Result of [`lqr_then_verify`][tstoolbox.lqr_then_verify].

    Attributes
    ----------
    K : array (r, m, n)
        PDC gains ``−K_dlqr,i`` (convention ``u = Σ_j h_j K_j x``).
    K_dlqr : array (r, m, n)
        The gains exactly as ``control.dlqr`` returned them (``u = −K x``).
    S : array (r, n, n)
        The vertex Riccati solutions.
    vertex_poles : array (r, n)
        Eigenvalues of ``A_i + B_i K_i`` (each LQR loop alone).
    certificate : Certificate
        [`verify_pdc`][tstoolbox.verify_pdc] on ``Disk(0, radius)``.
    status : str
        ``certificate.status``.
    radius : float
        ``1 + delta_r``.
    min_radius : float
        Smallest certified radius (upper end of the final bracket; a common X for these gains
        exists on ``Disk(0, min_radius)``, checked with the margin rule). ``nan`` if none found.
    min_radius_lower : float
        Lower end of the bracket: ``max`` of the necessary bound (spectral radius of the closed
        loop at the vertices and pair mid-points) and the radii the solver proved infeasible.
    radius_tol : float
        Requested bracket width.
    min_radius_certificate : Certificate or None
        The certificate of the last feasible bisection solve.
    asymptotically_stable : bool
        True only when ``min_radius < 1`` (a certified common quadratic Lyapunov function).
    n_solves : int
        LMI solves used by the bisection.
    total_time : float
        End-to-end seconds of [`lqr_then_verify`][tstoolbox.lqr_then_verify] (dlqr, verification and
        bisection); ``certificate.total_time`` is the verification alone.
    X, P, variables, solver, solver_time, margin
        Read-only, from ``certificate`` (the verification on ``Disk(0, radius)``).
    """

    K: np.ndarray
    K_dlqr: np.ndarray
    S: np.ndarray
    vertex_poles: np.ndarray
    certificate: Certificate
    status: str
    radius: float
    min_radius: float
    min_radius_lower: float
    radius_tol: float
    min_radius_certificate: Certificate | None
    asymptotically_stable: bool
    n_solves: int
    bracket_note: str = ""
    total_time: float = float("nan")

    @property
    def X(self) -> np.ndarray | None:
        """Common ``X`` on ``Disk(0, radius)`` (``certificate.X``)."""
        return self.certificate.X

    @property
    def P(self) -> np.ndarray | None:
        """``P = X⁻¹`` (``certificate.P``; None unless feasible)."""
        return self.certificate.P

    def _summary_lines(self) -> list[str]:
        """Plain-language verdict."""
        r = self.K.shape[0]
        lines = [
            f"LQR at {r} vertices; verify_pdc on Disk(0, {self.radius:g}): "
            f"{self.status.upper()}, {self.certificate._margin_phrase()} "
            f"({self.certificate.conditions} conditions).",
        ]
        if np.isfinite(self.min_radius):
            lines.append(
                f"Smallest radius with a common Lyapunov matrix: {self.min_radius:.6f} "
                f"(bracket [{self.min_radius_lower:.6f}, {self.min_radius:.6f}], "
                f"tol {self.radius_tol:g}, {self.n_solves} solves)."
            )
        else:
            lines.append("No radius with a common Lyapunov matrix was found.")
        if self.asymptotically_stable:
            lines.append(
                f"ρ = {self.min_radius:.6f} < 1: the PDC closed loop is asymptotically stable "
                "(common quadratic Lyapunov function; ‖x_k‖ ≤ c ρ^k ‖x_0‖)."
            )
        else:
            lines.append(
                "No certified radius below 1: a radius ≥ 1 certifies NO asymptotic stability "
                "(it only bounds the growth, ‖x_k‖ ≤ c ρ^k ‖x_0‖)."
            )
        if self.bracket_note:
            lines.append(self.bracket_note)
        return lines

    def _repr_body(self) -> str:
        return (
            f"status={self.status!r}, radius={self.radius:g}, "
            f"min_radius={self.min_radius:.6f}, asymptotically_stable={self.asymptotically_stable}"
            f"{'' if self.asymptotically_stable else ' (radius >= 1 certifies NO asymptotic stability)'}"
        )


def _check_weight(W: Any, size: int, name: str, definite: bool) -> np.ndarray:
    W = as_finite_array(W, name)
    if W.ndim == 0 and size == 1:
        W = W.reshape(1, 1)
    if W.shape != (size, size):
        raise InvalidInputError(f"{name} must have shape ({size}, {size}); received {W.shape}.")
    if not np.allclose(W, W.T, atol=1e-12 * max(1.0, np.abs(W).max())):
        raise InvalidInputError(f"{name} must be symmetric; received an asymmetric matrix.")
    ev = np.linalg.eigvalsh(W)
    tol = 1e-12 * max(1.0, np.abs(ev).max())
    if (definite and ev[0] <= tol) or (not definite and ev[0] < -tol):
        kind = "positive definite" if definite else "positive semidefinite"
        raise InvalidInputError(f"{name} must be {kind}; its smallest eigenvalue is {ev[0]:.3g}.")
    return W


def _stabilizable(A: np.ndarray, B: np.ndarray) -> tuple[bool, complex | None]:
    n = A.shape[0]
    scale = max(1.0, np.abs(A).max(), np.abs(B).max())
    for lam in np.linalg.eigvals(A):
        if abs(lam) < 1.0 - 1e-10:
            continue
        M = np.hstack([lam * np.eye(n) - A, B.astype(complex)])
        sv = np.linalg.svd(M, compute_uv=False)
        if sv[-1] <= 1e-10 * scale * n:
            return False, complex(lam)
    return True, None


def _radius_of(X: np.ndarray, mats: list[tuple[np.ndarray, float]]) -> float:
    """Radius certified by X: max_k ‖X^{-1/2} S_k X^{1/2}‖₂ / W_k."""
    w, V = np.linalg.eigh(X)
    if w[0] <= 0:
        return np.inf
    Xh = (V * np.sqrt(w)) @ V.T
    Xih = (V / np.sqrt(w)) @ V.T
    S = np.stack([m for m, _ in mats])
    W = np.array([wt for _, wt in mats])
    return float(np.max(np.linalg.norm(Xih @ S @ Xh, ord=2, axis=(1, 2)) / W))


def _check_disk(X: np.ndarray, mats: list[tuple[np.ndarray, float]], rho: float,
                margin: float) -> bool:
    """Numpy re-check of [[−ρ W X, S X], [(S X)ᵀ, −ρ W X]] ≺ 0 with the margin rule."""
    n = X.shape[0]
    S = np.stack([m for m, _ in mats])
    W = np.array([wt for _, wt in mats])[:, None, None]
    SX = S @ X
    F = np.zeros((len(mats), 2 * n, 2 * n))
    F[:, :n, :n] = -rho * W * X
    F[:, n:, n:] = -rho * W * X
    F[:, :n, n:] = SX
    F[:, n:, :n] = SX.transpose(0, 2, 1)
    Fa = np.zeros_like(F)
    Fa[:, :n, :n] = rho * W * np.abs(X)
    Fa[:, n:, n:] = rho * W * np.abs(X)
    Fa[:, :n, n:] = np.abs(S) @ np.abs(X)
    Fa[:, n:, :n] = Fa[:, :n, n:].transpose(0, 2, 1)
    lam = np.linalg.eigvalsh(F)[:, -1]
    sc = np.linalg.eigvalsh(Fa)[:, -1]
    return bool(np.all(lam <= -margin * sc)) and np.linalg.eigvalsh(X)[0] > margin * np.abs(X).max()


@front_end
def lqr_then_verify(
    model: TSModel,
    Q: Any,
    R: Any,
    delta_r: float = 5e-4,
    *,
    radius_tol: float = 1e-4,
    max_solves: int = 40,
    relaxation: Any = "tanaka-wang",
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> LQRVerifyDesign:
    """Discrete LQR at each vertex, then [`verify_pdc`][tstoolbox.verify_pdc] on
    ``Disk(0, 1 + delta_r)``.

    Conditions: those of [`verify_pdc`][tstoolbox.verify_pdc] with ``K_i = −K_dlqr,i`` — diagonal
    when all B_i are equal, else Tanaka–Wang pairwise on
    ``Υ(G) = [[−ρ X, G X], [(G X)ᵀ, −ρ X]] ≺ 0``. ``min_radius`` is the smallest such ρ, to
    ``radius_tol`` (bisection, see the module docstring). A radius ``≥ 1`` certifies **no**
    asymptotic stability; ``asymptotically_stable`` is True only for a certified radius below 1.

    Parameters
    ----------
    model : TSModel
        A **discrete** model (``model.dt`` set); see
        [`tstoolbox.discretize`][tstoolbox.model.discretize.discretize].
    Q : array (n, n)
        State weight, symmetric positive semidefinite.
    R : array (m, m)
        Input weight, symmetric positive definite.
    delta_r : float
        Radius increment: the verification disk is ``Disk(0, 1 + delta_r)`` (``> -1``).
    radius_tol : float
        Width of the final ``min_radius`` bracket.
    max_solves : int
        Cap on bisection solves.
    relaxation : {"tanaka-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
        Passed to [verify_pdc][tstoolbox.verify_pdc].
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

    Raises
    ------
    InvalidInputError
        Continuous model, bad Q/R/delta_r.
    UnstabilizableError
        A vertex ``(A_i, B_i)`` is not stabilizable (or ``dlqr`` fails there); the message
        names the vertex.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, lqr_then_verify
    >>> A = np.array([[[1.0, 0.1], [0.0, 1.0]], [[1.0, 0.1], [0.05, 1.0]]])
    >>> B = np.array([[[0.0], [0.1]], [[0.0], [0.12]]])
    >>> res = lqr_then_verify(TSModel.from_vertices(A, B, dt=0.1), np.eye(2), np.eye(1))
    >>> res.status, res.asymptotically_stable, bool(res.min_radius < 1)
    ('feasible', True, True)
    """
    t0 = time.perf_counter()
    so = merge_options(lqr_then_verify, options, solve_options)  # checked before any dlqr
    relax = get_relaxation(relaxation)
    model = check_model(model)
    Q, R, delta_r, radius_tol = _check_inputs(model, Q, R, delta_r, radius_tol, max_solves)
    Kd, S = _vertex_lqr(model, Q, R)
    K = -Kd
    G = model.A + model.B @ K
    poles = np.linalg.eigvals(G)

    radius = 1.0 + delta_r
    cert = verify_pdc(model, K, Disk(0.0, radius), relaxation=relax, options=so)
    lo, hi, best, n_solves, note = _min_radius(model, K, relax, so, cert, radius, poles,
                                               radius_tol, max_solves)
    min_radius = float(hi) if np.isfinite(hi) else float("nan")
    stable = bool(np.isfinite(hi) and hi < 1.0)
    for a in (K, Kd, S, poles):
        a.setflags(write=False)
    return LQRVerifyDesign(
        K=K, K_dlqr=Kd, S=S, vertex_poles=poles, certificate=cert, status=cert.status,
        radius=radius, min_radius=min_radius, min_radius_lower=float(lo), radius_tol=radius_tol,
        min_radius_certificate=best, asymptotically_stable=stable, n_solves=n_solves,
        bracket_note=note.strip(), total_time=time.perf_counter() - t0,
    )


def _check_inputs(model: TSModel, Q: Any, R: Any, delta_r: Any, radius_tol: Any,
                  max_solves: Any) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Stage 1 of `lqr_then_verify`: a discrete model, the weights and the bisection settings."""
    if not model.is_discrete:
        raise InvalidInputError(
            "lqr_then_verify needs a DISCRETE TS model (model.dt is None here); discretize it "
            "first, e.g. tstoolbox.discretize(model, Ts)."
        )
    n, m = model.n_states, model.n_inputs
    Q = _check_weight(Q, n, "Q", definite=False)
    R = _check_weight(R, m, "R", definite=True)
    try:
        delta_r = float(delta_r)
    except (TypeError, ValueError):
        raise InvalidInputError(f"delta_r must be a real number; received {delta_r!r}.") from None
    if not np.isfinite(delta_r) or delta_r <= -1.0:
        raise InvalidInputError(f"delta_r must be finite and > -1; received {delta_r!r}.")
    try:
        radius_tol = float(radius_tol)
    except (TypeError, ValueError):
        raise InvalidInputError(f"radius_tol must be a number; received {radius_tol!r}.") from None
    if not np.isfinite(radius_tol) or radius_tol <= 0:
        raise InvalidInputError(f"radius_tol must be finite and > 0; received {radius_tol!r}.")
    if not isinstance(max_solves, int) or max_solves < 0:
        raise InvalidInputError(f"max_solves must be an int >= 0; received {max_solves!r}.")
    return Q, R, delta_r, radius_tol


def _vertex_lqr(model: TSModel, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stage 2 of `lqr_then_verify`: ``control.dlqr`` at every vertex (gains ``Kd``, Riccati ``S``)."""
    import control  # python-control is heavy to import: only when an LQR design is asked for

    n, m, r = model.n_states, model.n_inputs, model.n_vertices
    Kd = np.empty((r, m, n))
    S = np.empty((r, n, n))
    for i in range(r):
        ok, lam = _stabilizable(model.A[i], model.B[i])
        if not ok:
            assert lam is not None
            raise UnstabilizableError(
                f"vertex {i} is not stabilizable: its mode λ = {lam:.6g} "
                f"(|λ| = {abs(lam):.6g} ≥ 1) is uncontrollable from B_{i}; no dlqr gain exists."
            )
        try:
            Ki, Si, _ = control.dlqr(model.A[i], model.B[i], Q, R, method="scipy")
        except Exception as exc:  # control raises LinAlgError / ControlArgument
            raise UnstabilizableError(
                f"control.dlqr failed at vertex {i}: {exc} — check that "
                f"(A_{i}, B_{i}) is stabilizable and (Q^½, A_{i}) detectable."
            ) from exc
        Kd[i], S[i] = np.asarray(Ki), np.asarray(Si)
    return Kd, S


def _min_radius(model: TSModel, K: np.ndarray, relax: Any, so: SolveOptions, cert: Certificate,
                radius: float, poles: np.ndarray, radius_tol: float, max_solves: int) -> tuple[
        float, float, Certificate | None, int, str]:
    """Stage 3 of `lqr_then_verify`: ``min_radius`` by bisection, ``(lo, hi, best, n_solves, note)``."""
    n = model.n_states
    # ---- min_radius by bisection ---------------------------------------------------------
    _, combos, _, _ = pdc_conditions(model, K, relax)
    mats = []
    for c in combos:
        Sm = np.zeros((n, n))
        for i, j, w in c.weights:
            Sm = Sm + w * (model.A[i] + model.B[i] @ K[j])
        mats.append((Sm, c.total))
    margin = so.margin
    # necessary lower bound: closed loop at vertices and pair mid-points (h_i = h_j = 1/2)
    Gall = model.A[:, None] + model.B[:, None] @ K[None, :]  # (r, r, n, n): A_i + B_i K_j
    mid = (Gall.diagonal(axis1=0, axis2=1).transpose(2, 0, 1)[:, None]
           + Gall.diagonal(axis1=0, axis2=1).transpose(2, 0, 1)[None, :]
           + Gall + Gall.transpose(1, 0, 2, 3)) / 4.0
    lo = float(max(np.abs(poles).max(), np.abs(np.linalg.eigvals(mid)).max()))
    hi = np.inf
    best: Certificate | None = None
    note = ""

    def _tighten(c: Certificate, rho: float) -> float:
        X = np.asarray(c.X)
        cand = _radius_of(X, mats) * (1.0 + 10 * margin) + 1e-15
        if cand < rho and _check_disk(X, mats, cand, margin):
            return cand
        return rho

    if cert.status == "feasible":
        hi = _tighten(cert, radius)
        best = cert
    # X = I certifies max_k ‖S_k‖ / W_k
    eye_r = _radius_of(np.eye(n), mats) * (1.0 + 10 * margin) + 1e-15
    if eye_r < hi and _check_disk(np.eye(n), mats, eye_r, margin):
        hi = eye_r
    if bracket_status(cert) == "infeasible" and radius > lo:
        lo = radius

    n_solves = 0
    if hi - lo > radius_tol and max_solves > 0:
        # the engine's certified routine: every feasible X is tightened to the radius it
        # certifies (`_radius_of`), re-checked on the rebuilt verify_pdc problem
        objective = Objective(
            "ρ", "minimize", lambda rho: VerifyPDCProblem(model, K, Disk(0.0, rho), relax), bound=lo,
            bound_reason="spectral radius of the frozen closed loops",
            certifies=lambda values, _out: _radius_of(np.asarray(values["X"]), mats),
            certified=hi if np.isfinite(hi) else math.nan, atol=radius_tol,
            steps=(10 * margin, 1e-4, 1e-2))
        opt = optimize(objective, so, rtol=0.0, max_solves=max_solves)
        res = opt.bracket
        assert res is not None
        n_solves = res.n_solves
        lo, hi = res.lower, min(hi, res.upper)
        if opt.by_step and opt.found:
            best = opt.certificate
        if res.inaccurate_steps:
            note += (" Some bisection solves were 'inaccurate' and were treated as infeasible, "
                     "so min_radius_lower is not proved.")
    if hi - lo > radius_tol:
        note = f"Bracket not closed to {radius_tol:g} within max_solves={max_solves}. {note}"
    return lo, hi, best, n_solves, note

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"LQRVerifyResult": ("LQRVerifyDesign", LQRVerifyDesign)})
