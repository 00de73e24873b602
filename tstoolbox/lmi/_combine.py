"""Shared plumbing of the catalog theorems (H∞, observers, decay, domains). Internal.

* [add_relaxed][tstoolbox.lmi._combine.add_relaxed]: one LMI ``Σ w_ij Υ_ij ≺ 0`` per relaxation
  combination, for any ``Υ_ij`` given as a function of ``(i, j)`` returning an affine
  expression — the same weighted combinations as
  [add_combination_lmis][tstoolbox.lmi.conditions.add_combination_lmis] uses for regions, but for
  blocks that are not region LMIs (the bounded real lemma, observer error dynamics).
* [implied_pairs][tstoolbox.lmi._combine.implied_pairs]: the one exact rule deciding which pairs
  are implied by the diagonal ones (``Υ_ij + Υ_ji = Υ_ii + Υ_jj``), used by every front end
  (synthesis, analysis, H∞, observers, domains, decay, LQR-then-verify).
* [combos_for][tstoolbox.lmi._combine.combos_for]: the combinations, with those pairs offered
  to the relaxation as implied.
* [recheck][tstoolbox.lmi._combine.recheck]: a certificate's LMIs rebuilt at a tightened scalar
  (γ, α, ρ) from the *same* decision matrices, checked with the margin rule.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._validation import as_positive_scalar
from ..errors import InvalidInputError
from ..tsmodel import TSModel
from .certificate import Certificate, check_program
from .problem import StateData
from .program import Aff, LMIProgram, ScaleLaw, bmat
from .relaxations import Combination, Relaxation, diagonal
from .scaling import choose_unit_scaling

__all__ = [
    "add_relaxed",
    "all_identical",
    "as_vertex_stack",
    "bracket_status",
    "canonical_inputs",
    "combos_for",
    "default_bound",
    "default_bound_value",
    "implied_pairs",
    "infeasible_reason",
    "norm_bound",
    "recheck",
    "region_note",
    "solved_program",
    "validity_note",
]


def norm_bound(M: Aff, bound: float, s: np.ndarray, R: np.ndarray) -> Aff:
    """``[[b I, G M̃], [(G M̃)ᵀ, b R]] ⪰ 0`` (``G = diag(s)``; ``R = I``: ``‖G M̃‖₂ ≤ b``) in the
    congruent, balanced form ``[[μ b G⁻², M̃], [M̃ᵀ, (b/μ) R]]`` (congruence by
    ``diag(√μ G⁻¹, I/√μ)``, ``μ`` the geometric mean of ``s`` times the square root of that of
    ``diag R``); with ``G = I``, ``R = I`` exactly the plain form. With ``s`` the input scaling of the solve (``M = S M̃``) it bounds the original
    ``M``; ``R`` a role-``"X"`` matrix (``R = I`` in the original states: ``T⁻²``) keeps it
    congruent under a state scaling.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.lmi.program import LMIProgram
    >>> prog = LMIProgram(); M = prog.full("M", 1, 1)
    >>> norm_bound(M, 2.0, np.array([10.0]), np.eye(1)).value(np.array([0.1]))
    array([[0.2, 0.1],
           [0.1, 0.2]])
    """
    mu = float(np.exp(np.mean(np.log(s)))) if s.size else 1.0
    # balance the state side as well: with R = T⁻² (x = T x̃, T of any magnitude — an x0 set
    # of size 10⁶ is solved in states of that size) the plain form spans the decades of T²
    dg = np.diag(np.asarray(R, dtype=float))
    if dg.size and np.all(dg > 0) and np.all(np.isfinite(dg)):
        mu *= float(np.exp(0.5 * np.mean(np.log(dg))))
    return bmat([[np.diag(mu * bound / s**2), M], [M.T, (bound / mu) * R]])


#: The default bound on a gain-side decision matrix is this many times its natural size.
BOUND_FACTOR = 1e3


def default_bound_value(A: np.ndarray, G: np.ndarray, *, unit: float = 1.0,
                        x_scale: float = 1.0) -> float:
    """The one default well-posedness bound of the toolbox: ``10³ · max(unit, ‖A‖/‖G‖) · x̄``.

    ``A`` (r, n, n) are the vertex matrices, ``G`` the vertex stacks multiplying the bounded
    decision matrix (``B S₀`` for ``M_j = K_j X`` in canonical input units ``S₀``; ``Cᵀ`` for an
    observer's ``N_i = P L_i``), ``‖·‖`` the largest spectral norm over the vertices.
    ``‖A‖/‖G‖`` is the size of a gain that moves the poles by ``‖A‖``, ``unit`` the canonical
    unit of a gain (1 in canonical input units; ``1/c₀`` for a rate in canonical time units
    ``c₀``) and ``x_scale`` the size of the Lyapunov-type matrix the gain multiplies — 1 under
    the normalization ``X ⪯ I`` of a homogeneous problem, the bound ``x̄`` of ``X ⪯ x̄ I``
    otherwise (``x̄ ∝ |x0|²`` for an x0 set) — so that ``K = M X⁻¹`` has the same room in every
    case, and the bound scales as ``X`` does when the problem does (``x0 → c x0``:
    ``X, M → c² X, c² M``).

    The bound is no part of any theorem: the front ends add it as a ``"normalization"`` LMI
    (reported, not required by "feasible", and its dual is never part of a Farkas proof — see
    ``tstoolbox.lmi.certificate.DualCheck``). A bound the *user* gives is part of the problem
    as stated: a checked non-strict LMI, and an "infeasible" that uses it names it.

    Examples
    --------
    >>> import numpy as np
    >>> default_bound_value(np.array([[[2.0]]]), np.array([[[0.5]]]), x_scale=10.0)
    40000.0
    """
    a = float(np.linalg.norm(A, 2, axis=(1, 2)).max()) if np.size(A) else 0.0
    g = max(float(np.linalg.norm(G, 2, axis=(1, 2)).max()) if np.size(G) else 0.0, 1e-300)
    ratio = a / g
    value = BOUND_FACTOR * max(float(unit), ratio) * float(x_scale)
    if not (np.isfinite(value) and value > 0):
        raise InvalidInputError(
            f"no default bound on the gain-side decision matrices: the data give "
            f"‖A‖ = {a:g}, ‖G‖ = {g:g}, unit = {unit!r}, x_scale = {x_scale!r} (expected finite, "
            "positive); pass the bound explicitly.")
    return value


def default_bound(model: TSModel, bound: Any, name: str,
                  x_scale: float = 1.0) -> tuple[float, np.ndarray]:
    """``(b̄, w)``: the bound on ``‖diag(w) M‖₂`` of an input-side decision matrix ``M``.

    Given (``bound`` not None): ``b̄ = bound`` on ``‖M‖₂`` (``w = 1``). Default: in the model's
    canonical input units ``S₀`` ([choose_unit_scaling][tstoolbox.lmi.scaling.choose_unit_scaling],
    ``S₀ = I`` for data of ordinary size), ``‖S₀⁻¹ M‖₂ ≤ 10³ · max(1, ‖A‖/‖B S₀‖) · x_scale``
    (`default_bound_value`), so that ``B × 10^k`` (``M × 10^−k``) gives the same bound;
    ``‖A‖/‖B‖`` does not change with time units. ``x_scale``: the bound of ``X`` the gain
    multiplies (1 under ``X ⪯ I``).
    """
    if bound is not None:
        return as_positive_scalar(bound, name), np.ones(model.n_inputs)
    unit = choose_unit_scaling(StateData(model), inputs=True, time=False)
    s0 = np.ones(model.n_inputs) if unit is None or unit.inputs is None else unit.inputs
    return default_bound_value(model.A, model.B * s0, x_scale=x_scale), 1.0 / s0


def canonical_inputs(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Canonical input units ``s₀`` (powers of ten) of vertex data ``A`` (r, n, n), ``B``
    (r, n, m): ``s₀_l = 10^(−k_l)``, ``k_l = round(log10(max_i ‖B_i e_l‖ / max_i ‖A_i‖₂))``.

    Unlike the units of a solve ([choose_unit_scaling][tstoolbox.lmi.scaling.choose_unit_scaling],
    which leaves data within `DECADES` of unit size alone) there is no threshold, so ``B × 10^k``
    gives exactly ``s₀ × 10^−k`` for every ``k``: a default bound stated on ``S₀⁻¹ M`` is the
    same constraint in every input unit (``M × 10^−k``).

    Examples
    --------
    >>> import numpy as np
    >>> canonical_inputs(np.eye(2)[None], np.array([[[1e10, 1.0], [0.0, 20.0]]])).tolist()
    [1e-10, 0.1]
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    m = B.shape[-1]
    a = float(np.linalg.norm(A, 2, axis=(1, 2)).max()) if A.size else 0.0
    b = np.linalg.norm(B, axis=1).max(axis=0) if m else np.zeros(0)
    if m == 0 or not (a > 0 and np.isfinite(a)):
        return np.ones(m)
    ok = (b > 0) & np.isfinite(b)
    k = np.zeros(m)
    k[ok] = np.round(np.log10(b[ok] / a))
    return 10.0 ** -k


def as_vertex_stack(value: Any, name: str, r: int, rows: int | None, cols: int | None,
                    *, default_zero: tuple[int, int] | None = None) -> np.ndarray:
    """``value`` as an (r, rows, cols) stack: a 2-D matrix is shared by every vertex.

    ``rows``/``cols`` None means any size. ``None`` gives zeros of ``default_zero`` when set.
    """
    from .._validation import as_finite_array

    if value is None:
        if default_zero is None:
            raise InvalidInputError(f"{name} is required.")
        return np.zeros((r, *default_zero))
    a = as_finite_array(value, name, ndim=(2, 3))
    if a.ndim == 2:
        a = np.broadcast_to(a, (r, *a.shape))
    if a.shape[0] != r or (rows is not None and a.shape[1] != rows) or (
            cols is not None and a.shape[2] != cols):
        dims = ["*" if w is None else str(w) for w in (rows, cols)]
        raise InvalidInputError(
            f"{name} must have shape ({dims[0]}, {dims[1]}) (common to all vertices) or "
            f"({r}, {dims[0]}, {dims[1]}) (one per vertex); received shape {np.shape(value)}."
        )
    return np.array(a, dtype=float)


def _identical(S: np.ndarray) -> np.ndarray:
    """(r, r) bool: ``S_i == S_j`` entry by entry (exact float equality)."""
    d = S[:, None] == S[None, :]
    return np.all(d.reshape(*d.shape[:2], -1), axis=2)


def _product_zero(S: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(r, r) bool: ``(S_i − S_j)(K_i − K_j) = 0`` *exactly* (real arithmetic on the floats).

    Decided without any tolerance: an entry with no index ``m`` where both ``S_i − S_j`` and
    ``K_i − K_j`` are nonzero is zero; an entry whose float value exceeds a rigorous bound on
    its rounding error (``2(m + 3) eps Σ|·||·|`` plus an underflow allowance) is nonzero;
    every other entry (possible cancellation, underflow, overflow) is computed with
    ``fractions.Fraction`` from the float data — exact.
    """
    from fractions import Fraction

    r, m = S.shape[0], S.shape[2]
    nzS = S[:, None] != S[None, :]  # (r, r, p, m): the exact nonzero pattern of S_i − S_j
    nzK = K[:, None] != K[None, :]  # (r, r, m, n)
    live = np.einsum("ijpm,ijmn->ijpn", nzS.astype(np.int64), nzK.astype(np.int64)) > 0
    with np.errstate(all="ignore"):
        DS, DK = S[:, None] - S[None, :], K[:, None] - K[None, :]
        val = np.einsum("ijpm,ijmn->ijpn", DS, DK)
        mag = np.einsum("ijpm,ijmn->ijpn", np.abs(DS), np.abs(DK))
        sure = np.abs(val) > 2.0 * (m + 3) * np.finfo(float).eps * mag + 1e-300
    zero = ~live
    for i, j, p, n in zip(*np.nonzero(live & ~sure), strict=True):
        exact = sum((Fraction(S[i, p, k]) - Fraction(S[j, p, k]))
                    * (Fraction(K[i, k, n]) - Fraction(K[j, k, n])) for k in range(m))
        zero[i, j, p, n] = exact == 0
    return np.all(zero.reshape(r, r, -1), axis=2)


def implied_pairs(cross: Sequence[np.ndarray], K: np.ndarray | None = None) -> np.ndarray:
    """(r, r) bool: the pairs ``(i, j)`` whose condition is implied by the diagonal ones.

    The one rule of every front end (issue 30): ``Υ_ij`` is affine in the closed-loop data of
    the pair, and the data indexed by both ``i`` and ``j`` are products ``S_i N_j`` of a vertex
    stack ``S`` in ``cross`` (``B`` for ``G_ij = A_i + B_i K_j``; ``B`` *and* ``Dzu`` for the
    bounded real lemma's ``Cz_i + Dzu_i K_j``; ``C`` for an observer's ``N_i C_j``, …) and the
    second index's matrix ``N_j``. Then

        Υ_ij + Υ_ji − Υ_ii − Υ_jj = terms in (S_i − S_j)(N_j − N_i), one per stack,

    so the pair is implied — ``Υ_ij + Υ_ji = Υ_ii + Υ_jj``, its omission provably harmless —
    exactly when each of these products vanishes:

    * ``K`` None (``N_j`` a decision matrix, synthesis): iff ``S_i = S_j`` for *every* stack;
    * ``K`` given (fixed gains, analysis): iff ``(S_i − S_j)(K_i − K_j) = 0`` for every stack.

    Both are decided **exactly** on the floats (no tolerance, relative or absolute: a
    tolerance once dropped the pairs of ``B = ±1e-13``, ``K = ∓2e13`` and gave a false H∞
    certificate, issue 30; differences of ``1e-13`` relative can matter against gains of
    ``1e13``). The diagonal is always True.

    Examples
    --------
    >>> import numpy as np
    >>> B = np.array([[[1.0]], [[1.0]], [[1.0 + 2**-52]]])
    >>> implied_pairs([B]).astype(int).tolist()
    [[1, 1, 0], [1, 1, 0], [0, 0, 1]]
    >>> K = np.array([[[3.0]], [[5.0]], [[3.0]]])
    >>> implied_pairs([B], K).astype(int).tolist()        # K_0 = K_2: (B_0 − B_2)·0 = 0
    [[1, 1, 1], [1, 1, 0], [1, 0, 1]]
    """
    stacks = [np.asarray(c, dtype=float) for c in cross]
    if not stacks:
        raise ValueError("implied_pairs needs at least one cross-data stack")
    r = stacks[0].shape[0]
    eq = np.ones((r, r), dtype=bool)
    for S in stacks:  # every stack: H∞'s Dzu as well as B
        if S.shape[0] != r:
            raise ValueError(f"cross-data stacks must all have {r} vertices; got {S.shape}")
        if K is None:
            eq &= _identical(S)
        else:
            eq &= _product_zero(S, np.asarray(K, dtype=float))
    return eq


def all_identical(cross: Sequence[np.ndarray]) -> bool:
    """True when every stack in ``cross`` is the same at every vertex (exactly): the double
    sum is then a single sum and the r diagonal conditions are the whole condition."""
    return bool(implied_pairs(cross).all())


def combos_for(relax: Relaxation, r: int, cross: Sequence[np.ndarray],
               K: np.ndarray | None = None) -> tuple[list[Combination], str]:
    """Combinations of ``relax`` for ``r`` vertices and the conditions' name.

    ``cross`` are the vertex stacks that multiply the *second* index's matrix in ``Υ_ij``
    (``B_i`` and ``Dzu_i`` for ``M_j``); ``K`` the fixed gains of an analysis (None in a
    synthesis). The pairs of [implied_pairs][tstoolbox.lmi._combine.implied_pairs] are
    offered to ``relax`` as implied. When the stacks are identical at every vertex the double
    sum is a single sum and only the r diagonal conditions remain ("diagonal").
    """
    stacks = [np.asarray(c, dtype=float) for c in cross]
    if all_identical(stacks):
        return diagonal(r), "diagonal"
    eq = implied_pairs(stacks, K)
    combos = relax.combinations(r, lambda i, j: bool(eq[i, j]))
    return combos, relax.name


def add_relaxed(
    prog: LMIProgram,
    name: str,
    combos: Sequence[Combination],
    upsilon: Callable[[int, int], Aff],
    formula: str,
    scale: ScaleLaw | None = None,
) -> None:
    """Add ``Σ_(i,j,w) w · Υ_ij ≺ 0`` (strict) for every combination.

    ``Υ_ij`` must be affine in the closed-loop data of the pair ``(i, j)`` and *contain* its
    constant blocks (e.g. ``−γ I``): summing with the weights gives ``(Σ w) · const``, which is
    what ``Σ_ij h_i h_j = 1`` gives in the blended inequality.

    ``scale`` is the law of the ``Υ_ij`` blocks under the state scaling
    (``Υ = left · Υ̃ · right``, ``tstoolbox.lmi.program.ScaleLaw``); a relaxation with
    slack variables of its own (Liu–Zhang) declares them with it, and is refused without it
    (its slack would not map back from a scaled solve).
    """
    cache: dict[tuple[int, int], Aff] = {}
    owner = combos[0].owner if combos else None  # a relaxation with its own LMIs (Liu–Zhang)
    if owner is not None and scale is None:
        raise InvalidInputError(
            f"relaxation={owner.name!r} is not available in this front end (its slack "
            "variables need the scaling law of these LMI blocks, which the front end does not "
            "declare); use 'tanaka-wang', 'tuan' or 'polya' here.")
    built: list[tuple[Combination, Aff]] = []
    for c in combos:
        F: Aff | None = None
        for i, j, w in c.weights:
            if (i, j) not in cache:
                cache[(i, j)] = upsilon(i, j)
            term = cache[(i, j)] * w
            F = term if F is None else F + term
        assert F is not None
        if owner is None:
            prog.add(f"{name} {c.label}", F, "strict", f"{c.formula}  with {formula}")
        else:
            built.append((c, F))
    if owner is not None:
        assert scale is not None
        owner.add_lmis(prog, built, tag=name, formula=f"  with {formula}", scale=scale)


def recheck(cert: Certificate, prog: LMIProgram, values: dict[str, np.ndarray],
            margin: float, description: str, original: bool = True,
            solved: tuple[LMIProgram, dict[str, np.ndarray]] | None = None) -> Certificate | None:
    """The certificate with its LMIs rebuilt in ``prog`` (the problem at a tightened scalar)
    from ``values`` (the same decision matrices), or None when they fail the margin rule.

    Both checks are redone: the plain one and (``original=True``, when the certificate had
    one) the Jacobi-equilibrated one of the final check (see
    [check_program][tstoolbox.lmi.certificate.check_program]). ``solved`` — the tightened
    problem built in the coordinates of the certificate's solve and the values mapped there
    (`solved_program`) — makes the plain check the one of the solve, as for the certificate's
    own ``lmis``: in original coordinates the relative margin of a badly scaled problem (a
    time-scaled bounded real lemma is ``c E⁻¹ Υ̃ E⁻¹``, ``E = diag(c I, I, I)``) is not the
    solve's, and a tightening that holds would be refused.
    """
    try:
        y = prog.vector(values)
        ps, ys = (prog, y) if solved is None else (solved[0], solved[0].vector(solved[1]))
    except (KeyError, ValueError):
        return None
    checks, m = check_program(ps, ys, margin)
    if not all(c.satisfied for c in checks):
        return None
    if not original:
        return dataclasses.replace(cert, lmis=checks, margin=m, description=description)
    ochecks, om = check_program(prog, y, margin, equilibrate=True)
    if not all(c.satisfied for c in ochecks):
        return None
    return dataclasses.replace(cert, lmis=checks, margin=m, original_lmis=ochecks,
                               original_margin=om, description=description)


def solved_program(problem: Any, scaling: Any, values: dict[str, np.ndarray]) -> tuple[
        LMIProgram, dict[str, np.ndarray]] | None:
    """``problem`` built in the coordinates of ``scaling`` (a pipeline ``Solution.scaling``)
    and ``values`` (original coordinates) mapped there; None for an unscaled solve."""
    if scaling is None:
        return None
    prog = LMIProgram(t_cap=1.0)
    problem.build(prog, scaling.apply(problem.data()))
    return prog, scaling.forward(values, prog)


def validity_note(model: TSModel, relaxation: Any = None) -> str:
    """Where a certificate on ``model`` holds, in words.

    ``relaxation`` (a Relaxation, or the combinations a problem was built from) adds what its
    conditions assume about the memberships (e.g. the firing structure of
    [TanakaIkedaWang][tstoolbox.lmi.relaxations.TanakaIkedaWang]).
    """
    owner = relaxation
    if isinstance(relaxation, (list, tuple)):
        owner = relaxation[0].owner if relaxation and relaxation[0].owner is not None else None
    extra = owner.assumption(model.n_vertices) if isinstance(owner, Relaxation) else None
    base = _validity_note(model)
    return base if extra is None else f"{base} {extra}"


def _validity_note(model: TSModel) -> str:
    v = getattr(model, "validity", None)
    if v is not None:
        return (f"The certificate holds while the state stays in the model's validity region "
                f"{v!r} (where the premises are in their bounds and the TS model is exact).")
    if model.premises:
        names = ", ".join(f"{p.name} ∈ [{p.lo:g}, {p.hi:g}]" for p in model.premises)
        return (f"The certificate holds while the premises stay in their bounds ({names}); the "
                "model has no validity region (TSModel(validity=...)), so the corresponding "
                "state region is not known here.")
    return ("The certificate holds for every membership function (the model has no premises "
            "and no validity region: it is a polytopic model without a state region).")


def region_note(region: Any, discrete: bool) -> str:
    """What a feasible region certificate does *not* say, in words ("" when nothing to add).

    A region LMI with a common matrix places the eigenvalues of every *frozen* loop (constant
    memberships); a time-varying membership has no eigenvalues. Only a region inside the
    stability region of the model's time domain certifies stability, and only the decay part of
    a region (``HalfPlane(α ≥ 0)`` in continuous time, ``Disk(0, ρ ≤ 1)`` in discrete time) is a
    rate along every trajectory; the rest of its shape (sector, strip, disk off the origin)
    concerns the frozen loops. docs/verdicts.md, "What a certificate does not say".

    Examples
    --------
    >>> from tstoolbox import ConicSector, Disk, HalfPlane
    >>> region_note(HalfPlane(1.0), False)
    ''
    >>> print(region_note(HalfPlane(1.0) & ConicSector(0.5), False))  # doctest: +ELLIPSIS
    ConicSector(theta=0.5) places the eigenvalues of every frozen loop (constant memberships); ...
    >>> print(region_note(Disk(-0.3, 0.5), False))  # doctest: +ELLIPSIS
    Disk(center=-0.3, radius=0.5) is not inside the stability region ... no stability is certified.
    """
    from ..regions import Disk, HalfPlane, Region

    if not isinstance(region, Region):
        return ""
    kind = "discrete" if discrete else "continuous"
    if not region.within_stability_region(discrete):
        return (f"{region!r} is not inside the stability region of this {kind}-time model: the "
                "certificate places the eigenvalues of every frozen loop (constant memberships) "
                "in it, and no stability is certified.")

    def decay_part(p: Region) -> bool:
        if discrete:
            return isinstance(p, Disk) and p.center == 0.0 and p.radius <= 1.0
        return isinstance(p, HalfPlane) and p.alpha >= 0.0

    shape = [p for p in region.parts if not decay_part(p)]
    if not shape:
        return ""
    return (f"{' & '.join(repr(p) for p in shape)} places the eigenvalues of every frozen loop "
            "(constant memberships); a time-varying membership has no eigenvalues, and for it "
            "the certificate is the region LMI with the common matrix (docs/verdicts.md).")


def bracket_status(cert: Certificate) -> str:
    """The verdict as a bisection may use it: "infeasible" only with a passed Farkas check
    (`DualCheck`), whose bound holds for every point and every scaling — so a step never moves
    the *proved* end of a bracket on a solver's bare word."""
    if cert.status == "infeasible" and (cert.dual is None or not cert.dual.passed):
        return "inaccurate"
    return cert.status


def infeasible_reason(problem: Any) -> str:
    """Why the end of a bracket moved by "infeasible" steps holds, naming the bounds the user
    gave (``problem.user_bounds``: a given ``m_bound``, ``max_gain``) — those proofs may rest on
    them. Default bounds are never named: they are "normalization" LMIs, whose duals no Farkas
    proof uses, so the end holds for the problem without them."""
    names = list(dict.fromkeys((getattr(problem, "user_bounds", None) or {}).values()))
    base = "checked Farkas certificates (infeasible solves)"
    return base if not names else f"{base}, within {'; '.join(names)}"
