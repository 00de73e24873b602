"""PDC synthesis: vertex gains ``K_i = M_i X⁻¹`` from LMIs in ``(X, M_1 … M_r)``.

With ``u = Σ_j h_j K_j x`` and the change of variables ``M_j = K_j X`` the region LMI of the
closed loop becomes ``Σ_i Σ_j h_i h_j Υ_ij ≺ 0`` with

    Υ_ij = L ⊗ X + M ⊗ (A_i X + B_i M_j) + Mᵀ ⊗ (A_i X + B_i M_j)ᵀ,

linear in the decision matrices; a relaxation (:mod:`tstoolbox.lmi.relaxations`) turns this into
finitely many LMIs. Discrete time, unit disk: ``Υ_ij = [[−X, A_i X + B_i M_j], [(·)ᵀ, −X]]``
(Tanaka–Wang discrete design, the Schur complement of ``G_ij X G_ijᵀ ≺ X``); continuous time,
``Re s < −α``: ``Υ_ij = A_i X + X A_iᵀ + B_i M_j + M_jᵀ B_iᵀ + 2αX`` (Tanaka & Wang, *Fuzzy
Control Systems Design and Analysis*, Wiley 2001, Thm 3.2 and §3.4 for the decay rate).

Performance options (Tanaka & Wang 2001, §3.5; invariance of ``E = {x : xᵀ X⁻¹ x ≤ 1}``):

* ``x0``: the initial states. A float ``φ`` means the ball ``‖x0‖ ≤ φ`` (``X ⪰ φ² I``); an
  (n,) vector one point (``[[1, x0ᵀ], [x0, X]] ⪰ 0``); an (n, n) SPD ``S`` the ellipsoid
  ``{x0 : x0ᵀ S⁻¹ x0 ≤ 1}`` (``X ⪰ S``).
* ``input_bound=μ``: ``‖u(t)‖₂ ≤ μ`` for all t ≥ 0: ``[[X, M_iᵀ], [M_i, μ² I]] ⪰ 0`` for all i
  (``‖K_i x‖ ≤ μ`` on ``E`` ⇔ ``K_i X K_iᵀ ⪯ μ² I``; ``‖Σ h_i K_i x‖ ≤ max_i ‖K_i x‖``).
* ``output_bound=λ``: ``‖y(t)‖₂ ≤ λ``: ``[[X, X C_iᵀ], [C_i X, λ² I]] ⪰ 0`` for all i.
  Both need ``x0`` and the closed loop's stability LMIs (added automatically when ``region``
  is not inside the stability region), so that ``E`` is invariant.
* ``max_gain=k̄``: ``‖K_i‖₂ ≤ k̄`` through ``X ⪰ I`` and ``[[k̄ I, M_i], [M_iᵀ, k̄ I]] ⪰ 0``
  (``‖K_i‖ ≤ ‖M_i‖ ‖X⁻¹‖ ≤ k̄``); conservative but keeps gains implementable.

Well-posedness. Without performance bounds the conditions are homogeneous in ``(X, M)``, so
``X ⪯ I`` is imposed without loss of generality; ``‖M_j‖₂ ≤ m_bound`` (each j) keeps the
decision variables bounded (default ``1e3 · max(1, ‖A‖/‖B‖)``; it is reported as a checked
non-strict LMI). With ``max_gain`` the normalization is ``I ⪯ X ⪯ x_bound I`` instead.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import as_finite_array, as_positive_scalar
from ..errors import InvalidInputError
from ..regions import Disk, HalfPlane, Region, as_region, default_region
from ..tsmodel import TSModel
from ._common import (
    SolveOptions,
    check_model,
    reject_unknown,
    scale_back,
    solve_and_certify,
    solve_with_rescaling,
    state_scaling,
)
from .certificate import DEFAULT_MARGIN, Certificate, CertificateFields
from .conditions import add_combination_lmis
from .program import LMIProgram, bmat
from .relaxations import Combination, NoRelaxation, Polya, TanakaWang, Tuan, get_relaxation

__all__ = ["PDCDesign", "pdc_synthesis"]


@dataclass(frozen=True, repr=False)
class PDCDesign(CertificateFields):
    """Result of :func:`pdc_synthesis`.

    Attributes
    ----------
    K : array (r, m, n) or None
        Vertex gains ``K_i = M_i X⁻¹`` (``u = Σ_j h_j K_j x``); None unless feasible.
    status : str
        ``certificate.status``.
    certificate : Certificate
        The checked certificate (decision matrices ``X``, ``M1`` … ``Mr``).
    X, P : arrays or None
        ``X`` and ``P = X⁻¹`` (``V(x) = xᵀ P x``).
    region : Region
    relaxation : str
    closed_loop_poles : array (r, n) or None
        Eigenvalues of ``A_i + B_i K_i``.
    gain_norms : array (r,) or None
        ``‖K_i‖₂``.
    variables, solver, solver_time, total_time, margin
        Read-only, from the certificate (decision matrices by name, solver name, the solver's
        own and the end-to-end time in seconds, achieved relative margin).
    """

    K: np.ndarray | None
    status: str
    certificate: Certificate
    X: np.ndarray | None
    P: np.ndarray | None
    region: Region
    relaxation: str
    closed_loop_poles: np.ndarray | None
    gain_norms: np.ndarray | None

    @property
    def total_time(self) -> float:
        """End-to-end time, seconds (``certificate.total_time``)."""
        return self.certificate.total_time

    def summary(self) -> str:
        """Human-readable lines: the certificate's summary and the largest gain norm.

        >>> import numpy as np
        >>> from tstoolbox import TSModel, pdc_synthesis
        >>> A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
        >>> B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
        >>> print(pdc_synthesis(TSModel.from_vertices(A, B, dt=0.1)).summary())  # doctest: +ELLIPSIS
        pdc_synthesis: FEASIBLE (pairwise conditions, ... LMIs, region Disk(center=0, radius=1))
        ...
        """
        lines = [self.certificate.summary()]
        if self.K is not None and self.gain_norms is not None:
            lines.append(f"gain norms ‖K_i‖: max {self.gain_norms.max():.4g}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        kn = "" if self.gain_norms is None else f", max_gain_norm={self.gain_norms.max():.4g}"
        return (
            f"PDCDesign(status={self.status!r}, relaxation={self.relaxation!r}, "
            f"region={self.region!r}, n_lmis={len(self.certificate.lmis)}{kn})"
        )


_COND = {NoRelaxation: "all-terms", TanakaWang: "pairwise", Tuan: "tuan", Polya: "polya"}


def _x0_lmi(prog: LMIProgram, X: Any, x0: Any, n: int) -> str:
    if np.isscalar(x0):
        phi = as_positive_scalar(x0, "x0")
        prog.add("x0 ball", phi**2 * np.eye(n) - X, "nonstrict", "X ⪰ φ² I  (‖x0‖ ≤ φ)")
        return f"‖x0‖ ≤ {phi:g}"
    x0 = as_finite_array(x0, "x0")
    if x0.shape == (n,):
        F = -bmat([[np.ones((1, 1)), x0[None, :]], [x0[:, None], X]])
        prog.add("x0 point", F, "nonstrict", "[[1, x0ᵀ], [x0, X]] ⪰ 0")
        return "x0 given"
    if x0.shape == (n, n):
        if not np.allclose(x0, x0.T) or np.linalg.eigvalsh(x0)[0] <= 0:
            raise InvalidInputError("x0 as an (n, n) matrix must be symmetric positive definite.")
        prog.add("x0 ellipsoid", x0 - X, "nonstrict", "X ⪰ S  (x0ᵀ S⁻¹ x0 ≤ 1)")
        return "x0 in ellipsoid"
    raise InvalidInputError(
        f"x0 must be a float (ball radius), an ({n},) vector or an ({n}, {n}) SPD matrix; "
        f"received shape {x0.shape}."
    )


def pdc_synthesis(
    model: TSModel,
    region: Region | None = None,
    relaxation: Any = "tanaka-wang",
    *,
    decay_rate: float | None = None,
    x0: Any = None,
    input_bound: float | None = None,
    output_bound: float | None = None,
    max_gain: float | None = None,
    m_bound: float | None = None,
    x_bound: float = 1e4,
    scaling: Any = "auto",
    backend: Any = "auto",
    solver: str = "auto",
    margin: float = DEFAULT_MARGIN,
    verbose: bool = False,
    solver_settings: dict | None = None,
    **unknown: Any,
) -> PDCDesign:
    """Design PDC gains ``K_i = M_i X⁻¹`` placing the closed loop in ``region``.

    Conditions (one LMI per relaxation combination and region part; see the module docstring)::

        X ≻ 0,   Σ w_ij Υ_ij ≺ 0,   Υ_ij = L⊗X + M⊗(A_i X + B_i M_j) + Mᵀ⊗(A_i X + B_i M_j)ᵀ

    e.g. discrete Tanaka–Wang on the unit disk: ``[[−X, A_i X + B_i M_i], [(·)ᵀ, −X]] ≺ 0`` and
    ``[[−2X, (A_i X + B_i M_j + A_j X + B_j M_i)], [(·)ᵀ, −2X]] ≺ 0`` for ``i < j``. Pairs with
    ``B_i = B_j`` are implied and dropped; with a common B only the r diagonal LMIs remain.

    Parameters
    ----------
    model : TSModel
        Continuous or discrete.
    region : Region, optional
        Pole region (default: the stability region).
    relaxation : {"tanaka-wang", "tuan", "polya", "none"} or Relaxation
    decay_rate : float, optional
        ``α > 0``: continuous ``Re s < −α``, discrete ``|z| < exp(−α dt)``; intersected with
        ``region`` (the redundant part of the intersection is dropped).
    x0 : float, array (n,) or array (n, n), optional
        Initial states: ball radius, one point, or an SPD ellipsoid matrix (module docstring).
    input_bound, output_bound : float, optional
        ``‖u(t)‖₂ ≤ μ`` / ``‖y(t)‖₂ ≤ λ`` for trajectories from ``x0`` (need ``x0``).
    max_gain : float, optional
        ``‖K_i‖₂ ≤ k̄``.
    m_bound : float, optional
        Bound on ``‖M_j‖₂`` (well-posedness; default ``1e3 · max(1, ‖A‖/‖B‖)``).
    x_bound : float
        Upper bound on ``X`` when the problem is not homogeneous (default 1e4).
    scaling, backend, solver, margin, verbose, solver_settings
        See :func:`tstoolbox.quadratic_stability`.
    **unknown
        Rejected with an error naming the option and listing the valid ones.

    Returns
    -------
    PDCDesign

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, pdc_synthesis, Disk
    >>> A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    >>> B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
    >>> d = pdc_synthesis(TSModel.from_vertices(A, B, dt=0.1), Disk(0, 0.9))
    >>> d.status, d.K.shape, bool(np.abs(d.closed_loop_poles).max() < 0.9)
    ('feasible', (2, 1, 2), True)
    """
    t0 = time.perf_counter()
    reject_unknown(pdc_synthesis, unknown)
    model = check_model(model)
    opts = dict(decay_rate=decay_rate, x0=x0, input_bound=input_bound, output_bound=output_bound,
                max_gain=max_gain, m_bound=m_bound, x_bound=x_bound, scaling=scaling,
                backend=backend, solver=solver, margin=margin, verbose=verbose,
                solver_settings=solver_settings)
    so, extra = SolveOptions.parse(
        opts,
        ("decay_rate", "x0", "input_bound", "output_bound", "max_gain", "m_bound", "x_bound",
         "scaling"),
    )
    relax = get_relaxation(relaxation)
    region = as_region(region, model.is_discrete)
    n, m, r = model.n_states, model.n_inputs, model.n_vertices
    A, B = model.A, model.B
    if extra.get("decay_rate") is not None:
        alpha = as_positive_scalar(extra["decay_rate"], "decay_rate")
        if model.is_discrete:
            region = region & Disk(0.0, math.exp(-alpha * model.dt))
        else:
            region = region & HalfPlane(alpha)
    bounds = extra.get("input_bound") is not None or extra.get("output_bound") is not None
    if bounds and extra.get("x0") is None:
        raise InvalidInputError(
            "input_bound/output_bound need x0 (a ball radius, a point or an ellipsoid of initial "
            "states) — the bound holds for trajectories starting there."
        )
    if extra.get("output_bound") is not None and model.C is None:
        raise InvalidInputError("output_bound needs an output matrix: build the model with C.")
    max_gain = extra.get("max_gain")
    if max_gain is not None:
        max_gain = as_positive_scalar(max_gain, "max_gain")

    eqB = np.all(np.abs(B[:, None] - B[None, :]) <= 1e-12 * max(1.0, np.abs(B).max()),
                 axis=(2, 3))
    if model.common_B:
        combos = [Combination(f"({i + 1},{i + 1})", ((i, i, 1.0),)) for i in range(r)]
        conditions = "diagonal"
    else:
        combos = relax.combinations(r, lambda i, j: bool(eqB[i, j]))
        conditions = _COND.get(type(relax), relax.name)
    scaling_opt = extra.get("scaling", "auto")
    if bounds or extra.get("x0") is not None or max_gain is not None:
        scaling_opt = None  # the bounds are stated in the original coordinates

    def build(As: np.ndarray, Bs: np.ndarray) -> tuple[LMIProgram, int, list[str]]:
        prog = LMIProgram(t_cap=1.0)
        X = prog.symmetric("X", n)
        Ms = [prog.full(f"M{j + 1}", m, n) for j in range(r)]
        prog.add("X > 0", -X, "strict", "X ≻ 0")
        dropped = add_combination_lmis(prog, region, X, combos, As, Bs, Ms=Ms)
        notes = []
        homogeneous = not bounds and extra.get("x0") is None
        if bounds or extra.get("x0") is not None:
            notes.append(_x0_lmi(prog, X, extra.get("x0"), n))
            if not region.within_stability_region(model.is_discrete):
                stab = default_region(model.is_discrete)
                add_combination_lmis(prog, stab, X, combos, As, Bs, Ms=Ms)
                notes.append(f"stability LMIs on {stab!r} added for invariance")
        if extra.get("input_bound") is not None:
            mu = as_positive_scalar(extra["input_bound"], "input_bound")
            for j, Mj in enumerate(Ms):
                F = -bmat([[X, Mj.T], [Mj, mu**2 * np.eye(m)]])
                prog.add(f"input bound M{j + 1}", F, "nonstrict", "[[X, M_iᵀ], [M_i, μ² I]] ⪰ 0")
            notes.append(f"‖u‖ ≤ {mu:g}")
        if extra.get("output_bound") is not None:
            lam = as_positive_scalar(extra["output_bound"], "output_bound")
            for i in range(r):
                C = model.C[i]
                F = -bmat([[X, X @ C.T], [C @ X, lam**2 * np.eye(C.shape[0])]])
                prog.add(f"output bound C{i + 1}", F, "nonstrict", "[[X, X C_iᵀ], [C_i X, λ² I]] ⪰ 0")
            notes.append(f"‖y‖ ≤ {lam:g}")
        a_scale = float(np.linalg.norm(A, 2, axis=(1, 2)).max())
        b_scale = max(float(np.linalg.norm(B, 2, axis=(1, 2)).max()), 1e-300)
        x_bound = as_positive_scalar(extra.get("x_bound", 1e4), "x_bound")
        if max_gain is not None:
            prog.add("normalization X >= I", np.eye(n) - X, "nonstrict", "X ⪰ I")
            prog.add("X bound", X - x_bound * np.eye(n), "normalization", "X ⪯ x_bound I")
            for j, Mj in enumerate(Ms):
                F = -bmat([[max_gain * np.eye(m), Mj], [Mj.T, max_gain * np.eye(n)]])
                prog.add(f"gain bound M{j + 1}", F, "nonstrict", "[[k̄ I, M_i], [M_iᵀ, k̄ I]] ⪰ 0")
            prog.initial["X"] = 2.0 * np.eye(n)
            notes.append(f"‖K_i‖ ≤ {max_gain:g} via X ⪰ I, ‖M_i‖ ≤ k̄")
        else:
            if homogeneous:
                prog.add("normalization X <= I", X - np.eye(n), "normalization", "X ⪯ I")
                prog.initial["X"] = 0.5 * np.eye(n)
            else:
                xs = x_bound * max(1.0, _x0_scale(extra.get("x0"), n))
                prog.add("X bound", X - xs * np.eye(n), "normalization", "X ⪯ x_bound I")
                prog.initial["X"] = 2.0 * _x0_scale(extra.get("x0"), n) * np.eye(n) + np.eye(n)
            m_bound = extra.get("m_bound")
            m_bound = 1e3 * max(1.0, a_scale / b_scale) if m_bound is None else as_positive_scalar(
                m_bound, "m_bound")
            # one small LMI per vertex (a stacked one would couple all r·m·n gain variables
            # in one block: k² s² ≈ 31 GFlop per IPM iteration at n = 12, r = 32)
            for j, Mj in enumerate(Ms):
                F = -bmat([[m_bound * np.eye(m), Mj], [Mj.T, m_bound * np.eye(n)]])
                prog.add(f"M bound M{j + 1}", F, "nonstrict", "‖M_j‖₂ ≤ m_bound")
        return prog, dropped, notes

    original: dict[str, Any] = {}

    def solve(scaling: Any) -> Certificate:
        t = state_scaling(model, None, scaling)
        As, Bs, transform, snote = A, B, None, ""
        if t is not None:
            As, Bs = A * t[None, None, :] / t[None, :, None], B / t[None, :, None]

            def transform(values: dict[str, np.ndarray], t=t) -> dict[str, np.ndarray]:
                return scale_back(values, t)

            snote = (f"; solved in scaled states x̃ = T⁻¹x, t ∈ [{t.min():.3g}, {t.max():.3g}] "
                     "(congruent LMIs; X = T X̃ T, M_j = M̃_j T)")
        prog, dropped, notes = build(As, Bs)
        if "prog" not in original:  # the same LMIs in the original coordinates, built once
            original["prog"] = prog if t is None else build(A, B)[0]
        source = (
            relax.reference
            if conditions != "diagonal"
            else "common B: closed loop Σ h_i (A_i + B K_i)"
        )
        desc = (
            f"PDC synthesis on {region!r} with {conditions} conditions ({source}): "
            f"X ≻ 0, Σ w_ij Υ_ij ≺ 0, Υ_ij = L⊗X + M⊗(A_i X + B_i M_j) + Mᵀ⊗(·)ᵀ, K_i = M_i X⁻¹"
            f"{'; ' + '; '.join(notes) if notes else ''}"
            f"{f'; {dropped} duplicate LMIs dropped' if dropped else ''}{snote}."
        )

        def extract(values: dict[str, np.ndarray]) -> np.ndarray:
            Xv = values["X"]
            return np.stack([np.linalg.solve(Xv.T, values[f"M{j + 1}"].T).T for j in range(r)])

        cert = solve_and_certify(
            prog, so, t_start=t0, problem="pdc_synthesis", conditions=conditions,
            description=desc, region=region, extract_K=extract, transform=transform,
            extra={"relaxation": relax.name, "n_duplicates": dropped},
            original=(original["prog"], _user_values),
        )
        return cert

    def _user_values(values: dict[str, np.ndarray], K: np.ndarray) -> dict[str, np.ndarray]:
        # what the user receives: X and K; M_j = K_j X (not the solver's M_j)
        Xv = values["X"]
        return {"X": Xv, **{f"M{j + 1}": K[j] @ Xv for j in range(r)}}

    cert = solve_with_rescaling(solve, scaling_opt, so.margin)
    feasible = cert.status == "feasible"
    K = np.asarray(cert.K) if (feasible and cert.K is not None) else None
    poles = norms = None
    if K is not None:
        poles = np.linalg.eigvals(A + B @ K)
        norms = np.linalg.norm(K, 2, axis=(1, 2))
    return PDCDesign(
        K=K, status=cert.status, certificate=cert, X=cert.X, P=cert.P, region=region,
        relaxation=relax.name if conditions != "diagonal" else "diagonal",
        closed_loop_poles=poles, gain_norms=norms,
    )


def _x0_scale(x0: Any, n: int) -> float:
    if x0 is None:
        return 1.0
    if np.isscalar(x0):
        return float(x0) ** 2
    x0 = np.asarray(x0, dtype=float)
    if x0.ndim == 1:
        return float(x0 @ x0)
    return float(np.linalg.eigvalsh(x0)[-1])
