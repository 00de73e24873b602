"""The generic region LMI and the PDC condition builders (internal).

Region LMI (Chilali & Gahinet 1996), built once from the characteristic matrices ``(L, M)``:

    M_D(A, X) = L ⊗ X + M ⊗ (A X) + Mᵀ ⊗ (A X)ᵀ ≺ 0,    X ≻ 0.

For a weighted combination ``Σ w_ij Υ_ij`` (see `tstoolbox.lmi.blocks.relaxations`) the LMI is
``(Σ w_ij) L ⊗ X + M ⊗ S + Mᵀ ⊗ Sᵀ ≺ 0`` with ``S = Σ w_ij (A_i X + B_i M_j)``
(synthesis, ``M_j = K_j X``) or ``S = Σ w_ij (A_i + B_i K_j) X`` (analysis with given gains).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...model.regions import Region
from ...model.validity import ValidityRegion
from ..engine.program import (
    Aff,
    KronAff,
    LMIProgram,
    ScaleLaw,
    kron,
    law_power,
    variable_law,
    with_law,
)
from .relaxations import Combination, Relaxation

__all__ = [
    "add_combination_lmis", "ellipsoid_in_polytope_lmis", "lyapunov_variable", "region_block",
    "region_law", "region_lmi"
]


def region_law(X: Any) -> ScaleLaw:
    """The law of a region-type LMI block in the Lyapunov-like variable ``X`` (derived).

    Chilali–Gahinet ``L ⊗ X + M ⊗ (A X) + Mᵀ ⊗ (A X)ᵀ`` with ``X`` of law ``(T, T, p)``
    (``X = c^p T X̃ T``): the data map as ``A = c⁻¹ T Ã T⁻¹`` and the region as ``L → c L``
    (``M_j`` with the law of ``K_j X``: ``B M_j`` as ``A X``), so every entry of the block is
    ``c^(p−1) (I_q ⊗ T) Υ̃ (I_q ⊗ T)`` — law ``(T, T, p − 1)``, the sides of ``X`` (``I_q ⊗``
    applied by size). The same for the observer's form in ``P`` (``(T⁻¹, T⁻¹, p − 1)``).

    Examples
    --------
    >>> prog = LMIProgram()
    >>> region_law(prog.symmetric("X", 2, role="state")), region_law(
    ...     prog.symmetric("Xc", 2, role="state", time=-1))
    (('T', 'T', -1), ('T', 'T', -2))
    """
    law = variable_law(X)
    left, right = law[:2]
    p = law_power(law) - 1
    return (left, right, p) if p else (left, right)


def region_block(F: Aff, X: Any) -> Aff:
    """``F``, a region-type LMI block in ``X``, marked with its law `region_law` (a
    relaxation's slack over it is declared with that law)."""
    return with_law(F, region_law(X))


def region_lmi(L: np.ndarray, M: np.ndarray, X: Aff, AX: Aff, weight: float = 1.0) -> Aff:
    """``weight · L ⊗ X + M ⊗ AX + Mᵀ ⊗ AXᵀ`` (the Chilali–Gahinet region LMI, ``≺ 0``).

    The reference formula; [`add_combination_lmis`][tstoolbox.lmi.blocks.conditions.add_combination_lmis]
    builds the same arrays for many combinations at once.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> from tstoolbox import Disk
    >>> prog = LMIProgram(); X = prog.symmetric("X", 1)
    >>> L, M = Disk(0, 0.5).characteristic_matrices()
    >>> F = region_lmi(L, M, X, 0.4 * X)          # A = 0.4: [[−0.5 X, 0.4 X], [0.4 X, −0.5 X]]
    >>> F.value(np.array([1.0]))
    array([[-0.5,  0.4],
           [ 0.4, -0.5]])
    """
    F = kron(weight * L, X) + kron(M, AX) + kron(M.T, AX.T)
    try:
        return region_block(F, X)
    except ValueError:  # X is not a plain decision variable: no law to derive
        return F


def _key(*arrays: np.ndarray) -> bytes:
    """Duplicate key: the exact float bytes of each array (with its shape; ``−0.0`` as ``0.0``).

    Only *identical* conditions are dropped as duplicates (issue 30): a key rounded to 12
    significant digits relative to each array's largest entry made ``diag(−1e13, −1, −1)`` and
    the unstable ``diag(−1e13, [[−1, 3], [3, −1]])`` "equal", and quadratic_stability certified
    a model with an eigenvalue +2.

    The reference definition; `add_combination_lmis` computes the same bytes in batches
    (`_key_parts`)."""
    parts = []
    for a in arrays:
        a = np.asarray(a, float) + 0.0
        parts.append(f"{a.shape}".encode() + a.tobytes())
    return b"".join(parts)


def _key_parts(stack: np.ndarray) -> list[bytes]:
    """`_key`'s bytes for each array of a stack."""
    a = np.asarray(stack, float) + 0.0
    shape = f"{a.shape[1:]}".encode()
    return [shape + a[c].tobytes() for c in range(a.shape[0])]


def _single_var(expr: Aff):
    if len(expr.terms) != 1 or expr.const.any():
        raise ValueError("expected a plain decision variable")
    (v, basis), = expr.terms.items()
    return v, basis


def _kron_factors(L, Mc, Ws, Aws, xv, pairs, mvars, Bs) -> list[dict]:
    """Kronecker factors of the region LMIs for the built-in IPM (see `LMI.factors`).

    The LMI is ``H + Hᵀ`` with ``H = ½W L⊗X + M⊗(S)``; column block β of ``H`` is
    ``U_β X`` (``U_β = ½W L[:, β] ⊗ I + M[:, β] ⊗ A_w``) plus ``Σ_j (M[:, β] ⊗ B_j) M_j``.
    """
    q, n = L.shape[0], Aws[0].shape[0]
    eye = np.eye(n)
    V = np.zeros((q, q * n, n))  # V_β = e_β ⊗ I (exact zeros and ones: no products needed)
    for b in range(q):
        V[b, b * n:(b + 1) * n] = eye
    Aw = np.stack(Aws)  # (C, n, n)
    # U[c, β] = ½ W_c L[:, β] ⊗ I + M[:, β] ⊗ A_w   (rows: block α, then i)
    UX = (np.einsum("c,ab,ij->cbaij", 0.5 * np.asarray(Ws), L, eye)
          + np.einsum("ab,cij->cbaij", Mc, Aw)).reshape(len(Aws), q, q * n, n)
    out: list[dict] = [{xv: (UX[c], V)} for c in range(len(Aws))]
    cols = [b for b, used in enumerate(Mc.any(axis=0).tolist()) if used]
    if pairs and cols:
        Bst = np.stack(Bs)  # (P, n, m)
        UM = np.einsum("ab,pij->pbaij", Mc[:, cols], Bst).reshape(len(Bs), len(cols), q * n, -1)
        Vc = V[cols]  # one array for every pair: the certificate sees the shared selectors
        for pidx, (c, j) in enumerate(pairs):
            out[c][mvars[j][0]] = (UM[pidx], Vc)
    return out


def _weighted_closed_loops(combos: list[Combination], A: np.ndarray, B: np.ndarray,
                           K: np.ndarray | None) -> list[tuple]:
    """``(combo, W, A_w, {})`` with ``A_w = Σ w (A_i + B_i K_j)`` (``Σ w A_i`` without ``K``)."""
    built_all: list[tuple] = []
    for combo in combos:
        W = combo.total
        Aw = np.zeros_like(A[0])
        for i, j, w in combo.weights:
            Aw = Aw + w * (A[i] if K is None else A[i] + B[i] @ K[j])
        built_all.append((combo, W, Aw, {}))
    return built_all


def _weighted_sums(combos: list[Combination], A: np.ndarray, B: np.ndarray) -> list[tuple]:
    """``(combo, W, A_w, {j: B_j})`` with ``A_w = Σ w A_i`` and ``B_j = Σ_{(i, j, w)} w B_i``.

    The sums of all combinations at once, term position by term position (a padded term
    ``0 · A_0`` adds a zero: the same sums, in the same order, as one combination at a time;
    issue 25: 528 combinations are 2,000 small numpy operations otherwise); the ``B_j`` of a
    combination in the order of ``j``.
    """
    width = max((len(c.weights) for c in combos), default=0)
    js: list[list[int]] = []
    totals = []
    rows: list[list[tuple[int, float, int]]] = []  # (i, w, row of (combo, j) in the B_j stack)
    n_slots = 0
    for combo in combos:
        totals.append(combo.total)
        order = sorted({j for _, j, _ in combo.weights})
        js.append(order)
        rows.append([(i, w, n_slots + order.index(j)) for i, j, w in combo.weights])
        n_slots += len(order)
    for row in rows:  # padding: 0 · A_0 into a spare row of the B_j stack
        row.extend([(0, 0.0, n_slots)] * (width - len(row)))
    C = len(combos)
    # one table (i, w, slot) per term, as floats (the small ints exactly)
    tab = np.array(rows, dtype=float).reshape(C, width, 3)
    ii = tab[:, :, 0].astype(int)
    ww = tab[:, :, 1]
    slot = tab[:, :, 2].astype(int)
    Aw = np.zeros((C, *A.shape[1:]))
    Bs = np.zeros((n_slots + 1, *B.shape[1:]))
    for t in range(width):
        Aw = Aw + ww[:, t, None, None] * A[ii[:, t]]
        sl = slot[:, t]
        Bs[sl] = Bs[sl] + ww[:, t, None, None] * B[ii[:, t]]
    Bs[n_slots] = 0.0
    out = []
    pos = 0
    for c, combo in enumerate(combos):
        out.append((combo, totals[c], Aw[c], {j: Bs[pos + k] for k, j in enumerate(js[c])}))
        pos += len(js[c])
    return out


def add_combination_lmis(
    prog: LMIProgram,
    region: Region,
    X: Aff,
    combos: list[Combination],
    A: np.ndarray,
    B: np.ndarray,
    *,
    K: np.ndarray | None = None,
    Ms: list[Aff] | None = None,
    relaxation: Relaxation | None = None,
    region_scale: float = 1.0,
    tag: str = "",
) -> int:
    """Add one strict LMI per (combination, region part); return how many duplicates were dropped.

    Give ``K`` (r, m, n) for analysis with fixed gains (``S = Σ w (A_i + B_i K_j) X``) or ``Ms``
    (list of r m×n decision matrices) for synthesis (``S = Σ w (A_i X + B_i M_j)``); with
    neither, ``S = Σ w A_i X`` (open loop). Each LMI is kept in factored form
    (`tstoolbox.lmi.engine.program.KronAff`: ``H + Hᵀ`` with ``H = ½W L⊗X + M⊗S``, the
    factors of all combinations built at once), never as dense coefficient arrays. With ``relaxation`` the built matrices of
    each region part are handed to ``relaxation.add_lmis`` (which may declare its own slack
    variables, e.g. Liu–Zhang); duplicates are then kept unless ``relaxation.dedup``.
    ``region_scale`` (a time-scaled problem's ``d.region_scale``, ``c``) builds the LMIs of the
    region ``{c s : s ∈ region}`` (``L → c L``); the labels keep the region's own name.
    A relaxation's slack blocks take the law of these blocks, derived from the law of ``X``
    (`region_law`: ``("T", "T", -1)`` for ``X = T X̃ T``; the theorem writes none).
    ``tag`` is appended to the relaxation's tag (its slack names), for a builder that
    calls this several times with one relaxation (robust PDC: once per unscheduled vertex).
    """
    if relaxation is None and combos and combos[0].owner is not None:
        relaxation = combos[0].owner  # a relaxation with its own variables (Liu–Zhang)
    dedup = relaxation is None or relaxation.dedup
    seen: set[bytes] = set()
    dropped = 0
    keep: list[tuple[Combination, float, np.ndarray, dict[int, np.ndarray]]] = []
    built_all: list[tuple] = (_weighted_sums(combos, A, B) if Ms is not None
                 else _weighted_closed_loops(combos, A, B, K))
    if not dedup:  # every combination is kept: no duplicate keys to compute
        keep = built_all
    else:
        # the duplicate keys of `_key`, rounded in batches: (W, A_w, then (j, B_j) by j)
        kw = _key_parts(np.array([[c[1]] for c in built_all])) if built_all else []
        ka = _key_parts(np.stack([c[2] for c in built_all])) if built_all else []
        bl = [(j, c[3][j]) for c in built_all for j in sorted(c[3])]
        kj = _key_parts(np.array([[float(j)] for j, _ in bl])) if bl else []
        kb = _key_parts(np.stack([b for _, b in bl])) if bl else []
        pos = 0
        for c, item in enumerate(built_all):
            nb = len(item[3])
            key = kw[c] + ka[c] + b"".join(kj[pos + t] + kb[pos + t] for t in range(nb))
            pos += nb
            if key in seen:
                dropped += 1
                continue
            seen.add(key)
            keep.append(item)
    if not keep:
        return dropped
    xv, _ = _single_var(X)
    slack = region_law(X)
    mvars = [_single_var(Mj) for Mj in Ms] if Ms is not None else []
    pairs = [(c, j) for c, k in enumerate(keep) for j in sorted(k[3])]
    for part, L, Mc in ((p, *p.characteristic_matrices()) for p in region.parts):
        if region_scale != 1.0:
            L = region_scale * L
        # factored LMIs (KronAff): no dense (size² × #variables) coefficient arrays are built
        # here; back ends other than the built-in IPM build them on demand, LMI by LMI
        factors_of = _kron_factors(L, Mc, [k[1] for k in keep], [k[2] for k in keep], xv,
                                   pairs, mvars, [keep[c][3][j] for c, j in pairs])
        zero = np.zeros((L.shape[0] * A.shape[1],) * 2)
        built: list[tuple[Combination, Aff]] = [
            (combo, KronAff(zero, factors_of[c])) for c, (combo, _, _, _) in enumerate(keep)]
        if relaxation is not None:
            relaxation.add_lmis(prog, built, tag=f"region {part!r}{tag}",
                                formula=f"  with Υ_ij = L⊗X + M⊗(G_ij X) + Mᵀ⊗(·)ᵀ for {part!r}",
                                scale=slack)
            continue
        name = repr(part)
        for combo, F in built:
            prog.add(
                f"region {name} {combo.label}",
                F,
                "strict",
                f"{combo.formula}  with Υ_ij = L⊗X + M⊗(G_ij X) + Mᵀ⊗(G_ij X)ᵀ for {name}",
                symmetric=True,
            )
    return dropped


def lyapunov_variable(prog: LMIProgram, n: int) -> Aff:
    """The common ``X ≻ 0`` with the normalization ``X ⪯ I`` (homogeneous conditions)."""
    X = prog.symmetric("X", n, role="state")
    prog.add("X > 0", -X, "strict", "X ≻ 0")
    prog.add("normalization X <= I", X - np.eye(n), "normalization", "X ⪯ I")
    prog.initial["X"] = 0.5 * np.eye(n)
    return X


def ellipsoid_in_polytope_lmis(prog: LMIProgram, X: Any, validity: ValidityRegion,
                               level: float = 1.0, H: np.ndarray | None = None) -> None:
    """Add ``h_kᵀ X h_k ≤ b_k² / level`` (``{xᵀ X⁻¹ x ≤ level} ⊂ {H x ≤ b}``), non-strict.

    ``H`` replaces ``validity.H`` — the normals in state-scaled coordinates (``H T``, data role
    ``"C"``), when ``X`` is the scaled ``X̃ = T⁻¹ X T⁻¹``: ``h_kᵀ X h_k = (T h_k)ᵀ X̃ (T h_k)``.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import ValidityRegion
    >>> prog = LMIProgram(); X = prog.symmetric("X", 2)
    >>> ellipsoid_in_polytope_lmis(prog, X, ValidityRegion.box([(-1, 1), (-2, 2)]))
    >>> len(prog.lmis), prog.lmis[0].expr.value(np.array([1.0, 0.0, 4.0]))  # X = diag(1, 4)
    (4, array([[0.]]))
    """
    normals = validity.H if H is None else np.asarray(H, dtype=float)
    for k, (h, b) in enumerate(zip(normals, validity.b, strict=True)):
        F = h[None, :] @ X @ h[:, None] - (b**2 / level) * np.ones((1, 1))
        prog.add(f"ellipsoid in face {k}", F, "nonstrict", "h_kᵀ X h_k ≤ b_k²")
