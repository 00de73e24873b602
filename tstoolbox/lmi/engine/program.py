"""A thin, vectorized LMI modelling layer in numpy (internal).

Decision variables are stacked in one vector ``y``; every matrix expression is *affine* in ``y``
and stored as a constant plus, per variable it depends on, a dense coefficient array
(``(p, q, size_of_variable)``) — or, for the region LMIs, in factored form (`KronAff`: a few
small Kronecker factors per variable; the dense arrays are built only on demand). Block LMIs are written naturally (``bmat``, ``kron``, ``@``,
``.T``) and each LMI ``F(y) ⪯ 0`` is then handed to a back end in solver standard form in one
sparse matrix. Building here costs numpy operations on small arrays, not a modelling layer's
per-atom overhead, which is why the problem build is a small fraction of the solve.

The program always has one extra scalar variable ``t`` (the margin): the solve maximizes ``t``
subject to ``F_k(y) + t I ⪯ 0`` for every *strict* LMI, ``G_k(y) ⪯ 0`` for every non-strict and
normalization LMI, and ``t ≤ t_cap``.

Examples
--------
>>> import numpy as np
>>> prog = LMIProgram()
>>> X = prog.symmetric("X", 2)
>>> A = np.array([[0.5, 1.0], [0.0, 0.3]])
>>> F = A @ X @ A.T - X
>>> prog.add("Lyapunov", F, kind="strict")
>>> prog.lmis[0].size, prog.n_vars
(2, 3)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.sparse as sp

from .svec import einsum, tril

__all__ = [
    "VARIABLE_ROLES", "Aff", "KronAff", "LMIProgram", "ScaleLaw", "StandardForm", "Variable",
    "block_law", "bmat", "kron", "kron_coefficients", "law_power", "side_diagonal",
    "symmetrized",
    "variable_law", "with_law"
]


#: How a decision matrix maps back from a scaled problem (states ``x = T x̃``, ``T = diag(t)``;
#: inputs ``u = S ũ``, ``S = diag(s)``; time ``A, B → c A, c B``): ``value = left · scaled_value ·
#: right`` with each side ``"T"``, ``"Tinv"``, ``"S"``, ``"Sinv"`` or ``None`` (identity).
#: Examples: ``X = T X̃ T`` is ``("T", "T")``; ``P = T⁻¹ P̃ T⁻¹`` is ``("Tinv", "Tinv")``;
#: ``M = K X = S M̃ T`` is ``("S", "T")``; ``N = P L = T⁻¹ Ñ`` is ``("Tinv", None)``
#: (``"S"`` is the identity unless the problem is ``input_scalable``).
#: A side of size ``q·n`` applies ``I_q ⊗ T`` (a relaxation's slack block over a ``q``-row region
#: LMI). A side may also be a **block-diagonal law**, a tuple of blocks each ``"T"``/``"Tinv"``
#: (an n×n block) or an int ``k ≥ 1`` (``I_k``): the slack block of a bounded-real-lemma LMI
#: ``Υ = diag(T, I_nw, I_nz) Υ̃ diag(T, I_nw, I_nz)`` is declared with
#: ``(("T", nw, nz), ("T", nw, nz))`` (see [side_diagonal][tstoolbox.lmi.engine.program.side_diagonal]).
#: **Time units** (problems that are ``time_scalable``): a block may be a pair ``(block, p)``,
#: the block times ``c^p`` (``(nw, 1)`` is ``c I_nw``), and the law may have a third entry, an
#: int ``p``: ``value = c^p · left · scaled · right`` — e.g. a slack matrix of region LMIs that
#: become ``c`` times themselves is ``("T", "T", -1)``, the τ of the bounded real lemma
#: ``(None, None, 1)``. Powers of ``c`` (a power of ten) keep the inversion exact.
ScaleLaw = tuple[Any, ...]
_SCALE_SIDES = (None, "T", "Tinv", "S", "Sinv")

VARIABLE_ROLES: dict[str, tuple[Any, Any]] = {
    "state": ("T", "T"),
    "costate": ("Tinv", "Tinv"),
    "input_state": ("S", "T"),
    "costate_output": ("Tinv", None),
    "input": ("S", None),
    "scalar": (None, None),
}
"""The roles of decision variables (issue 21: units for theorem authors): a theorem declares
what a matrix *is*, and its law follows. ``time`` (a keyword of
``LMIProgram.symmetric`` / ``full``) adds
the power ``p`` of the time scale, ``value = c^p · …`` (e.g. ``X = T X̃ T / c``: ``time=-1``).

