"""A structure-exploiting primal-dual interior-point solver for block-diagonal LMIs (internal).

Why it exists: TS conditions are hundreds to thousands of small LMIs sharing a few dozen to a
few hundred decision variables. General conic solvers handle this shape poorly (measured on the
136-LMI pairwise case, n = 8, r = 16: Clarabel and CVXOPT need 0.13–0.2 s per iteration and
30–40 iterations). Here every LMI keeps its own dual block and the Schur complement is formed
with batched numpy products.

**Problem**, in SDP "dual" form with ``S_k = C_k − Σ_p y_p A_kp − w_k t I`` (``C_k = −F_k(0)``,
``A_kp`` the coefficient of variable ``p`` in ``F_k``; ``w_k`` the margin weight of a *strict*
LMI, ``0`` for the non-strict and normalization ones) and one 1×1 block ``t_cap − t ≥ 0``:

    maximize t   s.t.   S_k(y) ⪰ 0,          and its dual   minimize Σ_k ⟨C_k, X_k⟩
                                                              s.t. Σ_k ⟨A_kp, X_k⟩ = b_p, X_k ⪰ 0,

``b = e_t`` — the same problem every other back end solves (margin only on the strict LMIs).
Infeasible-primal / feasible-dual path following with the HKM direction and Mehrotra's
predictor-corrector (Helmberg–Rendl–Vanderbei–Wolkowicz 1996; Kojima–Shindoh–Hara 1997; as in
SDPT3, Toh–Todd–Tütüncü 1999). The ``y``-iterates stay strictly feasible, so any of them can be
checked. A start with ``S_k ≻ 0`` needs ``t`` very negative for the strict LMIs and an interior
point of the non-strict ones: when the start point is not one, **phase 1** first maximizes a
slack ``τ`` on the non-strict LMIs alone (``S_k − τ I ⪰ 0``, ``t`` free) until ``τ > 0``;
phase 2 then solves the problem above from there, without ``τ``.

**Structure.** An LMI whose coefficients come with Kronecker factors (`LMI.factors`: for each
variable ``A_p = H(E_p) + H(E_p)ᵀ``, ``H(E) = Σ_t U_t E V_tᵀ``; the region LMIs
``L ⊗ X + M ⊗ (A X) + Mᵀ ⊗ (A X)ᵀ`` and ``M ⊗ (B M_j)`` supply them) never has its dense
coefficients touched inside the solver: with ``W = X_k`` and ``R = Z_k⁻¹``,

    tr(A_a W A_b R) = tr(H_a W H_b R) + tr(H_a R H_b W) + tr(H_a W H_bᵀ R) + tr(H_a R H_bᵀ W),

and each term is an entry of a Kronecker product of small Gram matrices (``V_tᵀ W U_u`` …), so
the Schur block of two variables is one matrix product over all LMIs that share them —
``O(n⁴)`` per LMI for an n×n ``X`` instead of ``O(k² s²)``. The factors are checked against the
dense coefficients at set-up (a random probe); an LMI that fails, or has none, takes the dense
path (``U_p = R_Xᵀ A_p L_Z⁻ᵀ``, ``M_pq = ⟨U_p, U_q⟩``).

**Per-block kernels.** The step to the boundary, ``sup{α : X_k + α dX_k ⪰ 0}``, is found by
Cholesky tests (``X_k + dX_k / c ≻ 0  ⟺  λ_max(−L_k⁻¹ dX_k L_k⁻ᵀ) < c``) that prune the blocks
against the largest ``λ`` found so far; eigenvalues are computed only for the few blocks left
(`_step_length`). Triangular inverses come from LAPACK ``trtri``, the step tests' Cholesky
factors are the next iterate's, and the Gram blocks of the region LMIs are views of
``W Û``, ``Ûᵀ W Û`` and ``W`` (their ``V̂`` are runs of unit columns), never assembled.
``A(y)`` and ``A*(X)`` take one product per run of columns (``[Û_a Û_b …]`` against the
block-diagonal ``Y``), one GEMM over all LMIs for a variable they all share (the Lyapunov
``X``); the Schur blocks are added through a strided block view of the Schur matrix,
on and below its diagonal only (the triangle the factorization reads). From a Schur size of
`MIXED_MIN_N` on, the Schur system is factored in float32 and each solve refined in float64
to LAPACK ``dsposv``'s backward-error rule, with a float64 fallback (`_SchurSystem`), and a
diagonal slot pair's symmetric C/D product is formed on half its rows (`_half_cd`): both
change the iterates at the rounding level only, and nothing below that size.

**Start and step.** The start's smallest eigenvalues of a large group are found by shifted
Cholesky tests that rule out most blocks, with eigenvalues for the rest (`_min_eig`: the
numbers ``eigvalsh`` of every block gives, proved by rounding bounds). From `MIXED_MIN_N` on,
the predictor's ``dZ Z⁻¹`` also gives the corrector's right-hand side (`_newton_step`; a
rounding-level change, as the mixed-precision solves).

**Stopping** (a *feasibility* solver, like LMI Lab's ``feasp``; ``early_stop=False`` runs to the
optimality tolerance instead): as soon as the margin ``t`` of a feasible ``y`` exceeds
``target`` (default ``TARGET_REL ×`` the median LMI scale) or a fraction of the dual bound
``⟨C, X⟩ ≥ t*``, or a nearly primal-feasible ``X`` has ``⟨C, X⟩ < 0`` (``t* < 0``), or the
duality gap is below ``gap_tol ×`` scale. The margin judged is the point's own: an iterate's
``t`` lies below what its other variables achieve (by about ``μ / λ_max(X_k)`` on the central
path), so where raising ``t`` to the smallest margin that stops keeps every exact slack
positive definite (one Cholesky test, `_lifted`), the solve stops there, with that ``t`` — often
a Newton step earlier; the path is unchanged. Also stops at ``time_limit`` seconds (status
"inaccurate"). Before the solve the memory it needs is estimated and compared with
``max_memory`` (default: the available memory): a problem that will not fit raises
`SolverError` before anything large is allocated; a large solve keeps the memory it frees
until it returns (`_kept_heap`: no page faults of the same work arrays every iteration).
Verdicts are *not* taken from here: the certificate rebuilds every LMI, and checks ``X`` as a
Farkas certificate for infeasibility.
"""

from __future__ import annotations

import copy
import ctypes
import ctypes.util
import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import LinAlgError
from scipy.linalg.blas import dsymv as _dsymv
from scipy.linalg.blas import strsv as _strsv
from scipy.linalg.lapack import dpotrf as _potrf
from scipy.linalg.lapack import dpotrs as _potrs
from scipy.linalg.lapack import dtrtri as _trtri
from scipy.linalg.lapack import spotrf as _spotrf

from ...errors import SolverError
from ..engine.program import LMIProgram
from ..engine.svec import tril

# the gufuncs behind np.linalg.cholesky / eigvalsh, without the wrapper (None: another numpy
# layout, where the public functions are used; tests/test_ipm_kernels.py checks bit equality)
_UL: Any = getattr(np.linalg, "_umath_linalg", None)
_CHOL_LO: Any = getattr(_UL, "cholesky_lo", None)
_EIGVALSH_LO: Any = getattr(_UL, "eigvalsh_lo", None)


class _FPState:
    """A floating-point rule (``np.errstate``'s keywords) made once and set by `enter` /
    `leave` as often as needed: the context variable numpy's ufuncs read, set to a state
    built once, where ``with np.errstate(...)`` builds it at every entry (≈ 1.1 µs against
    0.2 µs; a small problem's solve enters such a rule ≈ 280 times: the Cholesky and
    eigenvalue kernels below). Another numpy layout (no ``_ufunc_config._extobj_contextvar``):
    ``np.errstate`` itself. ``enter`` returns the token that ``leave`` needs (nested and
    concurrent uses each keep their own)."""

    _CFG: Any = getattr(getattr(np, "_core", None), "_ufunc_config", None)
    _VAR: Any = getattr(_CFG, "_extobj_contextvar", None)
    _MAKE: Any = getattr(_CFG, "_make_extobj", None)

    def __init__(self, **rule: str) -> None:  # np.errstate's keywords and values
        self.rule = rule
        self.state = None if self._VAR is None or self._MAKE is None else self._MAKE(**rule)

    def enter(self) -> Any:
        if self.state is not None:
            return self._VAR.set(self.state)
        ctx = np.errstate(**self.rule)  # type: ignore[arg-type]  # pragma: no cover
        ctx.__enter__()  # pragma: no cover
        return ctx  # pragma: no cover

    def leave(self, token: Any) -> None:
        if self.state is not None:
            self._VAR.reset(token)
        else:  # pragma: no cover - another numpy layout
            token.__exit__(None, None, None)


#: ``invalid`` raises (a failed Cholesky or eigenvalue block), the rest is ignored
_FP_RAISE_INVALID = _FPState(invalid="raise", over="ignore", divide="ignore", under="ignore")
#: everything ignored (the Cholesky test, whose failed blocks come back as NaN)
_FP_IGNORE = _FPState(invalid="ignore", over="ignore", divide="ignore", under="ignore")

__all__ = ["IPMResult", "available_memory", "estimate_memory", "ipm_solve"]

# ---- named constants (relative ones multiply the median LMI scale ``sbar``)
TARGET_REL = 1e-3  # comfortable margin: stop once t >= TARGET_REL * sbar
MARGINAL_REL = 1e-4  # below this margin a problem is "marginal": get close to t*
NEAR_FRACTION = 0.5  # comfortable: stop at t >= NEAR_FRACTION * dual bound
NEAR_FRACTION_MARGINAL = 0.98  # marginal: stop at t >= 98 % of the dual bound
NEAR_PINF = 1e-6  # primal residual below which the dual bound is trusted for that stop
START_SHIFT_REL = 0.1  # the start margin lies this far (× sbar) below the largest feasible one
START_SHIFT_ABS = 1e-3
PHASE1_TARGET_REL = 1e-3  # phase 1 stops once τ >= this × the non-strict scale
PHASE1_CAP_REL = 1.0  # τ <= this × the non-strict scale (keeps phase 1 bounded)
INTERIOR_REL = 1e-14  # the start is interior for the non-strict LMIs if λ_min > this × scale
RAISED = "the point's own margin: t raised from"  # `_lifted`'s stops say so in their reason
STEP_FRACTION = 0.95  # fraction of the step to the boundary
BACKTRACK = 0.7  # step shrink factor when rounding defeats the fraction-to-boundary rule
MAX_BACKTRACK = 30
SCHUR_REGULARIZATION = 1e-14  # added to the unit diagonal of the equilibrated Schur matrix
PROBE_TOL = 1e-10  # relative mismatch allowed between the Kronecker factors and the dense data
KRON_MIN_VARS = 3  # variables of an LMI below which the dense path is as cheap
SHARED_PAIR_FRACTION = 4  # a variable pair shared by >= K / this LMIs: one product over them
MEMORY_FRACTION = 0.8  # default max_memory: this fraction of the available memory
MERGE_MAX_VARS = 64  # up to this many variables, dense LMIs of one size form one group
STEP_EXACT_BLOCKS = 8  # step length: blocks whose λ is computed exactly once the tests pruned
STEP_REL_TOL = 1e-3  # … or once the bracket of the largest λ is this tight (ties)
STEP_GROW = 4.0  # bracket growth factor of the step-length tests
MAX_STEP_TESTS = 60  # doubling tests before falling back to eigenvalues
# `_min_eig` (the start's smallest eigenvalues): a block is ruled out by a Cholesky test
# shifted this × s² ε × its size above the smallest value found (generous against the
# rounding bounds of the test and of eigvalsh: see `_min_eig`; ~1e-10 relative at s = 24);
# rounds of testing before the remaining blocks' eigenvalues are computed
SCREEN_ERR = 1024.0
SCREEN_ROUNDS = 3
SCREEN_MIN_BLOCKS = 16  # stacks of at most this many blocks: every eigenvalue (as cheap)
HEAP_MIN_BYTES = 32 * 2**20  # solves estimated above this keep their freed memory (`_kept_heap`)
HEAP_MMAP_THRESHOLD = 32 * 2**20  # glibc's largest dynamic mmap threshold (64-bit)
SCRATCH_MIN_BYTES = 2**20  # `_Kron._scratch`: groups whose Schur work arrays are smaller get
# them from malloc's free lists without page faults, and a kept buffer's look-ups cost more
# than they save (n = 2, r = 4, 0.07 MB: `_schur` +3 %; n = 4, r = 8, 1.1 MB: ±0)
RUNS_MIN_SIZE = 4096  # `_as_runs`, `_Kron._kron_sum`: below this many floats the views or
# the transposed layouts cost more than they save
# mixed-precision Schur solves (`_SchurSystem`): from this Schur size on, the Cholesky factor is
# LAPACK ``spotrf`` of a float32 copy and each solve is refined in float64. Measured (CPU, one
# BLAS thread; factorization + the two solves of an iteration, equilibrated SPD matrices,
# κ ≈ 3e5): float64 0.31 / 1.15 / 2.87 / 7.8 / 13.7 ms against mixed 0.36 / 1.04 / 2.29 / 5.7 /
# 10.4 ms at N = 300 / 500 / 700 / 1,000 / 1,232 (682 against 394 ms at N = 4,232). Below
# 1,000 the gain is under 2 ms an iteration, and those problems (all of the test suite's, the
# pendubot designs: N ≤ 100) keep the plain float64 solve, bit-identical to it
MIXED_MIN_N = 1000
# `_slack_hd`: groups of at least this many numbers keep the diagonals of A(y), so that
# `_lifted` raises t without rebuilding A(y) (n = 12, r = 32: 3.4 ms a try); below it the
# rebuild costs about what keeping them every iteration does (the Fang model's programs)
RAISE_MIN_SIZE = 4096
REFINE_MAX_STEPS = 5  # corrections before falling back to ``dpotrf`` (2 suffice on the
# benchmark models; beyond ≈ 6 the refinement costs more than the float32 factor saves)
NORM_POWER_STEPS = 2  # power steps of the ‖M‖ lower bound in the refinement's stopping rule
# (on the benchmark models 1 or 2 give the same refinement steps as 3: the bound only needs to
# be within ~10× of ‖M̂‖∞; each step is one dsymv, 0.3 ms at N = 1,232)
F32_SCALE_MAX = 1e30  # mixed precision only if every Schur diagonal scale is within 1e∓30
# (its float32 copy is equilibrated while converting: no intermediate may leave float32's range)


