"""Checked certificates: every LMI is rebuilt in numpy from the returned numbers.

**The margin rule.** A strict LMI ``F(y) ≺ 0`` counts as satisfied only when

    λ_max(F(y)) ≤ −required_margin · scale,     scale = λ_max(|F_0| + Σ_k |F_k| |y_k|),

i.e. the largest eigenvalue is negative by a margin *relative to the size of the terms that make
up the LMI* (``|·|`` entrywise; ``scale ≥ ‖F(y)‖₂`` and bounds the rounding error of forming F,
so the verdict does not change when the decision matrices are rescaled). Non-strict LMIs
(performance bounds) must satisfy ``λ_max ≤ +required_margin · scale``; normalization LMIs
(``X ⪯ I``, without loss of generality for homogeneous conditions, and every *default* bound on
the decision variables — ``‖M_j‖ ≤ m̄``, ``X ⪯ x̄ I`` — that is only there to keep the solve
bounded) are reported, not required.
The default ``required_margin`` is ``1e-7``: seven orders of magnitude above double-precision
rounding. The *achieved* margin is ``min_k (−λ_max(F_k) / scale_k)`` over the strict LMIs.

**Verdicts.** ``"feasible"``: every LMI satisfied by the rule above (whatever the solver
said). ``"infeasible"``: the solver's dual matrices, projected onto the dual equality
constraints and checked in numpy, form a Farkas certificate
([`DualCheck`][tstoolbox.lmi.DualCheck]): no decision matrices satisfy the strict LMIs. (The
solver's bare claim is never used: without usable duals the verdict is "inaccurate".)
Normalization LMIs are no part of that system either — their duals are dropped — so the proof
holds for the conditions *without* the default bounds, homogeneous or not (an x0 set, input
bounds). A bound you give (``m_bound``, ``max_gain``) is a non-strict LMI of the problem; an
"infeasible" whose certificate uses its dual names it (`DualCheck.used`, "infeasible within
‖M_j‖₂ ≤ …"). ``"inaccurate"``: neither is supported by the numbers.

**The final check in the original coordinates.** A solve may run in rescaled states
(``x̃ = T⁻¹ x``; then ``X = T X̃ T``, ``M_j = M̃_j T``). "feasible" additionally requires every
LMI rebuilt from the *original* model matrices and what the user receives (``X``, ``K``; for
synthesis ``M_j = K_j X``) to pass the same margin rule after a Jacobi congruence ``D⁻¹ F D⁻¹``
(sign-exact, see `check_program`); its margin is ``Certificate.original_margin``. A wrong
back-transform therefore gives "inaccurate", never "feasible". When the only failures are
strict LMIs that are negative definite but short of the *relative* margin, the problem is
solved once more maximizing the relative margin (`LMIProgram.set_margin_weights`).
Note that for the homogeneous conditions (stability, D-stability) the maximal margin ``t*`` is
never negative — ``X = 0`` gives ``t = 0`` — so "the optimum is below zero" is not a usable
infeasibility test; the dual certificate is.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from scipy.linalg import lapack, solve_triangular
from scipy.sparse import csr_matrix as sp_csr
from scipy.sparse import diags as sp_diags

from ..backends.base import SolveResult
from .design import Design
from .options import DEFAULT_MARGIN
from .program import KronAff, LMIProgram, kron_coefficients
from .svec import tril

__all__ = [
    "DEFAULT_MARGIN", "Certificate", "CertificateFields", "CheckPlan", "DualCheck", "LMICheck",
    "Verdict", "check_program", "dual_check", "solver_advice", "solver_words", "verdict"
]



@dataclass(frozen=True)
class LMICheck:
    """One rebuilt LMI ``F ≺ 0`` (strict), ``F ⪯ 0`` (non-strict) or a normalization.

    ``max_eig`` is the largest eigenvalue of ``F`` at the returned values, ``scale`` the size
    of its terms, ``required`` the absolute margin demanded (``required_margin · scale``).
    ``violation > 0`` means the check fails (by that much, in absolute terms).
    """

    name: str
    kind: str
    size: int
    max_eig: float
    scale: float
    required: float
    formula: str = ""

    @property
    def relative(self) -> float:
        """``max_eig / scale`` (negative: satisfied with that relative margin)."""
        return self.max_eig / self.scale if self.scale > 0 else float(np.sign(self.max_eig))

    @property
    def violation(self) -> float:
        if self.kind == "strict":
            return self.max_eig + self.required
        if self.kind == "nonstrict":
            return self.max_eig - self.required
        return -np.inf

    @property
    def satisfied(self) -> bool:
        return bool(self.violation <= 0.0)

    def __repr__(self) -> str:
        ok = "ok" if self.satisfied else f"VIOLATED by {self.violation:.3g}"
        return (
            f"LMICheck({self.name!r}, {self.kind}, size={self.size}, max_eig={self.max_eig:.3e}, "
            f"scale={self.scale:.3g}, {ok})"
        )


@dataclass(frozen=True)
class DualCheck:
    """Farkas check of an infeasibility claim, from the solver's dual matrices ``Z_k``.

    **The lemma.** The system ``F_k(y) ≺ 0`` (strict LMIs) with ``G_j(y) ⪯ 0`` (the non-strict
    ones) has no solution if there are ``Z_k ⪰ 0`` (not all zero on the strict LMIs) and
    ``W_j ⪰ 0`` with ``Σ_k ⟨Z_k, F_kp⟩ + Σ_j ⟨W_j, G_jp⟩ = 0`` for every variable ``p`` and
    ``c₀ = Σ_k ⟨Z_k, F_k0⟩ + Σ_j ⟨W_j, G_j0⟩ ≥ 0``: for a solution ``y`` the same sum would be
    ``Σ ⟨Z_k, F_k(y)⟩ + Σ ⟨W_j, G_j(y)⟩ < 0``. Normalization LMIs (``X ⪯ I``, and the default
    bounds ``‖M_j‖ ≤ m̄``, ``X ⪯ x̄ I`` that only keep a solve bounded) are not part of the
    system judged — "feasible" does not require them either — so their duals are dropped: a
    passing certificate proves the conditions infeasible *without* them. That matters for
    inhomogeneous conditions (an x0 set ``X ⪰ φ² I``, input bounds): there a bound's dual,
    with its constant ``−m̄``, could pay for the constant of ``X ⪰ φ² I`` and "prove" a
    feasible problem infeasible (issue 30: ``‖M_j‖ ≤ m̄`` against ``X ⪰ 10⁴``). For
    homogeneous conditions nothing changes (there ``c₀ ≥ 0`` leaves no room for a bound's
    dual anyway).

    **What is checked: a bound free of units and coordinates.** The solver's duals are
    projected onto the equality constraints (column-equilibrated least squares) and replaced
    by their positive semidefinite parts ``Z⁺`` (alternating a few times), so the matrices
    judged are PSD *exactly*. Let ``r_p = Σ_k ⟨Z_k⁺, F_kp⟩ + Σ_j ⟨W_j⁺, G_jp⟩`` be what is left
    of the equality constraints and ``T_p = Σ_k ⟨|Z_k⁺|, |F_kp|⟩`` (``p = 0``: the constants)
    the size of the strict LMIs' terms the certificate is made of. For a point ``y`` that
    passes the margin rule with relative margin ``δ`` — ``F_k(y) ⪯ −δ s_k(y) I`` with
    ``s_k(y) = λ_max(|F_k0| + Σ_p |F_kp| |y_p|)``, and ``G_j(y) ⪯ 0`` —

        c₀ + Σ_p y_p r_p = Σ_k ⟨Z_k⁺, F_k(y)⟩ + Σ_j ⟨W_j⁺, G_j(y)⟩ ≤ −δ Σ_k s_k(y) tr Z_k⁺
                         ≤ −δ (T_0 + Σ_p |y_p| T_p)

    (``⟨|Z|, M⟩ ≤ λ_max(M) tr Z`` for ``Z ⪰ 0`` and ``M ≥ 0`` entrywise, since
    ``|Z_ab| ≤ √(Z_aa Z_bb)``), hence

        δ ≤ ε* = max( max(−c₀, 0) / T_0,  max_p |r_p| / T_p ) = ``margin_bound``

    for *every* ``y``: **no solution has a relative margin above** ``margin_bound``. (Where
    ``T_0 = 0`` — homogeneous strict LMIs — the constant part needs ``c₀ ≥ 0``.) For a
    symmetric variable the conditions keep positive semidefinite (an LMI ``C − V ⪯ 0`` with
    ``C ⪰ 0``, such as ``X ≻ 0``), ``|V_ab| ≤ (V_aa + V_bb)/2`` lets the residuals of its
    off-diagonal entries be charged to its diagonal ones instead (their terms dropped from
    ``T``); the smaller of the two bounds is reported. That matters when the certificate
    barely touches an off-diagonal entry: its terms are then of rounding size, and so is
    its residual.

    That statement does not depend on the coordinates: a positive diagonal congruence of an
    LMI (``C F C``, with ``Z ↦ C⁻¹ Z C⁻¹``: ``|C⁻¹ZC⁻¹| = C⁻¹|Z|C⁻¹``), a rescaled variable
    or a rescaled LMI leave every ratio unchanged — and so do the state, input and time units
    of a scaled solve. The "infeasible" of a solve in scaled coordinates is therefore the same
    statement in the original coordinates, and it excludes a "feasible" there (which needs a
    margin of at least ``required_margin``) whenever ``tol ≤ required_margin``.

    Two such certificates are tried: the duals of all strict and non-strict LMIs, then the
    strict LMIs' alone (a certificate of a subsystem is one of the whole system; for
    homogeneous conditions the bounds' duals only add rounding), each also with the tiny
    eigenvalues set to zero (`_FLOORS`), so that a variable the certificate does not touch
    has neither terms nor residual.

    **No reference scale.** Until this rule, a certificate that failed these ratios could
    still pass with the residuals weighted by the magnitudes of a *reference point* (the start
    point grown to the normalization ``X ⪯ I``). That bound held at one scale, in the
    coordinates of one solve, and it called feasible problems infeasible: a PDC design for
    decay rate 10⁴ that `verify_pdc` certifies with pole-placement gains, and the certified
    pendubot design at ``x_bound = 3e3`` solved without state scaling. Duals that are no
    certificate under the ratios above now give "inaccurate", never "infeasible".

    ``passed`` iff the strict part is not zero and ``margin_bound ≤ tol`` (default ``1e-7``, the
    relative margin a "feasible" verdict demands).

    Attributes
    ----------
    passed : bool
    margin_bound : float
        Proven bound on the relative margin of any solution (``inf``: no bound).
    residual : float
        ``max_p |r_p| / T_p``.
    value : float
        ``c₀ / T_0``, the dual value relative to the strict LMIs' constant terms (``nan`` when
        they are zero: homogeneous conditions).
    min_eig : float
        Most negative eigenvalue of a projected dual block relative to its largest one
        (what the clipping removed; informative only).
    residual_before_projection : float
        The solver's own equality residual, relative (informative only).
    tol : float
    support : str
        ``"strict+nonstrict"`` or ``"strict"``: whose duals make the certificate.
    used : tuple of int
        Indices (in ``prog.lmis``) of the non-strict LMIs whose duals are part of the
        certificate (nonzero trace): the proof covers the conditions *with* these constraints
        (a user's ``m_bound``, say), which an "infeasible" verdict then names.
    """

    passed: bool
    margin_bound: float
    residual: float
    value: float
    min_eig: float
    residual_before_projection: float
    tol: float
    support: str = "strict+nonstrict"
    used: tuple[int, ...] = ()

    def __repr__(self) -> str:
        return (
            f"DualCheck(passed={self.passed}, margin_bound={self.margin_bound:.2e} "
            f"(tol {self.tol:.0e}), residual={self.residual:.2e}, value={self.value:.2e}, "
            f"min_eig={self.min_eig:.2e}, support={self.support!r})"
        )


def _unpack(vec: np.ndarray, offsets: np.ndarray, sizes: np.ndarray):
    """svec blocks → list of (idx, full matrices) grouped by size."""
    out = []
    for s in np.unique(sizes):
        idx = np.flatnonzero(sizes == s)
        i, j, _ = tril(s)
        unscale = np.where(i == j, 1.0, 1.0 / np.sqrt(2.0))
        rows = offsets[idx][:, None] + np.arange(i.size)[None, :]
        F = np.zeros((idx.size, s, s))
        F[:, i, j] = vec[rows] * unscale
        F[:, j, i] = vec[rows] * unscale
        out.append((idx, F))
    return out


def svec_blocks(mats: Any, sizes: list[int]) -> np.ndarray:
    """Full symmetric matrices → the scaled lower-triangle vector used by the standard form."""
    parts = []
    for Z, s in zip(mats, sizes, strict=True):
        Z = np.asarray(Z, dtype=float).reshape(s, s)
        Z = 0.5 * (Z + Z.T)
        i, j, _ = tril(s)
        parts.append(Z[i, j] * np.where(i == j, 1.0, np.sqrt(2.0)))
    return np.concatenate(parts) if parts else np.zeros(0)


DUAL_TOL = 1e-7  # = the default required margin: no solution that would pass as 'feasible'
_REPAIR_ROUNDS = 8
#: Relative eigenvalue floors of the candidates `_check_support` tries (0: plain PSD part).
_FLOORS = (0.0, 1e-12, 1e-9, 1e-6)
#: Pivots of the equilibrated Gram matrix below this (times its order) count as dependent.
_RANK_TOL = 1e-14
#: The certificates tried, in order: the duals of which LMI kinds are kept.
_SUPPORTS = (("strict+nonstrict", ("strict", "nonstrict")), ("strict", ("strict",)))
#: `dual_check` works on the dense constraint matrix when it has at most this many entries
#: (rows × variables; the same products, without scipy.sparse's per-call overhead: issue 25,
#: two thirds of the Farkas check of the Fang model's Tanaka–Wang point), sparse above.
DENSE_ENTRIES = 1 << 16


def dual_check(prog: LMIProgram, duals: Any, tol: float = DUAL_TOL,
               y: np.ndarray | None = None) -> DualCheck | None:
    """Check the solver's duals as a Farkas certificate (the rules: `DualCheck`).

    ``y`` (the solver's primal answer) is not used: the bound holds for every point. Returns
    None when there are no usable duals.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> prog = LMIProgram(); X = prog.symmetric("X", 1)
    >>> prog.add("X > 0", -X); prog.add("unstable", 2.0 * X)       # X ≻ 0 and 2X ≺ 0
    >>> prog.add("normalization", X - np.eye(1), "normalization")
    >>> d = dual_check(prog, [np.eye(1), 0.5 * np.eye(1), np.zeros((1, 1))])
    >>> d.passed, d.margin_bound == 0.0
    (True, True)
    """
    if duals is None or any(d is None for d in duals):
        return None
    sf = prog.standard_form()
    try:
        z0 = svec_blocks(duals, sf.sizes)
    except (ValueError, TypeError):
        return None
    if z0.size != sf.A.shape[0] or not np.all(np.isfinite(z0)) or not np.any(z0):
        return None
    Ay = sf.A[:, : sf.t_index].tocsc()
    if Ay.shape[0] * Ay.shape[1] <= DENSE_ENTRIES:
        Ay = Ay.toarray()  # a small program: dense numpy, not scipy.sparse's per-call overhead
    absAy = abs(Ay)
    r0 = float(np.linalg.norm(Ay.T @ z0)) / max(float(np.linalg.norm(absAy.T @ np.abs(z0))),
                                                1e-300)
    sizes = np.asarray(sf.sizes)
    offsets = np.concatenate([[0], np.cumsum(sizes * (sizes + 1) // 2)]).astype(int)
    kinds = np.array([lmi.kind for lmi in prog.lmis])
    strict = kinds == "strict"
    block_of_row = np.repeat(np.arange(len(sizes)), np.diff(offsets))
    psd_vars = _psd_variables(prog)
    best: DualCheck | None = None
    tried: set[tuple[int, ...]] = set()
    for label, keep_kinds in _SUPPORTS:
        keep = np.isin(kinds, keep_kinds)
        key = tuple(int(i) for i in np.flatnonzero(keep))
        if key in tried or not keep[strict].any():
            continue
        tried.add(key)
        rows = keep[block_of_row]
        try:
            chk = _check_support(Ay, absAy, sf.b, z0, rows, strict[block_of_row], offsets,
                                 sizes, keep, strict, r0, tol, label, psd_vars)
        except (np.linalg.LinAlgError, ValueError, FloatingPointError):
            continue
        if chk is not None and (best is None or chk.margin_bound < best.margin_bound):
            best = chk
        if best is not None and best.passed:
            return best
    return best


def _psd_variables(prog: LMIProgram) -> list[tuple[np.ndarray, np.ndarray]]:
    """``[(off, pairs)]`` for every symmetric variable ``V`` that the conditions keep
    positive semidefinite: a strict or non-strict LMI that reads ``C − V ⪯ 0`` with
    ``C ⪰ 0`` (``X ≻ 0``, ``X ⪰ I``). ``off`` are the positions of its off-diagonal entries
    in ``y``, ``pairs`` (len(off), 2) the positions of the two diagonal entries of each:
    ``|V_ab| ≤ (V_aa + V_bb) / 2`` for any solution."""
    rng = np.random.default_rng(0)
    out = []
    seen: set[int] = set()
    for lmi in prog.lmis:
        if lmi.kind not in ("strict", "nonstrict"):
            continue
        vs = lmi.expr.variables()
        if len(vs) != 1:
            continue
        v = vs[0]
        if v.kind != "sym" or v.shape[0] != lmi.size or v.offset in seen:
            continue
        C = np.asarray(lmi.expr.const, dtype=float)
        y = np.zeros(prog.n_vars + 1)
        y[v.offset : v.offset + v.size] = rng.standard_normal(v.size)
        G = lmi.expr.value(y) - C
        if not np.allclose(G, -v.value(y), rtol=1e-12, atol=0.0):
            continue
        if np.linalg.eigvalsh(0.5 * (C + C.T))[0] < 0:
            continue
        seen.add(v.offset)
        n = v.shape[0]
        i, j, _ = tril(n)
        pos = v.offset + np.arange(v.size)
        dpos = np.empty(n, dtype=int)
        dpos[i[i == j]] = pos[i == j]
        o = i != j
        out.append((pos[o], np.stack([dpos[i[o]], dpos[j[o]]], axis=1)))
    return out


def _check_support(Ay, absAy, b, z0, rows, strict_rows, offsets, sizes, keep, strict, r0,
                   tol, label, psd_vars=()) -> DualCheck | None:
    """Project–clip–judge the duals of the blocks ``keep`` (the others set to zero).

    Candidates alternate the projection onto the equality constraints with the PSD part. One
    keeps every eigenvalue ≥ 0; the others (`_FLOORS`) set to zero the eigenvalues below
    ``floor · λ_max`` (largest over all blocks, in the solver's own dual scale) and the rows
    and columns left with a diagonal below that, and then project within the entries still
    alive (the face of the cone the certificate lies on): a variable the certificate does not
    touch then has neither terms nor residual, instead of a residual of rounding relative to
    terms of rounding. All candidates share the first projection and eigendecomposition;
    further rounds go to the most promising first. Any passing candidate is a proof.
    """
    z_in = np.where(rows, z0, 0.0)
    if not np.any(z_in[rows]):
        return None
    project = _nullspace_projector(Ay, rows)
    z1 = project(z_in)
    parts = _eig_blocks(z1, offsets, sizes)
    mins = np.zeros(len(sizes))
    for idx, w, _ in parts:
        mins[idx] = w[:, 0] / np.maximum(np.abs(w).max(axis=1), 1e-300)
    min_eig = float(mins[keep].min()) if keep.any() else float("nan")

    def judge(zplus: np.ndarray, trace: np.ndarray) -> DualCheck:
        return _backward_error(Ay, absAy, b, zplus, trace, strict, strict_rows, min_eig, r0,
                               tol, label, psd_vars)

    first = []
    for floor in _FLOORS:
        zplus, trace, live = _psd_from(parts, z1, offsets, floor)
        chk = judge(zplus, trace)
        if chk.passed:
            return chk
        first.append((chk.margin_bound, floor, zplus, live, chk))
    first.sort(key=lambda c: c[0])
    best = first[0][4]
    for _, floor, zplus, live, chk in first:
        if chk.residual == 0.0 or not np.any(zplus):
            continue
        proj = _nullspace_projector(Ay, rows & live) if floor > 0 else project
        for _ in range(_REPAIR_ROUNDS - 1):
            z = proj(zplus)  # alternate: back onto the equality constraints, clip again
            zplus, trace, _live = _psd_from(_eig_blocks(z, offsets, sizes), z, offsets, floor)
            chk = judge(zplus, trace)
            if chk.margin_bound < best.margin_bound:
                best = chk
            if best.passed:
                return best
            if chk.residual == 0.0 or not np.any(zplus):
                break
    return best


def _nullspace_projector(Ay: Any, rows: np.ndarray | None = None) -> Any:
    """``z ↦ z − A (AᵀA)⁺ Aᵀ z`` on the rows ``rows`` of ``Ay`` (the others stay zero), with
    column equilibration and one refinement step.

    The range of ``A`` comes from a pivoted Cholesky factor of the equilibrated Gram matrix
    (LAPACK ``pstrf``, rank-revealing: dependent columns are left out), a third of the work
    of the eigendecomposition it replaces."""
    A = Ay if rows is None else Ay[np.flatnonzero(rows), :]
    if not A.shape[1]:
        return lambda z: z
    dense = isinstance(A, np.ndarray)  # (`DENSE_ENTRIES`: a small program's A is dense)
    cn = np.sqrt((A * A).sum(axis=0) if dense else np.asarray(A.multiply(A).sum(axis=0)).ravel())
    keep = cn > 0
    if not keep.any():
        return lambda z: z
    if dense:
        As = A[:, keep] * (1.0 / cn[keep])
        G = As.T @ As
    else:
        As = (A[:, keep] @ sp_diags(1.0 / cn[keep])).tocsc()
        G = (As.T @ As).toarray()
    L, piv, rank, info = lapack.dpstrf(G, lower=1, tol=_RANK_TOL * G.shape[0])
    if info < 0:
        raise np.linalg.LinAlgError(f"pstrf failed (info {info})")
    order = piv[:rank] - 1
    Lr = np.tril(L[:rank, :rank])
    Ar = As[:, order] if dense else As[:, order].tocsc()
    idx = None if rows is None else np.flatnonzero(rows)

    def project(z: np.ndarray) -> np.ndarray:
        zs = z if idx is None else z[idx]
        for _ in range(2):
            c = solve_triangular(Lr, Ar.T @ zs, lower=True)
            zs = zs - Ar @ solve_triangular(Lr, c, lower=True, trans="T")
        if idx is None:
            return zs
        out = np.zeros_like(z)
        out[idx] = zs
        return out

    return project


def _eig_blocks(z: np.ndarray, offsets: np.ndarray, sizes: np.ndarray):
    """``[(idx, w, V)]``: the eigendecomposition of every svec block, batched by size."""
    out = []
    for idx, Z in _unpack(z, offsets, sizes):
        w, V = np.linalg.eigh(Z)
        out.append((idx, w, V))
    return out


def _psd_from(parts, z: np.ndarray, offsets: np.ndarray, floor: float = 0.0):
    """Per-block PSD parts (svec) from `_eig_blocks`, their traces, and the svec entries still
    alive.

    Eigenvalues below ``floor`` times the largest eigenvalue of any block are set to zero, and
    so are the rows and columns whose diagonal then lies below that cut (an exact certificate
    supported on some coordinates only — an unstable mode along a state axis — is approached
    by the solver with entries of rounding size elsewhere; they would leave residuals as large
    as their terms on the variables the certificate does not touch). Zeroing a row and
    column of a PSD matrix leaves it PSD (a principal part, padded)."""
    trace = np.zeros(len(offsets) - 1)
    zplus = np.zeros_like(z)
    live_rows = np.ones(z.shape, dtype=bool)
    top_all = max((float(w[:, -1].max(initial=0.0)) for _, w, _ in parts), default=0.0)
    cut = floor * top_all
    for idx, w, V in parts:
        wp = np.where(w > cut, w, 0.0) if cut > 0 else np.maximum(w, 0.0)
        Zp = (V * wp[:, None, :]) @ np.swapaxes(V, 1, 2)
        s = V.shape[1]
        if cut > 0:
            live = np.diagonal(Zp, axis1=1, axis2=2) > cut
            Zp = Zp * live[:, :, None] * live[:, None, :]
        else:
            live = np.ones((idx.size, s), dtype=bool)
        trace[idx] = np.trace(Zp, axis1=1, axis2=2)
        i, j, _ = tril(s)
        rows = offsets[idx][:, None] + np.arange(i.size)[None, :]
        zplus[rows] = Zp[:, i, j] * np.where(i == j, 1.0, np.sqrt(2.0))
        live_rows[rows] = live[:, i] & live[:, j]
    return zplus, trace, live_rows


def _max_ratio(num: np.ndarray, den: np.ndarray) -> float:
    """``max_p num_p / den_p`` (``0/0 = 0``, ``x/0 = inf``; 0 for no entries)."""
    pos = den > 0
    ratio = np.zeros_like(num)
    ratio[pos] = num[pos] / den[pos]
    ratio[~pos & (num != 0)] = np.inf
    return float(ratio.max()) if ratio.size else 0.0


def _backward_error(Ay, absAy, b, zplus, trace, strict, strict_rows, min_eig, r0, tol,
                    label, psd_vars=()) -> DualCheck:
    """The `DualCheck` numbers of one exactly-PSD candidate ``zplus``: ``ε* = max_p ε_p``."""
    zs = np.where(strict_rows, np.abs(zplus), 0.0)
    res = Ay.T @ zplus                 # Σ_k ⟨Z_k, F_kp⟩ + Σ_j ⟨W_j, G_jp⟩ per variable
    terms = absAy.T @ zs               # Σ_k ⟨|Z_k|, |F_kp|⟩ over the strict LMIs
    residual = _max_ratio(np.abs(res), terms)
    if psd_vars and residual > 0:  # |V_ab| ≤ (V_aa + V_bb)/2: fold off-diagonal residuals
        rf = np.abs(res)            # into the diagonal ones, drop the off-diagonal terms
        tf = terms.copy()
        for off, pairs in psd_vars:
            np.add.at(rf, pairs[:, 0], 0.5 * rf[off])
            np.add.at(rf, pairs[:, 1], 0.5 * rf[off])
            rf[off] = 0.0
            tf[off] = 0.0
        residual = min(residual, _max_ratio(rf, tf))
    c0 = float(zplus @ (-b))           # Σ_k ⟨Z_k, F_k0⟩
    t0 = float(zs @ np.abs(b))
    if t0 > 0:
        value = c0 / t0
        e0 = max(-value, 0.0)
    else:
        value = float("nan")
        e0 = 0.0 if c0 >= 0 else float("inf")
    if not (trace[strict].max(initial=0.0) > 0):  # nothing on the strict LMIs: no certificate
        return DualCheck(False, float("inf"), residual, value, min_eig, r0, tol, label)
    bound = max(residual, e0)
    bound = float(bound) if np.isfinite(bound) else float("inf")
    used = tuple(int(k) for k in np.flatnonzero(~strict & (trace > 0)))
    return DualCheck(bool(bound <= tol), bound, residual, value, min_eig, r0, tol, label, used)


def solver_words(status: str, raw: str) -> str:
    """What the solver did, in words that never contradict the verdict ``status``.

    The solver's own status (``raw``, kept in ``Certificate.solver_status``) is not a verdict:
    a solver that stopped at its iteration limit may still have left a checked Farkas
    certificate, and one that says "optimal" may have left a point that fails the margin rule.

    Examples
    --------
    >>> solver_words("infeasible", "inaccurate: iteration limit (100)")
    'proved infeasible by a checked Farkas bound; the solver stopped at its iteration limit'
    >>> solver_words("inaccurate", "optimal: dual bound -77.3 <= 0: no positive margin")
    'no verdict from the checks; the solver reported no solution, but its duals are no checked Farkas certificate'
    >>> solver_words("feasible", "Solved")
    'the solver reported a solution, and it passes every check'
    >>> solver_words("feasible", "optimal: margin 0.0253 above the target 0.00356 (6 iterations)")
    'the solver reported a solution, and it passes every check'
    """
    low = str(raw).lower()
    # "iteration limit" (the built-in IPM), "MaxIterations" (Clarabel), "max_iters" (SCS) — not
    # the IPM's count "(6 iterations, …)" that every one of its reports carries
    if "iteration limit" in low or "maxiter" in low or "max_iter" in low:
        did = "stopped at its iteration limit"
    elif "time" in low and "limit" in low:
        did = "stopped at its time limit"
    elif "infeas" in low or "no positive margin" in low or "no interior" in low:
        did = "reported no solution"
    elif any(k in low for k in ("inaccurate", "almost", "insufficient", "unknown", "stall",
                                "numerical", "failed", "error")):
        did = "stopped short of its accuracy"
    elif low.startswith(("optimal", "solved")):
        did = "reported a solution"
    else:
        did = "stopped"
    if status == "feasible":
        return (f"the solver {did}, and it passes every check" if did == "reported a solution"
                else f"the solver {did}, but its point passes every check")
    if status == "infeasible":
        tail = ", which fails the margin rule" if did == "reported a solution" else ""
        return f"proved infeasible by a checked Farkas bound; the solver {did}{tail}"
    if did == "reported a solution":
        return (f"no verdict from the checks; the solver {did}, but its point fails the checks "
                "and its duals are no checked Farkas certificate")
    if did == "reported no solution":
        return (f"no verdict from the checks; the solver {did}, but its duals are no checked "
                "Farkas certificate")
    return f"no verdict from the checks; the solver {did}"


@dataclass(frozen=True, repr=False)
class Certificate(Design):
    """A verdict with the numbers that support it (see the module docstring for the rules).

    Attributes
    ----------
    status : {"feasible", "infeasible", "inaccurate"}
    problem : str
        ``"quadratic_stability"``, ``"verify_pdc"`` or ``"pdc_synthesis"``.
    conditions : str
        Which conditions were used: ``"vertex"`` (open-loop vertices), ``"diagonal"`` (all
        pairs implied, e.g. a common B), or the relaxation's name (``"tanaka-wang"``,
        ``"tuan"``, ``"polya"``, ``"none"``, or a user relaxation's).
    description : str
        A plain sentence saying what was checked and why it suffices.
    region : Region
    X, P : arrays or None
        The common matrix ``X`` of the region LMIs and ``P = X⁻¹`` (``V(x) = xᵀ P x``).
    K : array (r, m, n) or None
        The gains (given or designed), convention ``u = Σ_j h_j K_j x``.
    variables : mapping
        Every decision matrix by name (``"X"``, ``"M0"``, …).
    solver, solver_status : str
    solver_time, build_time, total_time : float
        The solver's own time, the problem-building time and the end-to-end time, seconds.
    margin : float
        Achieved relative margin ``min_k (−λ_max(F_k) / scale_k)`` over the strict LMIs.
    required_margin : float
    t : float
        The solver's optimal value of the margin variable (absolute units of the normalization).
    lmis : tuple of LMICheck
        The checks of the problem as solved (in scaled states when a state scaling was used).
    message : str
    original_margin : float
        Achieved relative margin of the *independent final check*: every LMI rebuilt from the
        original model matrices and what the user receives (``X``, ``K``; for synthesis
        ``M_j = K_j X``), Jacobi-equilibrated (``D⁻¹ F D⁻¹``, see `check_program`).
        "feasible" requires both checks to pass; ``nan`` when there were no values.
    original_lmis : tuple of LMICheck
        The checks of that final check.
    """

    status: str
    problem: str
    conditions: str
    description: str
    region: Any
    X: np.ndarray | None
    P: np.ndarray | None
    K: np.ndarray | None
    variables: MappingProxyType
    solver: str
    solver_status: str
    solver_time: float
    build_time: float
    total_time: float
    margin: float
    required_margin: float
    t: float
    lmis: tuple[LMICheck, ...]
    message: str = ""
    dual: DualCheck | None = None
    extra: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    original_margin: float = float("nan")
    original_lmis: tuple[LMICheck, ...] = ()

    @property
    def feasible(self) -> bool:
        """True when ``status == "feasible"``."""
        return self.status == "feasible"

    def worst(self) -> LMICheck | None:
        """The checked LMI closest to (or furthest into) violation, by relative margin."""
        checked = [c for c in self.lmis if c.kind != "normalization"]
        if not checked:
            return None
        return max(checked, key=lambda c: c.violation / c.scale if c.scale > 0 else c.violation)

    def violated(self) -> tuple[LMICheck, ...]:
        """All LMIs that fail the margin rule."""
        return tuple(c for c in self.lmis if not c.satisfied)

    @property
    def certified_margin(self) -> float:
        """The one margin the verdict rests on (the first line of ``summary()``).

        "feasible": the relative margin of the final check in the original coordinates (every
        LMI rebuilt from what you receive), or ``margin`` when there was no final check;
        "infeasible": ``dual.margin_bound``, the checked Farkas bound (no decision matrices
        satisfy the conditions with a larger relative margin); "inaccurate": ``nan``.
        """
        if self.status == "feasible":
            orig = self.original_margin
            return float(orig) if self.original_lmis and np.isfinite(orig) else float(self.margin)
        if self.status == "infeasible" and self.dual is not None:
            return float(self.dual.margin_bound)
        return float("nan")

    def _margin_phrase(self) -> str:
        """The verdict's one margin, saying what it is relative to."""
        if self.status == "feasible":
            where = ("every LMI rebuilt from the returned values in the original coordinates"
                     if self.original_lmis else "every LMI rebuilt from the returned values")
            return (f"certified margin {self.certified_margin:.3e} (relative to each LMI's size; "
                    f"{where})")
        if self.status == "infeasible" and self.dual is not None:
            return (f"no decision matrices satisfy the conditions with a relative margin above "
                    f"{self.dual.margin_bound:.1e} (checked Farkas bound)")
        return "no verdict: neither a checked solution nor a checked Farkas bound"

    def _summary_lines(self) -> list[str]:
        """A few human-readable lines: the verdict with its one margin first (every number is
        explained in docs/verdicts.md, "Reading a summary")."""
        w = self.worst()
        within = self.extra.get("within")
        head = self.status.upper() + (f" within {'; '.join(within)}" if within else "")
        lines = [
            f"{self.problem}: {head}, {self._margin_phrase()} — {self.conditions} conditions, "
            f"{len(self.lmis)} LMIs, region {self.region!r}",
            self.description,
            f"solver {self.solver}: {solver_words(self.status, self.solver_status)}; "
            f"{self.solver_time * 1e3:.1f} ms, total {self.total_time * 1e3:.1f} ms",
        ]
        point = (f"the solver's point: margin {self.margin:.3e} in the solved problem"
                 f" (required {self.required_margin:.1e})")
        if self.original_lmis and self.status != "feasible" and np.isfinite(self.original_margin):
            point += f", {self.original_margin:.3e} in the original coordinates"
        lines.append(point)
        if w is not None:
            lines.append(f"worst LMI: {w!r}")
        if self.extra.get("where"):
            lines.append(str(self.extra["where"]))
        if self.message:
            lines.append(self.message)
        return ["\n".join(lines)]

    def _repr_body(self) -> str:
        return (
            f"status={self.status!r}, problem={self.problem!r}, "
            f"conditions={self.conditions!r}, n_lmis={len(self.lmis)}, margin={self.margin:.3e}, "
            f"required_margin={self.required_margin:.1e}, solver={self.solver!r}, "
            f"solver_time={self.solver_time:.3g}, total_time={self.total_time:.3g}"
        )


class CertificateFields(Design):
    """Base of the designs that carry a ``certificate``: its headline numbers as read-only
    properties (a [Design][tstoolbox.lmi.engine.design.Design])."""

    certificate: Certificate

    @property
    def variables(self) -> Any:
        """The decision matrices by name (``"X"``, ``"M0"`` …), from ``certificate.variables``."""
        return self.certificate.variables

    @property
    def solver(self) -> str:
        """The solver that ran (``certificate.solver``)."""
        return self.certificate.solver

    @property
    def solver_time(self) -> float:
        """The solver's own time, seconds (``certificate.solver_time``)."""
        return self.certificate.solver_time

    @property
    def margin(self) -> float:
        """Achieved relative margin of the strict LMIs (``certificate.margin``)."""
        return self.certificate.margin


#: Entries of dense coefficients built at a time for the term sizes of factored LMIs.
CHUNK_ENTRIES = 1 << 22


def _unit_selectors(V: np.ndarray) -> np.ndarray | None:
    """``sel (K, T, q)`` when every ``V_t`` of every LMI is made of distinct unit columns
    (``V_t[:, j] = e_sel[t, j]``, block selectors such as ``e_β ⊗ I``), else None."""
    K, T, _, q = V.shape
    sel = np.argmax(np.abs(V), axis=2)  # (K, T, q)
    unit = np.zeros_like(V)
    kk, tt, jj = np.meshgrid(np.arange(K), np.arange(T), np.arange(q), indexing="ij")
    unit[kk, tt, sel, jj] = 1.0
    if not np.array_equal(V, unit):
        return None
    flat = np.sort(sel.reshape(K, -1), axis=1)
    if flat.shape[1] > 1 and not np.all(np.diff(flat, axis=1) > 0):
        return None
    return sel


_SELECTORS: dict[tuple, np.ndarray | None] = {}
#: Larger selector arrays are not remembered (their bytes would be the key).
SELECTOR_CACHE_BYTES = 1 << 16


def _unit_selectors_cached(V: np.ndarray) -> np.ndarray | None:
    """`_unit_selectors` remembered by the bytes of ``V`` (selectors are structure: the same
    for every call of one problem shape; issue 25)."""
    if V.nbytes > SELECTOR_CACHE_BYTES:
        return _unit_selectors(V)
    key = (V.shape, V.tobytes())
    if key not in _SELECTORS:
        if len(_SELECTORS) > 1024:
            _SELECTORS.clear()
        sel = _unit_selectors(V)
        if sel is not None:
            sel.setflags(write=False)
        _SELECTORS[key] = sel
    return _SELECTORS[key]


def _term_families(kind: str, p: int, q: int, T: int) -> list[tuple]:
    """`_unit_term_sizes`' basis matrices grouped by their column sources: ``(e, jc, iu, t)``
    — column ``sel[t, jc]`` of ``H_k`` is ``U_t[:, iu]`` for basis matrix ``e`` (structure
    only: remembered per shape)."""
    key = (kind, p, q, T)
    fams = _FAMILIES.get(key)
    if fams is not None:
        return fams
    t_ = np.arange(T)
    fams = []
    if kind == "sym":
        i, j, _ = tril(p)
        d = np.flatnonzero(i == j)
        o = np.flatnonzero(i != j)
        fams.append((d, np.repeat(i[d, None], T, 1), np.repeat(i[d, None], T, 1),
                     np.tile(t_, (d.size, 1))))
        fams.append((o, np.concatenate([np.repeat(j[o, None], T, 1),
                                        np.repeat(i[o, None], T, 1)], 1),
                     np.concatenate([np.repeat(i[o, None], T, 1),
                                     np.repeat(j[o, None], T, 1)], 1),
                     np.tile(np.concatenate([t_, t_]), (o.size, 1))))
    else:
        e = np.arange(p * q)
        fams.append((e, np.repeat((e % q)[:, None], T, 1), np.repeat((e // q)[:, None], T, 1),
                     np.tile(t_, (e.size, 1))))
    for f in fams:
        for a in f:
            a.setflags(write=False)
    _FAMILIES[key] = fams
    return fams


_FAMILIES: dict[tuple, list[tuple]] = {}
_SCATTERS: dict[tuple, Any] = {}


def _scatter(c: np.ndarray, s: int) -> Any:
    """The 0/1 matrix (s² × E m²) that adds entry ``(e, a, b)`` of a correction into entry
    ``(c[e, a], c[e, b])`` of an s × s block (CSR, sorted: each sum in the order of ``(e, a,
    b)``, as ``np.bincount`` adds them). Remembered per ``(s, c)`` (structure only)."""
    key = (s, c.shape, c.tobytes())
    S = _SCATTERS.get(key)
    if S is None:
        if len(_SCATTERS) > 256:
            _SCATTERS.clear()
        pos = (c[:, :, None] * s + c[:, None, :]).ravel()
        S = sp_csr((np.ones(pos.size), (pos, np.arange(pos.size))), shape=(s * s, pos.size))
        S.sort_indices()
        _SCATTERS[key] = S
    return S


def _unit_term_sizes(U: np.ndarray, sel: np.ndarray, var: Any, ya: np.ndarray) -> np.ndarray:
    """``Σ_k |A_k| |y_k|`` of one factored variable with unit-column ``V`` — exactly, without
    the dense coefficients ``A_k = H_k + H_kᵀ`` (``H_k = Σ_t U_t E_k V_tᵀ``).

    Column ``sel[t, j]`` of ``H_k`` is ``U_t E_k[:, j]``, a column of ``U_t`` or zero, so
    ``Σ_k |y_k| |H_k| = P`` with column ``sel[t, b]`` of ``P`` equal to ``|U_t| |Y|[:, b]``
    (``|Y|`` the matrix of ``|y_k|``). ``|H_k + H_kᵀ| = |H_k| + |H_k|ᵀ`` except on the rows and
    columns ``C_k`` that ``H_k`` occupies, where ``|y_k| (|H_k| + |H_k|ᵀ − |H_k + H_kᵀ|)`` is
    subtracted again (a few ``2T × 2T`` blocks per basis matrix).
    When every LMI of the stack has the same selectors (the region LMIs' ``e_β ⊗ I``), the
    positions of those blocks are the same in every LMI: the index arrays and the scatter are
    built once per structure (issue 25), with the same sums in the same order.
    """
    K, T, s, p = U.shape
    q = sel.shape[2]
    if var.kind == "sym":
        i, j, _ = tril(p)
        Ya = np.zeros((K, p, p))
        Ya[:, i, j] = ya
        Ya[:, j, i] = ya
    else:
        Ya = ya.reshape(K, p, q)
    Q = np.abs(U) @ Ya[:, None]  # (K, T, s, q)
    Pt = np.zeros((K, s, s))  # Pᵀ: row sel[t, b] is column b of |U_t| |Y|
    common = K == 1 or sel.shape[0] == 1 or bool(np.all(sel == sel[:1]))
    if common:
        Pt[:, sel[0].ravel()] = np.swapaxes(Q, 2, 3).reshape(K, T * q, s)
    else:
        kk = np.arange(K)[:, None]
        Pt[kk, sel.reshape(K, -1)] = np.swapaxes(Q, 2, 3).reshape(K, T * q, s)
    out = Pt + np.swapaxes(Pt, 1, 2)
    # basis matrices by their column sources: column sel[t, jc] of H_k is U_t[:, iu]
    corr: np.ndarray | None = None  # made when a correction is not all zeros
    finite = bool(np.all(np.isfinite(ya)))
    for eidx, jc, iu, tt in _term_families(var.kind, p, q, T):
        if eidx.size == 0 or T * (2 if jc.shape[1] > T else 1) < 2:
            continue  # one column per basis matrix: |h + h| = |h| + |h|, nothing to correct
        if common:
            c0 = sel[0][tt, jc]  # (E, m): the rows/columns H_k occupies, in every LMI
            Hs = U[:, tt[:, None, :], c0[:, :, None], iu[:, None, :]]  # (K, E, m, m)
        else:
            c = sel[:, tt, jc]  # (K, E, m): the rows/columns H_k occupies
            Hs = U[np.arange(K)[:, None, None, None], tt[None, :, None, :],
                   c[:, :, :, None], iu[None, :, None, :]]  # H_k[c_a, c_b] (K, E, m, m)
        Ht = np.swapaxes(Hs, 2, 3)
        D = np.abs(Hs) + np.abs(Ht) - np.abs(Hs + Ht)
        if finite and not D.any():
            continue  # entries of one sign: |h| + |hᵀ| = |h + hᵀ|, the correction is +0
        w = ya[:, eidx, None, None] * D
        if corr is None:
            corr = np.zeros(K * s * s)
        if common:
            corr.reshape(K, s * s)[...] += (_scatter(c0, s) @ w.reshape(K, -1).T).T
            continue
        flat = (np.arange(K)[:, None, None, None] * (s * s) + c[:, :, :, None] * s
                + c[:, :, None, :])
        corr += np.bincount(flat.ravel(), weights=w.ravel(), minlength=K * s * s)
    return out if corr is None else out - corr.reshape(K, s, s)


def _stacked_selectors(Vs: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray | None]:
    """The ``V`` factors of one group of LMIs and their unit selectors (`_unit_selectors`).

    When every LMI holds the *same* array (the region LMIs' ``e_β ⊗ I``, one object for all
    combinations), ``V`` is that array with a leading axis of 1 and ``sel (1, T, q)`` is
    found on it once: nothing is stacked (issue 25). Otherwise ``V (K, T, s, q)`` stacked.
    """
    V0 = Vs[0]
    V = V0[None] if all(Vk is V0 for Vk in Vs) else np.array(Vs)
    return V, _unit_selectors_cached(V)


def _times_selectors(W: np.ndarray, V: np.ndarray, sel: np.ndarray | None,
                     finite: bool) -> np.ndarray:
    """``H + Hᵀ`` with ``H = Σ_t (U_t Y) V_tᵀ``, ``W (K, s, T q)`` the products ``U_t Y`` side
    by side and ``V (K or 1, T, s, q)``.

    With the same unit selectors in every LMI (``sel (1, T, q)``, distinct unit columns) and
    finite values, column ``sel[t, j]`` of ``H`` *is* column ``(t, j)`` of ``W`` and the others
    are zero: ``H`` is assembled by placement — the same numbers as the product, whose one
    nonzero term per entry is exact — instead of one (s × T q)(T q × s) product per LMI.
    """
    K, s, _ = W.shape
    if sel is not None and sel.shape[0] == 1 and finite:
        H = np.zeros((K, s, s))
        H[:, :, sel[0].ravel()] = W
    else:
        Vb = np.swapaxes(V, 1, 2).reshape(V.shape[0], s, -1).transpose(0, 2, 1)
        H = W @ Vb  # (K, s, T q) @ (K or 1, T q, s)
    return H + np.swapaxes(H, 1, 2)


@dataclass(eq=False)
class _Slot:
    """One factor position of a group of factored LMIs: its stacked factors (the program's
    data, not the point's) and, for a variable common to the whole group (``X``), the last
    parts it gave (``memo``: the exact bytes of its entries of ``y`` → ``H + Hᵀ``, terms)."""

    vs: list[Any]
    var: Any
    U: np.ndarray
    V: np.ndarray
    sel: np.ndarray | None
    offs: np.ndarray
    memo: tuple[bytes, np.ndarray, np.ndarray] | None = None


class CheckPlan:
    """What `check_program` may reuse between checks of one program (issue 25).

    The pipeline makes one per certification: the check of the solved program and the final
    check in the original coordinates — for an unscaled solve the same program, at a point
    that differs only in ``M_j = K_j X``. Kept: the grouping of the LMIs, their stacked
    factors (the program's data), and the parts of ``F`` and of the term sizes that come from
    a variable common to a whole group of LMIs (``X``), keyed by the exact bytes of that
    variable's entries of ``y`` (and whether ``y`` is finite): equal bytes, the same numbers.

    The plan holds for one program only, and only while every LMI's expression, every factor
    array and every factor's variable is the *same object* as when it was made — checked at
    each use; otherwise it is made again. Nothing computed for other data is ever reused.
    """

    def __init__(self) -> None:
        self._prog: LMIProgram | None = None
        self._sig: list[tuple[Any, tuple | None]] = []
        self.plain: dict[int, list[int]] = {}
        self.groups: list[tuple[np.ndarray, int, list[_Slot]]] = []

    @staticmethod
    def _signature(prog: LMIProgram) -> list[tuple[Any, tuple | None]]:
        out: list[tuple[Any, tuple | None]] = []
        for lmi in prog.lmis:
            e = lmi.expr
            out.append((e, tuple((v, U, V) for v, (U, V) in e.factors.items())
                        if isinstance(e, KronAff) else None))
        return out

    def _holds(self, prog: LMIProgram) -> bool:
        if self._prog is not prog or len(self._sig) != len(prog.lmis):
            return False
        for lmi, (e, fac) in zip(prog.lmis, self._sig, strict=True):
            if lmi.expr is not e:
                return False
            if fac is None or not isinstance(e, KronAff):  # (fac: e is a KronAff)
                continue
            held = e.factors  # the same variables and arrays as when the plan was made
            if len(fac) != len(held) or not all(
                    v is v0 and U is U0 and V is V0
                    for (v, (U, V)), (v0, U0, V0) in zip(held.items(), fac, strict=True)):
                return False
        return True

    def prepare(self, prog: LMIProgram) -> None:
        """Make the plan for ``prog`` unless the one held is for it (see the class)."""
        if self._holds(prog):
            return
        self._prog, self._sig = prog, self._signature(prog)
        fact: dict[tuple, list[int]] = {}
        self.plain = {}
        for k, (_, fac) in enumerate(self._sig):
            if fac:
                key = (prog.lmis[k].size,
                       tuple((v.kind, v.shape, U.shape, V.shape) for v, U, V in fac))
                fact.setdefault(key, []).append(k)
            else:
                self.plain.setdefault(prog.lmis[k].size, []).append(k)
        self.groups = []
        for (s, _), ids in fact.items():
            # np.array of the lists, not np.stack: the same arrays, without np.stack's
            # per-item expand_dims (10× slower for 500 small blocks; issue 25)
            facs: list[tuple] = [self._sig[k][1] or () for k in ids]
            slots = []
            for a in range(len(facs[0])):
                vs = [f[a][0] for f in facs]
                V, sel = _stacked_selectors([f[a][2] for f in facs])
                var = vs[0] if all(v is vs[0] for v in vs) else None
                slots.append(_Slot(vs, var, np.array([f[a][1] for f in facs]), V, sel,
                                   np.array([v.offset for v in vs], dtype=np.intp)))
            self.groups.append((np.asarray(ids), s, slots))


def _slot_parts(sl: _Slot, y: np.ndarray, ya: np.ndarray, finite: bool,
                vals: dict[int, np.ndarray]) -> tuple[np.ndarray, np.ndarray | None]:
    """``H + Hᵀ`` and the term sizes (None: not unit selectors, see `_rebuilt`) of one slot."""
    key = None
    if sl.var is not None and sl.sel is not None:
        key = bytes([finite]) + y[sl.var.offset : sl.var.offset + sl.var.size].tobytes()
        if sl.memo is not None and sl.memo[0] == key:
            return sl.memo[1], sl.memo[2]
    for v in sl.vs:
        if id(v) not in vals:
            vals[id(v)] = v.value(y)
    Y = np.array([vals[id(v)] for v in sl.vs])
    U = sl.U
    Kn, Tn, sn, qn = U.shape[0], U.shape[1], U.shape[2], sl.V.shape[-1]
    W = np.swapaxes(U @ Y[:, None], 1, 2).reshape(Kn, sn, Tn * qn)
    HH = _times_selectors(W, sl.V, sl.sel, finite)
    if sl.sel is None:
        return HH, None
    yv = ya[sl.offs[:, None] + np.arange(sl.vs[0].size)]
    TS = _unit_term_sizes(U, sl.sel, sl.vs[0], yv)
    if key is not None:
        HH.setflags(write=False)
        TS.setflags(write=False)
        sl.memo = (key, HH, TS)
    return HH, TS


def _rebuilt(prog: LMIProgram, y: np.ndarray, plan: CheckPlan | None = None):
    """``(ids, F, |F|-terms)`` batches: every LMI's matrix ``F(y)`` and term-size matrix
    ``|F_0| + Σ_p |F_p| |y_p|`` (the margin rule's ``scale``), rebuilt in numpy from the
    program's own expressions.

    Factored LMIs (`KronAff`) of one shape are evaluated together from their factors: ``F``
    without any dense coefficient array, the term sizes from dense coefficients built a chunk
    of LMIs at a time (the same numbers as from the full arrays, in bounded memory). Other
    LMIs one by one from their coefficient arrays. ``plan`` (`CheckPlan`): what an earlier
    check of the same program may lend.
    """
    plan = CheckPlan() if plan is None else plan
    plan.prepare(prog)
    ya = np.abs(y)
    finite = bool(np.all(np.isfinite(y)))
    for s, ids in plan.plain.items():
        F = np.empty((len(ids), s, s))
        Fa = np.empty((len(ids), s, s))
        for r, k in enumerate(ids):
            e = prog.lmis[k].expr
            F[r] = e.value(y)
            Fa[r] = np.abs(e.const)
            for v, c in e.terms.items():
                Fa[r] += np.abs(c) @ ya[v.offset : v.offset + v.size]
        yield np.asarray(ids), F, Fa
    vals: dict[int, np.ndarray] = {}  # matrix value of each variable (by id), computed once
    for gids, s, slots in plan.groups:
        F = np.array([prog.lmis[k].expr.const for k in gids])
        Fa = np.abs(F)
        for sl in slots:
            HH, TS = _slot_parts(sl, y, ya, finite, vals)
            F += HH
            if TS is not None:
                Fa += TS
                continue
            v0 = sl.vs[0]
            yv = ya[sl.offs[:, None] + np.arange(v0.size)]
            V = np.broadcast_to(sl.V, sl.U.shape[:2] + sl.V.shape[-2:])
            step = max(1, CHUNK_ENTRIES // max(s * s * v0.shape[0] * v0.shape[1], 1))
            for c0 in range(0, len(gids), step):
                coef = np.abs(kron_coefficients(sl.U[c0 : c0 + step], V[c0 : c0 + step], v0))
                Fa[c0 : c0 + step] += (coef.reshape(-1, s * s, v0.size)
                                       @ yv[c0 : c0 + step, :, None]).reshape(-1, s, s)
        yield gids, F, Fa


def check_program(
    prog: LMIProgram, y: np.ndarray, required_margin: float, equilibrate: bool = False,
    plan: CheckPlan | None = None,
) -> tuple[tuple[LMICheck, ...], float]:
    """Rebuild every LMI of ``prog`` at ``y``; return the checks and the achieved margin.

    ``equilibrate=True`` checks ``D⁻¹ F D⁻¹`` instead of ``F``, with ``D = diag(√s_a)`` from the
    diagonal ``s_a`` of the term-size matrix ``|F_0| + Σ_k |F_k| |y_k|`` of the same LMI (Jacobi
    equilibration, recomputed from the numbers checked). A positive diagonal congruence does not
    change the sign of ``F`` — ``F ≺ 0 ⇔ D⁻¹ F D⁻¹ ≺ 0`` exactly — and maps the term-size matrix
    the same way, so the margin rule stays sound (it still bounds the rounding of forming F);
    it only stops badly scaled states (entries of X spanning many decades) from hiding the
    margin. This is how a check in the original coordinates of a state-scaled solve is made.

    ``plan`` (a `CheckPlan`, shared by the checks of one certification) lets a second check of
    the same program reuse its grouping, stacked factors and the parts of an unchanged common
    variable: the same numbers, without computing them again.
    """
    y0 = np.array(y, dtype=float, copy=True)
    y0[prog.n_vars:] = 0.0  # the margin variable t is not part of F
    n_lmi = len(prog.lmis)
    max_eig = np.empty(n_lmi)
    scale = np.empty(n_lmi)
    # one batched eigvalsh per batch of `_rebuilt` (each matrix's eigenvalues are its own:
    # batches need not be joined by size first)
    for idx, F, Fa in _rebuilt(prog, y0, plan):
        if equilibrate:
            dg = np.sqrt(np.diagonal(Fa, axis1=1, axis2=2))
            dg = np.where(dg > 0, dg, 1.0)
            Dinv = 1.0 / dg
            # in place (the batches are this call's own arrays): (F_ab / d_a) / d_b as before
            F *= Dinv[:, :, None]
            F *= Dinv[:, None, :]
            Fa *= Dinv[:, :, None]
            Fa *= Dinv[:, None, :]
        max_eig[idx] = np.linalg.eigvalsh(F)[:, -1]
        scale[idx] = np.linalg.eigvalsh(Fa)[:, -1]
    scale = np.maximum(scale, _TINY)  # (each entry: the larger of the two, as before)
    checks = tuple(
        LMICheck(lmi.name, lmi.kind, lmi.size, me, sc, required_margin * sc, lmi.formula)
        for lmi, me, sc in zip(prog.lmis, max_eig.tolist(), scale.tolist(), strict=True))
    strict = np.array([lmi.kind == "strict" for lmi in prog.lmis], dtype=bool)
    margin = float((-max_eig[strict] / scale[strict]).min()) if strict.any() else float("inf")
    return checks, margin


_TINY = float(np.finfo(float).tiny)


_ADVICE = {
    "native/ipm": 'solver="clarabel" or solver="cvxopt"',
    "native/clarabel": 'solver="ipm" (the built-in interior-point method) or solver="cvxopt"',
    "native/cvxopt": 'solver="ipm" or solver="clarabel"',
    "cvxpy/clarabel": 'solver="ipm" or solver="cvxopt"',
    "cvxpy/scs": 'solver="ipm" or solver="clarabel" (SCS is a first-order method: its duals '
                 "are rarely accurate enough to prove infeasibility)",
    "cvxpy/cvxopt": 'solver="ipm" or solver="clarabel"',
    "picos/cvxopt": 'solver="ipm" or solver="clarabel"',
}


def solver_advice(solver: str) -> str:
    """One sentence naming the solvers to try after an "inaccurate" answer from ``solver``.

    Examples
    --------
    >>> solver_advice("native/clarabel")
    'Try solver="ipm" (the built-in interior-point method) or solver="cvxopt" (docs/verdicts.md).'
    """
    alt = _ADVICE.get(solver, 'solver="ipm" or solver="clarabel"')
    return f"Try {alt} (docs/verdicts.md)."


@dataclass(frozen=True)
class Verdict:
    """The status of one solve, from the numbers alone (see the module docstring's rules).

    ``checks``/``margin`` are the margin-rule checks of the program as solved (empty/nan when
    the solver returned no values); ``dual`` the Farkas check when one was made.
    """

    status: str
    checks: tuple[LMICheck, ...]
    margin: float
    dual: DualCheck | None
    message: str


def verdict(prog: LMIProgram, result: SolveResult, required_margin: float,
            plan: CheckPlan | None = None) -> Verdict:
    """Judge a back end's raw result: ``"feasible"``, ``"infeasible"`` or ``"inaccurate"``.

    "feasible" needs every LMI rebuilt at the returned values to pass the margin rule;
    "infeasible" a checked Farkas certificate (`dual_check`; the duals of normalization LMIs
    are no part of it). A solver's own infeasibility claim without usable duals is never
    taken: "inaccurate". ``plan``: see `check_program`.
    """
    dchk = None
    if result.y is None:
        checks: tuple[LMICheck, ...] = ()
        margin = float("nan")
        dchk = dual_check(prog, result.duals)
        if dchk is not None and dchk.passed:
            status = "infeasible"
            msg = f"Infeasible: the solver's duals are a checked Farkas certificate ({dchk!r})."
        else:
            status = "inaccurate"
            msg = (
                f"The solver returned no values (status {result.raw_status!r}) and "
                + ("no dual matrices to check" if dchk is None else
                   f"its dual matrices are no Farkas certificate under the relative checks "
                   f"({dchk!r})")
                + f". {solver_advice(result.solver)}"
            )
        return Verdict(status, checks, margin, dchk, msg)
    checks, margin = check_program(prog, result.y, required_margin, plan=plan)
    if all(c.satisfied for c in checks):
        return Verdict("feasible", checks, margin, None,
                       "Every LMI rebuilt from the returned values satisfies the margin rule.")
    dchk = dual_check(prog, result.duals)
    if dchk is not None and dchk.passed:
        status = "infeasible"
        msg = (
            "Infeasible: the solver's dual matrices, projected and checked in numpy, are a "
            "Farkas certificate — no decision matrices satisfy these LMIs with a relative "
            f"margin above {dchk.margin_bound:.1e}, in any units ({dchk!r})."
        )
    else:
        status = "inaccurate"
        bad = [c for c in checks if not c.satisfied]
        msg = (
            f"{len(bad)} LMI(s) fail the margin rule and no valid Farkas certificate was "
            f"found (solver status {result.raw_status!r}, t = {result.t:.3e}"
            f"{'' if dchk is None else ', ' + repr(dchk)}). {solver_advice(result.solver)}"
        )
    return Verdict(status, checks, margin, dchk, msg)
