"""The built-in IPM over a stack of same-structure problems at once (issue 25, internal).

A feasibility map, a bisection or a robustness check solves the *same* program with different
data hundreds of times. `ipm_solve_batch` runs the path-following method of
`tstoolbox.lmi.backends.ipm` (HKM direction, Mehrotra predictor-corrector, phase 1 for the
non-strict LMIs, the same start, step and stopping rules and constants) on ``B`` such programs
together: every per-block kernel (Cholesky factors, triangular inverses, the Schur products,
eigenvalues of the step tests) is one numpy/LAPACK call over the whole stack ``(B, K, s, s)``
— the idea of batching equal-size cones (CuClarabel) applied to whole problems — and every
per-problem quantity stays per problem:

* **step lengths** ``α_p, α_d`` per problem (each problem's own fraction-to-boundary rule and
  backtracking);
* **stopping** per problem: a problem that meets a stopping rule (or the iteration limit, or
  breaks down numerically) leaves the stack with its own answer, the others go on;
* **Schur systems** ``(B, N, N)``, factored per problem (a problem whose Schur complement is not
  positive definite stops "inaccurate" alone).

The stack takes the dense path of `ipm` for every LMI (``structure="dense"``: the Schur blocks
``⟨U_p, U_q⟩`` from the coefficients; for the small problems batched here it is as cheap as the
Kronecker path and gives the same Schur complement up to rounding). The step length is the
exact rule of ``ipm._step_length`` (``min(1, frac / max_k λ_max(−L_k⁻¹ dS_k L_k⁻ᵀ))``, every
eigenvalue computed in one batched call) without its bracketing shortcut.

Nothing here is a verdict: each answer goes through the certificate on its own, exactly as a
single `ipm_solve` answer does (`tstoolbox.lmi.engine.batch`).

Programs share a structure (`structure_key`) when they have the same LMIs in the same order:
same sizes, kinds, variables (shapes and offsets), which coefficients are nonzero does not
matter (zeros are data), the same margin weights and ``t_cap``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ...errors import SolverError
from ..engine.program import LMIProgram
from .ipm import (
    BACKTRACK,
    MAX_BACKTRACK,
    MEMORY_FRACTION,
    PHASE1_CAP_REL,
    PHASE1_TARGET_REL,
    RAISED,
    SCHUR_REGULARIZATION,
    START_SHIFT_ABS,
    START_SHIFT_REL,
    STEP_FRACTION,
    IPMResult,
    _build,
    _cap,
    _Dense,
    _diag_clear,
    _early_stop,
    _lift_goal,
    _start,
    _step_x,
    _sym,
    available_memory,
    estimate_memory,
)

__all__ = ["ipm_solve_batch", "structure_key"]


def structure_key(prog: LMIProgram) -> tuple[Any, ...] | None:
    """What two programs must share to be solved in one stack; None: not batchable here.

    The LMIs' sizes and kinds, each LMI's variables (by offset and shape), the margin weights
    of the strict LMIs (a relative-margin re-solve, ``t_weight ≠ 1``, is not batched) and
    ``t_cap``. Data (constants, coefficients) may differ.
    """
    rows = []
    for lmi in prog.lmis:
        if lmi.kind == "strict" and lmi.t_weight != 1.0:
            return None
        vs = tuple(sorted((v.offset, v.shape, v.kind) for v in lmi.expr.variables()))
        rows.append((lmi.size, lmi.kind, vs))
    return (prog.n_vars, float(prog.t_cap), tuple(rows))


# ------------------------------------------------------------------------------ the stack
class _Stack:
    """One dense group of `ipm` (same K, s, variable indices) over a stack of problems."""

    def __init__(self, C: np.ndarray, A2: np.ndarray | None, Ais: np.ndarray | None,
                 proto: _Dense, N: int) -> None:
        self.C, self.A2, self.Ais = C, A2, Ais  # (B, K, s, s), (B, K, k, s²), (B, K, s, k s)
        self.proto, self.N = proto, N
        self.K, self.s, self.k = proto.K, proto.s, proto.k
        self.wt, self.wu, self.ids = proto.wt, proto.wu, proto.ids
        self.any_wt, self.any_wu = bool(np.any(self.wt)), bool(np.any(self.wu))
        if self.k:
            K, k = self.K, self.k
            # A*(X): v (B, K k) → (B, N); the Schur scatter: (B, K k k) → (B, distinct entries)
            self.P_op = sp.csr_matrix((np.ones(K * k), (proto.idx.ravel(), np.arange(K * k))),
                                      shape=(N, K * k))
            self.P_schur = sp.csr_matrix((np.ones(K * k * k), (proto.inv, np.arange(K * k * k))),
                                         shape=(proto.uflat.size, K * k * k))

    @classmethod
    def of(cls, groups: Sequence[_Dense], N: int) -> _Stack:
        p = groups[0]
        C = np.stack([g.C for g in groups])
        if p.k:
            A2 = np.stack([g.A2 for g in groups])
            Ais = np.stack([g.Ais for g in groups])
            return cls(C, A2, Ais, p, N)
        return cls(C, None, None, p, N)

    def take(self, keep: np.ndarray) -> _Stack:
        out = object.__new__(_Stack)
        out.__dict__.update(self.__dict__)
        out.C = self.C[keep]
        if self.k:
            out.A2, out.Ais = self.A2[keep], self.Ais[keep]  # type: ignore[index]
        return out

    def adj(self, y: np.ndarray, t_idx: int, use_tau: bool) -> np.ndarray:
        """``Σ_p y_p A_kp + (wt t + wu τ) I`` per problem and block: (B, K, s, s)."""
        if self.k:
            out = (y[:, self.proto.idx][:, :, None, :] @ self.A2).reshape(self.C.shape)
        else:
            out = np.zeros_like(self.C)
        if not (self.any_wt or (use_tau and self.any_wu)):
            return out
        sc = self.wt[None, :] * y[:, t_idx, None]
        if use_tau:
            sc = sc + self.wu[None, :] * y[:, t_idx + 1, None]
        if np.any(sc):
            out = out + sc[:, :, None, None] * np.eye(self.s)
        return out

    def op(self, X: np.ndarray, out: np.ndarray, t_idx: int, use_tau: bool) -> None:
        """``out_bp += Σ_k ⟨A_kp, X_bk⟩`` (scalars included); ``out`` (B, N)."""
        B = X.shape[0]
        if self.k:
            v = (self.A2 @ X.reshape(B, self.K, -1, 1))[..., 0]  # (B, K, k)
            out += (self.P_op @ v.reshape(B, -1).T).T
        tr = np.trace(X, axis1=2, axis2=3)
        out[:, t_idx] += tr @ self.wt
        if use_tau:
            out[:, t_idx + 1] += tr @ self.wu

    def schur_vars(self, Lzi: np.ndarray, Rx: np.ndarray, M: np.ndarray) -> None:
        """``M_b[p, q] += Σ_k tr(A_kp X_k A_kq Z_k⁻¹)`` (``U_p = Rxᵀ A_p Lz⁻ᵀ``), ``M`` (B, N²)."""
        if not self.k:
            return
        B, K, s, k = Rx.shape[0], self.K, self.s, self.k
        T1 = (np.swapaxes(Rx, 2, 3) @ self.Ais).reshape(B, K, s * k, s)
        U = (T1 @ np.swapaxes(Lzi, 2, 3)).reshape(B, K, s, k, s)
        Uf = np.ascontiguousarray(U.transpose(0, 1, 3, 2, 4)).reshape(B, K, k, s * s)
        G = (Uf @ np.swapaxes(Uf, 2, 3)).reshape(B, -1)
        M[:, self.proto.uflat] += (self.P_schur @ G.T).T


def _inner(A: list[np.ndarray], B_: list[np.ndarray]) -> np.ndarray:
    """``Σ_g ⟨A_g, B_g⟩`` per problem: (B,)."""
    out = np.zeros(A[0].shape[0])
    for a, b in zip(A, B_, strict=True):
        out += np.einsum("bkij,bkij->b", a, b)
    return out


def _chol(Ss: list[np.ndarray]) -> tuple[list[np.ndarray], np.ndarray]:
    """Cholesky factors of every block of every problem, and per problem whether all exist."""
    B = Ss[0].shape[0]
    try:
        return [np.linalg.cholesky(S) for S in Ss], np.ones(B, dtype=bool)
    except np.linalg.LinAlgError:
        pass
    ok = np.ones(B, dtype=bool)
    Ls = [np.zeros_like(S) for S in Ss]
    for b in range(B):
        try:
            for L, S in zip(Ls, Ss, strict=True):
                L[b] = np.linalg.cholesky(S[b])
        except np.linalg.LinAlgError:
            ok[b] = False
    for L in Ls:  # failed problems: identity factors (never used; keeps later algebra finite)
        L[~ok] = np.eye(L.shape[-1])
    return Ls, ok


def _tri_inv(L: np.ndarray) -> np.ndarray:
    """Inverses of a stack of lower-triangular factors (batched LAPACK)."""
    return np.linalg.inv(L)


def _step(Lis: list[np.ndarray], dSs: list[np.ndarray], frac: float) -> np.ndarray:
    """Per problem ``min(1, frac · α*)``, ``α* = 1 / max_k λ_max(−L_k⁻¹ dS_k L_k⁻ᵀ)`` (the
    rule of ``ipm._step_length``, every eigenvalue at once)."""
    lam = np.zeros(Lis[0].shape[0])
    for Li, dS in zip(Lis, dSs, strict=True):
        Q = -_sym(Li @ dS @ np.swapaxes(Li, 2, 3))
        ev = np.linalg.eigvalsh(Q)[..., -1]  # (B, K)
        lam = np.maximum(lam, ev.max(axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(lam <= 0, 1.0, np.minimum(1.0, frac / lam))
    return np.where(np.isfinite(out), out, 0.0)


@dataclass
class _Answer:
    status: str
    reason: str
    y: np.ndarray
    Xs: list[np.ndarray]
    it: int
    pobj: float


@dataclass
class _Phase:
    """Per-problem parameters of one `_pdip_batch` call (arrays over the stack)."""

    obj: int
    use_tau: bool
    target: np.ndarray
    sbar: np.ndarray
    smin: np.ndarray
    max_iter: np.ndarray  # int


def _stop_tests(t: np.ndarray, pinf: np.ndarray, gap: np.ndarray, pobj: np.ndarray,
                target: np.ndarray, sbar: np.ndarray,
                smin: np.ndarray, x_bad: np.ndarray, *, early_stop: bool, feas_tol: float,
                infeasible_tol: float, gap_tol: float,
                deadline: float | None) -> tuple[np.ndarray, list[str], list[str]]:
    """``ipm._pdip``'s stopping rules, in its order, per problem: (stops, status, reason);
    then a problem whose ``X`` had no Cholesky factor breaks down, as the serial loop does
    at its next factorization."""
    n = t.size
    done = np.zeros(n, dtype=bool)
    status, reason = [""] * n, [""] * n
    for r in range(n):
        why = _early_stop(t[r], target[r], pobj[r], pinf[r], sbar[r], 0.0) if early_stop else None
        if why is not None:
            status[r], reason[r] = "optimal", why
        elif pinf[r] <= feas_tol and pobj[r] <= infeasible_tol * smin[r]:
            status[r], reason[r] = "optimal", f"dual bound {pobj[r]:.3g} <= 0: no positive margin"
        elif pinf[r] <= feas_tol and gap[r] <= gap_tol * sbar[r]:
            status[r], reason[r] = "optimal", f"duality gap {gap[r]:.3g} below the tolerance"
        elif deadline is not None and time.perf_counter() > deadline:
            status[r], reason[r] = "inaccurate", "time limit reached"
        elif x_bad[r] or not (np.isfinite(gap[r]) and np.isfinite(pobj[r])):
            status[r], reason[r] = "inaccurate", "numerical breakdown (last feasible iterate kept)"
        else:
            continue
        done[r] = True
    return done, status, reason


def _lift(groups: list[_Stack], y: np.ndarray, Zs: list[np.ndarray], Lzs: list[np.ndarray],
          target: np.ndarray, pobj: np.ndarray, pinf: np.ndarray, sbar: np.ndarray,
          t_idx: int) -> np.ndarray:
    """``ipm._lifted`` per problem, in place: each problem's margin raised to the smallest one
    at which it stops early, where that point is strictly feasible (its exact slacks and
    their factors replace the iterate's); returns which problems were raised."""
    t = y[:, t_idx].copy()
    goal = np.full(t.size, np.nan)
    for r in range(t.size):
        if _early_stop(t[r], target[r], pobj[r], pinf[r], sbar[r], 0.0) is None:
            c = _lift_goal(t[r], target[r], pobj[r], pinf[r], sbar[r], 0.0)
            goal[r] = np.nan if c is None else c
    ok = np.isfinite(goal)
    for g, Z in zip(groups, Zs, strict=True):  # most are ruled out by the diagonals
        if g.any_wt and ok.any():
            ok &= _diag_clear(Z, goal - t, g.wt)
    rows = np.flatnonzero(ok)
    raised = np.zeros(t.size, dtype=bool)
    if rows.size == 0:
        return raised
    yl = y[rows].copy()
    yl[:, t_idx] = goal[rows]
    Zl = [gr.C - gr.adj(yl, t_idx, False) for gr in (g.take(rows) for g in groups)]
    Ll, okl = _chol(Zl)
    done = rows[okl]
    y[done] = yl[okl]
    for Z, L, Zk, Lk in zip(Zs, Lzs, Zl, Ll, strict=True):
        Z[done], L[done] = Zk[okl], Lk[okl]
    raised[done] = True
    return raised


def _schur_batch(groups: list[_Stack], Xs: list[np.ndarray], Lzs: list[np.ndarray],
                 Rxs: list[np.ndarray], N: int, t_idx: int,
                 use_tau: bool) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray]]:
    """``ipm._schur`` per problem: the Schur matrices (B, N, N), ``Z⁻¹`` and the inverse
    factors of ``Z``."""
    Bn = Xs[0].shape[0]
    Mf = np.zeros((Bn, N * N))
    Zinv, Lzis = [], []
    row_t = np.zeros((Bn, N))
    row_u = np.zeros((Bn, N))
    for g, X, Lz, Rx in zip(groups, Xs, Lzs, Rxs, strict=True):
        Lzi = _tri_inv(Lz)
        Zi = np.swapaxes(Lzi, 2, 3) @ Lzi
        Zinv.append(Zi)
        Lzis.append(Lzi)
        g.schur_vars(Lzi, Rx, Mf)
        WR = _sym(X @ Zi)
        if g.any_wt:
            g.op(g.wt[None, :, None, None] * WR, row_t, t_idx, use_tau)
        if use_tau and g.any_wu:
            g.op(g.wu[None, :, None, None] * WR, row_u, t_idx, use_tau)
    M = Mf.reshape(Bn, N, N)
    M[:, t_idx, :] += row_t
    M[:, :t_idx, t_idx] += row_t[:, :t_idx]
    if use_tau:
        M[:, t_idx + 1, :] += row_u
        M[:, :t_idx, t_idx + 1] += row_u[:, :t_idx]
    else:
        M[:, t_idx + 1, :] = 0.0
        M[:, :, t_idx + 1] = 0.0
        M[:, t_idx + 1, t_idx + 1] = 1.0
    return M, Zinv, Lzis


