"""Shared plumbing of the catalog theorems (H∞, observers, decay, domains). Internal.

* [add_relaxed][tstoolbox.lmi._combine.add_relaxed]: one LMI ``Σ w_ij Υ_ij ≺ 0`` per relaxation
  combination, for any ``Υ_ij`` given as a function of ``(i, j)`` returning an affine
  expression — the same weighted combinations as
  [add_combination_lmis][tstoolbox.lmi.conditions.add_combination_lmis] uses for regions, but for
  blocks that are not region LMIs (the bounded real lemma, observer error dynamics).
* [combos_for][tstoolbox.lmi._combine.combos_for]: the combinations, with the pairs that are
  implied by the diagonal ones dropped (``Υ_ij + Υ_ji = Υ_ii + Υ_jj`` whenever the
  cross-indexed data agree).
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
    "as_vertex_stack",
    "bracket_status",
    "canonical_inputs",
    "combos_for",
    "default_bound",
    "default_bound_value",
    "infeasible_reason",
    "norm_bound",
    "recheck",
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


def _equal(a: np.ndarray) -> np.ndarray:
    """(r, r) bool: stacks a_i and a_j identical (only then is a dropped pair proved implied)."""
    d = a[:, None] == a[None, :]
    return np.all(d.reshape(*d.shape[:2], -1), axis=2)


def combos_for(relax: Relaxation, r: int, cross: Sequence[np.ndarray]) -> tuple[
        list[Combination], str]:
    """Combinations of ``relax`` for ``r`` vertices and the conditions' name.

    ``cross`` are the vertex stacks that multiply the *second* index's decision matrix in
    ``Υ_ij`` (``B_i`` and ``Dzu_i`` for ``M_j``): when they are all equal at ``i`` and ``j``,
    ``Υ_ij + Υ_ji = Υ_ii + Υ_jj`` and the pair is implied. When they are equal at every vertex
    the double sum is a single sum and only the r diagonal conditions remain ("diagonal").
    """
    eq = np.ones((r, r), dtype=bool)
    for c in cross:
        eq &= _equal(np.asarray(c))
    if bool(eq.all()):
        return diagonal(r), "diagonal"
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


def validity_note(model: TSModel) -> str:
    """Where a certificate on ``model`` holds, in words."""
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
