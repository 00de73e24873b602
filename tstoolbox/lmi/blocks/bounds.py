"""Bounds on decision variables: the norm-bound LMI, the one default-bound rule and the
names of the bounds a user gave (moved out of ``_combine`` and ``synthesis``, issue 21).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._validation import as_finite_array, as_positive_scalar
from ...errors import InvalidInputError
from ...model.tsmodel import TSModel
from ...model.validity import ValidityRegion, as_validity, check_premise_bounds
from ..engine.optimize import Objective
from ..engine.problem import StateData
from ..engine.program import Aff, KronAff, bmat, symmetrized
from ..engine.scaling import choose_unit_scaling

__all__ = [
    "BOUND_FACTOR",
    "canonical_inputs",
    "check_x0",
    "default_bound",
    "default_bound_value",
    "domain_region",
    "domain_shape",
    "input_bound_lmi",
    "norm_bound",
    "norm_bound_lmis",
    "shape_objective",
    "shape_units",
    "solved_default_bound",
    "solved_x_bound",
    "user_bounds",
    "x0_size"
]


#: Largest relative asymmetry ``max|S − Sᵀ| / max|S|`` of an x0 matrix that is read as
#: rounding (and symmetrized); more is refused. Relative, so it judges S and 1e±10·S alike.
X0_SYMMETRY_RTOL = 1e-9


def check_x0(x0: Any, n: int) -> Any:
    """The initial-state data ``x0`` of a synthesis, checked: ``None``, a ball radius (float
    > 0, returned as a float), a nonzero point ``(n,)`` or an ellipsoid matrix ``(n, n)``
    (symmetric to rounding — relative asymmetry ≤ `X0_SYMMETRY_RTOL`, returned symmetrized —
    and positive definite). One rule for every front end that takes ``x0``.

    Examples
    --------
    >>> check_x0(0.5, 2), check_x0([1.0, 0.0], 2).tolist(), check_x0(1e-12 * np.eye(2), 2)[0, 0]
    (0.5, [1.0, 0.0], np.float64(1e-12))
    """
    if x0 is None:
        return None
    if np.isscalar(x0):
        return as_positive_scalar(x0, "x0")
    arr = as_finite_array(x0, "x0")
    if arr.shape == (n,):
        if not np.any(arr):
            raise InvalidInputError(
                f"x0 as a point must be nonzero (the origin lies in every ellipsoid: it bounds "
                f"nothing); received the zero vector of {n} states — give x0=None.")
        return arr
    if arr.shape == (n, n):
        size = float(np.max(np.abs(arr)))
        asym = float(np.max(np.abs(arr - arr.T)))
        if asym > X0_SYMMETRY_RTOL * size:
            raise InvalidInputError(
                f"x0 as an ({n}, {n}) matrix must be symmetric; received max|x0 − x0ᵀ| = {asym:.3g}"
                f" against max|x0| = {size:.3g} (relative {asym / size:.3g} > "
                f"{X0_SYMMETRY_RTOL:g}) — if that is rounding, give x0=0.5 * (x0 + x0.T).")
        sym = 0.5 * (arr + arr.T)
        lam = np.linalg.eigvalsh(sym)
        if not lam[0] > 0:
            raise InvalidInputError(
                f"x0 as an ({n}, {n}) matrix must be positive definite (an ellipsoid of initial "
                f"states); received smallest eigenvalue {lam[0]:.3g}.")
        return sym
    raise InvalidInputError(
        f"x0 must be a float (ball radius), a nonzero ({n},) vector or an ({n}, {n}) symmetric "
        f"positive definite matrix; received shape {arr.shape}.")


def user_bounds(r: int, max_gain: Any, m_bound: Any) -> dict[str, str]:
    """The bounds a user gave to [pdc_synthesis][tstoolbox.pdc_synthesis], by the name of the
    LMIs that state them (``max_gain``: ``X ⪰ I`` and ``‖M_i‖₂ ≤ k̄``; else a given
    ``m_bound``). An "infeasible" whose Farkas proof uses one names it; the default
    ``m_bound`` is a normalization and never appears."""
    if max_gain is not None:
        kb = float(max_gain)
        gb = f"‖K_i‖₂ ≤ {kb:g} through X ⪰ I and ‖M_i‖₂ ≤ {kb:g} (max_gain)"
        return {"normalization X >= I": gb, **{f"gain bound M{j}": gb for j in range(r)}}
    if m_bound is not None:
        return {f"M bound M{j}": f"‖M_j‖₂ ≤ {float(m_bound):g} (m_bound)" for j in range(r)}
    return {}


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
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> prog = LMIProgram(); M = prog.full("M", 1, 1)
    >>> norm_bound(M, 2.0, np.array([10.0]), np.eye(1)).value(np.array([0.1]))
    array([[0.2, 0.1],
           [0.1, 0.2]])
    """
    top, bottom = _norm_blocks(bound, s, R)
    return bmat([[top, M], [M.T, bottom]])