@dataclass(frozen=True)
class IPMResult:
    """What `ipm_solve` returns.

    status : {"optimal", "infeasible", "inaccurate"}
        ``"optimal"``: a stopping rule was met (see the module docstring, and ``reason``);
        ``"infeasible"``: phase 1 proved that the non-strict LMIs have no interior point
        (``τ* < 0`` by the dual bound); ``"inaccurate"``: iteration or time limit, or a
        numerical breakdown — ``y`` is then the last (feasible) iterate.
    reason : str
        Which rule stopped the solve, in words.
    y : array
        Stacked decision vector with the margin ``t`` last.
    iterations, phase1_iterations : int
        Newton steps in total, and of them in phase 1.
    solve_time, build_time : float
        Seconds in the iterations, and in setting up (grouping, factor checks).
    duals : tuple
        ``X_k ⪰ 0`` per LMI of the program (the dual matrices).
    structured_lmis : int
        LMIs whose Schur blocks came from their Kronecker factors (the rest: dense).
    memory_estimate : int
        Bytes the solve was estimated to need.
    """

    status: str
    reason: str
    y: np.ndarray = field(repr=False)
    iterations: int
    phase1_iterations: int
    solve_time: float
    build_time: float
    duals: tuple = field(repr=False)
    structured_lmis: int = 0
    memory_estimate: int = 0

    @property
    def t(self) -> float:
        """The margin variable of the returned point."""
        return float(self.y[-1])


_EYES: dict[int, np.ndarray] = {}


def _eye(s: int) -> np.ndarray:
    """``np.eye(s)``, made once per size (read-only)."""
    e = _EYES.get(s)
    if e is None:
        e = _EYES[s] = np.eye(s)
        e.setflags(write=False)
    return e


def _sym(M: np.ndarray) -> np.ndarray:
    out = M + M.swapaxes(-1, -2)
    out *= 0.5  # in place: the value of 0.5 * (M + Mᵀ), one temporary less
    return out


def _step_x(Xs: list, Zinv: list, dZ: list, rhs_blocks: list | None,
            rz: list | None = None) -> list:
    """The dual step of each block from the slack step: ``dX = sym(R Z⁻¹ − X dZ Z⁻¹) − X``
    (``R = 0`` for the predictor — ``rhs_blocks`` and ``rz`` None —, the corrector's
    right-hand sides ``R`` otherwise); for one problem (K, s, s) or a stack of them
    (B, K, s, s). ``rz``: the products ``R Z⁻¹`` if the caller has them (then ``rhs_blocks``
    is not read; the same numbers; one product per block less)."""
    if rz is None:
        if rhs_blocks is None:  # −sym(P) − X, P = X dZ Z⁻¹ (in place: the same numbers)
            return [_half_sym_minus(X @ dz @ Zi, -0.5, X) for Zi, X, dz in
                    zip(Zinv, Xs, dZ, strict=True)]
        rz = [Rb @ Zi for Rb, Zi in zip(rhs_blocks, Zinv, strict=True)]
    return [_half_sym_minus(_rsub(RZ, X @ dz @ Zi), 0.5, X) for RZ, Zi, X, dz in
            zip(rz, Zinv, Xs, dZ, strict=True)]