def _backtrack_x(Xs: list[np.ndarray], dX: list[np.ndarray], ap: np.ndarray,
                 bad: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """``X + α_p dX`` with ``α_p`` shrunk per problem until it has a Cholesky factor (at most
    `MAX_BACKTRACK` times); returns the new blocks, their factors and which problems have
    them. ``ap`` is updated in place."""
    Xn = [X + ap[:, None, None, None] * a for X, a in zip(Xs, dX, strict=True)]
    Rxn, okx = _chol(Xn)
    for _ in range(MAX_BACKTRACK):
        redo = np.flatnonzero(~okx & ~bad)
        if redo.size == 0:
            break
        ap[redo] *= BACKTRACK
        for X, a, Xk in zip(Xs, dX, Xn, strict=True):
            Xk[redo] = X[redo] + ap[redo, None, None, None] * a[redo]
        Rr, okr = _chol([Xk[redo] for Xk in Xn])
        for R, Rk in zip(Rxn, Rr, strict=True):
            R[redo] = Rk
        okx[redo] = okr
    return Xn, Rxn, okx


def _backtrack_z(groups: list[_Stack], y: np.ndarray, dy: np.ndarray, ad: np.ndarray,
                 bad: np.ndarray, t_idx: int, use_tau: bool,
                 ) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray], np.ndarray]:
    """``y + α_d dy`` and its exact slacks, ``α_d`` shrunk per problem until every slack has
    a Cholesky factor (at most `MAX_BACKTRACK` times; ``ad`` updated in place)."""
    yn = y + ad[:, None] * dy
    Zn = [g.C - g.adj(yn, t_idx, use_tau) for g in groups]
    Lzn, okz = _chol(Zn)
    for _ in range(MAX_BACKTRACK):
        redo = np.flatnonzero(~okz & ~bad)
        if redo.size == 0:
            break
        ad[redo] *= BACKTRACK
        yn[redo] = y[redo] + ad[redo, None] * dy[redo]
        Zr = [Zk[redo] for Zk in (g.C - g.adj(yn, t_idx, use_tau) for g in groups)]
        Lr, okr = _chol(Zr)
        for Zk, L, Zrk, Lrk in zip(Zn, Lzn, Zr, Lr, strict=True):
            Zk[redo], L[redo] = Zrk, Lrk
        okz[redo] = okr
    return yn, Zn, Lzn, okz


