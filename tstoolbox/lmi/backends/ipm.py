"""A vectorized primal-dual interior-point solver for block-diagonal LMI problems (internal).

Why it exists: TS conditions are hundreds of small LMIs sharing a few dozen to a few hundred
decision variables. General conic solvers handle this shape poorly — measured on the 136-LMI
pairwise case (n = 8, r = 16) Clarabel and CVXOPT need 0.13–0.2 s per iteration and 30–40
iterations. Here each LMI keeps its *own* variables and the Schur complement is formed with
batched numpy products, so an iteration costs milliseconds.

Problem, in SDP "dual" form with ``S_k = C_k − Σ_p y_p A_kp`` (``C_k = −F_k(0)``,
``A_kp`` the coefficient of variable ``p`` in ``F_k``, plus ``t I``; one extra 1×1 block
``t_cap − t ≥ 0``)::

    maximize t   s.t.   S_k(y) ⪰ 0,          and its dual   minimize Σ_k ⟨C_k, X_k⟩
                                                              s.t. Σ_k ⟨A_kp, X_k⟩ = b_p, X_k ⪰ 0,

``b = e_t``. Infeasible-primal / feasible-dual path following with the HKM direction and
Mehrotra's predictor-corrector (Helmberg–Rendl–Vanderbei–Wolkowicz 1996; Kojima–Shindoh–Hara
1997; as in SDPT3, Toh–Todd–Tütüncü 1999). The start ``y0`` is strictly feasible (``t`` very
negative), so the ``y``-iterates stay feasible and any of them can be checked.

Stopping (a *feasibility* solver, like LMI Lab's ``feasp``; ``early_stop=False`` runs to the
maximal margin instead): as soon as the margin ``t`` of a
feasible ``y`` exceeds ``target`` (default ``1e-3 ×`` the median LMI scale — comfortably
checkable) or half the dual bound ``⟨C, X⟩ ≥ t*`` (so ``t ≥ t*/2``; for marginal problems,
``t < 1e-4 ×`` scale, 98 % of it), or a nearly primal-feasible ``X`` has ``⟨C, X⟩ < 0`` (weak duality: ``t* < 0``),
or the duality gap is below ``gap_tol ×`` scale. Verdicts are *not* taken from here: the
certificate rebuilds every LMI, and checks ``X`` as a Farkas certificate for infeasibility.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.linalg import LinAlgError, cho_factor, cho_solve

from ..program import LMIProgram

__all__ = ["ipm_solve"]


class _Group:
    __slots__ = ("A", "A2", "Ais", "C", "flat", "ids", "idx", "k", "s")

    def __init__(self, C, A, idx, ids, N):
        self.C = C  # (K, s, s)        S = C − Σ_p y_p A_p
        self.A = A  # (K, k, s, s)
        self.idx = idx  # (K, k) global indices
        self.ids = ids  # (K,) LMI numbers (−1 for the cap block)
        self.s = C.shape[1]
        self.k = A.shape[1]
        K = A.shape[0]
        self.A2 = A.reshape(K, self.k, self.s * self.s)  # for A(X) and A*(y)
        self.Ais = np.ascontiguousarray(A.transpose(0, 2, 1, 3)).reshape(K, self.s, -1)
        self.flat = (idx[:, :, None] * N + idx[:, None, :]).ravel()


def _groups(prog: LMIProgram) -> tuple[list[_Group], int]:
    N = prog.n_vars + 1
    t_idx = prog.n_vars
    buckets: dict[tuple, list] = {}
    for k, lmi in enumerate(prog.lmis):
        e = lmi.expr
        s = lmi.size
        vs = sorted(e.terms, key=lambda v: v.offset)
        idx = np.concatenate([np.arange(v.offset, v.offset + v.size) for v in vs] + [[t_idx]])
        tw = lmi.t_weight if lmi.kind == "strict" else 1.0
        coef = np.concatenate([e.terms[v] for v in vs] + [tw * np.eye(s)[:, :, None]], axis=2)
        # S = −F − tI = −F0 − Σ y_p coef_p − t I  →  C = −F0, A_p = coef_p
        buckets.setdefault((s, idx.size), []).append((k, -e.const, coef, idx))
    groups = [
        _Group(
            np.stack([it[1] for it in items]),
            np.ascontiguousarray(np.stack([it[2] for it in items]).transpose(0, 3, 1, 2)),
            np.stack([it[3] for it in items]).astype(np.intp),
            np.array([it[0] for it in items]),
            N,
        )
        for items in buckets.values()
    ]
    # cap block: t_cap − t ≥ 0  (C = t_cap, A_t = 1)
    groups.append(
        _Group(
            np.array([[[prog.t_cap]]]),
            np.ones((1, 1, 1, 1)),
            np.array([[t_idx]], dtype=np.intp),
            np.array([-1]),
            N,
        )
    )
    return groups, N


def _Aadj(g: _Group, y: np.ndarray) -> np.ndarray:
    """Σ_p y_p A_kp for each block of the group: (K, s, s)."""
    return (y[g.idx][:, None, :] @ g.A2).reshape(g.C.shape)


def _Aop(groups: list[_Group], Xs: list[np.ndarray], N: int) -> np.ndarray:
    """A(X)_p = Σ_k ⟨A_kp, X_k⟩."""
    out = np.zeros(N)
    for g, X in zip(groups, Xs, strict=True):
        v = (g.A2 @ X.reshape(X.shape[0], -1, 1))[:, :, 0]
        out += np.bincount(g.idx.ravel(), weights=v.ravel(), minlength=N)
    return out


def _sym(M: np.ndarray) -> np.ndarray:
    return 0.5 * (M + np.swapaxes(M, -1, -2))


def _max_step(Lis: list[np.ndarray], dXs: list[np.ndarray]) -> float:
    """Largest α ≤ ∞ with X + α dX ⪰ 0 for every block (``Lis``: inverse Cholesky factors)."""
    amax = np.inf
    for Li, dX in zip(Lis, dXs, strict=True):
        ev = np.linalg.eigvalsh(-_sym(Li @ dX @ np.swapaxes(Li, 1, 2)))[:, -1].max()
        if ev > 0:
            amax = min(amax, 1.0 / ev)
    return amax


def _chol_ok(Ss: list[np.ndarray]) -> bool:
    try:
        for S in Ss:
            np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        return False
    return True


def ipm_solve(
    prog: LMIProgram,
    *,
    y0: np.ndarray | None = None,
    target: float | None = None,
    gap_tol: float = 1e-9,
    feas_tol: float = 1e-8,
    infeasible_tol: float = 1e-9,
    max_iter: int = 100,
    early_stop: bool = True,
    verbose: bool = False,
) -> dict:
    """Solve the margin problem of ``prog``; return a dict with y, status, iterations, duals."""
    t_start = time.perf_counter()
    groups, N = _groups(prog)
    t_idx = N - 1
    cap = prog.t_cap
    nu = float(sum(g.s * g.C.shape[0] for g in groups))
    y = np.zeros(N)
    if y0 is not None:
        y[:-1] = y0
    S0 = [g.C - _Aadj(g, y) for g in groups[:-1]]
    lam_min = min(float(np.linalg.eigvalsh(S)[:, 0].min()) for S in S0)
    scales = np.concatenate([np.abs(S).sum(axis=2).max(axis=1) for S in S0])
    sbar = max(float(np.median(scales)) if scales.size else 1.0, 1e-12)
    t_init = lam_min - max(0.5 * abs(lam_min), 0.1 * sbar, 1e-3)
    if t_init < 0:  # S_k = S0_k − w_k t I ⪰ 0 needs t ≤ λ_min(S0_k) / w_k for every block
        t_init /= min([lmi.t_weight for lmi in prog.lmis if lmi.kind == "strict"] + [1.0])
    y[t_idx] = min(t_init, cap - 1.0)
    if target is None:
        target = 1e-3 * sbar
    target = min(target, 0.5 * cap)
    b = np.zeros(N)
    b[t_idx] = 1.0
    Zs = [g.C - _Aadj(g, y) for g in groups]
    xi = 1.0 / nu
    Xs = [np.broadcast_to(xi * np.eye(g.s), g.C.shape).copy() for g in groups]
    build_time = time.perf_counter() - t_start
    status = "inaccurate"
    it = 0
    for it in range(1, max_iter + 1):
        mu = sum(float(np.einsum("kij,kij->", X, Z)) for X, Z in zip(Xs, Zs, strict=True)) / nu
        rp = b - _Aop(groups, Xs, N)
        pobj = sum(float(np.einsum("kij,kij->", g.C, X)) for g, X in zip(groups, Xs, strict=True))
        t = float(y[t_idx])
        pinf = float(np.linalg.norm(rp))
        if verbose:
            print(f"  ipm {it:3d}: t={t:+.6e} pobj={pobj:+.6e} mu={mu:.2e} pinf={pinf:.2e}")
        near = t >= (0.5 if t >= 1e-4 * sbar else 0.98) * pobj  # marginal: get close to t*
        if early_stop and (t >= target or (t > 0 and pinf <= 1e-6 and near)):
            status = "optimal"  # comfortable or near-maximal margin: stop (feasibility solver)
            break
        if pinf <= feas_tol and pobj <= infeasible_tol * sbar:
            status = "optimal"  # t* <= pobj ~ 0: X is (nearly) a Farkas certificate
            break
        if pinf <= feas_tol and mu * nu <= gap_tol * sbar:
            status = "optimal"
            break
        try:
            # ---- Schur complement M_pq = Σ_k tr(A_kp X_k A_kq Z_k⁻¹)  (HKM)
            M = np.zeros(N * N)
            Zinv, Lzis, Lxis = [], [], []
            for g, X, Z in zip(groups, Xs, Zs, strict=True):
                K, s_, k_ = X.shape[0], g.s, g.k
                Lzi = np.linalg.inv(np.linalg.cholesky(Z))
                Zinv.append(np.swapaxes(Lzi, 1, 2) @ Lzi)
                Rx = np.linalg.cholesky(X)
                Lzis.append(Lzi)
                Lxis.append(np.linalg.inv(Rx))
                # U_p = Rxᵀ A_p Lz⁻ᵀ  →  ⟨U_p, U_q⟩ = tr(A_p X A_q Z⁻¹)
                T1 = (np.swapaxes(Rx, 1, 2) @ g.Ais).reshape(K, s_ * k_, s_)
                U = (T1 @ np.swapaxes(Lzi, 1, 2)).reshape(K, s_, k_, s_)
                Uf = np.ascontiguousarray(U.transpose(0, 2, 1, 3)).reshape(K, k_, s_ * s_)
                M += np.bincount(g.flat, weights=(Uf @ np.swapaxes(Uf, 1, 2)).ravel(),
                                 minlength=N * N)
            M = M.reshape(N, N)
            d = np.sqrt(np.maximum(np.diagonal(M), 1e-300))
            try:
                cf = cho_factor(M / d[:, None] / d[None, :] + 1e-14 * np.eye(N))
            except (LinAlgError, ValueError):
                status = "inaccurate"
                break

            def solve(rhs_blocks, cf=cf, d=d, Zinv=Zinv, Xs=Xs):
                # M dy = b − A(rhs_k Z_k⁻¹)   (dual feasible: R_d = 0)
                rz = [_sym(R @ Zi) for R, Zi in zip(rhs_blocks, Zinv, strict=True)]
                h = b - _Aop(groups, rz, N)
                dy = cho_solve(cf, h / d) / d
                dZ = [-_Aadj(g, dy) for g in groups]
                dX = [_sym(R @ Zi - X @ dz @ Zi) - X for R, Zi, X, dz in
                      zip(rhs_blocks, Zinv, Xs, dZ, strict=True)]
                return dy, dX, dZ

            # predictor (σ = 0): X Z + dX Z + X dZ = 0
            zero = [np.zeros_like(X) for X in Xs]
            dy, dX, dZ = solve(zero)
            ap = min(1.0, 0.95 * _max_step(Lxis, dX))
            ad = min(1.0, 0.95 * _max_step(Lzis, dZ))
            mu_aff = sum(float(np.einsum("kij,kij->", X + ap * a, Z + ad * c))
                         for X, a, Z, c in zip(Xs, dX, Zs, dZ, strict=True)) / nu
            sigma = min(1.0, (mu_aff / mu) ** 3)
            # corrector: X Z + dX Z + X dZ = σ μ I − dX_aff dZ_aff
            rhs = [sigma * mu * np.eye(X.shape[1]) - a @ c for X, a, c in zip(Xs, dX, dZ, strict=True)]
            dy, dX, dZ = solve(rhs)
            ap = min(1.0, 0.95 * _max_step(Lxis, dX))
            ad = min(1.0, 0.95 * _max_step(Lzis, dZ))
            for _ in range(30):  # rounding can defeat the 0.95 rule near the boundary
                Xn = [X + ap * a for X, a in zip(Xs, dX, strict=True)]
                if _chol_ok(Xn):
                    break
                ap *= 0.7
            for _ in range(30):
                yn = y + ad * dy
                Zn = [g.C - _Aadj(g, yn) for g in groups]  # exact slack of the new y
                if _chol_ok(Zn):
                    break
                ad *= 0.7
            else:
                status = "inaccurate"
                break
            Xs, y, Zs = Xn, yn, Zn
        except (np.linalg.LinAlgError, LinAlgError, ValueError):
            status = "inaccurate"  # numerical breakdown: keep the last (feasible) iterate
            break
    duals = [None] * len(prog.lmis)
    for g, X in zip(groups, Xs, strict=True):
        for kk, lid in enumerate(g.ids):
            if lid >= 0:
                duals[lid] = X[kk]
    return {
        "status": status,
        "y": y,
        "iterations": it,
        "time": time.perf_counter() - t_start - build_time,
        "build": build_time,
        "duals": duals,
    }