def _norm_blocks(bound: float, s: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The constant diagonal blocks ``μ b G⁻²`` and ``(b/μ) R`` of `norm_bound`."""
    # (unit s or diag R: their factor is exp(0) = 1 exactly, without the numpy calls)
    mu = float(np.exp(np.mean(np.log(s)))) if s.size and not np.all(s == 1.0) else 1.0
    # balance the state side as well: with R = T⁻² (x = T x̃, T of any magnitude — an x0 set
    # of size 10⁶ is solved in states of that size) the plain form spans the decades of T²
    dg = np.diag(np.asarray(R, dtype=float))
    if (dg.size and not np.all(dg == 1.0) and np.all(dg > 0)
            and np.all(np.isfinite(dg))):
        mu *= float(np.exp(0.5 * np.mean(np.log(dg))))
    return np.diag(mu * bound / s**2), (bound / mu) * R


def norm_bound_lmis(Ms: list[Aff], bound: float, s: np.ndarray, R: np.ndarray) -> list[Aff]:
    """``−norm_bound(M, bound, s, R)`` for each ``M``, symmetrized as `LMIProgram.add` stores
    it: to be added with ``symmetric=True`` (the ``≺ 0`` form of ``norm_bound ⪰ 0``).

    The balancing factor and constant blocks are computed once, and matrices ``M`` with the
    same coefficient array and the same constant (exact bytes) — the vertices' ``M_j``, which
    share their basis (`shared_basis`) — share the resulting arrays: the same operations on
    the same numbers (issue 25: a front end bounds every ``M_j`` alike).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> prog = LMIProgram(); Ms = [prog.full(f"M{j}", 1, 1) for j in range(2)]
    >>> F = norm_bound_lmis(Ms, 2.0, np.array([10.0]), np.eye(1))
    >>> F[1].value(np.array([0.0, 0.1]))
    array([[-0.2, -0.1],
           [-0.1, -0.2]])
    """
    top, bottom = _norm_blocks(bound, s, R)
    out: list[Aff] = []
    done: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
    for M in Ms:
        key = None
        if len(M.terms) == 1 and not isinstance(M, KronAff):
            ((v, c),) = M.terms.items()
            key = (id(c), c.shape, M.const.shape, M.const.tobytes())
            if key in done:
                const, coef = done[key]
                out.append(Aff(const, {v: coef}))
                continue
        G = symmetrized([-bmat([[top, M], [M.T, bottom]])])[0]
        if key is not None:
            done[key] = (G.const, G.terms[v])
        out.append(G)
    return out


def input_bound_lmi(X: Aff, M: Aff, mu: float, s: np.ndarray, *,
                    balanced: bool = True) -> Aff:
    """``‖u‖₂ ≤ μ`` on ``{xᵀX⁻¹x ≤ 1}`` for ``u = K x``, ``M = K X`` (Tanaka & Wang 2001, §3.5:
    ``K X Kᵀ ⪯ μ² I``), as ``[[X̃, (G M̃)ᵀ], [G M̃, I]] ⪰ 0`` with ``G = diag(s)/μ`` — the
    balanced form, congruent (by ``diag(I, G)``) to ``[[X̃, M̃ᵀ], [M̃, μ² S⁻²]] ⪰ 0``, i.e. to
    ``[[X, Mᵀ], [M, μ² I]] ⪰ 0`` in the original coordinates (``M = S M̃ Tᵀ``, ``X = T X̃ T``).
    ``balanced=False``: the plain form ``[[X̃, M̃ᵀ], [M̃, μ² S⁻²]]``.

    Why balanced: at a solution that uses the bound, ``G M̃ = M T⁻¹ / μ ~ √X̃`` — the input in
    units of its bound — so every block is of the size of ``X̃`` whatever ``μ`` and the input
    scale ``S`` are. The plain form put ``μ² S⁻²`` next to ``X̃`` (``10⁻⁶`` against ``10⁻²``
    with a state in units 10³: the solver's absolute tolerance then decided the verdict, issue
    "units"). Both forms have the same solutions (a congruence), but not the same solver
    path: `tstoolbox.lmi.problems.pdc` states the balanced one in the pipeline's equivariant
    coordinates and keeps the plain one in the first attempt, whose designs (the pendubot
    case's firmware) it reproduces. ``X``, ``M`` are given in the solved coordinates, ``s``
    the input scale of the solve (``d.input_scale``).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.lmi.engine.program import LMIProgram
    >>> prog = LMIProgram(); X = prog.symmetric("X", 1); M = prog.full("M", 1, 1)
    >>> F = input_bound_lmi(X, M, 2.0, np.array([10.0]))
    >>> F.value(prog.vector({"X": np.array([[1.0]]), "M": np.array([[0.1]])}))
    array([[1. , 0.5],
           [0.5, 1. ]])
    """
    s = np.asarray(s, dtype=float)
    if not balanced:
        return bmat([[X, M.T], [M, float(mu) ** 2 * np.diag(1.0 / s**2)]])
    g = s / float(mu)
    GM = np.diag(g) @ M
    return bmat([[X, GM.T], [GM, np.eye(g.size)]])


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
    ``tstoolbox.lmi.engine.certificate.DualCheck``). A bound the *user* gives is part of the problem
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
    canonical input units ``S₀`` ([choose_unit_scaling][tstoolbox.lmi.engine.scaling.choose_unit_scaling],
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


def solved_default_bound(d: StateData, x_scale: float) -> tuple[float, np.ndarray]:
    """`default_bound` computed on the data of a solve: ``(b̄, w)`` bounding ``‖diag(w) M̃‖₂``
    of the solve's own ``M̃`` (``d.B`` already carries its input scale), with ``x_scale`` the
    bound of its ``X̃``. A normalization stated this way is the same for every unit of each
    state when the solve's coordinates are chosen equivariantly (the pipeline's
    ``scaling="auto"``); stated on the user's ``M`` it bounded ``‖M T⁻¹‖`` by a number
    computed from ``‖A‖`` in the user's units (issue "units": scale 10¹² for a state in units
    10⁻¹⁰, and the solution lay outside it). On the original data it is `default_bound`.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> m = TSModel.from_vertices([[[2.0]]], [[[0.5]]])
    >>> solved_default_bound(StateData(m), 10.0)[0] == default_bound(m, None, "m", 10.0)[0]
    True
    """
    unit = choose_unit_scaling(d, inputs=True, time=False)
    s0 = np.ones(d.m) if unit is None or unit.inputs is None else unit.inputs
    return default_bound_value(d.A, d.B * s0, x_scale=x_scale), 1.0 / s0


def x0_size(d: StateData) -> float:
    """The size ``s_x`` of the x0 set in the coordinates of ``d``: ``λ_max(T⁻¹ S T⁻¹)`` for
    a ball or an ellipsoid (data ``"x0 set"``, role ``"X"``), ``|T⁻¹ x0|²`` for a point
    (data ``"x0 point"``, role ``"B"``), 1 without x0.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> m = TSModel.from_vertices([np.eye(2)], [np.ones((2, 1))])
    >>> d = StateData(m, **{"x0 set": (np.diag([4.0, 1.0]), "X")})
    >>> x0_size(d), x0_size(d.scaled(np.array([2.0, 1.0])))
    (4.0, 1.0)
    """
    if "x0 set" in d:
        return float(np.linalg.eigvalsh(d["x0 set"])[-1])
    if "x0 point" in d:
        return float(np.sum(np.asarray(d["x0 point"]) ** 2))
    return 1.0


def solved_x_bound(d: StateData, x_bound: float) -> float:
    """The default normalization ``X̃ ⪯ x̄ I`` of an x0 problem in the pipeline's equivariant
    solved states (``d.solved_frame``): ``x̄ = x_bound · max(1, s̃_x)`` with the size
    ``s̃_x`` of the x0 set measured there (`x0_size`) — the rule of
    [pdc_synthesis][tstoolbox.pdc_synthesis] (issue "units"), shared by every theorem that
    bounds a Lyapunov-type matrix of an x0 problem. Stated as ``X ⪯ x̄ I`` in the user's
    states instead, a badly scaled state needs ``X`` far above ``x̄`` (``X ~ T²``). The
    gain-side bound of the same solve is `solved_default_bound` with this ``x̄``.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> m = TSModel.from_vertices([np.eye(2)], [np.ones((2, 1))])
    >>> solved_x_bound(StateData(m, **{"x0 set": (np.diag([4.0, 1.0]), "X")}), 1e4)
    40000.0
    """
    return float(x_bound) * max(1.0, x0_size(d))


def canonical_inputs(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Canonical input units ``s₀`` (powers of ten) of vertex data ``A`` (r, n, n), ``B``
    (r, n, m): ``s₀_l = 10^(−k_l)``, ``k_l = round(log10(max_i ‖B_i e_l‖ / max_i ‖A_i‖₂))``.

    Unlike the units of a solve ([choose_unit_scaling][tstoolbox.lmi.engine.scaling.choose_unit_scaling],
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


def shape_units(model: TSModel, validity: ValidityRegion, R: np.ndarray) -> tuple[
        float, np.ndarray, float]:
    """``(x_z, s₀, m̄)``: the size of the validity region, the canonical input units and the
    default bound on ``‖S₀⁻¹ M_j R^{-1/2}‖₂``, all computed in the shape coordinates
    ``z = R^{-1/2} x`` — so that none depends on the units of the states, the inputs or time.

    ``x_z = max_k b_k² / (h_kᵀ R h_k)`` (the largest face distance in units of the shape;
    ``X ⪯ 10³ x_z R`` bounds ``X`` when the validity region is unbounded),
    ``A_z = R^{-1/2} A_i R^{1/2}``,
    ``B_z = R^{-1/2} B_i``, ``s₀`` the canonical input units of ``(A_z, B_z)``
    (``tstoolbox.lmi.blocks.bounds.canonical_inputs``) and
    ``m̄ = 10³ · max(1, ‖A_z‖ / ‖B_z S₀‖) · x_z``. A change of state units ``x → D x``
    (``A → D A D⁻¹``, ``B → D B``, ``R → D R D``, ``H → H D⁻¹``) changes ``A_z``, ``B_z`` only by
    an orthogonal congruence; ``B × 10^k`` changes ``s₀`` by ``10^−k``; time units change
    ``A_z``, ``B_z`` by the same factor.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, ValidityRegion
    >>> m = TSModel.from_vertices([[[0.0, 1.0], [1.0, 0.0]]], [[0.0], [1.0]])
    >>> x_z, s0, mb = shape_units(m, ValidityRegion.box([(-1, 1), (-2, 2)]), np.diag([1.0, 4.0]))
    >>> x_z, s0.tolist(), mb       # ‖A_z‖ = 2, ‖B_z‖ = 0.5: u in units of 10
    (1.0, [10.0], 1000.0)
    """
    w, V = np.linalg.eigh(R)
    Rh, Rih = (V * np.sqrt(w)) @ V.T, (V / np.sqrt(w)) @ V.T
    Az = Rih @ np.asarray(model.A, dtype=float) @ Rh
    Bz = Rih @ np.asarray(model.B, dtype=float)
    H, b = validity.H, validity.b
    x_z = float(np.max(b**2 / np.einsum("ki,ij,kj->k", H, R, H)))
    s0 = canonical_inputs(Az, Bz)
    return x_z, s0, default_bound_value(Az, Bz * s0, x_scale=x_z)


def domain_region(model: TSModel, box: Any, who: str) -> ValidityRegion:
    """Where a domain theorem keeps its ellipsoid: ``box`` (checked inside the premises'
    bounds: the domain is certified only where the TS model is the plant) or, without it, the
    model's validity region; refused naming ``who`` when neither is known."""
    if box is None:
        if model.validity is None:
            raise InvalidInputError(f"{who} needs the validity region: pass box=... or build "
                                    "the model with validity=...")
        return model.validity
    v = as_validity(box, model.n_states)
    assert v is not None  # as_validity returns None only for box=None
    if model.premises:
        check_premise_bounds(v, model.premises, "box")
    return v