def _rsub(A: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``A − P`` in ``P`` (a fresh product; the same numbers as ``np.subtract(A, P)``)."""
    return np.subtract(A, P, out=P)


def _half_sym_minus(P: np.ndarray, c: float, X: np.ndarray) -> np.ndarray:
    """``c (P + Pᵀ) − X`` with ``c = ±½`` (``−sym(P) − X`` or ``sym(P) − X``, the same
    numbers: ``−(½ s) = (−½) s`` exactly), in one new array instead of three."""
    out = P + P.swapaxes(-1, -2)
    out *= c
    out -= X
    return out


def _sigma_mu_minus(P: np.ndarray, smu: float) -> np.ndarray:
    """``smu I − P`` of each block, in place in ``P`` (the same numbers: ``0 − p = −p``,
    ``smu − p = −p + smu``)."""
    np.negative(P, out=P)
    _diag(P)[...] += smu
    return P


def _diag(S: np.ndarray) -> np.ndarray:
    """The diagonals of a stack of square blocks as a writable (…, s) view (a strided view
    of a contiguous stack; otherwise through a diagonal view of the last two axes)."""
    s = S.shape[-1]
    if S.flags.c_contiguous:
        return S.reshape(*S.shape[:-2], s * s)[..., :: s + 1]
    return np.einsum("...ii->...i", S)


def _slack(g: _Group, y: np.ndarray, t_idx: int, use_tau: bool) -> np.ndarray:
    """``C − A(y) − (wt t + wu τ) I`` of group ``g``, in the array `adj` returns (the same
    numbers as ``g.C - g.adj(y)``, one temporary less)."""
    A = g.adj(y, t_idx, use_tau)
    return np.subtract(g.C, A, out=A)


def _slack_hd(g: _Group, y: np.ndarray, t_idx: int,
              use_tau: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """`_slack`, and the diagonals ``(K, s)`` of ``A(y)`` before the scalar terms are added
    (None for a group without the margin ``t``, or smaller than `RAISE_MIN_SIZE`): what
    `_raised` needs to move ``t`` alone."""
    A = g.adj_vars(y)
    hd = _diag(A).copy() if g._any_wt and A.size >= RAISE_MIN_SIZE else None
    g.add_scalars(A, y, t_idx, use_tau)
    return np.subtract(g.C, A, out=A), hd


def _slacks_hd(groups: list, y: np.ndarray, t_idx: int,
               use_tau: bool) -> tuple[list[np.ndarray], list[np.ndarray | None]]:
    """`_slack_hd` of every group: the slacks and their diagonals before ``t``."""
    Zs, Hds = [], []
    for g in groups:
        Z, hd = _slack_hd(g, y, t_idx, use_tau)
        Zs.append(Z)
        Hds.append(hd)
    return Zs, Hds


def _raised(g: _Group, Z: np.ndarray, hd: np.ndarray | None, y: np.ndarray,
            t_idx: int) -> np.ndarray:
    """``_slack(g, y, t_idx, False)`` from the slack ``Z`` (and ``hd``, `_slack_hd`) of a point
    with the same variables and another ``t``, without ``A(y)``: off the diagonal ``C − A(y)``
    does not depend on ``t`` (``Z``'s numbers), on it the same sums as `_slack`'s,
    ``C_ii − (A(y)_ii + wt t)``. Bit for bit `_slack`'s numbers; ``Z`` itself for a group
    without ``t``; `_slack` itself for a small group (no ``hd``)."""
    if not g._any_wt:
        return Z
    if hd is None:
        return _slack(g, y, t_idx, False)
    out = Z.copy()
    sc = g.scalars(y, t_idx, False)
    _diag(out)[...] = _diag(g.C) - (hd + sc[:, None] if sc.any() else hd)
    return out


def _axpy(a: float, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y + a x``, one temporary (the same numbers)."""
    out = x * a
    out += y
    return out


def _chol(S: np.ndarray) -> np.ndarray:
    """``np.linalg.cholesky(S)`` of a stack (K, s, s) of float blocks: the same gufunc under the
    same floating-point rule (an ``invalid`` status, which a failed block signals, raises
    ``LinAlgError``), without numpy's per-call checks and conversions (issue 25: a small problem
    makes ~100 of these calls per solve)."""
    if _CHOL_LO is None:  # pragma: no cover - another numpy layout
        return np.linalg.cholesky(S)
    tok = _FP_RAISE_INVALID.enter()
    try:
        return _CHOL_LO(S, signature="d->d")
    except FloatingPointError:
        raise np.linalg.LinAlgError("Matrix is not positive definite") from None
    finally:
        _FP_RAISE_INVALID.leave(tok)


def _eigvalsh(S: np.ndarray) -> np.ndarray:
    """``np.linalg.eigvalsh(S)`` of a stack of float blocks (ascending): the same gufunc under
    the same floating-point rule (``invalid`` raises ``LinAlgError``), without the wrapper."""
    if _EIGVALSH_LO is None:  # pragma: no cover - another numpy layout
        return np.linalg.eigvalsh(S)
    tok = _FP_RAISE_INVALID.enter()
    try:
        return _EIGVALSH_LO(S, signature="d->d")
    except FloatingPointError:
        raise np.linalg.LinAlgError("Eigenvalues did not converge") from None
    finally:
        _FP_RAISE_INVALID.leave(tok)


# ------------------------------------------------------------------------------- groups
class _Group:
    """LMIs of one shape: ``S_k = C_k − A_k(y) − (wt_k t + wu_k τ) I``."""

    C: np.ndarray
    ids: np.ndarray
    wt: np.ndarray
    wu: np.ndarray
    s: int
    K: int

    def _scalars(self, C, ids, wt, wu):
        self.C = C
        self.ids = ids
        self.K, self.s = C.shape[0], C.shape[1]
        self.wt = wt
        self.wu = wu
        self._any_wt = bool(np.any(wt))
        self._wt_one = bool(np.all(wt == 1.0))  # weights 1: ``wt · W`` is ``W`` exactly
        self._any_wu = bool(np.any(wu))

    def nbytes(self) -> int:  # pragma: no cover - abstract
        """Bytes of work arrays one Schur-complement build of this group needs."""
        raise NotImplementedError

    def adj_vars(self, y: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def op_vars(self, X: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
        raise NotImplementedError

    def schur_vars(self, W, R, Lzi, Rx, M) -> None:  # pragma: no cover
        raise NotImplementedError

    def adj(self, y: np.ndarray, t_idx: int, use_tau: bool) -> np.ndarray:
        """``Σ_p y_p A_kp + (wt t + wu τ) I`` for each block: (K, s, s)."""
        return self.add_scalars(self.adj_vars(y), y, t_idx, use_tau)

    def add_scalars(self, out: np.ndarray, y: np.ndarray, t_idx: int,
                    use_tau: bool) -> np.ndarray:
        """``out + (wt t + wu τ) I``, in place (``out``: a fresh array of `adj_vars`)."""
        if not (self._any_wt or (use_tau and self._any_wu)):  # sc ≡ 0: nothing to add
            return out
        sc = self.scalars(y, t_idx, use_tau)
        if sc.any():  # on the diagonal, in place
            _diag(out)[...] += sc[:, None]
        return out

    def scalars(self, y: np.ndarray, t_idx: int, use_tau: bool) -> np.ndarray:
        """``wt t + wu τ`` of each block (K,)."""
        return self.wt * y[t_idx] + (self.wu * y[t_idx + 1] if use_tau else 0.0)

    def op(self, X: np.ndarray, out: np.ndarray, t_idx: int, use_tau: bool) -> None:
        """``out_p += Σ_k ⟨A_kp, X_k⟩`` (scalars included)."""
        self.op_vars(X, out)
        tr = X.trace(axis1=1, axis2=2)
        out[t_idx] += float(self.wt @ tr)
        if use_tau:
            out[t_idx + 1] += float(self.wu @ tr)


class _Dense(_Group):
    """Dense coefficients ``A (K, k, s, s)`` with global indices ``idx (K, k)``."""

    def __init__(self, C, A, idx, ids, wt, wu, N):
        self._scalars(C, ids, wt, wu)
        self.k = A.shape[1]
        self.A2 = A.reshape(self.K, self.k, self.s * self.s)
        self.Ais = (np.ascontiguousarray(A.transpose(0, 2, 1, 3)).reshape(
            self.K, self.s, self.k * self.s) if self.k else None)
        self.idx = idx
        self.idx_flat = idx.ravel()
        flat = (idx[:, :, None] * N + idx[:, None, :]).ravel()
        # the distinct Schur entries this group touches, and where each term goes among them
        self.uflat, self.inv = np.unique(flat, return_inverse=True)

    def adj_vars(self, y):
        if self.k == 0:
            return np.zeros_like(self.C)
        return (y[self.idx][:, None, :] @ self.A2).reshape(self.C.shape)

    def op_vars(self, X, out):
        if self.k == 0:
            return
        v = (self.A2 @ X.reshape(self.K, -1, 1))[:, :, 0]
        out += np.bincount(self.idx_flat, weights=v.ravel(), minlength=out.size)

    def schur_vars(self, W, R, Lzi, Rx, M):
        if self.k == 0:
            return
        K, s, k = self.K, self.s, self.k
        # U_p = Rxᵀ A_p Lz⁻ᵀ  →  ⟨U_p, U_q⟩ = tr(A_p X A_q Z⁻¹)
        T1 = (Rx.swapaxes(1, 2) @ self.Ais).reshape(K, s * k, s)
        U = (T1 @ Lzi.swapaxes(1, 2)).reshape(K, s, k, s)
        Uf = np.ascontiguousarray(U.transpose(0, 2, 1, 3)).reshape(K, k, s * s)
        M[self.uflat] += np.bincount(self.inv, weights=(Uf @ Uf.swapaxes(1, 2)).ravel(),
                                     minlength=self.uflat.size)

    def nbytes(self) -> int:
        return 8 * self.K * (5 * self.k * self.s * self.s + 2 * self.k * self.k)


def _as_runs(dst: np.ndarray, src: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``dst`` and ``src`` (the same shape, float64) with their last axis as one element of a
    void dtype of that many bytes, when it is contiguous in both: a copy between them then
    moves whole runs of floats (numpy's strided loop per element, not per run of 3–12 floats:
    half the time of a cached copy, ≈ 5 % of `_Kron.schur_vars` at n = 12, r = 32); the same
    bytes."""
    n = src.shape[-1]
    if n < 2 or src.size < RUNS_MIN_SIZE or src.strides[-1] != 8 or dst.strides[-1] != 8:
        return dst, src
    v = _RUN_DTYPES.get(n)
    if v is None:
        v = _RUN_DTYPES[n] = np.dtype((np.void, 8 * n))
    return dst.view(v)[..., 0], src.view(v)[..., 0]


_RUN_DTYPES: dict[int, np.dtype] = {}


def _fresh(name: str, shape: tuple) -> np.ndarray:
    """`_Kron._scratch` for a group that keeps no work arrays: a new one."""
    return np.empty(shape)


def _upper(q: int) -> tuple[np.ndarray, np.ndarray]:
    """The index pairs ``(j, l)``, ``j <= l``, of a q × q matrix, row by row (made once)."""
    jl = _UPPER.get(q)
    if jl is None:
        jl = _UPPER[q] = np.triu_indices(q)
    return jl


_UPPER: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _pair_sum(o1: np.ndarray, o2: np.ndarray, dims: tuple[int, int, int, int], diag: bool,
              scratch: Any) -> np.ndarray:
    """A slot pair's A/B products ``o1`` (L, q1·p2, q2·p1) and C/D products ``o2``
    (L, q1·q2, p2·p1), one per LMI or per group of LMIs, summed into the pair's Schur block
    layout ``(L, p·q, p·q)`` — ``(p1 q1, p2 q2)`` for a diagonal pair, the transposed
    ``(p2 q2, p1 q1)`` below the diagonal otherwise (the layout `_add_blocks` writes), into the
    work array ``scratch("mt", ·)`` (no copy at the reshape)."""
    p1, q1, p2, q2 = dims
    L = o1.shape[0]
    o1, o2 = o1.reshape(L, q1, p2, q2, p1), o2.reshape(L, q1, q2, p2, p1)
    if diag:
        mt = scratch("mt", (L, p1, q1, p2, q2))
        np.add(o1.transpose(0, 4, 1, 2, 3), o2.transpose(0, 4, 1, 3, 2), out=mt)
    else:
        mt = scratch("mt", (L, p2, q2, p1, q1))
        np.add(o1.transpose(0, 2, 3, 4, 1), o2.transpose(0, 3, 2, 4, 1), out=mt)
    return mt.reshape(L, mt.shape[1] * mt.shape[2], -1)


def _half_cd(h: np.ndarray, q: int, p: int, out: np.ndarray | None = None) -> np.ndarray:
    """A diagonal slot pair's C/D products ``o2 (G, q q, p p)`` from their rows ``(j, l)``,
    ``j <= l`` (``h (G, q (q + 1) / 2, p p)``, in `_upper` order):
    ``o2[(l, j), (i, k)] = o2[(j, l), (k, i)]``.

    Why it holds: ``o2[(j,l),(k,i)] = Σ_c X_c[j,l] Y_c[k,i]`` over ``c = (half, t, u)`` with
    ``X = V_tᵀ P V_u`` and ``Y = U_uᵀ P' U_t`` of the same slot and symmetric ``P, P'`` (W, R),
    so ``X_(t,u)ᵀ = X_(u,t)`` and ``Y_(t,u)ᵀ = Y_(u,t)``: the sum over (t, u) is unchanged by
    transposing both — the symmetry ``tr(H_p W H_qᵀ R) = tr(H_q W H_pᵀ R)`` of the Schur
    complement's C/D terms. Half the rows of the product (the X–X block's larger GEMM) are
    then not computed; the result differs from the full product at the rounding level only."""
    jj, ll = _upper(q)
    G = h.shape[0]
    o2 = (np.empty((G, q, q, p, p)) if out is None else out).reshape(G, q, q, p, p)
    hb = h.reshape(G, -1, p, p)
    o2[:, ll, jj] = hb.transpose(0, 1, 3, 2)
    o2[:, jj, ll] = hb  # j == l: this one (the same in exact arithmetic)
    return o2.reshape(G, q * q, p * p)


def _add_blocks(M: np.ndarray, r0: np.ndarray, c0: np.ndarray, B: np.ndarray) -> None:
    """``M[r0_g : r0_g + h, c0_g : c0_g + w] += B_g`` for every g (``M`` the flat N × N Schur
    matrix, ``B`` (G, h, w); the blocks must not overlap). One fancy-indexed update of a
    strided view whose entry ``[r, c]`` is the h × w block at ``(r, c)``: contiguous rows
    are copied, not N² flat indices gathered and scattered (issue 25; the same additions in
    the same order as the flat-index update it replaces, so the matrix is bit-identical)."""
    if B.shape[0] == 0:
        return
    N = math.isqrt(M.size)
    h, w = B.shape[1], B.shape[2]
    M2 = M.reshape(N, N)
    st = M2.strides
    view = np.lib.stride_tricks.as_strided(M2, shape=(N - h + 1, N - w + 1, h, w),
                                           strides=(st[0], st[1], st[0], st[1]))
    view[r0, c0] += B


class _Slot:
    """One variable position of a structured group: factors, basis and global offsets."""

    __slots__ = (
        "J",
        "T",
        "U",
        "U2",
        "V",
        "common",
        "diag_pos",
        "ia",
        "ib",
        "ib_c",
        "off",
        "p",
        "pcols",
        "q",
        "qcols",
        "size",
        "sym",
        "var",
    )

    def __init__(self, U, V, J, off, var, pcols, qcols, sym):
        self.U, self.V, self.J, self.off, self.var, self.sym = U, V, J, off, var, sym
        self.T, self.p, self.q = U.shape[1], U.shape[3], V.shape[3]
        self.size = J.shape[1]
        self.pcols, self.qcols = pcols, qcols  # column ranges in the stacked F = [Û, V̂]
        # one variable in every LMI of the group (the Lyapunov X of the region LMIs): its
        # products with the factors are one GEMM over the stacked rows of all U_t (issue 25)
        self.common = bool(off.size) and bool(np.all(off == off[0]))
        self.U2 = np.ascontiguousarray(U).reshape(-1, self.p) if self.common else None
        if sym:  # column a of J: vec(E_ij + E_ji) (i ≠ j) or vec(E_ii)
            i, j, _ = tril(self.p)
            self.ia, self.ib = i * self.p + j, np.where(i != j, j * self.p + i, -1)
            self.ib_c = np.where(self.ib >= 0, self.ib, 0)  # (i, i): any index, zeroed
            self.diag_pos = np.flatnonzero(self.ib < 0)

    def reduce_rows(self, A: np.ndarray, axis: int) -> np.ndarray:
        """``Jᵀ A`` along ``axis`` (sums the (i, j) and (j, i) entries; identity if full)."""
        if not self.sym:
            return A
        # rows (i, j) plus rows (j, i), the latter 0 for i = j: the numbers of
        # A[ia] + where(ib >= 0, A[ib], 0), gathered along ``axis`` (whole rows, no moveaxis)
        out = np.take(A, self.ia, axis=axis)
        other = np.take(A, self.ib_c, axis=axis)
        at: list = [slice(None)] * A.ndim
        at[axis] = self.diag_pos
        other[tuple(at)] = 0.0
        out += other
        return out


class _Kron(_Group):
    """LMIs with Kronecker factors: ``A_p = H(E_p) + H(E_p)ᵀ``, ``H(E) = Σ_t U_t E V_tᵀ``."""

    def __init__(self, C, slots_data, ids, wt, wu, N):
        self._scalars(C, ids, wt, wu)
        self.slots: list[_Slot] = []
        K, s = self.K, self.s
        ptot = sum(U.shape[1] * U.shape[3] for U, *_ in slots_data)
        pc, qc = 0, ptot
        for U, V, J, off, var, sym in slots_data:
            T, p, q = U.shape[1], U.shape[3], V.shape[3]
            sl = _Slot(U, V, J, off, var, slice(pc, pc + T * p), slice(qc, qc + T * q), sym)
            pc += T * p
            qc += T * q
            self.slots.append(sl)
        # stacked factors F = [Û, V̂] (K, s, Σ T p + Σ T q); columns ordered (slot, t, i). Only
        # Û (and Ûᵀ) are made here: F, Fᵀ, V̂ᵀ and the Uᵀ serve the general V̂ only, and are
        # made when first used (issue 25: 30 MB of copies at n = 12, r = 32; the same arrays)
        self.Uf = np.concatenate([sl.U.transpose(0, 2, 1, 3).reshape(K, s, -1)
                                  for sl in self.slots], axis=2)
        self.Uft = np.ascontiguousarray(np.swapaxes(self.Uf, 1, 2))
        self.ptot = ptot
        self.ncols = qc  # columns of F
        # V̂ made of unit columns, the same for every LMI (block selectors e_β ⊗ I, as in the
        # region LMIs): then V̂ᵀ W Û and V̂ᵀ W V̂ are row/column selections, not products. A V
        # shared by every LMI (a broadcast view, `_kron_group`) is checked once
        v_shared = all(sl.V.strides[0] == 0 for sl in self.slots)
        Vh = self._vhat(1 if v_shared else K)
        sel = np.argmax(np.abs(Vh[0]), axis=0)
        unit = np.zeros_like(Vh[0])
        unit[sel, np.arange(sel.size)] = 1.0
        self.sel = sel if np.array_equal(Vh, np.broadcast_to(unit, Vh.shape)) else None
        # … and each slot's V̂ columns one contiguous run of rows (e_β ⊗ I, β = t + const):
        # then every Gram block is a view of W Û, Ûᵀ W Û or W itself, never assembled
        self.rows: list[slice] | None = None
        if self.sel is not None:
            rows = []
            for sl in self.slots:
                r = sel[sl.qcols.start - ptot: sl.qcols.stop - ptot]
                if not np.array_equal(r, np.arange(r[0], r[0] + r.size)):
                    break
                rows.append(slice(int(r[0]), int(r[0]) + r.size))
            else:
                self.rows = rows
        self.idx = [sl.off[:, None] + np.arange(sl.size)[None, :] for sl in self.slots]
        self.runs = self._adj_runs() if self.rows is not None else []
        # slot pairs (a <= b): the LMIs grouped by the pair of global variables they couple
        self.pairs = []
        self.inv_perm: dict[int, np.ndarray] = {}  # pair index → the inverse of its perm
        self._half_ix: dict[tuple[int, int], np.ndarray] = {}  # `_half_gather`'s indices
        self._scratch_bufs: dict[str, np.ndarray] = {}  # `_scratch`
        for a in range(len(self.slots)):
            for b in range(a, len(self.slots)):
                key = self.slots[a].var * (N + 1) + self.slots[b].var
                uniq, inv = np.unique(key, return_inverse=True)
                shared = uniq.size * SHARED_PAIR_FRACTION <= K
                if shared:  # LMIs sorted by variable pair (perm): each pair one slice
                    order = np.argsort(inv, kind="stable")
                    starts = np.flatnonzero(np.r_[True, np.diff(inv[order]) != 0])
                    bounds = [slice(int(b0), int(b1)) for b0, b1 in
                              zip(starts, [*starts[1:], K], strict=True)]
                    perm = None if np.array_equal(order, np.arange(K)) else order
                    if perm is not None:  # `schur_vars` scatters by the inverse permutation
                        inv = np.empty_like(perm)
                        inv[perm] = np.arange(K)
                        self.inv_perm[len(self.pairs)] = inv
                    self.pairs.append((a, b, True, bounds, perm, None, order[starts]))
                elif uniq.size == K:  # every LMI its own pair: no sums needed
                    self.pairs.append((a, b, False, None, None, None, np.arange(K)))
                else:
                    order = np.argsort(inv, kind="stable")
                    starts = np.flatnonzero(np.r_[True, np.diff(inv[order]) != 0])
                    self.pairs.append((a, b, False, None, order, starts, order[starts]))
        self.keeps_scratch = SCRATCH_MIN_BYTES <= self.nbytes() < HEAP_MIN_BYTES  # `_scratch`

    def _vhat(self, K: int) -> np.ndarray:
        """V̂ of the first ``K`` LMIs: (K, s, Σ T q)."""
        return np.concatenate([sl.V[:K].transpose(0, 2, 1, 3).reshape(K, self.s, -1)
                               for sl in self.slots], axis=2)

    @functools.cached_property
    def F(self) -> np.ndarray:
        """``[Û, V̂]`` (K, s, Σ T p + Σ T q), made when first used."""
        return np.concatenate([self.Uf, self._vhat(self.K)], axis=2)

    @functools.cached_property
    def Ft(self) -> np.ndarray:
        """``Fᵀ`` (K, Σ T p + Σ T q, s), contiguous."""
        return np.ascontiguousarray(np.swapaxes(self.F, 1, 2))

    @functools.cached_property
    def Vt(self) -> np.ndarray:
        """``V̂ᵀ`` (K, Σ T q, s), contiguous."""
        return np.ascontiguousarray(self.Ft[:, self.ptot:, :])

    @functools.cached_property
    def Ut(self) -> list[np.ndarray]:
        """Each slot's ``U_tᵀ`` (K, T, p, s), contiguous."""
        return [np.ascontiguousarray(np.swapaxes(sl.U, 2, 3)) for sl in self.slots]

    def _adj_runs(self) -> list[tuple]:
        """`adj_vars`' plan for V̂ in runs of columns: the slots whose ``V_t`` select the same
        run of columns (with the same ``T`` and ``q``; and all or none of them common to the
        group), with their ``Û`` columns side by side — then that run of ``H`` is one product
        ``[Û_a Û_b …] · blockdiag_t([Y_a; Y_b; …])`` (one GEMM over all LMIs when common)."""
        assert self.rows is not None
        K, s = self.K, self.s
        plan: dict[tuple, list[int]] = {}
        for a, (sl, rows) in enumerate(zip(self.slots, self.rows, strict=True)):
            plan.setdefault((rows.start, rows.stop, sl.T, sl.q, sl.common), []).append(a)
        runs = []
        for (r0, r1, T, q, common), members in plan.items():
            Ucat = np.ascontiguousarray(np.concatenate(
                [self.Uf[:, :, self.slots[a].pcols] for a in members], axis=2))
            offs, o = [], 0
            for a in members:
                offs.append(o)
                o += T * self.slots[a].p
            runs.append((slice(r0, r1), common, members, offs, T, q,
                         Ucat.reshape(K * s, o) if common else Ucat))
        return runs

    def _Y(self, a: int, y: np.ndarray) -> np.ndarray:
        """The matrix value of slot ``a``'s variable in each LMI (K, p, q); (1, p, q) if common."""
        sl, ix = self.slots[a], self.idx[a]
        yv = y[ix[:1]] if sl.common else y[ix]
        if not sl.sym:
            return yv.reshape(-1, sl.p, sl.q)
        Y = np.zeros((yv.shape[0], sl.p * sl.p))
        Y[:, sl.ia] = yv
        Y[:, sl.ib[sl.ib >= 0]] = yv[:, sl.ib >= 0]
        return Y.reshape(-1, sl.p, sl.p)

    def adj_vars(self, y):
        K = self.K
        if self.runs:  # H[:, :, run] = Σ_slots Σ_t U_t Y (V_t: column block t of the run)
            H = None
            for run, common, members, offs, T, q, Ucat in self.runs:
                BD = np.zeros((1 if common else K, Ucat.shape[-1], T * q))
                for a, o in zip(members, offs, strict=True):
                    Y, p = self._Y(a, y), self.slots[a].p
                    for t in range(T):
                        BD[:, o + t * p: o + (t + 1) * p, t * q: (t + 1) * q] = Y
                part = ((Ucat @ BD[0]).reshape(K, self.s, T * q) if common else Ucat @ BD)
                if H is None and run.start == 0 and run.stop == self.s:
                    H = part  # a fresh array: the first run covering every column is H
                else:
                    if H is None:
                        H = np.zeros((K, self.s, self.s))
                    H[:, :, run] += part
            assert H is not None
            return H + np.swapaxes(H, 1, 2)
        parts = []  # general V̂: H = [U_t Y]_(slot, t) V̂ᵀ
        for a, sl in enumerate(self.slots):
            Y = self._Y(a, y)
            if sl.common:  # the same Y in every LMI: one (K T s × p) @ (p × q) product
                UY = (sl.U2 @ Y[0]).reshape(K, sl.T, self.s, sl.q)
            else:
                UY = sl.U @ Y[:, None]  # (K, T, s, q)
            parts.append(UY.transpose(0, 2, 1, 3).reshape(K, self.s, -1))
        H = np.concatenate(parts, axis=2) @ self.Vt if len(parts) > 1 else parts[0] @ self.Vt
        return H + np.swapaxes(H, 1, 2)

    def op_vars(self, X, out):
        K = self.K
        if self.runs:  # Σ_t U_tᵀ X V_t = diagonal blocks t of [Û_a Û_b …]ᵀ X[:, :, run]
            for run, common, members, offs, T, q, Ucat in self.runs:
                if common:  # summed over the LMIs inside one GEMM
                    G = Ucat.T @ X.reshape(K * self.s, self.s)[:, run]  # (Σ T p, T q)
                else:
                    G = np.swapaxes(Ucat, 1, 2) @ X[:, :, run]  # (K, Σ T p, T q)
                for a, o in zip(members, offs, strict=True):
                    sl, ix = self.slots[a], self.idx[a]
                    p = sl.p
                    Ga = G[..., o: o + p, 0: q]
                    for t in range(1, T):
                        Ga = Ga + G[..., o + t * p: o + (t + 1) * p, t * q: (t + 1) * q]
                    g = 2.0 * sl.reduce_rows(Ga.reshape(-1, p * q), 1)
                    if common:
                        out[ix[0]] += g[0]
                    else:
                        out += np.bincount(ix.ravel(), weights=g.ravel(), minlength=out.size)
            return
        q0 = self.slots[0].qcols.start
        XV = X @ self.F[:, :, q0:]  # (K, s, Σ T q): general V̂
        for sl, Ut, ix in zip(self.slots, self.Ut, self.idx, strict=True):
            XVa = XV[:, :, sl.qcols.start - q0: sl.qcols.stop - q0]
            XVs = XVa.reshape(self.K, self.s, sl.T, sl.q).transpose(0, 2, 1, 3)
            if sl.common:  # Σ_k Σ_t U_tᵀ X_k V_t: one GEMM over the stacked rows
                G = sl.U2.T @ np.ascontiguousarray(XVs).reshape(-1, sl.q)
                g = 2.0 * sl.reduce_rows(G.reshape(1, -1), 1)
                out[ix[0]] += g[0]
                continue
            G = (Ut @ XVs).sum(axis=1)  # Σ_t U_tᵀ X V_t: (K, p, q)
            g = 2.0 * sl.reduce_rows(G.reshape(self.K, -1), 1)
            out += np.bincount(ix.ravel(), weights=g.ravel(), minlength=out.size)

    def _scratch(self, name: str, shape: tuple) -> np.ndarray:
        """A work array of ``schur_vars`` (uninitialized), for a group that keeps them
        (`keeps_scratch`: work arrays between `SCRATCH_MIN_BYTES` and `HEAP_MIN_BYTES`): a
        buffer kept for the solve (the groups are made per solve) and shared by the slot
        pairs in turn — the same memory every iteration, not a fresh allocation whose first
        touch page-faults once glibc has returned it, which `_kept_heap` prevents only for
        solves estimated above `HEAP_MIN_BYTES` (at n = 8, r = 16 the fresh arrays made
        `_schur` ≈ 14 % slower: 19.5 against 16.7 ms a solve). Above it fresh arrays are the
        faster ones (freed blocks reused while in cache; kept ones cost ≈ 2 % of the n = 12,
        r = 32 solve) and the memory is not held. One array per ``name`` is live at a time."""
        size = math.prod(shape)
        buf = self._scratch_bufs.get(name)
        if buf is None or buf.size < size:
            buf = self._scratch_bufs[name] = np.empty(size)
        return buf[:size].reshape(shape)

    def _pieces(self, W: np.ndarray, tag: str, scratch: Any) -> tuple:
        """What the Gram blocks of ``W`` are views of: ``(W Û, Ûᵀ W Û, W)``, or ``(G,)``
        (``scratch``: `_scratch` or `_fresh`; ``tag``: which buffers hold them)."""
        if self.rows is None:
            return (self._gram(W),)
        K, P = self.K, self.ptot
        WU = np.matmul(W, self.Uf, out=scratch("wu" + tag, (K, self.s, P)))  # (K, s, P)
        return WU, np.matmul(self.Uft, WU, out=scratch("uwu" + tag, (K, P, P))), W

    def _blk(self, P: tuple, kr: str, a: int, kc: str, b: int) -> np.ndarray:
        """Gram block ``F_rᵀ W F_c`` (rows: slot ``a``'s Û (``kr`` "p") or V̂ ("q") columns;
        columns: slot ``b``'s), as a view ``(K, T_a, d_a, T_b, d_b)``."""
        sa, sb = self.slots[a], self.slots[b]
        da, db = (sa.p if kr == "p" else sa.q), (sb.p if kc == "p" else sb.q)
        if self.rows is None:
            G = P[0]
            X = G[:, sa.pcols if kr == "p" else sa.qcols, sb.pcols if kc == "p" else sb.qcols]
        elif kr == "q" and kc == "p":
            X = P[0][:, self.rows[a], sb.pcols]
        elif kr == "q":
            X = P[2][:, self.rows[a], self.rows[b]]
        else:  # kr == kc == "p" (Ûᵀ W V̂ is never needed)
            X = P[1][:, sa.pcols, sb.pcols]
        return X.reshape(X.shape[0], sa.T, da, sb.T, db)

    def _half_gather(self, P: tuple, a: int, b: int) -> np.ndarray:
        """The rows ``(j, l)``, ``j <= l``, of a diagonal slot pair's C/D operand: the block
        ``_blk(P, "q", a, "q", b)`` as ``(K, T_a, T_b, q_a (q_a + 1) / 2)``. One `np.take`
        along each LMI's row of the piece (``W`` or the Gram matrix), with flat indices made
        once per slot pair by applying the same views to an index array; the fancy-indexed
        gather of the strided view it replaces took 6× longer (0.53 against 0.085 ms per
        call at n = 12, r = 32). The same numbers."""
        k = 0 if self.rows is None else 2
        src = P[k]
        ix = self._half_ix.get((a, b))
        if ix is None:
            ids = np.arange(src[0].size).reshape(1, *src.shape[1:])
            jl = _upper(self.slots[a].q)
            view = self._blk((ids, ids, ids), "q", a, "q", b).transpose(0, 1, 3, 2, 4)
            ix = self._half_ix[(a, b)] = view[..., jl[0], jl[1]][0]
        if not src.flags.c_contiguous:  # pragma: no cover - the pieces are contiguous
            src = np.ascontiguousarray(src)
        return np.take(src.reshape(self.K, -1), ix.ravel(), axis=1).reshape(self.K, *ix.shape)

    def schur_vars(self, W, R, Lzi, Rx, M):
        """Add this group's Schur blocks to ``M`` (flat N × N) on and below the diagonal only:
        a slot pair ``a < b`` couples variables with ``offset_a < offset_b`` (slots are sorted
        by offset), its block goes below the diagonal as ``Bᵀ`` at ``(offset_b, offset_a)``,
        and the mirror image above it is not written — the factorization (`_schur_factor`)
        reads only the lower triangle (the same numbers there as when both were written)."""
        K = self.K
        scratch = self._scratch if self.keeps_scratch else _fresh
        PW, PR = self._pieces(W, "W", scratch), self._pieces(R, "R", scratch)
        for ip, (a, b, shared, groups, order, starts, rep) in enumerate(self.pairs):
            s1, s2 = self.slots[a], self.slots[b]
            T1, T2, p1, q1, p2, q2 = s1.T, s2.T, s1.p, s1.q, s2.p, s2.q
            diag = a == b
            # A/B: Σ_tu X[t,u]_{jk} Y[u,t]_{li},  (X, Y) = (V_tᵀWU_u, V_uᵀRU_t), (V_tᵀRU_u, V_uᵀWU_t)
            # — for a == b the second pair gives the transpose of the first's sum (t ↔ u)
            # C/D: Σ_tu X[t,u]_{jl} Y[u,t]_{ki},  (V_tᵀWV_u, U_uᵀRU_t), (V_tᵀRV_u, U_uᵀWU_t)
            # each built once, in the (K, c, ·) layout of the products below (c: half, t, u)
            ha = 1 if diag else 2
            # a pair of one LMI each (a < b): X's factors of A/B and C/D as (k, j) and (l, j)
            # blocks, so that both products come out with j (the columns of the block's rows)
            # last and their sum below moves whole runs of q1 (`_kron_sum`; for small blocks
            # the plain sum is as fast: `RUNS_MIN_SIZE`)
            runs = not shared and not diag and K * p1 * q1 * p2 * q2 >= RUNS_MIN_SIZE
            xa = scratch("xa", (K, ha, T1, T2, p2, q1) if runs else (K, ha, T1, T2, q1, p2))
            ya = scratch("ya", (K, ha, T1, T2, q2, p1))
            # a diagonal pair's C/D products are symmetric (`_half_cd`): from MIXED_MIN_N on (a
            # rounding-level change, as there) only the rows j <= l are formed
            half = diag and shared and q1 > 1 and M.size >= MIXED_MIN_N**2
            xc = scratch("xc", (K, 2, T1, T2, q1 * (q1 + 1) // 2) if half
                         else (K, 2, T1, T2, q2, q1) if runs else (K, 2, T1, T2, q1, q2))
            yc = scratch("yc", (K, 2, T1, T2, p2, p1))
            # shared pairs: LMIs in the order of their slices (`dst[i] = src[perm[i]]`), written
            # as `dst[inv[k]] = src[k]`: one pass over the strided source (np.take would copy it
            # to a contiguous temporary first: 10× slower at K = 496); the same values
            inv = self.inv_perm.get(ip) if shared and order is not None else None

            def put(dst, src, inv=inv):
                dst, src = _as_runs(dst, src)
                if inv is None:
                    dst[...] = src
                else:
                    dst[inv] = src

            for h, (P1, P2) in enumerate(((PW, PR), (PR, PW))):
                if h < ha:
                    put(xa[:, h], self._blk(P1, "q", a, "p", b).transpose(
                        (0, 1, 3, 4, 2) if runs else (0, 1, 3, 2, 4)))
                    put(ya[:, h], self._blk(P2, "q", b, "p", a).transpose(0, 3, 1, 2, 4))
                if half:  # the columns (j, l), j <= l, gathered from the source in one pass
                    put(xc[:, h], self._half_gather(P1, a, b))
                else:
                    put(xc[:, h], self._blk(P1, "q", a, "q", b).transpose(
                        (0, 1, 3, 4, 2) if runs else (0, 1, 3, 2, 4)))
                put(yc[:, h], self._blk(P2, "p", b, "p", a).transpose(0, 3, 1, 2, 4))
            ca, cc = ha * T1 * T2, 2 * T1 * T2
            xa = xa.reshape(K, ca, q1 * p2)
            ya = ya.reshape(K, ca, q2 * p1)
            xc = xc.reshape(K, cc, xc.shape[-1] if half else q1 * q2)
            yc = yc.reshape(K, cc, p2 * p1)
            # the block goes below the diagonal as Bᵀ (a < b): its summands are written in that
            # layout (contiguous for `_add_blocks`; the same sums, reduced in the same order)
            ax = (1, 2) if diag else (2, 1)  # the axes s1's and s2's rows are on
            if shared:  # one product over all LMIs coupling the same two variables
                # … into stacks, then the symmetrizations and transpositions once over all
                # groups (not per group: 124 groups at n = 12, r = 32); the same numbers
                G = len(groups)
                o1 = scratch("o1", (G, q1 * p2, q2 * p1))
                o2 = scratch("o2", (G, xc.shape[-1], p2 * p1))
                for k, g in enumerate(groups):
                    np.matmul(xa[g].reshape(-1, q1 * p2).T, ya[g].reshape(-1, q2 * p1), out=o1[k])
                    np.matmul(xc[g].reshape(-1, xc.shape[-1]).T, yc[g].reshape(-1, p2 * p1),
                              out=o2[k])
                if diag:
                    o1 = np.add(o1, np.swapaxes(o1, 1, 2), out=scratch("o1s", o1.shape))
                if half:
                    o2 = _half_cd(o2, q1, p1, scratch("o2s", (G, q1 * q1, p2 * p1)))
                B = _pair_sum(o1, o2, (p1, q1, p2, q2), diag, scratch)
                B = s2.reduce_rows(s1.reduce_rows(B, ax[0]), ax[1])
            elif runs:  # LMI by LMI: the products in the layouts that `_kron_sum` adds
                mt = self._kron_sum(xa, ya, xc, yc, (p1, q1, p2, q2), scratch)
                B = s2.reduce_rows(s1.reduce_rows(mt.reshape(K, p2 * q2, p1 * q1), 2), 1)
                if order is not None:
                    B = np.add.reduceat(B[order], starts, axis=0)
            else:  # LMI by LMI, then summed per variable pair
                o1 = np.matmul(np.swapaxes(xa, 1, 2), ya,
                               out=scratch("o1", (K, q1 * p2, q2 * p1)))
                if diag:
                    o1 = np.add(o1, np.swapaxes(o1, 1, 2), out=scratch("o1s", o1.shape))
                o2 = np.matmul(np.swapaxes(xc, 1, 2), yc, out=scratch("o2", (K, q1 * q2, p2 * p1)))
                B = _pair_sum(o1, o2, (p1, q1, p2, q2), diag, scratch)
                B = s2.reduce_rows(s1.reduce_rows(B, ax[0]), ax[1])
                if order is not None:
                    B = np.add.reduceat(B[order], starts, axis=0)
            r0, c0 = s1.off[rep], s2.off[rep]
            # distinct variable pairs: no repeated targets; on and below the diagonal only
            _add_blocks(M, c0, r0, B)

    def _kron_sum(self, xa, ya, xc, yc, dims, scratch) -> np.ndarray:
        """A non-diagonal slot pair's per-LMI block ``mt (K, p2, q2, p1, q1)`` — rows
        ``(k, l)`` of slot b's variable, columns ``(i, j)`` of slot a's — from the operands
        ``xa (K, c, p2 q1)``, ``ya (K, c, q2 p1)``, ``xc (K, c, q2 q1)``, ``yc (K, c, p2 p1)``:
        ``mt[k,l,i,j] = Σ_c xa[c,k,j] ya[c,l,i] + xc[c,l,j] yc[c,k,i]``. The products are
        ``yaᵀ xa (l, i, k, j)`` and ``ycᵀ xc (k, i, l, j)`` (the same multiplications and
        sums as ``xaᵀ ya``, ``xcᵀ yc`` with j first): both end in j, so the transposed sum
        reads runs of q1 numbers, not single ones 108 apart (at n = 12, r = 32 the two products
        and the sum of the M_i–M_j pair: 1.95 → 1.48 ms). The same numbers and sums."""
        p1, q1, p2, q2 = dims
        K = self.K
        o1 = np.matmul(np.swapaxes(ya, 1, 2), xa, out=scratch("o1", (K, q2 * p1, p2 * q1)))
        o2 = np.matmul(np.swapaxes(yc, 1, 2), xc, out=scratch("o2", (K, p2 * p1, q2 * q1)))
        o1, o2 = o1.reshape(K, q2, p1, p2, q1), o2.reshape(K, p2, p1, q2, q1)
        mt = scratch("mt", (K, p2, q2, p1, q1))
        np.add(o1.transpose(0, 3, 1, 2, 4), o2.transpose(0, 1, 3, 2, 4), out=mt)
        return mt

    def _gram(self, W: np.ndarray) -> np.ndarray:
        if self.sel is None:
            return self.Ft @ (W @ self.F)
        WU = W @ self.Uf  # (K, s, P)
        G = np.empty((self.K, self.ncols, self.ncols))
        p, sel = self.ptot, self.sel
        G[:, :p, :p] = self.Uft @ WU
        G[:, p:, :p] = WU[:, sel, :]
        G[:, :p, p:] = np.swapaxes(G[:, p:, :p], 1, 2)
        G[:, p:, p:] = W[:, sel][:, :, sel]
        return G

    def nbytes(self) -> int:
        K, s = self.K, self.s
        P = self.ncols
        per_pair = 0
        for a, b, shared, groups, *_ in self.pairs:
            s1, s2 = self.slots[a], self.slots[b]
            T = 2 * s1.T * s2.T
            # operands; products, symmetrized products and their sum (`_scratch`): per LMI,
            # or per variable pair of a shared slot pair
            pq = s1.p * s1.q * s2.p * s2.q
            per_pair = max(per_pair, K * 3 * T * (s1.q * s2.p + s2.q * s1.p + s1.q * s2.q
                                                  + s1.p * s2.p)
                           + (5 * len(groups) if shared else 4 * K) * pq)
        return 8 * (K * (5 * s * P + 4 * P * P) + per_pair)  # 5: with `runs`' copies of Û


# ------------------------------------------------------------------------------- set-up
def _factor_slots(lmi, vs):
    """Validated factors for ``lmi`` over its sorted variables ``vs`` and their signature
    ``((kind, shape, T) per variable)`` (`_build`'s group key), or None (dense path)."""
    f = lmi.factors
    if not f or len(f) != len(vs) or len(vs) < 1:
        return None
    # the keys of f are those of vs (neither repeats one): set(f) == set(vs). Without hashing
    # when f lists them in the order of vs (as the condition builders do), else one lookup each
    if all(a is b for a, b in zip(f, vs, strict=True)):
        pairs = list(f.values())
    else:
        pairs = [f.get(v) for v in vs]
        if any(UV is None for UV in pairs):
            return None
    s = lmi.size
    out, sig = [], []
    for v, UV in zip(vs, pairs, strict=True):
        U, V = np.asarray(UV[0], dtype=float), np.asarray(UV[1], dtype=float)
        shape = v.shape
        T = U.shape[0]
        if U.ndim != 3 or V.ndim != 3 or U.shape != (T, s, shape[0]) or V.shape != (
                T, s, shape[1]) or T < 1:
            return None
        out.append((U, V))
        sig.append((v.kind, shape, T))
    return out, tuple(sig)


def _dense_item(k, lmi, vs, wt, wu):
    idx = np.array([i for v in vs for i in range(v.offset, v.offset + v.size)], dtype=np.intp)
    terms = lmi.expr.terms if vs else {}
    coef = (np.concatenate([terms[v] for v in vs], axis=2) if vs
            else np.zeros((lmi.size, lmi.size, 0)))
    return (lmi.size, idx.size), (k, -lmi.expr.const, coef, idx, wt, wu)


def _kron_group(items, N) -> _Kron:
    slots = []
    K = len(items)
    for a in range(len(items[0][2])):
        v0 = items[0][2][a]
        J = v0.basis().reshape(v0.shape[0] * v0.shape[1], v0.size)
        # np.array of the list, not np.stack (the same array, ~10× faster for 500 blocks)
        U = np.array([it[3][a][0] for it in items], dtype=float)
        V0 = items[0][3][a][1]
        if all(it[3][a][1] is V0 for it in items):  # one V for all (the region LMIs'
            V = np.broadcast_to(V0, (K, *V0.shape))  # selectors): a view, not K copies
        else:
            V = np.array([it[3][a][1] for it in items], dtype=float)
        off = np.array([it[2][a].offset for it in items], dtype=np.intp)
        slots.append((U, V, J, off, off.astype(np.int64), v0.kind == "sym"))
    C = np.array([it[1] for it in items], dtype=float)  # the constants: C = −F(0), negated
    np.negative(C, out=C)  # once for the stack (exact, as LMI by LMI)
    return _Kron(C, slots, np.array([it[0] for it in items]),
                 np.array([it[4] for it in items]), np.array([it[5] for it in items]), N)


def _probe(g: _Kron, prog: LMIProgram, y: np.ndarray) -> np.ndarray:
    """Per LMI of the group: do the factors reproduce the dense coefficients at a random y?"""
    ok = np.ones(g.K, dtype=bool)
    todo = [kk for kk, lid in enumerate(g.ids) if not prog.lmis[lid].structured]
    if not todo:  # factored expressions (KronAff) whose factors are their definition
        return ok
    fact = g.adj_vars(y)
    for kk in todo:
        lid = g.ids[kk]
        dense = np.zeros((g.s, g.s))
        scale = 0.0
        for v, c in prog.lmis[lid].expr.terms.items():
            yv = y[v.offset: v.offset + v.size]
            dense += c @ yv
            scale += float(np.abs(c).sum(axis=2).max()) * float(np.abs(yv).max())
        ok[kk] = np.abs(dense - fact[kk]).max() <= PROBE_TOL * max(scale, 1e-300)
    return ok


def _offset(v) -> int:
    return v.offset


def _build(prog: LMIProgram, structure: str):
    """Group the LMIs by shape: Kronecker groups where factors exist and check out, else dense."""
    N = prog.n_vars + 2  # y, t, τ
    dense_b: dict[tuple, list] = {}
    kron_b: dict[tuple, list] = {}
    for k, lmi in enumerate(prog.lmis):
        vs = sorted(lmi.expr.variables(), key=_offset)
        strict = lmi.kind == "strict"
        wt = lmi.t_weight if strict else 0.0
        wu = 0.0 if strict else 1.0
        found = None
        if structure == "auto" and sum(v.size for v in vs) >= KRON_MIN_VARS:
            found = _factor_slots(lmi, vs)
        if found is not None:
            facs, sig = found
            kron_b.setdefault((lmi.size, sig), []).append((k, lmi.expr.const, vs, facs, wt, wu))
        else:
            key, item = _dense_item(k, lmi, vs, wt, wu)
            dense_b.setdefault(key, []).append(item)
    groups: list[_Group] = []
    n_struct = 0
    # the probe point of the factors (seeded; made only when there are factors to probe)
    y = np.random.default_rng(0).standard_normal(N) if kron_b else np.zeros(0)
    for items in kron_b.values():
        g = _kron_group(items, N)
        ok = _probe(g, prog, y)
        if not ok.all():  # wrong factors: those LMIs take the dense path
            for it in (it for it, good in zip(items, ok, strict=True) if not good):
                key, item = _dense_item(it[0], prog.lmis[it[0]], it[2], it[4], it[5])
                dense_b.setdefault(key, []).append(item)
            items = [it for it, good in zip(items, ok, strict=True) if good]
            if not items:
                continue
            g = _kron_group(items, N)
        groups.append(g)
        n_struct += len(items)
    if N <= MERGE_MAX_VARS:
        dense_b = _merged(dense_b)
    for items in dense_b.values():
        groups.append(_Dense(
            np.array([it[1] for it in items], dtype=float),
            np.ascontiguousarray(np.array([it[2] for it in items], dtype=float).transpose(
                0, 3, 1, 2)),
            np.array([it[3] for it in items]).reshape(len(items), len(items[0][3])).astype(
                np.intp),
            np.array([it[0] for it in items]),
            np.array([it[4] for it in items]), np.array([it[5] for it in items]), N))
    return groups, N, n_struct


def _merged(dense_b: dict[tuple, list]) -> dict[tuple, list]:
    """Dense items of one block size in one group (issue 25): each item's coefficients padded
    with zeros to the group's largest number of variables, the padded slots pointing at the
    item's own last variable (a zero coefficient adds nothing to ``A(y)``, ``A*(X)`` or the
    Schur complement). A small problem then pays the per-group cost of an iteration once per
    block size instead of once per (size, number of variables)."""
    out: dict[tuple, list] = {}
    for (s, k), items in dense_b.items():
        out.setdefault((s, k > 0), []).extend(items)
    for key, items in out.items():
        kmax = max(len(it[3]) for it in items)
        if not key[1] or all(len(it[3]) == kmax for it in items):
            continue
        padded = []
        for k, C, coef, idx, wt, wu in items:
            pad = kmax - idx.size
            if pad:
                coef = np.concatenate([coef, np.zeros((*coef.shape[:2], pad))], axis=2)
                idx = np.concatenate([idx, np.full(pad, idx[-1], dtype=idx.dtype)])
            padded.append((k, C, coef, idx, wt, wu))
        out[key] = padded
    return out


def _cap(value: float, which: int, N: int) -> _Dense:
    """The 1×1 block ``value − (t or τ) ≥ 0`` (``which`` 0: t, 1: τ)."""
    return _Dense(np.array([[[value]]]), np.zeros((1, 0, 1, 1)), np.zeros((1, 0), np.intp),
                  np.array([-1]), np.array([1.0 - which]), np.array([float(which)]), N)


def available_memory() -> int | None:
    """Bytes of memory available now (``MemAvailable`` of /proc/meminfo), or None."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def estimate_memory(groups: list[_Group], N: int) -> int:
    """Bytes the iterations need: per-block matrices, Schur work arrays, the Schur matrix (and
    its float32 copy from `MIXED_MIN_N` on)."""
    blocks = sum(16 * 8 * g.K * g.s * g.s for g in groups)  # X, Z, Z⁻¹, factors, steps …
    # the small structured groups keep their Schur work arrays for the solve
    # (`_Kron._scratch`); the others' are freed after each build
    kept = [isinstance(g, _Kron) and g.keeps_scratch for g in groups]
    work = sum(g.nbytes() for g, k in zip(groups, kept, strict=True) if k) + max(
        (g.nbytes() for g, k in zip(groups, kept, strict=True) if not k), default=0)
    mixed = 4 * N * N if N >= MIXED_MIN_N else 0  # the float32 copy of `_SchurSystem`
    return int(blocks + work + 4 * 8 * N * N + mixed)


_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # mallopt parameters (glibc malloc.h)
_LIBC: list = []  # [libc with mallopt/malloc_trim] or [None]: looked up once


def _glibc():
    """The C library if it is glibc (``mallopt``, ``malloc_trim``), else None."""
    if not _LIBC:
        lib = None
        try:
            name = ctypes.util.find_library("c")
            cand = ctypes.CDLL(name) if name else None
            if cand is not None and hasattr(cand, "gnu_get_libc_version") and hasattr(
                    cand, "mallopt") and hasattr(cand, "malloc_trim"):
                cand.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
                cand.malloc_trim.argtypes = [ctypes.c_size_t]
                lib = cand
        except (OSError, AttributeError, ImportError):  # pragma: no cover - not glibc
            lib = None
        _LIBC.append(lib)
    return _LIBC[0]


class _kept_heap:
    """During a large solve, keep freed memory in the process instead of returning it.

    Why: every iteration allocates and frees the same few dozen work arrays of MBs (Schur
    operands, per-block matrices). glibc returns the top of the heap to the kernel once more
    than ``M_TRIM_THRESHOLD`` is free (dynamically 2 × the mmap threshold, i.e. ≤ 64 MiB),
    so the next iteration page-faults the same memory back in, zero-filled: at n = 12,
    r = 32 that was 0.1 s of *system* time in 0.9 s (CPU time counts it), at n = 16, r = 64
    12 s in 27 s. Here the mmap threshold is set to its dynamic maximum, 32 MiB (what glibc
    itself moves it to once such a block is freed), and the trim threshold above the solve's
    estimated memory; on exit the trim threshold goes back to 2 × the mmap threshold (glibc's
    own dynamic rule) and ``malloc_trim(0)`` hands the freed memory back. The mmap threshold
    stays at 32 MiB (setting it ends glibc's dynamic adjustment for the process; 32 MiB is
    where that adjustment ends once a block that large was freed). A no-op below
    `HEAP_MIN_BYTES` and where the C library is not glibc. Process-wide, like the BLAS thread
    limit around the solve; the arithmetic is untouched (the iterates are bit-identical).
    """

    def __init__(self, nbytes: int) -> None:
        self.lib = _glibc() if nbytes >= HEAP_MIN_BYTES else None
        self.trim = int(min(max(2 * nbytes, 2 * HEAP_MMAP_THRESHOLD), 2**31 - 1))

    def __enter__(self) -> _kept_heap:
        if self.lib is not None:
            self.lib.mallopt(_M_MMAP_THRESHOLD, HEAP_MMAP_THRESHOLD)
            self.lib.mallopt(_M_TRIM_THRESHOLD, self.trim)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.lib is not None:
            self.lib.mallopt(_M_TRIM_THRESHOLD, 2 * HEAP_MMAP_THRESHOLD)
            self.lib.malloc_trim(0)


def _tri_inv(L: np.ndarray) -> np.ndarray:
    """Inverses of a stack of lower-triangular matrices (K, s, s): LAPACK ``trtri`` per block.

    A quarter of the cost of ``np.linalg.inv`` (an LU solve against the identity) at s = 24.
    """
    out = np.array(L, dtype=float, order="C")  # one copy; each block inverted in place
    for k in range(out.shape[0]):
        # out[k]ᵀ is Fortran-ordered: trtri of its upper triangle in place (the other
        # triangle, zero in a Cholesky factor, is not touched)
        inv, info = _trtri(out[k].T, lower=0, overwrite_c=1)
        if info != 0:
            raise np.linalg.LinAlgError("singular triangular factor")
        if k == 0 and not np.shares_memory(inv, out[0]):  # pragma: no cover - a wrapper
            return _tri_inv_copying(L)  # that copies: the old way, block by block
    return out


def _tri_inv_copying(L: np.ndarray) -> np.ndarray:  # pragma: no cover - see _tri_inv
    out = np.empty_like(L)
    for k in range(L.shape[0]):
        inv, info = _trtri(L[k].T, lower=0)
        if info != 0:
            raise np.linalg.LinAlgError("singular triangular factor")
        out[k] = inv.T
    return out


def _not_pd(S: np.ndarray) -> np.ndarray:
    """Per block of the stack ``S`` (K, s, s; may be overwritten): is it *not* positive
    definite? (The callers want the failing blocks: no negation of the mask at every test.)

    Positive definite: Cholesky (LAPACK ``potrf``) succeeds and its factor is free of NaN —
    OpenBLAS's ``potrf`` reports success on a block with a NaN, which is no test of
    definiteness; a NaN anywhere in the triangle it reads reaches the last pivot, so the
    factor's last diagonal entry decides (a rule of issue 25: before, such a block passed).
    Several blocks: one call of the Cholesky gufunc over the stack (a failed block comes back
    filled with NaN); one block: ``potrf`` itself, cheaper than the gufunc's set-up."""
    if S.shape[0] > 1 and _CHOL_LO is not None:
        tok = _FP_IGNORE.enter()
        try:
            L = _CHOL_LO(S, signature="d->d")
        finally:
            _FP_IGNORE.leave(tok)
        return np.isnan(L[:, -1, -1])
    bad = np.empty(S.shape[0], dtype=bool)
    for k in range(S.shape[0]):
        c, info = _potrf(S[k].T, lower=0, overwrite_a=1, clean=0)
        bad[k] = info != 0 or math.isnan(c[-1, -1])
    return bad


def _step_length(Ls: list, Lis: list | None, Ss: list, dSs: list, frac: float,
                 order: list[int] | None = None) -> float:
    """``min(1, frac · α*)``, ``α* = sup{α : S_k + α dS_k ⪰ 0 for every block}``.

    ``Ls`` are the Cholesky factors of ``Ss`` (``Lis`` their inverses, or None: computed where
    needed). With ``λ_k = λ_max(−L_k⁻¹ dS_k L_k⁻ᵀ)``, ``α* = 1 / max_k λ_k`` and, for ``c > 0``,
    ``S_k + dS_k / c ≻ 0  ⟺  λ_k < c`` — a Cholesky test, ~10× cheaper than an eigenvalue
    decomposition. Only blocks with ``λ_k ≥ frac`` matter (below it the step is 1) and only
    those at or above the largest ``λ`` found so far; the blocks that fail the test at that
    threshold are bracketed by more tests (doubling, then bisection on the shrinking set of
    blocks still failing) until at most ``STEP_EXACT_BLOCKS`` remain, whose ``λ_k`` is then
    computed exactly (``eigvalsh``) — or the bracket is within ``STEP_REL_TOL`` (ties), when
    its upper end is used (a step at most that fraction shorter than the exact rule).
    ``order``: `_step_order` of the blocks' shapes (computed here if not given).
    """
    lam = 0.0  # max_k λ_k over the blocks done so far (exact, or its upper bracket end)
    if order is None:
        order = _step_order(Ss)
    for i in order:  # small groups first: their λ prunes the large ones
        S, dS = Ss[i], dSs[i]
        lo = max(frac, lam)
        cand = _not_pd(_shifted(S, dS, lo)).nonzero()[0]  # λ_k ≥ lo
        if cand.size == 0:
            continue
        hi = STEP_GROW * lo
        if cand.size > STEP_EXACT_BLOCKS:  # else their λ_k at once (issue 25: the tests
            # cost more than the eigenvalues of a few small blocks; the largest λ is the same)
            hi, lo, cand = _bracket(S, dS, cand, lo, hi)
        if cand.size <= STEP_EXACT_BLOCKS or hi == math.inf:
            Li = Lis[i][cand] if Lis is not None else _tri_inv(Ls[i][cand])
            ev = _eigvalsh(-_sym(Li @ dS[cand] @ Li.swapaxes(1, 2)))[:, -1]
            lam = max(lam, float(ev.max()))
        else:  # ties: the bracket's upper end
            lam = max(lam, hi)
    return 1.0 if lam <= 0 else min(1.0, frac / lam)


def _shifted(S: np.ndarray, dS: np.ndarray, c: float) -> np.ndarray:
    """``S + dS · (1/c)``, one temporary (the same numbers)."""
    out = dS * (1.0 / c)
    out += S
    return out


def _step_order(Ss: list) -> list[int]:
    """`_step_length`'s order of the groups: by ``K s³``, small groups first."""
    return sorted(range(len(Ss)), key=lambda i: Ss[i].shape[0] * Ss[i].shape[1] ** 3)


def _bracket(S: np.ndarray, dS: np.ndarray, cand: np.ndarray, lo: float,
             hi: float) -> tuple[float, float, np.ndarray]:
    """`_step_length`'s tests on the candidate blocks ``cand`` (``λ_k ≥ lo``): doubling until
    every ``λ_k < hi`` (``hi = inf`` after `MAX_STEP_TESTS`), then bisection on the blocks
    still failing until at most `STEP_EXACT_BLOCKS` remain or the bracket is within
    `STEP_REL_TOL`. Returns ``(hi, lo, cand)``. The candidates' blocks are gathered once, and
    again (from those) only when the set shrinks: the same tests on the same numbers."""
    Sc, dSc = S[cand], dS[cand]
    for _ in range(MAX_STEP_TESTS):  # bracket: every candidate's λ_k < hi
        fail = _not_pd(_shifted(Sc, dSc, hi))
        if not fail.any():
            break
        if not fail.all():
            Sc, dSc, cand = Sc[fail], dSc[fail], cand[fail]
        lo, hi = hi, hi * STEP_GROW
    else:
        hi = math.inf
    while (cand.size > STEP_EXACT_BLOCKS and math.isfinite(hi)
           and hi > lo * (1.0 + STEP_REL_TOL)):
        mid = math.sqrt(lo * hi)
        fail = _not_pd(_shifted(Sc, dSc, mid))
        if fail.any():
            if not fail.all():
                Sc, dSc, cand = Sc[fail], dSc[fail], cand[fail]
            lo = mid
        else:
            hi = mid
    return hi, lo, cand


def _schur_factor(M: np.ndarray) -> np.ndarray:
    """The upper Cholesky factor of the (symmetric) Schur matrix ``M``, in place: LAPACK
    ``potrf`` of ``Mᵀ`` (Fortran-ordered: no N × N copy), what ``scipy.linalg.cho_factor``
    calls, without its wrapper (issue 25); ``LinAlgError`` if not positive definite. It reads
    the upper triangle of ``Mᵀ``, i.e. the lower triangle of ``M`` — the only part `_schur`
    fills completely."""
    cf, info = _potrf(M.T, lower=0, overwrite_a=1, clean=0)
    if info != 0:
        raise LinAlgError(f"Schur complement: potrf info {info}")
    return cf


def _pow2_scale(v: np.ndarray) -> float:
    """A power of two near ``1 / max|v|`` (1 for a zero or non-finite ``v``): scaling by it is
    exact, and brings ``v`` into float32's range whatever its units."""
    m = float(np.abs(v).max()) if v.size else 0.0
    if not (0.0 < m < math.inf):
        return 1.0
    return math.ldexp(1.0, -math.frexp(m)[1])


class _SchurSystem:
    """One iteration's Schur system ``M dy = h``, equilibrated (``D = diag(M)^½``,
    ``M̂ = D⁻¹ M D⁻¹ + reg I`` with ``reg`` = `SCHUR_REGULARIZATION`; ``M̂ x = D⁻¹ h``,
    ``dy = D⁻¹ x``): its factorization and solves.

    Below `MIXED_MIN_N` (no float32 buffer): ``M`` equilibrated in place, ``dpotrf`` of it
    (`_schur_factor`) and ``dpotrs`` — the float64 solve, unchanged. From `MIXED_MIN_N` on,
    *mixed-precision iterative refinement* as in LAPACK's ``dsposv`` (Langou et al. 2006,
    "Exploiting the performance of 32 bit floating point arithmetic in obtaining 64 bit
    accuracy"; Higham, *Accuracy and Stability of Numerical Algorithms*, §12.1): ``spotrf`` of
    a float32 copy of ``M̂`` (half the time of ``dpotrf``; the equilibration done while
    converting), ``M`` kept intact in float64, and ``x ← x + M̂₃₂⁻¹ (D⁻¹h − M̂ x)`` with the
    residual formed in float64 (``dsymv`` on the lower triangle, the only one `_schur` fills:
    ``D⁻¹ (h − M D⁻¹ x) − reg x``), until ``dsposv``'s backward-error rule holds:
    ``‖D⁻¹h − M̂ x‖∞ ≤ √N · eps₆₄ · ‖M̂‖ · ‖x‖∞`` — the solution is then as backward stable as
    the float64 Cholesky solve. ``‖M̂‖`` is a lower bound of ``‖M̂‖∞`` (the Rayleigh quotient
    of a few power steps, ``≤ λ_max = ‖M̂‖₂ ≤ ‖M̂‖∞``): the rule is at least as strict as
    ``dsposv``'s. ``spotrf`` failing (``M̂`` not definite in float32), `REFINE_MAX_STEPS`
    without meeting the rule, or a NaN fall back to the float64 path on the intact matrix.
    Right-hand sides and residuals are scaled by powers of two (exact) before they are rounded
    to float32, so that no units under- or overflow there; a ``D`` outside
    ``[1/F32_SCALE_MAX, F32_SCALE_MAX]`` takes the float64 path.
    """

    def __init__(self, M: np.ndarray, d: np.ndarray, buf32: np.ndarray | None) -> None:
        self.M, self.d = M, d
        self.dinv = 1.0 / d
        self.c32: np.ndarray | None = None
        self.cf: np.ndarray | None = None
        self.norm = math.nan
        if buf32 is not None and 1.0 / F32_SCALE_MAX <= float(d.min()) and float(
                d.max()) <= F32_SCALE_MAX:
            with np.errstate(over="ignore", under="ignore", invalid="ignore"):
                # buf32[i, j] = M[j, i] / d_i / d_j (Fortran order: its upper triangle is M̂'s
                # lower one); |M_ji| / d_i ≤ d_j for M ⪰ 0, in range by the check above
                np.multiply(M.T, self.dinv[:, None], out=buf32, casting="same_kind")
                buf32 *= self.dinv.astype(np.float32)[None, :]
            c, info = _spotrf(buf32, lower=0, overwrite_a=1, clean=0)
            if info == 0 and math.isfinite(float(c[-1, -1])):  # see _not_pd on NaN
                self.c32 = c
        if self.c32 is None:
            self._factor64()

    def _factor64(self) -> None:
        """The float64 path: ``M`` equilibrated in place (no N × N temporaries), ``dpotrf``."""
        M, d = self.M, self.d
        M /= d[:, None]
        M /= d[None, :]
        M[np.diag_indices(M.shape[0])] += SCHUR_REGULARIZATION
        self.cf = _schur_factor(M)

    def _apply(self, v: np.ndarray, h: np.ndarray | None) -> np.ndarray:
        """``M̂ v`` (``h`` None) or the residual ``D⁻¹ h − M̂ v``, in float64."""
        MT = self.M.T  # Fortran order: dsymv with lower=0 reads M's lower triangle
        if h is None:
            out = _dsymv(1.0, MT, v * self.dinv, lower=0)
            out *= self.dinv
            out += SCHUR_REGULARIZATION * v
            return out
        out = _dsymv(-1.0, MT, v * self.dinv, beta=1.0, y=h, lower=0)  # h is copied
        out *= self.dinv
        out -= SCHUR_REGULARIZATION * v
        return out

    def _solve32(self, v: np.ndarray) -> np.ndarray:
        """``M̂₃₂⁻¹ v`` in float64: two ``strsv`` with the factor ``U`` (``M̂₃₂ = UᵀU``; what
        ``spotrs`` does, 7× faster for one right-hand side at N = 1,232), ``v`` scaled by a
        power of two around it."""
        sc = _pow2_scale(v)
        z = _strsv(self.c32, (v * sc).astype(np.float32), trans=1, lower=0, overwrite_x=1)
        z = _strsv(self.c32, z, trans=0, lower=0, overwrite_x=1)
        return z.astype(float) * (1.0 / sc)

    def _norm_bound(self) -> float:
        """A lower bound of ``‖M̂‖∞``: the Rayleigh quotient after `NORM_POWER_STEPS` power
        steps from the ones vector (``≤ λ_max(M̂) = ‖M̂‖₂ ≤ ‖M̂‖∞`` for symmetric ``M̂ ⪰ 0``)."""
        v = np.ones(self.M.shape[0])
        lam = 0.0
        for _ in range(NORM_POWER_STEPS):
            w = self._apply(v, None)
            lam = float(v @ w) / float(v @ v)
            v = w * _pow2_scale(w)
        return lam

    def _refined(self, h: np.ndarray, he: np.ndarray) -> np.ndarray | None:
        """The refined ``x`` (``he = D⁻¹ h``), or None (the rule not met: float64 instead)."""
        if math.isnan(self.norm):
            self.norm = self._norm_bound()
        cte = math.sqrt(self.M.shape[0]) * _EPS * self.norm
        x = self._solve32(he)
        for k in range(REFINE_MAX_STEPS + 1):
            r = self._apply(x, h)
            if float(np.abs(r).max()) <= cte * float(np.abs(x).max()):  # False for NaN
                return x
            if k < REFINE_MAX_STEPS:
                x += self._solve32(r)
        return None

    def solve(self, h: np.ndarray) -> np.ndarray:
        """``dy`` with ``M dy = h`` (through the equilibrated system)."""
        he = h / self.d
        if self.c32 is not None:
            x = self._refined(h, he)
            if x is not None:
                return x / self.d
            self.c32 = None
            self._factor64()  # the float64 matrix, intact
        x, info = _potrs(self.cf, he, lower=0)
        if info != 0:
            raise ValueError(f"potrs: illegal argument {-info}")
        return x / self.d


_EPS = float(np.finfo(float).eps)


def _chol_all(Ss: list[np.ndarray]) -> list[np.ndarray] | None:
    """Cholesky factors of every block, or None if one is not positive definite."""
    try:
        return [_chol(S) for S in Ss]
    except np.linalg.LinAlgError:
        return None


# ------------------------------------------------------------------------------- the solver
def _schur(groups, Xs, Lzs, Rxs, N, t_idx, use_tau, out=None):
    """The Schur complement ``M`` (N × N) of `_pdip`'s Newton system at the iterate ``(Xs, Zs)``
    (Cholesky factors ``Lzs`` of Z, ``Rxs`` of X), with the rows of ``t`` and ``u``; also the
    ``Z⁻¹`` and inverse factors the search directions reuse. ``out``: an ``N²`` buffer to
    build it in (zeroed here; `_pdip` keeps one for all iterations: at n = 16, r = 64 it is
    143 MB, above glibc's mmap threshold, so a fresh one was mapped and page-faulted in at
    every iteration; peak RSS 1.69 → 1.54 GB)."""
    if out is None:
        M = np.zeros(N * N)
    else:
        M = out
        M.fill(0.0)
    Zinv, Lzis = [], []
    row_t = np.zeros(N)
    row_u = np.zeros(N)
    for g, X, Lz, Rx in zip(groups, Xs, Lzs, Rxs, strict=True):
        Lzi = _tri_inv(Lz)
        Zi = Lzi.swapaxes(1, 2) @ Lzi
        Zinv.append(Zi)
        Lzis.append(Lzi)
        g.schur_vars(X, Zi, Lzi, Rx, M)
        WR = _sym(X @ Zi)
        if g._any_wt:
            g.op(WR if g._wt_one else g.wt[:, None, None] * WR, row_t, t_idx, use_tau)
        if use_tau and g._any_wu:
            g.op(g.wu[:, None, None] * WR, row_u, t_idx, use_tau)
    M = M.reshape(N, N)
    M[t_idx, :] += row_t
    M[: t_idx, t_idx] += row_t[: t_idx]
    if use_tau:
        M[t_idx + 1, :] += row_u
        M[: t_idx, t_idx + 1] += row_u[: t_idx]
    else:
        M[t_idx + 1, :] = 0.0
        M[:, t_idx + 1] = 0.0
        M[t_idx + 1, t_idx + 1] = 1.0
    return M, Zinv, Lzis


def _newton_step(groups, Xs, Zs, Rxs, Lzs, Lzis, Zinv, cf, b, Aop, mu, nu, t_idx, use_tau, order,
                 mixed):
    """`_pdip`'s Mehrotra predictor-corrector step from the iterate ``(X, Z)`` with the factored
    Schur system ``cf``: ``(dy, dX, dZ, ap, ad, σ)``, the step lengths of the corrector.

    ``mixed`` (from `MIXED_MIN_N` Schur rows on, where the iterates may change at the rounding
    level, as in `_SchurSystem`): the predictor's ``Q = dZ Z⁻¹`` serves both its ``dX``
    (``X Q``) and the corrector's ``R Z⁻¹ = σμ Z⁻¹ − dX Q`` (one batched product less:
    ``(σμ I − dX dZ) Z⁻¹`` otherwise), and ``μ_aff = ⟨X + ap dX, Z + ad dZ⟩ / ν`` is expanded
    into three inner products (no two temporaries of every block)."""

    def solve(rz):
        # M dy = b − A(sym(R Z⁻¹))   (dual feasible: R_d = 0); rz None: R = 0
        h = b.copy() if rz is None else b - Aop([_sym(RZ) for RZ in rz])
        if not use_tau:
            h[t_idx + 1] = 0.0
        dy = cf.solve(h)
        return dy, [np.negative(A, out=A) for A in (g.adj(dy, t_idx, use_tau) for g in groups)]

    # predictor (σ = 0): X Z + dX Z + X dZ = 0
    dy, dZ = solve(None)
    Q = None
    if mixed:  # −sym(X Q) − X, Q = dZ Z⁻¹
        Q = [dz @ Zi for dz, Zi in zip(dZ, Zinv, strict=True)]
        dX = [_half_sym_minus(X @ q, -0.5, X) for X, q in zip(Xs, Q, strict=True)]
    else:
        dX = _step_x(Xs, Zinv, dZ, None)
    ap = _step_length(Rxs, None, Xs, dX, STEP_FRACTION, order)
    ad = _step_length(Lzs, Lzis, Zs, dZ, STEP_FRACTION, order)
    if mixed:
        mu_aff = (mu * nu + sum(ap * _dot(a, Z) + ad * _dot(X, c) + ap * ad * _dot(a, c)
                                for X, a, Z, c in zip(Xs, dX, Zs, dZ, strict=True))) / nu
        mu_aff = max(mu_aff, 0.0)  # ⟨X_aff, Z_aff⟩ ≥ 0: no cancellation below it
    else:
        mu_aff = sum(float(np.einsum("kij,kij->", _axpy(ap, a, X), _axpy(ad, c, Z)))
                     for X, a, Z, c in zip(Xs, dX, Zs, dZ, strict=True)) / nu
    sigma = min(1.0, (mu_aff / mu) ** 3)
    # corrector: X Z + dX Z + X dZ = σ μ I − dX_aff dZ_aff
    smu = sigma * mu
    if Q is not None:
        rz = [_rsub(Zi * smu, a @ q) for a, q, Zi in zip(dX, Q, Zinv, strict=True)]
    else:
        rz = [_sigma_mu_minus(a @ c, smu) @ Zi for a, c, Zi in zip(dX, dZ, Zinv, strict=True)]
    dy, dZ = solve(rz)
    dX = _step_x(Xs, Zinv, dZ, None, rz)
    ap = _step_length(Rxs, None, Xs, dX, STEP_FRACTION, order)
    ad = _step_length(Lzs, Lzis, Zs, dZ, STEP_FRACTION, order)
    return dy, dX, dZ, ap, ad, sigma


def _dot(A: np.ndarray, B: np.ndarray) -> float:
    """``Σ A ⊙ B`` of two contiguous stacks (BLAS ``ddot`` on the flat arrays)."""
    return float(np.vdot(A, B))


def _pdip(groups, N, y, obj, use_tau, target, sbar, smin, *, gap_tol, feas_tol, infeasible_tol,
          max_iter, early_stop, deadline, verbose, label):
    """Path following from the strictly feasible ``y``; returns (status, reason, y, Xs, it)."""
    t_idx = N - 2
    b = np.zeros(N)
    b[obj] = 1.0
    nu = float(sum(g.s * g.K for g in groups))
    Zs, Hds = _slacks_hd(groups, y, t_idx, use_tau)
    xi = 1.0 / nu
    Xs = [np.broadcast_to(xi * np.eye(g.s), g.C.shape).copy() for g in groups]
    order = _step_order(Zs)  # the step tests' order of the groups (X and Z: same shapes)

    def Aop(blocks):
        out = np.zeros(N)
        for g, X in zip(groups, blocks, strict=True):
            g.op(X, out, t_idx, use_tau)
        return out

    weighted = any(np.any((g.wt > 0) & (g.wt != 1.0)) for g in groups if g.ids[0] >= 0)
    Mbuf = np.empty(N * N)  # the Schur matrix of every iteration (factored in place)
    # its float32 copy for the mixed-precision factorization (`_SchurSystem`), large N only
    M32 = np.empty((N, N), dtype=np.float32, order="F") if N >= MIXED_MIN_N else None
    Rxs = Lzs = None  # Cholesky factors of Xs and Zs (None: not computed yet)
    status, reason = "inaccurate", f"iteration limit ({max_iter})"
    it = 0
    pobj = float("nan")
    for it in range(1, max_iter + 1):
        mu = sum(float(np.einsum("kij,kij->", X, Z)) for X, Z in zip(Xs, Zs, strict=True)) / nu
        rp = b - Aop(Xs)
        if not use_tau:
            rp[t_idx + 1] = 0.0
        pobj = sum(float(np.einsum("kij,kij->", g.C, X)) for g, X in zip(groups, Xs, strict=True))
        t = float(y[obj])
        pinf = float(np.linalg.norm(rp))
        if verbose:
            print(f"  ipm {label} {it:3d}: obj={t:+.6e} pobj={pobj:+.6e} mu={mu:.2e} "
                  f"pinf={pinf:.2e}")
        if early_stop:
            zmax = _zmax(groups, Zs, sbar) if weighted else 0.0
            why = _early_stop(t, target, pobj, pinf, sbar, zmax)
            if why is None and obj == t_idx and not use_tau:  # the point's own margin
                lifted = _lifted(groups, y, Zs, Hds, t,
                                 _lift_goal(t, target, pobj, pinf, sbar, zmax), t_idx)
                if lifted is not None:
                    y, Zs = lifted
                    why = _early_stop(float(y[obj]), target, pobj, pinf, sbar, zmax)
                    why = None if why is None else f"{why} ({RAISED} {t:.3g})"
            if why is not None:
                status, reason = "optimal", why
                break
        if pinf <= feas_tol and pobj <= infeasible_tol * smin:  # smallest LMI scale: strictest
            status, reason = "optimal", f"dual bound {pobj:.3g} <= 0: no positive margin"
            break
        if pinf <= feas_tol and mu * nu <= gap_tol * sbar:
            status, reason = "optimal", f"duality gap {mu * nu:.3g} below the tolerance"
            break
        if deadline is not None and time.perf_counter() > deadline:
            status, reason = "inaccurate", "time limit reached"
            break
        try:
            if Rxs is None:  # factors of the current iterate (kept from the step tests)
                Rxs = [_chol(X) for X in Xs]
            if Lzs is None:
                Lzs = [_chol(Z) for Z in Zs]
            M, Zinv, Lzis = _schur(groups, Xs, Lzs, Rxs, N, t_idx, use_tau, Mbuf)
            d = np.sqrt(np.maximum(np.diagonal(M), 1e-300))
            try:  # equilibrated (D⁻¹ M D⁻¹ + reg I) and factored: see _SchurSystem
                cf = _SchurSystem(M, d, M32)
            except (LinAlgError, ValueError):
                status, reason = "inaccurate", "Schur complement not positive definite"
                break
            del M

            dy, dX, _, ap, ad, sigma = _newton_step(
                groups, Xs, Zs, Rxs, Lzs, Lzis, Zinv, cf, b, Aop, mu, nu, t_idx, use_tau, order,
                N >= MIXED_MIN_N)
            Rxn = None
            for _ in range(MAX_BACKTRACK):  # rounding can defeat the fraction-to-boundary rule
                Xn = [_axpy(ap, a, X) for X, a in zip(Xs, dX, strict=True)]
                Rxn = _chol_all(Xn)
                if Rxn is not None:
                    break
                ap *= BACKTRACK
            for _ in range(MAX_BACKTRACK):
                yn = y + ad * dy
                # the exact slack of yn (and its diagonals before t, for `_lifted`)
                Zn, Hdn = _slacks_hd(groups, yn, t_idx, use_tau)
                Lzn = _chol_all(Zn)
                if Lzn is not None:
                    break
                ad *= BACKTRACK
            else:
                status, reason = "inaccurate", "no feasible dual step (numerical breakdown)"
                break
            if verbose:
                print(f"      steps: predictor sigma={sigma:.2e}  ap={ap:.3f} ad={ad:.3f}")
            Xs, y, Zs, Hds, Rxs, Lzs = Xn, yn, Zn, Hdn, Rxn, Lzn
        except (np.linalg.LinAlgError, LinAlgError, ValueError, FloatingPointError):
            status, reason = "inaccurate", "numerical breakdown (last feasible iterate kept)"
            break
    return status, reason, y, Xs, it, pobj


def _zmax(groups: list, Zs: list, sbar: float) -> float:
    """The largest strict slack's size ``max_k ‖Z_k‖∞ / w_k`` (`_early_stop`'s scale of a
    relative-margin re-solve)."""
    return max((float((np.abs(Z[g.wt > 0]).sum(axis=2).max(axis=1) / g.wt[g.wt > 0]).max())
                for g, Z in zip(groups, Zs, strict=True)
                if g.ids[0] >= 0 and np.any(g.wt)), default=sbar)


def _early_stop(t: float, target: float, pobj: float, pinf: float, sbar: float,
                zmax: float) -> str | None:
    """`_pdip`'s early stops at the margin ``t``: the reason, or None.

    *Marginal* is a small margin against the median LMI scale ``sbar`` — or, in a
    relative-margin re-solve (non-uniform weights: the first answer fell short of the relative
    margin), against the largest strict LMI ``zmax`` (0 otherwise), so that it runs close to
    ``t*``: a marginal margin stops only near the dual bound."""
    marginal = t < MARGINAL_REL * sbar or t < MARGINAL_REL * zmax
    frac = NEAR_FRACTION_MARGINAL if marginal else NEAR_FRACTION
    if t >= target and not marginal:
        return f"margin {t:.3g} above the target {target:.3g}"
    if t > 0 and pinf <= NEAR_PINF and t >= frac * pobj:
        return f"margin {t:.3g} within {frac:g} of the dual bound"
    return None


def _lift_goal(t: float, target: float, pobj: float, pinf: float, sbar: float,
               zmax: float) -> float | None:
    """The smallest margin above ``t`` at which `_early_stop` stops (None: none would), for a
    ``t`` at which it does not.

    `_early_stop` stops at every ``c ≥ max(target, m)`` (``m`` the marginal threshold) and,
    with a dual bound to trust, at every ``c ≥ max(NEAR_FRACTION · pobj, m)`` and every
    ``c ∈ [NEAR_FRACTION_MARGINAL · pobj, m)``: the smallest stop is one of these ends."""
    m = MARGINAL_REL * max(sbar, zmax)
    goals = [max(target, m)]
    if pinf <= NEAR_PINF and pobj > 0:
        goals += [max(NEAR_FRACTION * pobj, m), NEAR_FRACTION_MARGINAL * pobj]
    ok = [c for c in goals if c > t and _early_stop(c, target, pobj, pinf, sbar, zmax)]
    return min(ok, default=None)


def _lifted(groups: list, y: np.ndarray, Zs: list, Hds: list, t: float, goal: float | None,
            t_idx: int) -> tuple[np.ndarray, list] | None:
    """``y`` with its margin raised to ``goal`` and its exact slacks, if that point is strictly
    feasible (else None).

    The iterate's ``t`` lies below the margin its other variables achieve,
    ``t + min_k λ_min(Z_k) / w_k`` (the certificate's number): on the central path by about
    ``μ / λ_max(X_k)``. Raising ``t`` is a feasible point of the same problem whose margin
    may already stop the solve one Newton step earlier; the path itself is not changed (the
    raised point is only returned). Most iterations are ruled out by the diagonals
    (``λ_min ≤ min_i Z_ii``); the rest take one Cholesky test of the raised slacks."""
    if goal is None:
        return None
    d = np.asarray(goal - t)
    for g, Z in zip(groups, Zs, strict=True):
        if g._any_wt and not _diag_clear(Z, d, g.wt):
            return None
    yl = y.copy()
    yl[t_idx] = goal
    Zl = [_raised(g, Z, hd, yl, t_idx) for g, Z, hd in zip(groups, Zs, Hds, strict=True)]
    return None if _chol_all(Zl) is None else (yl, Zl)


def _diag_clear(Z: np.ndarray, d: np.ndarray, wt: np.ndarray) -> np.ndarray:
    """Whether the slacks ``Z`` (K, s, s) — or a stack of them (B, K, s, s), with ``d`` (B,) —
    may stay positive definite with the margin raised by ``d``: every diagonal entry above
    ``d · w_k`` (necessary, ``λ_min ≤ min_i Z_ii``; a non-strict block, ``w = 0``, needs
    ``Z_ii > 0``). `_lifted`'s and the batched IPM's gate before the Cholesky test."""
    dmin = _diag(Z).min(axis=-1)  # (…, K)
    return np.all(dmin > d[..., None] * wt, axis=-1)


@dataclass
class _Start:
    """``ipm_solve``'s start point and scales (also the batched IPM's, per problem)."""

    y: np.ndarray
    sbar: float
    sbar_n: float
    smin: float
    smin_n: float
    lmin_n: float
    need_phase1: bool
    target: float


def _start(prog: LMIProgram, groups: list, N: int, y0: np.ndarray | None,
           target: float | None) -> _Start:
    """The start point: the margin variable ``t`` below every strict LMI's smallest eigenvalue
    (shifted by ``START_SHIFT_*``), the scales ``sbar`` (median LMI size) and ``smin``, and whether
    the non-strict LMIs need phase 1 (not interior at ``y0``). The smallest eigenvalues of a
    large group are `_min_eig`'s: the numbers of ``eigvalsh``, without those of every block."""
    t_idx = N - 2
    cap = prog.t_cap
    y = np.zeros(N)
    if y0 is not None:
        y[: prog.n_vars] = np.asarray(y0, dtype=float)[: prog.n_vars]
    S0 = [_slack(g, y, t_idx, False) for g in groups]  # the numbers of g.C − g.adj(y, …)
    scales = [np.abs(S).sum(axis=2).max(axis=1) for S in S0]
    strict = [g.wt > 0 for g in groups]
    sc_all = np.concatenate(scales) if scales else np.ones(1)
    sbar = max(float(np.median(sc_all)) if sc_all.size else 1.0, 1e-12)
    sc_n = np.concatenate([sc[~m] for sc, m in zip(scales, strict, strict=True)] or [np.zeros(0)])
    sbar_n = max(float(np.median(sc_n)) if sc_n.size else sbar, 1e-12)
    # λ_min of each block of the small groups (all at once); the large ones screened
    lam_s, lam_n, sc_ns, big_s, big_n = [], [], [], [], []
    for S, sc, m, g in zip(S0, scales, strict, groups, strict=True):
        if S.shape[0] <= SCREEN_MIN_BLOCKS or not np.isfinite(sc).all():
            lam = _eigvalsh(S)[:, 0]
            lam_s.append(lam[m] / g.wt[m])
            lam_n.append(lam[~m])
            sc_ns.append(sc[~m])
            continue
        if m.any():
            big_s.append((S if m.all() else S[m], sc[m], g.wt[m]))
        if not m.all():
            big_n.append((S[~m] if m.any() else S, sc[~m], np.ones(int((~m).sum()))))
    lam_s_small = np.concatenate(lam_s or [np.zeros(0)])
    lmin = _min_eig(big_s, float(lam_s_small.min()) if lam_s_small.size else math.inf)
    lam_n_small = np.concatenate(lam_n or [np.zeros(0)])
    lmin_n = _min_eig(big_n, float(lam_n_small.min()) if lam_n_small.size else math.inf)
    lmin = 0.0 if lmin == math.inf else lmin  # no strict (non-strict) block at all
    lmin_n = 0.0 if lmin_n == math.inf else lmin_n
    # phase 1 if a non-strict block has λ_min <= INTERIOR_REL × its scale: a large group's
    # blocks need their eigenvalues only if its smallest one is not above all such bounds
    sc_small = np.concatenate(sc_ns or [np.zeros(0)])
    need_phase1 = bool(np.any(lam_n_small <= INTERIOR_REL * sc_small))
    if big_n and not need_phase1 and not lmin_n > max(
            float((INTERIOR_REL * sc).max()) for _, sc, _ in big_n):
        need_phase1 = any(bool(np.any(_eigvalsh(S)[:, 0] <= INTERIOR_REL * sc))
                          for S, sc, _ in big_n)
    sc_s = np.concatenate([sc[m] for sc, m in zip(scales, strict, strict=True)] or [np.zeros(0)])
    smin = max(min(float(sc_s.min()) if sc_s.size else sbar, sbar), 1e-300)
    t_init = lmin - max(0.5 * abs(lmin), START_SHIFT_REL * sbar, START_SHIFT_ABS)
    y[t_idx] = min(t_init, cap - 1.0)
    tgt = TARGET_REL * sbar if target is None else target
    return _Start(y, sbar, sbar_n, smin, max(float(sc_n.min()) if sc_n.size else 0.0, 1e-300),
                  lmin_n, need_phase1, min(tgt, 0.5 * cap))


def _min_eig(stacks: list[tuple[np.ndarray, np.ndarray, np.ndarray]], m: float) -> float:
    """``min(m, min_k λ_min(S_k) / w_k)`` over the blocks of the stacks ``(S, ‖S_k‖∞, w)`` (each
    with more than `SCREEN_MIN_BLOCKS` blocks, all finite): the number ``eigvalsh(S)[:, 0] / w``
    gives, bit for bit, with eigenvalues only for the blocks a Cholesky test cannot rule out
    (issue 25: at n = 12, r = 32 the eigenvalues of all 562 blocks were 8 of `_start`'s 11 ms).

    Why it is the same number: ``m`` is always ``inf`` or one of the values ``λ̂_j / w_j``
    (``λ̂``: ``eigvalsh``'s, per block, independent of the rest of the stack). A block ``k``
    whose ``S_k − c I`` passes the Cholesky test (`_not_pd`) for ``c = w_k m + δ_k`` has
    ``λ̂_k / w_k ≥ m``: the computed factor is exact for ``S_k − c I + E`` with
    ``‖E‖₂ ≤ (s + 1) s ε ‖S_k − c I‖₂`` (Higham, *Accuracy and Stability of Numerical
    Algorithms*, Thm 10.3, with ``‖ |L| |L|ᵀ ‖₂ ≤ s ‖L‖₂²``), the shift rounds by
    ``ε (|S_ii| + c)``, and ``eigvalsh`` (Householder tridiagonalization, backward stable) is
    within ``O(s² ε) ‖S_k‖₂`` of ``λ_min`` (Weyl); ``δ_k = SCREEN_ERR s² ε (‖S_k‖∞ + |c|)``
    exceeds all three, and ``‖S_k‖₂ ≤ ‖S_k‖∞``. So no block left out lies below the final
    ``m``, which is the smallest of the rest's exact values."""
    if m == -math.inf:
        return m
    screen = []
    for S, sc, w in stacks:
        # which blocks are likely lowest: Rayleigh quotients with the eigenvector of the
        # smallest eigenvalue of one block (the blocks of a group are alike); the best one's
        # eigenvalue is a first value of m
        v = np.linalg.eigh(S[int(np.argmin(_diag(S).min(axis=1) / w))])[1][:, 0]
        ray = (S @ v) @ v / w
        k = int(np.argmin(ray))
        m = min(m, float(_eigvalsh(S[k: k + 1])[0, 0] / w[k]))
        screen.append((S, sc, w, ray, k))
    for S, sc, w, ray, k in screen:
        todo = np.delete(np.arange(S.shape[0]), k)  # the blocks not known to lie above m
        err = SCREEN_ERR * S.shape[1] ** 2 * _EPS
        for rnd in range(SCREEN_ROUNDS):
            c = w[todo] * m
            T = S[todo]
            _diag(T)[...] -= (c + err * (sc[todo] + np.abs(c)))[:, None]
            todo = todo[_not_pd(T)]  # the blocks that may lie below m
            if todo.size <= STEP_EXACT_BLOCKS or rnd == SCREEN_ROUNDS - 1:
                break
            # many left: the eigenvalues of a few of them (the lowest quotients) lower m
            few = np.argsort(ray[todo])[:STEP_EXACT_BLOCKS]
            m = min(m, float((_eigvalsh(S[todo[few]])[:, 0] / w[todo[few]]).min()))
            todo = np.delete(todo, few)
        if todo.size:
            m = min(m, float((_eigvalsh(S[todo])[:, 0] / w[todo]).min()))
    return m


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
    time_limit: float | None = None,
    max_memory: float | None = None,
    structure: str = "auto",
    verbose: bool = False,
) -> IPMResult:
    """Solve the margin problem of ``prog`` (see the module docstring).

    Parameters
    ----------
    prog : LMIProgram
    y0 : array, optional
        Start values of the stacked variables (``prog.initial_vector()``); zeros by default.
    target : float, optional
        Stop once the margin exceeds it (default ``TARGET_REL ×`` the median LMI scale).
    gap_tol, feas_tol, infeasible_tol : float
        Relative duality gap, primal residual and dual-bound tolerances.
    max_iter : int
        Newton steps (phases 1 and 2 together).
    early_stop : bool
        ``False``: ignore ``target`` and the dual-bound fraction, run to ``gap_tol``.
    time_limit : float, optional
        Seconds; the solve stops with status "inaccurate" after the first iteration past it.
    max_memory : float, optional
        Bytes the solve may use (default ``MEMORY_FRACTION ×`` the available memory).
    structure : {"auto", "dense"}
        ``"dense"`` ignores the Kronecker factors (for tests and comparisons).
    verbose : bool
        Print one line per iteration.

    Returns
    -------
    IPMResult

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> prog = LMIProgram()
    >>> X = prog.symmetric("X", 2)
    >>> A = np.array([[0.5, 1.0], [0.0, 0.3]])
    >>> prog.add("Lyapunov", A @ X @ A.T - X, kind="strict")
    >>> prog.add("X <= I", X - np.eye(2), kind="normalization")
    >>> res = ipm_solve(prog)
    >>> res.status, res.t > 0
    ('optimal', True)
    """
    t_start = time.perf_counter()
    if structure not in ("auto", "dense"):
        raise SolverError(f"ipm setting structure must be 'auto' or 'dense'; received {structure!r}.")
    if time_limit is not None and not (float(time_limit) > 0):
        raise SolverError(f"ipm setting time_limit must be a positive number of seconds; "
                          f"received {time_limit!r}.")
    prog, unit = _margin_unit(prog)
    if target is not None:
        target = float(target) * unit
    groups, N, n_struct = _build(prog, structure)
    st = _start(prog, groups, N, y0, target)
    mem = estimate_memory(groups, N)
    limit = max_memory
    if limit is None:
        avail = available_memory()
        limit = None if avail is None else MEMORY_FRACTION * avail
    if limit is not None and mem > limit:
        raise SolverError(
            f"the built-in IPM needs about {mem / 2**30:.2f} GiB for this problem "
            f"({len(prog.lmis)} LMIs, {prog.n_vars} variables, Schur matrix {N}×{N}) but only "
            f"{limit / 2**30:.2f} GiB may be used (solver_settings max_memory, default "
            f"{MEMORY_FRACTION:g} × the available memory). Use fewer vertices or a relaxation "
            "with fewer LMIs, give the structured (Kronecker) path a chance by building the "
            "LMIs with tstoolbox's condition builders, or raise max_memory."
        )
    deadline = None if time_limit is None else t_start + float(time_limit)
    build_time = time.perf_counter() - t_start
    kw = dict(gap_tol=gap_tol, feas_tol=feas_tol, infeasible_tol=infeasible_tol,
              early_stop=True, deadline=deadline, verbose=verbose)
    with _kept_heap(mem):
        out = _phases(prog, groups, N, st, max_iter, early_stop, kw, t_start, build_time,
                      n_struct, mem)
    if unit == 1.0:
        return out
    y = out.y.copy()
    y[-1] /= unit
    return dataclasses.replace(
        out, y=y, duals=tuple(None if X is None else X / unit for X in out.duals),
        reason=f"{out.reason} (t in units of the heaviest strict LMI's weight {unit:.3g})")


def _margin_unit(prog: LMIProgram) -> tuple[LMIProgram, float]:
    """The program with ``t`` in units of its heaviest strict LMI's margin when every strict
    weight ``w_k`` is below 1, and that unit ``c = max_k w_k`` (else ``prog`` itself, 1).

    The start shift, the target and the marginal rule are stated for the absolute margin of a
    weight-1 LMI; with every weight at, say, 10⁻⁶ the start ``t`` lies 10⁶ times further below
    its cap than the slacks' size and the steps stall (a relative-margin re-solve of the
    pendubot's saturating domain diverged to ``t = −3·10⁷`` in 100 iterations; CVXOPT solved
    it in 21). ``w' = w/c``, ``t' = c t``, ``t'_cap = c t_cap`` is the same problem (a change
    of variable): the answer maps back as ``t = t'/c`` and the dual matrices as ``X = X'/c``
    (the dual of ``t`` reads ``Σ_k w_k tr X_k + x_cap = 1``). A weight above 1 (the gain phase's
    ``k̄``, ``tstoolbox.lmi.problems.pdc``) keeps the unit of its weight-1 LMIs."""
    c = max((lmi.t_weight for lmi in prog.lmis if lmi.kind == "strict"), default=1.0)
    if c >= 1.0:
        return prog, 1.0
    q = copy.copy(prog)
    q.lmis = [dataclasses.replace(lmi, t_weight=lmi.t_weight / c) if lmi.kind == "strict"
              else lmi for lmi in prog.lmis]
    q.t_cap = prog.t_cap * c
    q._sf = {}
    return q, c


def _phases(prog, groups, N, st, max_iter, early_stop, kw, t_start, build_time, n_struct, mem):
    """`ipm_solve`'s phase 1 (if the start is not interior for the non-strict LMIs), then 2."""
    t_idx = N - 2
    cap = prog.t_cap
    y, sbar_n = st.y, st.sbar_n
    it1 = 0
    if st.need_phase1:
        lmin_n = st.lmin_n
        y[t_idx + 1] = lmin_n - max(0.5 * abs(lmin_n), START_SHIFT_REL * sbar_n, START_SHIFT_ABS)
        g1 = [*groups, _cap(cap, 0, N), _cap(PHASE1_CAP_REL * sbar_n, 1, N)]
        status, reason, y, Xs1, it1, pobj = _pdip(
            g1, N, y, t_idx + 1, True, PHASE1_TARGET_REL * sbar_n, sbar_n,
            st.smin_n, max_iter=max_iter,
            label="phase 1", **kw)
        if y[t_idx + 1] <= 0:
            if status == "optimal" and pobj < 0:
                status, reason = "infeasible", (
                    f"phase 1: the non-strict LMIs have no interior point (dual bound {pobj:.3g})")
            elif status == "optimal":
                status, reason = "inaccurate", "phase 1: the non-strict LMIs have no interior point"
            return _result(prog, groups, status, reason, y, Xs1[: len(groups)], it1, it1,
                           t_start, build_time, n_struct, mem)
        # τ > 0: the non-strict blocks are interior without it; drop τ
        y[t_idx] = min(y[t_idx], cap - 1.0)
    g2 = [*groups, _cap(cap, 0, N)]
    kw["early_stop"] = early_stop
    status, reason, y, Xs, it2, _ = _pdip(
        g2, N, y, t_idx, False, st.target, st.sbar, st.smin, max_iter=max(max_iter - it1, 1),
        label="",
        **kw)
    return _result(prog, groups, status, reason, y, Xs[: len(groups)], it1 + it2, it1, t_start,
                   build_time, n_struct, mem)


def _result(prog, groups, status, reason, y, Xs, it, it1, t_start, build_time, n_struct, mem):
    duals: list = [None] * len(prog.lmis)
    for g, X in zip(groups, Xs, strict=True):
        for kk, lid in enumerate(g.ids):
            if lid >= 0:
                duals[lid] = X[kk]
    return IPMResult(
        status=status,
        reason=reason,
        y=np.asarray(y[: prog.n_vars + 1], dtype=float),
        iterations=it,
        phase1_iterations=it1,
        solve_time=time.perf_counter() - t_start - build_time,
        build_time=build_time,
        duals=tuple(duals),
        structured_lmis=n_struct,
        memory_estimate=mem,
    )