def _pdip_batch(groups: list[_Stack], N: int, y: np.ndarray, ph: _Phase, *, gap_tol: float,
                feas_tol: float, infeasible_tol: float, early_stop: bool,
                deadline: float | None) -> list[_Answer]:
    """`ipm._pdip` over the stack: one answer per problem, in order."""
    B0 = y.shape[0]
    t_idx, use_tau, obj = N - 2, ph.use_tau, ph.obj
    b = np.zeros(N)
    b[obj] = 1.0
    nu = float(sum(g.s * g.K for g in groups))
    answers: list[_Answer | None] = [None] * B0
    live = np.arange(B0)  # original index of each stack row
    target, sbar, smin, limit = ph.target, ph.sbar, ph.smin, ph.max_iter
    Zs = [g.C - g.adj(y, t_idx, use_tau) for g in groups]
    xi = 1.0 / nu
    Xs = [np.broadcast_to(xi * np.eye(g.s), g.C.shape).copy() for g in groups]
    Rxs, okx = _chol(Xs)
    Lzs, okz = _chol(Zs)
    x_bad = ~okx  # X not factorable: the serial loop breaks down at its next Cholesky
    pobj = np.full(B0, np.nan)

    def Aop(blocks: list[np.ndarray]) -> np.ndarray:
        out = np.zeros((blocks[0].shape[0], N))
        for g, X in zip(groups, blocks, strict=True):
            g.op(X, out, t_idx, use_tau)
        return out

    def finish(rows: np.ndarray, status: str, reasons: list[str] | str, it: int) -> None:
        for j, r in enumerate(rows):
            answers[live[r]] = _Answer(status, reasons if isinstance(reasons, str) else
                                       reasons[j], y[r].copy(), [X[r] for X in Xs], it,
                                       float(pobj[r]))

    it = 0
    max_it = int(limit.max()) if limit.size else 0
    for it in range(1, max_it + 1):
        if live.size == 0:
            break
        mu = _inner(Xs, Zs) / nu
        rp = b[None, :] - Aop(Xs)
        if not use_tau:
            rp[:, t_idx + 1] = 0.0
        pobj = _inner([g.C for g in groups], Xs)
        t = y[:, obj]
        pinf = np.linalg.norm(rp, axis=1)
        raised = np.zeros(t.size, dtype=bool)
        if early_stop and obj == t_idx and not use_tau:  # the points' own margins
            t0 = t.copy()
            raised = _lift(groups, y, Zs, Lzs, target, pobj, pinf, sbar, t_idx)
            t = y[:, obj]
        done, status, reason = _stop_tests(
            t, pinf, mu * nu, pobj, target, sbar, smin, x_bad,
            early_stop=early_stop, feas_tol=feas_tol, infeasible_tol=infeasible_tol,
            gap_tol=gap_tol, deadline=deadline)
        for r in np.flatnonzero(raised & done):
            reason[r] = f"{reason[r]} ({RAISED} {t0[r]:.3g})"
        for st in ("optimal", "inaccurate"):
            rows = np.flatnonzero(done & (np.array(status) == st))
            if rows.size:
                finish(rows, st, [reason[r] for r in rows], it)
        if done.any():
            keep = np.flatnonzero(~done)
            live, y, mu, pobj = live[keep], y[keep], mu[keep], pobj[keep]
            target, sbar, smin, limit = target[keep], sbar[keep], smin[keep], limit[keep]
            Xs, Zs = [X[keep] for X in Xs], [Z[keep] for Z in Zs]
            Rxs, Lzs = [R[keep] for R in Rxs], [L[keep] for L in Lzs]
            groups = [g.take(keep) for g in groups]
            x_bad = x_bad[keep]
            if live.size == 0:
                break
        Bn = live.size
        M, Zinv, Lzis = _schur_batch(groups, Xs, Lzs, Rxs, N, t_idx, use_tau)
        d = np.sqrt(np.maximum(np.diagonal(M, axis1=1, axis2=2), 1e-300))  # (Bn, N)
        M /= d[:, :, None]
        M /= d[:, None, :]
        M[:, np.arange(N), np.arange(N)] += SCHUR_REGULARIZATION
        M = _sym(M)  # cho_factor reads one triangle; the factor below reads the lower one
        Lm, okm = _chol([M[:, None]])
        Lmi = _tri_inv(Lm[0][:, 0])  # (Bn, N, N)
        bad = ~okm

        def solve(rhs_blocks: list[np.ndarray] | None, Bn: int = Bn, Zinv: list = Zinv,
                  Lmi: np.ndarray = Lmi, d: np.ndarray = d, groups: list = groups,
                  Xs: list = Xs) -> tuple[np.ndarray, list, list]:
            if rhs_blocks is None:
                h = np.broadcast_to(b, (Bn, N)).copy()
            else:
                rz = [_sym(Rb @ Zi) for Rb, Zi in zip(rhs_blocks, Zinv, strict=True)]
                h = b[None, :] - Aop(rz)
            if not use_tau:
                h[:, t_idx + 1] = 0.0
            w = (Lmi @ (h / d)[:, :, None])
            dy = (np.swapaxes(Lmi, 1, 2) @ w)[:, :, 0] / d
            dZ = [-g.adj(dy, t_idx, use_tau) for g in groups]
            return dy, _step_x(Xs, Zinv, dZ, rhs_blocks), dZ

        with np.errstate(all="ignore"):
            dy, dX, dZ = solve(None)
            Rxi = [_tri_inv(R) for R in Rxs]
            ap = _step(Rxi, dX, STEP_FRACTION)
            ad = _step(Lzis, dZ, STEP_FRACTION)
            mu_aff = _inner([X + ap[:, None, None, None] * a for X, a in zip(Xs, dX, strict=True)],
                            [Z + ad[:, None, None, None] * c for Z, c in
                             zip(Zs, dZ, strict=True)]) / nu
            sigma = np.minimum(1.0, (mu_aff / mu) ** 3)
            rhs = [(sigma * mu)[:, None, None, None] * np.eye(X.shape[-1]) - a @ c
                   for X, a, c in zip(Xs, dX, dZ, strict=True)]
            dy, dX, dZ = solve(rhs)
            ap = _step(Rxi, dX, STEP_FRACTION)
            ad = _step(Lzis, dZ, STEP_FRACTION)
        bad |= ~np.isfinite(dy).all(axis=1)
        # backtracking, per problem (rounding can defeat the fraction-to-boundary rule)
        Xn, Rxn, okx = _backtrack_x(Xs, dX, ap, bad)
        yn, Zn, Lzn, okz = _backtrack_z(groups, y, dy, ad, bad, t_idx, use_tau)
        stop_d = np.flatnonzero(~okz & ~bad)
        if stop_d.size:
            finish(stop_d, "inaccurate", "no feasible dual step (numerical breakdown)", it)
        stop_m = np.flatnonzero(bad)
        if stop_m.size:
            finish(stop_m, "inaccurate", [
                "Schur complement not positive definite" if not okm[r]
                else "numerical breakdown (last feasible iterate kept)" for r in stop_m], it)
        go = okz & ~bad
        # the update (problems that stopped above keep their iterate)
        y = np.where(go[:, None], yn, y)
        Xs = [np.where(go[:, None, None, None], Xk, X) for Xk, X in zip(Xn, Xs, strict=True)]
        Zs = [np.where(go[:, None, None, None], Zk, Z) for Zk, Z in zip(Zn, Zs, strict=True)]
        Rxs = [np.where(go[:, None, None, None], R, R0) for R, R0 in zip(Rxn, Rxs, strict=True)]
        Lzs = [np.where(go[:, None, None, None], L, L0) for L, L0 in zip(Lzn, Lzs, strict=True)]
        x_bad = ~okx
        out_of_iter = np.flatnonzero(go & (limit <= it))
        if out_of_iter.size:
            finish(out_of_iter, "inaccurate",
                   [f"iteration limit ({int(limit[r])})" for r in out_of_iter], it)
        keep = np.flatnonzero(go & (limit > it))
        if keep.size < live.size:
            live, y, pobj = live[keep], y[keep], pobj[keep]
            target, sbar, smin, limit = target[keep], sbar[keep], smin[keep], limit[keep]
            Xs, Zs = [X[keep] for X in Xs], [Z[keep] for Z in Zs]
            Rxs, Lzs = [R[keep] for R in Rxs], [L[keep] for L in Lzs]
            groups = [g.take(keep) for g in groups]
            x_bad = x_bad[keep]
    if live.size:  # pragma: no cover - every problem stops within its limit above
        finish(np.arange(live.size), "inaccurate", "iteration limit", it)
    assert all(a is not None for a in answers)
    return answers  # type: ignore[return-value]