def domain_shape(v: ValidityRegion, shape: Any, n: int) -> np.ndarray:
    """The shape ``R`` of the domain syntheses (``X ⪰ s R``; domain_synthesis, with or without
    saturation): the given one, checked, or by default
    the squared half-widths of the validity box (its scale for a general polytope)."""
    if shape is None:
        if v._box is not None:
            half = np.minimum(-v._box[:, 0], v._box[:, 1])
            fin = np.isfinite(half)
            d = np.where(fin, half, np.nan)
            d = np.where(fin, d, np.nanmin(d) if fin.any() else 1.0)
            R = np.diag(d**2)
        else:
            R = v.scale() ** 2 * np.eye(n)
    else:
        R = as_finite_array(shape, "shape", ndim=2)
        if R.shape != (n, n) or not np.allclose(R, R.T) or np.linalg.eigvalsh(R)[0] <= 0:
            raise InvalidInputError(f"shape must be an ({n}, {n}) symmetric positive definite "
                                    "matrix.")
    return R


def shape_objective(validity: ValidityRegion, R: np.ndarray, at: Any) -> Objective:
    """The size ``s`` of an ellipsoid ``{xᵀX⁻¹x ≤ 1}`` with ``X ⪰ s R`` inside ``validity``,
    maximized (the domain theorems' objective): a feasible X certifies
    ``λ_min(R^{-1/2} X R^{-1/2})`` exactly; ``X ⪰ sR`` must fit the faces,
    ``s ≤ min_k b_k² / h_kᵀ R h_k`` (necessary). ``at(s)`` rebuilds the problem at ``s``."""
    s_max = float(np.min(validity.b**2 / np.einsum("ki,ij,kj->k", validity.H, R, validity.H)))
    w, V = np.linalg.eigh(R)
    Rih = (V / np.sqrt(w)) @ V.T

    def certifies(values: Any, _out: Any) -> float:
        return float(np.linalg.eigvalsh(Rih @ values["X"] @ Rih)[0])

    return Objective("s", "maximize", at, bound=s_max,
                     bound_reason="X ⪰ sR must fit the faces", certifies=certifies,
                     start=0.5 * s_max, factor=2.0, steps=(1e-7, 1e-5, 1e-3))