| role | law | typical variable |
| --- | --- | --- |
| ``"state"`` | ``X = T X̃ T`` | a Lyapunov-like state matrix ``X`` (``V = xᵀX⁻¹x``), slack ``G_k`` |
| ``"costate"`` | ``P = T⁻¹ P̃ T⁻¹`` | a Lyapunov matrix ``P`` of ``V = xᵀPx`` |
| ``"input_state"`` | ``M = S M̃ T`` | ``M_j = K_j X`` (input × state) |
| ``"costate_output"`` | ``N = T⁻¹ Ñ`` | ``N_i = P L_i`` (an observer gain times ``P``) |
| ``"input"`` | ``M = S M̃`` | input-side only: ``M_j = F_j X₁₁`` (a static output gain times an output-space matrix), a diagonal multiplier |
| ``"scalar"`` | ``τ = τ̃`` | a multiplier ``τ``, ``γ²`` |

The slack matrices of relaxations and lemmas are not declared by the theorem: they take the
law of the block that creates them ([block_law][tstoolbox.lmi.engine.program.block_law]).
"""


def _role_law(role: str, time: int, name: str) -> ScaleLaw:
    """The law of a variable declared with ``role`` and time power ``time``."""
    if role not in VARIABLE_ROLES:
        raise ValueError(f"variable {name!r}: unknown role {role!r}; use one of "
                         f"{sorted(VARIABLE_ROLES)}.")
    if isinstance(time, bool) or not isinstance(time, int):
        raise ValueError(f"variable {name!r}: time must be an int (the power of the time scale "
                         f"c); received {time!r}.")
    left, right = VARIABLE_ROLES[role]
    return (left, right, time) if time else (left, right)


def _check_block(b: Any) -> bool:
    if b in ("T", "Tinv"):
        return True
    if isinstance(b, int) and not isinstance(b, bool):
        return b >= 1
    return (isinstance(b, tuple) and len(b) == 2 and _check_block(b[0])
            and not isinstance(b[0], tuple) and isinstance(b[1], int)
            and not isinstance(b[1], bool))


def _check_side(s: Any) -> bool:
    if s in _SCALE_SIDES:
        return True
    if not isinstance(s, tuple) or not s:
        return False
    return all(_check_block(b) for b in s)


def _check_law(scale: Any, name: str) -> ScaleLaw:
    if scale is None:
        return (None, None)
    ok = (isinstance(scale, tuple) and len(scale) in (2, 3)
          and _check_side(scale[0]) and _check_side(scale[1])
          and (len(scale) == 2 or (isinstance(scale[2], int) and not isinstance(scale[2], bool))))
    if not ok:
        raise ValueError(
            f"variable {name!r}: scale must be a pair (left, right) or a triple (left, right, p), "
            f"each side one of {_SCALE_SIDES} or a tuple of blocks 'T' / 'Tinv' / int k >= 1 "
            f"(identity I_k) / (block, p) (times c^p), p an int (the power of the time scale "
            f"c); received {scale!r}."
        )
    return scale


def law_power(scale: ScaleLaw) -> int:
    """The overall power ``p`` of the time scale ``c`` in a law (0 for a pair)."""
    return int(scale[2]) if len(scale) == 3 else 0


def variable_law(expr: Any) -> ScaleLaw:
    """The declared law of ``expr``, a plain decision variable (as `LMIProgram.symmetric` /
    ``full`` return it, possibly times a positive constant); ValueError for anything else."""
    terms = expr.factors if isinstance(expr, KronAff) else getattr(expr, "terms", None)
    if not isinstance(terms, dict) or len(terms) != 1 or np.asarray(expr.const).any():
        raise ValueError("the law of an expression is defined only for a plain decision variable")
    (v,) = terms
    return v.scale


def with_law(block: Aff, law: ScaleLaw) -> Aff:
    """``block`` marked with its law: ``Υ = c^p · left · Υ̃ · right`` between the original and
    the scaled coordinates (see `ScaleLaw`). The blocks of `tstoolbox.lmi.blocks` (region
    LMIs, the bounded real lemma, the observer's region LMI) mark what they build, so that a
    relaxation's slack matrices over them are declared with that law (`block_law`) and no
    theorem writes it."""
    block.law = _check_law(law, "block")
    return block


def block_law(block: Any) -> ScaleLaw | None:
    """The law `with_law` marked ``block`` with, or None (an unmarked expression)."""
    return getattr(block, "law", None)


def side_diagonal(side: Any, t: np.ndarray | None, size: int,
                  s: np.ndarray | None = None, c: float = 1.0) -> np.ndarray | None:
    """The diagonal of one side of a scale law for a dimension ``size`` (None: identity).

    ``"T"``/``"Tinv"`` give ``t``/``1/t`` repeated ``size / n`` times (``I_q ⊗ T``); a tuple of
    blocks gives their concatenation (``"T"`` → ``t``, ``"Tinv"`` → ``1/t``, ``k`` → ``k`` ones,
    ``(block, p)`` → that block times ``c^p``), which must have exactly ``size`` entries.
    ``"S"``/``"Sinv"`` give the input scaling ``s``/``1/s`` the same way. ``t=None`` (no state
    scaling) or ``s=None`` (no input scaling) make the sides of that kind the identity.

    Examples
    --------
    >>> import numpy as np
    >>> side_diagonal(("T", 1, "T", 2), np.array([2.0, 0.5]), 7)
    array([2. , 0.5, 1. , 2. , 0.5, 1. , 1. ])
    >>> side_diagonal("Tinv", np.array([2.0, 0.5]), 4)
    array([0.5, 2. , 0.5, 2. ])
    >>> side_diagonal((("T", -1), (1, 1)), None, 3, c=10.0)
    array([ 0.1,  0.1, 10. ])
    """
    if side is None:
        return None
    if side in ("S", "Sinv"):
        if s is None:
            return None
        if size % s.size:
            raise ValueError(f"scale side {side!r} needs a size that is a multiple of m = "
                             f"{s.size}; received {size}.")
        return np.tile(s if side == "S" else 1.0 / s, size // s.size)
    if isinstance(side, str):
        if t is None:
            return None
        n = t.size
        if size % n:
            raise ValueError(f"scale side {side!r} needs a size that is a multiple of n = {n}; "
                             f"received {size}.")
        return np.tile(t if side == "T" else 1.0 / t, size // n)
    blocks = [b if isinstance(b, tuple) else (b, 0) for b in side]
    timed = c != 1.0 and any(p for _, p in blocks)
    if t is None and not timed:
        return None
    if t is None:  # no state scaling: an n×n block is I_n, n from the size
        n_t = sum(1 for b, _ in blocks if isinstance(b, str))
        rest = size - sum(int(b) for b, _ in blocks if not isinstance(b, str))
        if n_t == 0 or rest % n_t:
            n = 0
        else:
            n = rest // n_t
        t = np.ones(n)
    parts = [(t if b == "T" else 1.0 / t if b == "Tinv" else np.ones(int(b))) * (c ** p if p else 1.0)
             for b, p in blocks]
    out = np.concatenate(parts)
    if out.size != size:
        raise ValueError(f"block scale law {side!r} has {out.size} rows for n = {t.size}; the "
                         f"variable has {size}.")
    return out


@dataclass(frozen=True)
class Variable:
    """A matrix decision variable: ``kind`` "sym" (n×n symmetric) or "full" (p×q).

    ``scale`` is its law under a state scaling (see [ScaleLaw][tstoolbox.lmi.engine.program.ScaleLaw]).
    """

    name: str
    kind: str
    shape: tuple[int, int]
    offset: int
    size: int
    scale: ScaleLaw = (None, None)

    def __hash__(self) -> int:
        # equal variables (``==`` compares every field) have equal names and offsets: the hash
        # of those two, not of all six (issue 25: every coefficient dict of a build and of a
        # check hashes its variables; the shape and law tuples made most of the cost)
        return hash((self.name, self.offset))

    def basis(self) -> np.ndarray:
        """Basis matrices, shape (p, q, size): value = basis @ y[offset:offset+size]."""
        return shared_basis(self.kind, *self.shape).copy()

    def value(self, y: np.ndarray) -> np.ndarray:
        """The matrix value of this variable for the stacked vector ``y``."""
        v = y[self.offset : self.offset + self.size]
        p, q = self.shape
        if self.kind == "full":
            return v.reshape(p, q).copy()
        out = np.zeros((p, p))
        i, j, _ = tril(p)
        out[i, j] = v
        out[j, i] = v
        return out


@lru_cache(maxsize=256)
def shared_basis(kind: str, p: int, q: int) -> np.ndarray:
    """The basis matrices of a ``kind`` ("sym": p = q, or "full") p×q variable, read-only.

    One array per shape, shared by the expressions `LMIProgram.symmetric` / ``full`` return
    (issue 25: every build declared its variables' bases anew); keyed by the exact ints, and
    read-only, so a term that shares it cannot be changed in place. `Variable.basis` gives a
    writable copy.

    Examples
    --------
    >>> shared_basis("sym", 2, 2)[:, :, 1]
    array([[0., 1.],
           [1., 0.]])
    >>> shared_basis("full", 1, 2).shape, shared_basis("full", 1, 2).flags.writeable
    ((1, 2, 2), False)
    """
    if kind == "full":
        E = np.eye(p * q).reshape(p, q, p * q)
    else:
        n = p
        size = n * (n + 1) // 2
        i, j, _ = tril(n)
        E = np.zeros((n, n, size))
        k = np.arange(size)
        E[i, j, k] = 1.0
        E[j, i, k] = 1.0
    E.setflags(write=False)
    return E


class Aff:
    """Affine matrix expression ``const + Σ_v coef_v · y_v`` (shape (p, q))."""

    # ``law``: set only on the LMI blocks that know it (`with_law`); read with `block_law`
    __slots__ = ("const", "law", "terms")
    __array_priority__ = 100.0
    law: ScaleLaw

    def __init__(self, const: np.ndarray, terms: dict[Variable, np.ndarray] | None = None):
        self.const = np.asarray(const, dtype=float)
        self.terms = terms if terms is not None else {}

    @property
    def shape(self) -> tuple[int, int]:
        p, q = self.const.shape
        return int(p), int(q)

    @staticmethod
    def lift(x: Any) -> Aff:
        if isinstance(x, Aff):
            return x
        return Aff(np.atleast_2d(np.asarray(x, dtype=float)))

    def _combine(self, other: Any, sign: float) -> Aff:
        other = Aff.lift(other)
        terms = dict(self.terms)
        for v, c in other.terms.items():
            terms[v] = terms[v] + sign * c if v in terms else sign * c
        return Aff(self.const + sign * other.const, terms)

    def __add__(self, other: Any) -> Aff:
        return self._combine(other, 1.0)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Aff:
        return self._combine(other, -1.0)

    def __rsub__(self, other: Any) -> Aff:
        return (-self)._combine(other, 1.0)

    def __neg__(self) -> Aff:
        return self * -1.0

    def __mul__(self, a: float) -> Aff:
        a = float(a)
        return Aff(self.const * a, {v: c * a for v, c in self.terms.items()})

    __rmul__ = __mul__

    def __matmul__(self, other: Any) -> Aff:
        if isinstance(other, Aff):
            raise TypeError("product of two affine expressions is not affine")
        B = np.atleast_2d(np.asarray(other, dtype=float))
        return Aff(self.const @ B, {v: np.einsum("ijv,jk->ikv", c, B) for v, c in self.terms.items()})

    def __rmatmul__(self, other: Any) -> Aff:
        A = np.atleast_2d(np.asarray(other, dtype=float))
        return Aff(A @ self.const, {v: np.einsum("ij,jkv->ikv", A, c) for v, c in self.terms.items()})

    @property
    def T(self) -> Aff:
        return Aff(self.const.T, {v: c.transpose(1, 0, 2) for v, c in self.terms.items()})

    def value(self, y: np.ndarray) -> np.ndarray:
        out = self.const.copy()
        for v, c in self.terms.items():
            out += c @ y[v.offset : v.offset + v.size]
        return out

    def variables(self) -> tuple[Variable, ...]:
        """The decision variables this expression depends on (without building coefficients)."""
        return tuple(self.terms)


def kron_coefficients(U: np.ndarray, V: np.ndarray, var: Variable) -> np.ndarray:
    """Dense coefficients ``H(E_k) + H(E_k)ᵀ``, ``H(E) = Σ_t U_t E V_tᵀ``, of a factored term.

    ``U`` (..., T, s, p), ``V`` (..., T, s, q) or (T, s, q) (one ``V`` for every LMI of the
    batch), ``var`` the p×q variable whose basis matrices ``E_k`` are meant; returns
    (..., s, s, var.size) (leading dimensions batch several LMIs).
    The products ``Σ_t U_t[:, i] V_t[:, j]ᵀ`` of the unit basis are formed once (one batched
    matrix product) and combined by index for a symmetric variable — not multiplied by the
    (sparse) basis.
    """
    *lead, T, s, p = U.shape
    q = V.shape[-1]
    Ut = U.swapaxes(-1, -2).reshape(*lead, T, p * s)  # rows t, columns (i, a)
    Vt = V.swapaxes(-1, -2).reshape(*V.shape[:-3], T, q * s)  # (a V without U's lead: shared)
    G = (Ut.swapaxes(-1, -2) @ Vt).reshape(*lead, p, s, q, s)  # G[i, a, j, b]
    L = len(lead)  # (..., a, b, i, j): H(e_i e_jᵀ)[a, b] (a view, as np.moveaxis gives)
    G = G.transpose(*range(L), L + 1, L + 3, L, L + 2)
    if var.kind == "full":
        H = G.reshape(*lead, s, s, p * q)
    else:
        i, j, _ = tril(p)
        H = G[..., i, j]
        off = i != j
        H[..., off] += G[..., j[off], i[off]]
    return H + H.swapaxes(-3, -2)


def _slices_like(H: np.ndarray) -> np.ndarray:
    """An empty array of ``H``'s shape whose slices ``[g]`` are laid out compactly in the order
    of ``H[g]``'s axes by stride — as the array of one expression symmetrized alone is (the
    same memory layout, not only the same entries, for whatever reads it afterwards)."""
    st = H.strides[1:]
    perm = sorted(range(H.ndim - 1), key=lambda ax: -st[ax])  # the slowest axis first
    buf = np.empty((H.shape[0], *(H.shape[1 + ax] for ax in perm)))
    return buf.transpose(0, *(1 + perm.index(ax) for ax in range(H.ndim - 1)))


def symmetrized(exprs: Sequence[Aff]) -> list[Aff]:
    """``½ (F + Fᵀ)`` of each expression, dense: what `LMIProgram.add` stores for ``F``.

    For a relaxation that combines every block with its own slack matrices (Liu–Zhang,
    Kim–Lee: ``F − X_ij − X_ijᵀ``, then added with ``symmetric=True``). The dense
    coefficients of several `KronAff` that share one ``V`` array (the region LMIs of
    `tstoolbox.lmi.blocks.conditions.add_combination_lmis`: one ``V`` for every combination)
    and have the same shapes are built and symmetrized in one batch — the same arrays, entry
    for entry, as one expression at a time (issue 25: a relaxation combining every region LMI
    with its slack built them one small call at a time). Expressions with the same constant
    array get one symmetrized constant (each is read, never written: an Aff operation makes
    a new constant).

    Examples
    --------
    >>> import numpy as np
    >>> prog = LMIProgram(); X = prog.symmetric("X", 1); v = prog.variable("X")
    >>> V = np.array([[[0.0], [1.0]]])
    >>> Fs = [KronAff(np.zeros((2, 2)), {v: (np.array([[[a], [0.0]]]), V)}) for a in (1.0, 2.0)]
    >>> [bool(np.array_equal(G.terms[v], F.terms[v])) for G, F in zip(symmetrized(Fs), Fs)]
    [True, True]
    >>> symmetrized([prog.full("M", 1, 2) @ np.ones((2, 1))])[0].terms[prog.variable("M")][0, 0]
    array([1., 1.])
    """
    out: list[dict[Variable, np.ndarray]] = [{} for _ in exprs]
    groups: dict[tuple, list[tuple[int, Variable, np.ndarray]]] = {}
    shared: dict[tuple, np.ndarray] = {}
    consts: dict[int, np.ndarray] = {}
    for k, e in enumerate(exprs):
        c = e.const
        if id(c) not in consts:
            consts[id(c)] = 0.5 * (c + c.T)
        if not isinstance(e, KronAff):
            out[k] = {v: 0.5 * (t + t.transpose(1, 0, 2)) for v, t in e.terms.items()}
            continue
        for v, (U, V) in e.factors.items():
            key = (id(V), v.kind, v.shape, U.shape)
            shared[key] = V
            groups.setdefault(key, []).append((k, v, U))
            out[k][v] = U  # a placeholder: keeps the expression's order of variables
    for key, items in groups.items():
        V = shared[key]
        U = items[0][2] if len(items) == 1 else np.stack([U for _, _, U in items])
        H = kron_coefficients(U, V, items[0][1])
        if len(items) == 1:
            out[items[0][0]][items[0][1]] = 0.5 * (H + H.swapaxes(-3, -2))
            continue
        S = _slices_like(H)
        np.add(H, H.swapaxes(-3, -2), out=S)
        np.multiply(S, 0.5, out=S)  # (½ · x and x · ½: the same IEEE product)
        for g, (k, v, _) in enumerate(items):
            out[k][v] = S[g]
    return [Aff(consts[id(e.const)], t) for e, t in zip(exprs, out, strict=True)]


class KronAff(Aff):
    """A symmetric affine expression kept in factored form (no dense coefficient arrays).

    ``F(y) = const + Σ_v (H_v(Y_v) + H_v(Y_v)ᵀ)``, ``H_v(Y) = Σ_t U_t Y V_tᵀ``, with ``factors``
    ``{variable: (U (T, s, p), V (T, s, q))}`` and ``Y_v`` the matrix value of variable ``v``.
    The region LMIs ``L ⊗ X + M ⊗ (A X + B M_j) + (·)ᵀ`` have this form with a handful of small
    factors, while their dense coefficients (``s × s × #variables`` per LMI) dominated the
    memory of large problems. ``value`` evaluates from the factors; ``terms`` builds the dense
    coefficients *on demand* and does not keep them (back ends other than the built-in IPM,
    arithmetic with other expressions), so a program of these holds only the factors.

    Examples
    --------
    >>> import numpy as np
    >>> prog = LMIProgram(); X = prog.symmetric("X", 1)
    >>> v = prog.variable("X")
    >>> U, V = np.array([[[1.0], [0.0]]]), np.array([[[0.0], [1.0]]])   # H(X) = [[0, X], [0, 0]]
    >>> F = KronAff(np.zeros((2, 2)), {v: (U, V)})
    >>> F.value(np.array([3.0]))
    array([[0., 3.],
           [3., 0.]])
    >>> bool(np.array_equal(F.terms[v][:, :, 0], Aff(F.const, F.terms).value(np.ones(1))))
    True
    """

    __slots__ = ("factors",)

    def __init__(self, const: np.ndarray,
                 factors: dict[Variable, tuple[np.ndarray, np.ndarray]]) -> None:
        self.const = np.asarray(const, dtype=float)
        self.factors = factors

    @property
    def terms(self) -> dict[Variable, np.ndarray]:  # type: ignore[override]
        """Dense coefficient arrays ``(s, s, size)`` per variable, built now (not cached)."""
        return {v: kron_coefficients(U, V, v) for v, (U, V) in self.factors.items()}

    def value(self, y: np.ndarray) -> np.ndarray:
        out = self.const.copy()
        for v, (U, V) in self.factors.items():
            H = einsum("tai,ij,tbj->ab", U, v.value(y), V)
            out += H + H.T
        return out

    def __mul__(self, a: float) -> Aff:
        a = float(a)
        return KronAff(self.const * a, {v: (a * U, V) for v, (U, V) in self.factors.items()})

    __rmul__ = __mul__

    def variables(self) -> tuple[Variable, ...]:
        return tuple(self.factors)



def kron(K: Any, F: Aff) -> Aff:
    """``K ⊗ F`` for a constant ``K`` and an affine ``F``."""
    K = np.atleast_2d(np.asarray(K, dtype=float))
    F = Aff.lift(F)
    a, b = K.shape
    p, q = F.shape
    const = np.kron(K, F.const)
    terms = {
        v: np.einsum("ab,ijv->aibjv", K, c).reshape(a * p, b * q, c.shape[2])
        for v, c in F.terms.items()
    }
    return Aff(const, terms)


def bmat(blocks: Sequence[Sequence[Any]]) -> Aff:
    """Block matrix of affine expressions / constants; ``None`` or ``0`` means a zero block."""
    nr, nc = len(blocks), len(blocks[0])
    rows: list[int | None] = [None] * nr
    cols: list[int | None] = [None] * nc
    # (i, j, constant, terms or None) of every sized block, row by row; a constant is taken as
    # `Aff.lift` takes it, without wrapping it in an Aff (issue 25: a few numpy calls per block)
    cells: list[tuple[int, int, np.ndarray, dict | None]] = []
    for i in range(nr):
        row = blocks[i]
        for j in range(nc):
            b = row[j]
            if isinstance(b, Aff):
                c, bt = b.const, b.terms
            elif b is None or (np.isscalar(b) and b == 0):
                continue
            else:
                c, bt = np.atleast_2d(np.asarray(b, dtype=float)), None
            rows[i], cols[j] = c.shape
            cells.append((i, j, c, bt))
    if None in rows or None in cols:
        raise ValueError("every block row and column needs at least one sized block")
    ro, co = [0], [0]  # the block offsets (Python ints: no numpy calls for a few numbers)
    for nrow in rows:
        ro.append(ro[-1] + int(nrow or 0))
    for ncol in cols:
        co.append(co[-1] + int(ncol or 0))
    const = np.zeros((ro[-1], co[-1]))
    terms: dict[Variable, np.ndarray] = {}
    for i, j, c, bt in cells:
        r0, r1, c0, c1 = ro[i], ro[i + 1], co[j], co[j + 1]
        const[r0:r1, c0:c1] = c
        if bt:
            for v, cv in bt.items():
                t = terms.get(v)
                if t is None:
                    t = terms[v] = np.zeros((ro[-1], co[-1], v.size))
                t[r0:r1, c0:c1] += cv
    return Aff(const, terms)


@dataclass
class LMI:
    """One constraint ``F(y) ⪯ 0`` with a name, a kind and its affine expression."""

    name: str
    expr: Aff
    kind: str  # "strict", "nonstrict", "normalization"
    formula: str = ""
    t_weight: float = 1.0  # strict: F + t_weight · t I ⪯ 0 (see LMIProgram.set_margin_weights)
    # Optional Kronecker structure for the built-in IPM: {variable: (U, V)}, U (T, s, p) and
    # V (T, s, q), such that the coefficient of every basis matrix E of the variable is
    # H(E) + H(E)ᵀ with H(E) = Σ_t U_t E V_tᵀ. Checked against the dense coefficients.
    factors: dict | None = None

    @property
    def size(self) -> int:
        return self.expr.shape[0]

    @property
    def structured(self) -> bool:
        """True when the expression itself is factored (`KronAff`) and ``factors`` are its own.

        Without hashing the variables when ``factors`` holds the expression's own keys and
        arrays in its order (as `LMIProgram.add` copies them; the built-in IPM asks this of
        every LMI of a solve), else by variable."""
        e, f = self.expr, self.factors
        if not isinstance(e, KronAff) or f is None:
            return False
        ef = e.factors
        if len(f) == len(ef) and all(a is b and fa[0] is ea[0] and fa[1] is ea[1]
                                     for (a, fa), (b, ea) in zip(f.items(), ef.items(), strict=True)):
            return True
        return (set(f) == set(ef)
                and all(f[v][0] is U and f[v][1] is V for v, (U, V) in ef.items()))


@dataclass
class StandardForm:
    """Solver data: maximize ``t`` s.t. ``svec(−F_k0) − A_k y ∈ PSD`` and ``t ≤ t_cap``.

    ``A`` stacks, for every LMI, the rows of the scaled lower triangle (row-major, off-diagonal
    entries times √2 — Clarabel's/SCS's convention) of ``F_k(y) − F_k(0) (+ t I if strict)``;
    ``b = −svec(F_k(0))``; ``sizes`` the block sizes; the last variable is ``t``.
    ``A_full``/``b_full`` are the same with full column-major ``vec`` rows (cvxpy, picos, cvxopt).
    """

    A: sp.csc_matrix
    b: np.ndarray
    sizes: list[int]
    n: int
    t_index: int
    t_cap: float
    A_full: sp.csc_matrix = field(default_factory=lambda: sp.csc_matrix((0, 0)))
    b_full: np.ndarray = field(default_factory=lambda: np.zeros(0))


class LMIProgram:
    """Variables, LMIs and their standard form. Internal to `tstoolbox.lmi`."""

    def __init__(self, t_cap: float = 1.0) -> None:
        self.variables: list[Variable] = []
        self.lmis: list[LMI] = []
        self.n_vars = 0
        self.t_cap = float(t_cap)
        self._sf: dict[bool, StandardForm] = {}
        self.initial: dict[str, np.ndarray] = {}

    def _new(self, name: str, kind: str, shape: tuple[int, int], size: int,
             scale: Any = None) -> Variable:
        if any(v.name == name for v in self.variables):
            raise ValueError(f"a decision variable named {name!r} exists already")
        v = Variable(name, kind, shape, self.n_vars, size, _check_law(scale, name))
        self.variables.append(v)
        self.n_vars += size
        self._sf.clear()
        return v

    @staticmethod
    def _law(name: str, scale: ScaleLaw | None, role: str | None, time: int) -> ScaleLaw | None:
        if role is None:
            if time:
                raise ValueError(f"variable {name!r}: time={time!r} needs a role.")
            return scale
        if scale is not None:
            raise ValueError(f"variable {name!r}: give a role or a scale law, not both.")
        return _role_law(role, time, name)

    def symmetric(self, name: str, n: int, scale: ScaleLaw | None = None, *,
                  role: str | None = None, time: int = 0) -> Aff:
        """A new symmetric n×n decision matrix, as an affine expression.

        ``role`` (one of `VARIABLE_ROLES`, with the power ``time`` of the time scale) says
        what the matrix is, and its law follows: ``role="state"`` is ``X = T X̃ T``. A theorem
        declares its variables by role; ``scale`` (an explicit law, e.g. ``("T", "T")``) is
        for the engine's own slack matrices, which take the law of their block. Neither:
        unchanged (e.g. a scalar γ²).
        """
        v = self._new(name, "sym", (n, n), n * (n + 1) // 2, self._law(name, scale, role, time))
        return Aff(np.zeros((n, n)), {v: shared_basis("sym", n, n)})

    def full(self, name: str, p: int, q: int, scale: ScaleLaw | None = None, *,
             role: str | None = None, time: int = 0) -> Aff:
        """A new p×q decision matrix, as an affine expression (``role``/``time``/``scale`` as
        in `symmetric`; ``role="input_state"`` is ``M = K X = S M̃ T``)."""
        v = self._new(name, "full", (p, q), p * q, self._law(name, scale, role, time))
        return Aff(np.zeros((p, q)), {v: shared_basis("full", p, q)})

    def variable(self, name: str) -> Variable:
        """The declared variable called ``name``."""
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)

    def add(self, name: str, expr: Aff, kind: str = "strict", formula: str = "",
            symmetric: bool = False, factors: dict | None = None) -> None:
        """Add ``expr ⪯ 0`` (``kind`` "strict": ``≺ 0`` with the margin).

        The expression is symmetrized exactly unless ``symmetric=True`` says it already is.
        ``factors`` optionally describes the (symmetrized) coefficients as Kronecker terms
        (see `LMI.factors`); the built-in IPM uses them for its Schur complement.
        """
        expr = Aff.lift(expr)
        p, q = expr.const.shape
        if p != q:
            raise ValueError(f"LMI {name!r} is not square: {expr.shape}")
        if isinstance(expr, KronAff):  # symmetric by construction but for the constant
            if not symmetric:
                expr = KronAff(0.5 * (expr.const + expr.const.T), expr.factors)
            if factors is None:
                factors = dict(expr.factors)
        elif not symmetric:
            expr = Aff(
                0.5 * (expr.const + expr.const.T),
                {v: 0.5 * (c + c.transpose(1, 0, 2)) for v, c in expr.terms.items()},
            )
        self.lmis.append(LMI(name, expr, kind, formula, factors=factors))
        self._sf.clear()

    def set_margin_weights(self, weights: Any) -> None:
        """Weight the margin per strict LMI: ``F_k + w_k t I ⪯ 0`` (default ``w_k = 1``).

        With ``w_k`` proportional to the size (scale) of LMI ``k``, maximizing ``t`` maximizes
        the smallest *relative* margin — the quantity the certificate's margin rule checks —
        instead of the absolute one. ``weights`` has one positive entry per LMI (entries of
        non-strict LMIs are ignored).
        """
        w = np.asarray(weights, dtype=float)
        if w.shape != (len(self.lmis),) or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ValueError("need one positive finite weight per LMI")
        for lmi, wk in zip(self.lmis, w, strict=True):
            lmi.t_weight = float(wk) if lmi.kind == "strict" else 1.0
        self._sf.clear()

    def initial_vector(self) -> np.ndarray:
        """Stacked start point from ``self.initial`` (name → matrix); other variables 0."""
        y = np.zeros(self.n_vars)
        for v in self.variables:
            if v.name in self.initial:
                M = np.asarray(self.initial[v.name], dtype=float)
                if v.kind == "sym":
                    i, j, _ = tril(v.shape[0])
                    y[v.offset : v.offset + v.size] = M[i, j]
                else:
                    y[v.offset : v.offset + v.size] = M.ravel()
        return y

    def vector(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """Stacked vector ``y`` (``t = 0``) from matrix values by name (inverse of `values`).

        Symmetric variables take the lower triangle of the symmetrized matrix; every variable
        must be given.
        """
        y = np.zeros(self.n_vars + 1)
        for v in self.variables:
            M = np.asarray(values[v.name], dtype=float).reshape(v.shape)
            if v.kind == "sym":
                i, j, _ = tril(v.shape[0])
                y[v.offset : v.offset + v.size] = (0.5 * (M + M.T))[i, j]
            else:
                y[v.offset : v.offset + v.size] = M.ravel()
        return y

    def values(self, y: np.ndarray) -> dict[str, np.ndarray]:
        """Matrix values of every variable for the stacked vector ``y``."""
        return {v.name: v.value(y) for v in self.variables}

    def standard_form(self, full: bool = False) -> StandardForm:
        """Assemble the sparse solver data (one pass over the LMIs, vectorized per LMI; cached)."""
        if full in self._sf:
            return self._sf[full]
        if not full and True in self._sf:
            return self._sf[True]
        N = self.n_vars + 1
        t_idx = self.n_vars
        rows, cols, vals, bs, sizes = [], [], [], [], []
        frows, fcols, fvals, fbs = [], [], [], []
        r0 = 0
        f0 = 0
        for lmi in self.lmis:
            s = lmi.size
            # the toolbox's one svec convention (tstoolbox.lmi.engine.svec)
            i, j, scale = tril(s)
            diag_rows = np.flatnonzero(i == j)
            ntri = i.size
            e = lmi.expr
            terms = e.terms  # built on demand for a factored expression: once per LMI
            bs.append(-e.const[i, j] * scale)
            for v, c in terms.items():
                blk = c[i, j, :] * scale[:, None]  # (ntri, size)
                rr, cc = np.nonzero(blk)
                rows.append(rr + r0)
                cols.append(cc + v.offset)
                vals.append(blk[rr, cc])
            if lmi.kind == "strict":
                rows.append(diag_rows + r0)
                cols.append(np.full(diag_rows.size, t_idx))
                vals.append(np.full(diag_rows.size, lmi.t_weight))
            if full:
                fbs.append(-e.const.reshape(-1, order="F"))
                for v, c in terms.items():
                    blk = c.reshape(s * s, -1, order="F")
                    rr, cc = np.nonzero(blk)
                    frows.append(rr + f0)
                    fcols.append(cc + v.offset)
                    fvals.append(blk[rr, cc])
                if lmi.kind == "strict":
                    d = np.arange(s) * (s + 1)
                    frows.append(d + f0)
                    fcols.append(np.full(s, t_idx))
                    fvals.append(np.full(s, lmi.t_weight))
                f0 += s * s
            sizes.append(s)
            r0 += ntri
        A = _csc(vals, rows, cols, (r0, N))
        sf = StandardForm(A, np.concatenate(bs), sizes, N, t_idx, self.t_cap)
        if full:
            sf.A_full = _csc(fvals, frows, fcols, (f0, N))
            sf.b_full = np.concatenate(fbs)
        self._sf[full] = sf
        return sf


def _csc(vals: list, rows: list, cols: list, shape: tuple[int, int]) -> sp.csc_matrix:
    """The canonical CSC matrix of the triplets (what ``sp.csc_matrix((v, (r, c)))`` gives:
    sorted row indices, duplicates summed), built with one sort (issue 25: scipy's COO path
    cost more than the rest of a small problem's standard form)."""
    v = np.concatenate(vals) if vals else np.zeros(0)
    r = np.concatenate(rows).astype(np.int64) if rows else np.zeros(0, np.int64)
    c = np.concatenate(cols).astype(np.int64) if cols else np.zeros(0, np.int64)
    key = c * max(shape[0], 1) + r
    if key.size and np.unique(key).size != key.size:  # duplicates: scipy sums them
        return sp.csc_matrix((v, (r, c)), shape=shape)
    order = np.argsort(key, kind="stable")
    indptr = np.zeros(shape[1] + 1, dtype=np.int64)
    np.cumsum(np.bincount(c, minlength=shape[1]), out=indptr[1:])
    idx_dtype = np.int32 if max(shape) < 2**31 - 1 and v.size < 2**31 - 1 else np.int64
    return sp.csc_matrix((v[order], r[order].astype(idx_dtype), indptr.astype(idx_dtype)),
                         shape=shape)
