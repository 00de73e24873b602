"""Analysis: quadratic (D-)stability of a TS model and verification of given PDC gains.

Both search one common ``X ≻ 0`` (``P = X⁻¹``, ``V(x) = xᵀ P x``) for the region LMI
``L ⊗ X + M ⊗ (G X) + Mᵀ ⊗ (G X)ᵀ ≺ 0`` at finitely many matrices ``G``; see
:mod:`tstoolbox.regions` for ``(L, M)``. For the unit disk this reads
``[[−X, G X], [X Gᵀ, −X]] ≺ 0`` ⇔ ``G X Gᵀ ≺ X`` ⇔ ``Gᵀ P G ≺ P``; for the left half-plane
``G X + X Gᵀ ≺ 0`` ⇔ ``Gᵀ P + P G ≺ 0``. Strictness is enforced by the margin rule of
:mod:`tstoolbox.lmi.certificate`; the solve maximizes the margin ``t`` with the normalization
``X ⪯ I`` (without loss of generality: the conditions are homogeneous in ``X``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..regions import Region, as_region
from ..tsmodel import TSModel
from ._common import (
    SolveOptions,
    check_gains,
    check_model,
    reject_unknown,
    scale_back,
    solve_and_certify,
    solve_with_rescaling,
    state_scaling,
)
from .certificate import DEFAULT_MARGIN, Certificate
from .conditions import add_combination_lmis
from .program import LMIProgram
from .relaxations import Combination, NoRelaxation, Polya, TanakaWang, Tuan, get_relaxation

__all__ = ["pdc_conditions", "quadratic_stability", "verify_pdc"]


def _base_program(n: int) -> tuple[LMIProgram, Any]:
    prog = LMIProgram(t_cap=1.0)
    X = prog.symmetric("X", n)
    prog.add("X > 0", -X, "strict", "X ≻ 0")
    prog.add("normalization X <= I", X - np.eye(n), "normalization", "X ⪯ I")
    prog.initial["X"] = 0.5 * np.eye(n)
    return prog, X


def quadratic_stability(
    model: TSModel,
    region: Region | None = None,
    *,
    scaling: Any = "auto",
    backend: Any = "auto",
    solver: str = "auto",
    margin: float = DEFAULT_MARGIN,
    verbose: bool = False,
    solver_settings: dict | None = None,
    **unknown: Any,
) -> Certificate:
    """Quadratic D-stability of the open loop ``Σ h_i A_i``: one ``X ≻ 0`` for all vertices.

    Conditions (Chilali & Gahinet 1996; for a polytope the LMI is affine in ``A``)::

        X ≻ 0,   L ⊗ X + M ⊗ (A_i X) + Mᵀ ⊗ (A_i X)ᵀ ≺ 0,   i = 1 … r

    (for the default regions: ``A_i X A_iᵀ ≺ X`` in discrete time, ``A_i X + X A_iᵀ ≺ 0`` in
    continuous time). Feasible ⇒ every ``Σ h_i A_i`` (also time-varying ``h``) has its
    eigenvalues in ``region`` and ``V = xᵀ X⁻¹ x`` is a common Lyapunov function.

    Parameters
    ----------
    model : TSModel
    region : Region, optional
        Default: ``Disk(0, 1)`` for discrete models, ``HalfPlane(0)`` for continuous ones.
    scaling : "auto", None or array (n,)
        ``"auto"`` (default): a diagonal state scaling from a Lyapunov matrix of one vertex,
        applied when the states' scales differ by more than 3×; None: off; or the scales
        ``t`` directly (see :func:`tstoolbox.lmi._common.state_scaling`).
    backend : {"auto", "native", "cvxpy", "picos"}
    solver : {"auto", "ipm", "clarabel", "scs", "cvxopt"}
    margin : float
        Required relative margin of the strict LMIs (default 1e-7).
    verbose : bool
    solver_settings : dict, optional
        Passed to the solver.
    **unknown
        Rejected: any other keyword raises :class:`~tstoolbox.errors.InvalidInputError` naming
        it and listing the valid options.

    Returns
    -------
    Certificate
        ``conditions == "vertex"``. ``X``/``P`` are in the original coordinates.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, quadratic_stability, Disk
    >>> m = TSModel.from_vertices([[[0.5, 0.2], [0.0, 0.4]], [[0.6, 0.0], [0.1, 0.3]]],
    ...                           np.zeros((2, 1)), dt=0.1)
    >>> quadratic_stability(m).status
    'feasible'
    >>> quadratic_stability(m, Disk(0, 0.5)).status
    'infeasible'
    """
    t0 = time.perf_counter()
    reject_unknown(quadratic_stability, unknown)
    model = check_model(model)
    so, extra = SolveOptions.parse(
        dict(scaling=scaling, backend=backend, solver=solver, margin=margin, verbose=verbose,
             solver_settings=solver_settings), ("scaling",))
    region = as_region(region, model.is_discrete)
    r = model.n_vertices
    combos = [Combination(f"({i + 1},{i + 1})", ((i, i, 1.0),)) for i in range(r)]

    def solve(scaling: Any) -> Certificate:
        prog, X = _base_program(model.n_states)
        A, B, _, transform, note = _scaled(model, model.A[0], None, scaling)
        dropped = add_combination_lmis(prog, region, X, combos, A, B, K=None)
        if "prog" not in original:  # the same LMIs from the original model, built once
            original["prog"] = prog if transform is None else _original_program(
                model, region, combos, None)
        desc = (
            f"Common X ≻ 0 with the region LMI L⊗X + M⊗(A_i X) + Mᵀ⊗(A_i X)ᵀ ≺ 0 at the {r} "
            f"vertices{f' ({dropped} duplicate vertices dropped)' if dropped else ''}; the LMI "
            f"is affine in A, so it holds for every convex combination Σ h_i A_i{note}."
        )
        return solve_and_certify(
            prog, so, t_start=t0, problem="quadratic_stability", conditions="vertex",
            description=desc, region=region, transform=transform,
            original=(original["prog"], _x_only),
        )

    original: dict[str, Any] = {}
    return solve_with_rescaling(solve, extra.get("scaling", "auto"), so.margin)


def _x_only(values: dict[str, np.ndarray], K: Any) -> dict[str, np.ndarray]:
    return {"X": values["X"]}


def _original_program(model: TSModel, region: Region, combos: list[Combination],
                      K: np.ndarray | None) -> LMIProgram:
    """The analysis LMIs built from the original model (and gains), for the final check."""
    prog, X = _base_program(model.n_states)
    add_combination_lmis(prog, region, X, combos, model.A, model.B, K=K)
    return prog


def _scaled(model: TSModel, G: np.ndarray | None, K: np.ndarray | None, option: Any):
    """Scaled (A, B, K), the map back for the decision matrices, and a note for the text."""
    t = state_scaling(model, G, option)
    if t is None:
        return model.A, model.B, K, None, ""
    T, Ti = np.diag(t), np.diag(1.0 / t)

    def transform(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return scale_back(values, t)

    Ks = None if K is None else K @ T
    note = (
        f" (solved in scaled states x̃ = T⁻¹x, T = diag(t), t ∈ [{t.min():.3g}, {t.max():.3g}]; "
        "the LMIs are congruent to the original ones; X = T X̃ T)"
    )
    return Ti @ model.A @ T, Ti @ model.B, Ks, transform, note


_COND_NAMES = {
    NoRelaxation: "all-terms",
    TanakaWang: "pairwise",
    Tuan: "tuan",
    Polya: "polya",
}


def verify_pdc(
    model: TSModel,
    K: Any,
    region: Region | None = None,
    *,
    relaxation: Any = "tanaka-wang",
    scaling: Any = "auto",
    backend: Any = "auto",
    solver: str = "auto",
    margin: float = DEFAULT_MARGIN,
    verbose: bool = False,
    solver_settings: dict | None = None,
    **unknown: Any,
) -> Certificate:
    """Verify given PDC gains: a common ``X ≻ 0`` for ``Σ_i Σ_j h_i h_j (A_i + B_i K_j)``.

    With ``G_ij = A_i + B_i K_j`` and ``Υ(G) = L ⊗ X + M ⊗ (G X) + Mᵀ ⊗ (G X)ᵀ`` (affine in
    ``G``), the region LMI of the closed loop is exactly
    ``Υ(Σ_ij h_i h_j G_ij) = Σ_i h_i² Υ(G_ii) + Σ_{i<j} 2 h_i h_j Υ((G_ij + G_ji)/2)``
    (``Σ_i h_i² + Σ_{i<j} 2 h_i h_j = 1`` carries the ``L ⊗ X`` term). Conditions used:

    * all ``B_i`` equal (``model.common_B``) → ``conditions == "diagonal"``:
      ``Υ(A_i + B K_i) ≺ 0`` for ``i = 1 … r``. Sufficient *and* exact for a common X: the closed
      loop is then ``Σ_i h_i (A_i + B K_i)``, a convex combination of these r matrices.
    * otherwise (default ``relaxation="tanaka-wang"``) → ``conditions == "pairwise"``:
      ``Υ(G_ii) ≺ 0`` and ``Υ(G_ij) + Υ(G_ji) ≺ 0`` (i.e. ``Υ((G_ij + G_ji)/2) ≺ 0``) for
      ``i < j``. Sufficient by the identity above (``h_i h_j ≥ 0``, ``Σ h_i² > 0``), and weaker
      than asking all r² terms ``Υ(G_ij) ≺ 0``. Pairs with ``(B_i − B_j)(K_i − K_j) = 0`` are
      implied by the diagonal ones (then ``G_ij + G_ji = G_ii + G_jj``) and dropped.
      In discrete time ``Υ(G) ≺ 0`` for the unit disk is ``[[−X, G X], [X Gᵀ, −X]] ≺ 0``
      ⇔ ``Gᵀ P G ≺ P`` with ``P = X⁻¹``. The Schur (region) form matters: ``Gᵀ P G − P`` is
      *not* affine in ``G``, so symmetrised sums of it would not be sufficient; ``Υ`` is.
    * ``relaxation="tuan"``, ``"polya"`` or ``"none"`` (all r² terms) may be passed instead.

    Feasible ⇒ for every (also time-varying) membership the closed-loop eigenvalues lie in
    ``region`` and ``V = xᵀ P x`` is a common quadratic Lyapunov function (for the unit disk /
    left half-plane).

    Parameters
    ----------
    model : TSModel
    K : array (r, m, n)
        Vertex gains, ``u = Σ_j h_j K_j x`` (a ``control.dlqr`` gain enters as ``−K``).
    region : Region, optional
        Default: the stability region of the model's time domain.
    relaxation : {"tanaka-wang", "tuan", "polya", "none"} or Relaxation
        For distinct B_i (ignored with a common B).
    scaling, backend, solver, margin, verbose, solver_settings
        See :func:`quadratic_stability`.
    **unknown
        Rejected with an error naming the option and listing the valid ones.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, verify_pdc
    >>> A = np.array([[[1.1, 0.1], [0.0, 0.9]], [[1.0, 0.2], [0.1, 0.8]]])
    >>> B = np.array([[[0.0], [1.0]], [[0.0], [1.2]]])
    >>> m = TSModel.from_vertices(A, B, dt=0.05)
    >>> K = np.array([[[-3.0, -0.8]], [[-2.5, -0.6]]])
    >>> cert = verify_pdc(m, K)
    >>> cert.status, cert.conditions, len(cert.lmis)
    ('feasible', 'pairwise', 5)
    """
    t0 = time.perf_counter()
    reject_unknown(verify_pdc, unknown)
    model = check_model(model)
    so, extra = SolveOptions.parse(
        dict(relaxation=relaxation, scaling=scaling, backend=backend, solver=solver,
             margin=margin, verbose=verbose, solver_settings=solver_settings),
        ("relaxation", "scaling"))
    K = check_gains(model, K)
    region = as_region(region, model.is_discrete)
    relax = get_relaxation(extra.get("relaxation", "tanaka-wang"))
    A, B = model.A, model.B
    conditions, combos, why, n_implied = pdc_conditions(model, K, relax)

    def solve(scaling: Any) -> Certificate:
        prog, X = _base_program(model.n_states)
        As, Bs, Ks, transform, note = _scaled(model, A[0] + B[0] @ K[0], K, scaling)
        dropped = add_combination_lmis(prog, region, X, combos, As, Bs, K=Ks)
        if "prog" not in original:
            original["prog"] = prog if transform is None else _original_program(
                model, region, combos, K)
        desc = (
            f"Common X ≻ 0 with Υ(G) = L⊗X + M⊗(G X) + Mᵀ⊗(G X)ᵀ ≺ 0 for region {region!r}: "
            f"{why}{f'; {n_implied} implied pair(s) skipped' if n_implied else ''}"
            f"{f'; {dropped} duplicate condition(s) dropped' if dropped else ''}{note}."
        )
        return solve_and_certify(
            prog, so, t_start=t0, problem="verify_pdc", conditions=conditions,
            description=desc, region=region, K=np.array(K), transform=transform,
            extra={"relaxation": relax.name if not model.common_B else "diagonal",
                   "n_implied_pairs": n_implied, "n_duplicates": dropped},
            original=(original["prog"], _x_only),
        )

    original: dict[str, Any] = {}
    return solve_with_rescaling(solve, extra.get("scaling", "auto"), so.margin)


def pdc_conditions(
    model: TSModel, K: np.ndarray, relax: Any
) -> tuple[str, list[Combination], str, int]:
    """Which combinations verify_pdc uses: ``(conditions, combos, why, n_implied_pairs)``."""
    r = model.n_vertices
    B = model.B
    if model.common_B:
        combos = [Combination(f"({i + 1},{i + 1})", ((i, i, 1.0),)) for i in range(r)]
        why = (
            "all B_i are equal, so the closed loop is Σ_i h_i (A_i + B K_i) and the r diagonal "
            "conditions Υ(A_i + B K_i) ≺ 0 suffice"
        )
        return "diagonal", combos, why, 0
    scale = max(1.0, float(np.abs(B).max()) * float(np.abs(K).max()))
    DB = B[:, None] - B[None, :]  # (r, r, n, m)
    DK = K[:, None] - K[None, :]  # (r, r, m, n)
    prod = np.abs(np.einsum("ijnm,ijmk->ijnk", DB, DK)).max(axis=(2, 3))
    implied_mat = prod <= 1e-12 * scale

    def implied(i: int, j: int) -> bool:
        return bool(implied_mat[i, j])

    combos = relax.combinations(r, implied)
    n_implied = int(np.triu(implied_mat, 1).sum()) if relax.name in ("tanaka-wang", "tuan") else 0
    conditions = _COND_NAMES.get(type(relax), relax.name)
    why = {
        "pairwise": "the B_i differ, so the Tanaka–Wang conditions Υ(G_ii) ≺ 0 and "
        "Υ(G_ij) + Υ(G_ji) ≺ 0 (i < j), G_ij = A_i + B_i K_j, are used; they suffice because "
        "Υ is affine in G and Υ(ΣΣ h_i h_j G_ij) = Σ h_i² Υ(G_ii) + Σ_{i<j} h_i h_j (Υ(G_ij) + "
        "Υ(G_ji))",
        "tuan": "the B_i differ; Tuan et al. (2001) conditions Υ(G_ii) ≺ 0 and "
        "(2/(r−1)) Υ(G_ii) + Υ(G_ij) + Υ(G_ji) ≺ 0 (i ≠ j) are used",
        "all-terms": "the B_i differ; all r² terms Υ(A_i + B_i K_j) ≺ 0 are required",
        "polya": f"the B_i differ; Pólya conditions of {relax!r} are used",
    }.get(conditions, f"relaxation {relax!r}")
    return conditions, combos, why, n_implied