# ------------------------------------------------------------------------------ set-up


def ipm_solve_batch(
    progs: Sequence[LMIProgram],
    *,
    y0s: Sequence[np.ndarray | None] | None = None,
    target: float | None = None,
    gap_tol: float = 1e-9,
    feas_tol: float = 1e-8,
    infeasible_tol: float = 1e-9,
    max_iter: int = 100,
    early_stop: bool = True,
    time_limit: float | None = None,
) -> list[IPMResult]:
    """Solve the margin problems of same-structure programs together (module docstring).

    Parameters
    ----------
    progs : sequence of LMIProgram
        Programs with one `structure_key` (refused otherwise).
    y0s : sequence of arrays or None, optional
        Start vectors (``prog.initial_vector()``), one per program.
    target, gap_tol, feas_tol, infeasible_tol, max_iter, early_stop, time_limit
        As for `tstoolbox.lmi.backends.ipm.ipm_solve`, applied to each problem on its own
        (``time_limit``: the whole stack).

    Returns
    -------
    list of IPMResult
        One per program, in order (``solve_time``: the stack's time divided evenly).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> def lyapunov(a):
    ...     prog = LMIProgram()
    ...     X = prog.symmetric("X", 2)
    ...     A = np.array([[a, 1.0], [0.0, 0.3]])
    ...     prog.add("Lyapunov", A @ X @ A.T - X, kind="strict")
    ...     prog.add("X <= I", X - np.eye(2), kind="normalization")
    ...     return prog
    >>> [r.status for r in ipm_solve_batch([lyapunov(0.5), lyapunov(0.9)])]
    ['optimal', 'optimal']
    """
    t_start = time.perf_counter()
    progs = list(progs)
    if not progs:
        return []
    keys = {structure_key(p) for p in progs}
    if len(keys) != 1 or None in keys:
        raise ValueError("ipm_solve_batch: the programs do not share one structure "
                         "(structure_key); solve them one at a time.")
    y0s = [None] * len(progs) if y0s is None else list(y0s)
    built = [_build(p, "dense") for p in progs]
    N = built[0][1]
    layouts = {tuple((type(g).__name__, g.K, g.s, g.k, g.idx.tobytes(), g.ids.tobytes(),
                      g.wt.tobytes(), g.wu.tobytes()) for g in gs) for gs, _, _ in built}
    if len(layouts) != 1:
        raise ValueError("ipm_solve_batch: the programs group their LMIs differently; solve "
                         "them one at a time.")
    per = [list(gs) for gs, _, _ in built]
    mem = len(progs) * estimate_memory(per[0], N)
    avail = available_memory()
    if avail is not None and mem > MEMORY_FRACTION * avail:
        raise SolverError(
            f"ipm_solve_batch: a stack of {len(progs)} programs needs about "
            f"{mem / 2**30:.2f} GiB, more than {MEMORY_FRACTION:g} × the available memory; "
            "solve fewer at once.")
    starts = [_start(p, gs, N, y0, target) for p, gs, y0 in zip(progs, per, y0s, strict=True)]
    deadline = None if time_limit is None else t_start + float(time_limit)
    build_time = time.perf_counter() - t_start
    B = len(progs)
    t_idx = N - 2
    cap = np.array([p.t_cap for p in progs])
    kw: dict[str, Any] = dict(gap_tol=gap_tol, feas_tol=feas_tol, infeasible_tol=infeasible_tol,
              deadline=deadline)
    y = np.stack([s.y for s in starts])
    it1 = np.zeros(B, dtype=int)
    final: list[tuple[str, str, np.ndarray, list, int, int] | None] = [None] * B
    p1 = np.flatnonzero([s.need_phase1 for s in starts])
    if p1.size:
        st = [starts[i] for i in p1]
        for j, i in enumerate(p1):
            s = st[j]
            y[i, t_idx + 1] = s.lmin_n - max(0.5 * abs(s.lmin_n), START_SHIFT_REL * s.sbar_n,
                                             START_SHIFT_ABS)
        g1 = [_Stack.of([per[i][k] for i in p1], N) for k in range(len(per[0]))]
        g1 += [_Stack.of([_cap(cap[i], 0, N) for i in p1], N),
               _Stack.of([_cap(PHASE1_CAP_REL * s.sbar_n, 1, N) for s in st], N)]
        ph = _Phase(t_idx + 1, True, np.array([PHASE1_TARGET_REL * s.sbar_n for s in st]),
                    np.array([s.sbar_n for s in st]), np.array([s.smin_n for s in st]),
                    np.full(p1.size, max_iter))
        ans1 = _pdip_batch(g1, N, y[p1].copy(), ph, early_stop=True, **kw)
        n_g = len(per[0])
        for i, a in zip(p1, ans1, strict=True):
            it1[i] = a.it
            y[i] = a.y
            if a.y[t_idx + 1] <= 0:
                status, reason = a.status, a.reason
                if status == "optimal" and a.pobj < 0:
                    status, reason = "infeasible", (
                        "phase 1: the non-strict LMIs have no interior point "
                        f"(dual bound {a.pobj:.3g})")
                elif status == "optimal":
                    status, reason = "inaccurate", (
                        "phase 1: the non-strict LMIs have no interior point")
                final[i] = (status, reason, a.y, a.Xs[:n_g], a.it, a.it)
            else:
                y[i, t_idx] = min(y[i, t_idx], cap[i] - 1.0)
    rest = np.array([i for i in range(B) if final[i] is None], dtype=int)
    if rest.size:
        g2 = [_Stack.of([per[i][k] for i in rest], N) for k in range(len(per[0]))]
        g2.append(_Stack.of([_cap(cap[i], 0, N) for i in rest], N))
        ph = _Phase(t_idx, False, np.array([starts[i].target for i in rest]),
                    np.array([starts[i].sbar for i in rest]),
                    np.array([starts[i].smin for i in rest]),
                    np.array([max(max_iter - it1[i], 1) for i in rest]))
        ans2 = _pdip_batch(g2, N, y[rest].copy(), ph, early_stop=early_stop, **kw)
        for i, a in zip(rest, ans2, strict=True):
            final[i] = (a.status, a.reason, a.y, a.Xs[: len(per[0])], it1[i] + a.it, it1[i])
    solve_time = (time.perf_counter() - t_start - build_time) / B
    out = []
    for prog, gs, f in zip(progs, per, final, strict=True):
        assert f is not None
        status, reason, yb, Xs, it, i1 = f
        duals: list = [None] * len(prog.lmis)
        for g, X in zip(gs, Xs, strict=True):
            for kk, lid in enumerate(g.ids):
                if lid >= 0:
                    duals[lid] = X[kk]
        out.append(IPMResult(status=status, reason=reason,
                             y=np.asarray(yb[: prog.n_vars + 1], dtype=float),
                             iterations=int(it), phase1_iterations=int(i1),
                             solve_time=solve_time, build_time=build_time / B,
                             duals=tuple(duals), structured_lmis=0, memory_estimate=0))
    return out



