"""Verification of given PDC gains: a common ``X ≻ 0`` for ``Σ_i Σ_j h_i h_j (A_i + B_i K_j)``.

With ``G_ij = A_i + B_i K_j`` and ``Υ(G) = L ⊗ X + M ⊗ (G X) + Mᵀ ⊗ (G X)ᵀ`` (affine in ``G``),
the region LMI of the closed loop is exactly
``Υ(Σ_ij h_i h_j G_ij) = Σ_i h_i² Υ(G_ii) + Σ_{i<j} 2 h_i h_j Υ((G_ij + G_ji)/2)``
(``Σ_i h_i² + Σ_{i<j} 2 h_i h_j = 1`` carries the ``L ⊗ X`` term). A relaxation
([relaxations][tstoolbox.lmi.blocks.relaxations]) turns this into finitely many LMIs; when every
``B_i`` is equal the closed loop is ``Σ_i h_i (A_i + B K_i)`` and the r diagonal conditions are
exact for a common X (``conditions == "diagonal"``). In discrete time, ``Υ(G) ≺ 0`` for the unit
disk is ``[[−X, G X], [X Gᵀ, −X]] ≺ 0`` ⇔ ``Gᵀ P G ≺ P``: the Schur (region) form matters,
because ``Gᵀ P G − P`` is *not* affine in ``G``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..._exports import deprecated_names
from ...errors import InvalidInputError
from ...model.regions import Region, as_region, stability_note
from ...model.tsmodel import TSModel
from ..blocks.combine import pdc_conditions
from ..blocks.conditions import add_combination_lmis, lyapunov_variable
from ..blocks.relaxations import get_relaxation
from ..engine.batch import solve_stacked
from ..engine.certificate import Certificate
from ..engine.design import front_end
from ..engine.inputs import check_gains, check_model
from ..engine.options import SolveOptions, merge_options
from ..engine.pipeline import blas_single_thread, solve_problem
from ..engine.problem import Problem, StateData
from ..engine.program import LMIProgram
from ..engine.scaling import lyapunov_hint

__all__ = ["VerifyPDCProblem", "verify_many", "verify_pdc"]


class VerifyPDCProblem(Problem):
    """Common ``X ≻ 0`` with ``Υ(G) ≺ 0`` for the relaxation's combinations of ``G_ij``."""

    name = "verify_pdc"

    def __init__(self, model: TSModel, K: Any, region: Region | None,
                 relaxation: Any = "tanaka-wang") -> None:
        self.model = check_model(model)
        self.K = check_gains(self.model, K)
        self.region = as_region(region, self.model.is_discrete, closed_loop=True)
        # e.g. Disk(0, 1 + Δr) of lqr_then_verify: a growth bound, no stability (issue 30)
        self.region_note = stability_note(self.region, self.model.is_discrete)
        self.relaxation = get_relaxation(relaxation)
        self.conditions, self.combos, self._why, self.n_implied = pdc_conditions(
            self.model, self.K, self.relaxation)
        self._data = StateData(self.model, K=(self.K, "K"))
        self._dropped = 0
        # input units (B → B S, K → S⁻¹ K: the closed loop is unchanged) and time units (the
        # LMIs are c times themselves at the same X; a relaxation's slack ("T", "T", -1))
        self.input_scalable = True
        self.time_scalable = True

    def data(self) -> StateData:
        return self._data

    def build(self, prog: LMIProgram, d: StateData) -> None:
        X = lyapunov_variable(prog, d.n)
        self._dropped = add_combination_lmis(prog, self.region, X, self.combos, d.A, d.B,
                                             K=d["K"], region_scale=d.region_scale)

    def read_back(self, values: Any, d: StateData) -> dict[str, Any]:
        return {"K": np.array(self.K)}

    def description(self) -> str:
        imp = f"; {self.n_implied} implied pair(s) skipped" if self.n_implied else ""
        dup = f"; {self._dropped} duplicate condition(s) dropped" if self._dropped else ""
        return (f"Common X ≻ 0 with Υ(G) = L⊗X + M⊗(G X) + Mᵀ⊗(G X)ᵀ ≺ 0 for region "
                f"{self.region!r}: {self._why}{imp}{dup}")

    def extra(self) -> dict[str, Any]:
        return {"relaxation": self.relaxation.name, "n_implied_pairs": self.n_implied,
                "n_duplicates": self._dropped}

    def scaling_hint(self, d: StateData) -> np.ndarray | None:
        return lyapunov_hint(d.A[0] + d.B[0] @ d["K"][0], d.is_discrete)


@front_end
def verify_pdc(
    model: TSModel,
    K: Any,
    region: Region | None = None,
    *,
    relaxation: Any = "tanaka-wang",
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> Certificate:
    """Verify given PDC gains: a common ``X ≻ 0`` for ``Σ_i Σ_j h_i h_j (A_i + B_i K_j)``.

    Conditions (see the module docstring):

    * all ``B_i`` identical (exactly, `identical_B`; not ``model.common_B``'s relative
      ``1e-12``) → ``conditions == "diagonal"``: ``Υ(A_i + B K_i) ≺ 0`` for every vertex —
      exact for a common X;
    * otherwise the relaxation's conditions (default ``"tanaka-wang"``: ``Υ(G_ii) ≺ 0`` and
      ``Υ(G_ij) + Υ(G_ji) ≺ 0`` for ``i < j``), with pairs whose cross terms are implied
      (``(B_i − B_j)(K_i − K_j) = 0`` exactly, the rule of every front end) dropped;
      ``conditions`` is the relaxation's name.

    Feasible ⇒ one ``X ≻ 0`` satisfies the region LMI of the blended closed loop
    ``Σ_ij h_i h_j G_ij`` for every membership in the premise bounds. Hence every *frozen* closed
    loop (constant ``h``) has its eigenvalues in ``region`` (Chilali & Gahinet 1996); a
    time-varying ``h`` has no eigenvalues. For time-varying memberships the certificate proves a
    Lyapunov decrease of ``V = xᵀ P x`` (``P = X⁻¹``) only when ``region`` lies inside the
    stability region of the model's time domain (the default; ``HalfPlane(α ≥ 0)``:
    ``V̇ ≤ −2αV``; ``Disk(c, ρ)`` with ``|c| + ρ ≤ 1`` in discrete time:
    ``V(x⁺) ≤ (|c| + ρ)² V(x)``), and only while the premises stay in their bounds.

    Parameters
    ----------
    model : TSModel
    K : array (r, m, n)
        Vertex gains, ``u = Σ_j h_j K_j x`` (a ``control.dlqr`` gain enters as ``−K``).
    region : Region, optional
        Default: the stability region of the model's time domain.
    relaxation : {"tanaka-wang", "tanaka-ikeda-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
        For distinct B_i (ignored with a common B).
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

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
    ('feasible', 'tanaka-wang', 5)
    """
    t0 = time.perf_counter()
    opts = merge_options(verify_pdc, options, solve_options)
    problem = VerifyPDCProblem(model, K, region, relaxation)
    return solve_problem(problem, opts, t_start=t0).certificate

def verify_many(
    models: Sequence[TSModel],
    K: Any,
    region: Region | None = None,
    *,
    relaxation: Any = "tanaka-wang",
    stack: bool = True,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> list[Certificate]:
    """Verify one design ``K`` against many plants of the same structure (issue 25).

    Sampled plants of one uncertain system (a robustness check of one design): every model is
    judged by the pipeline of [verify_pdc][tstoolbox.verify_pdc] — its own scaling, margin
    rule, Farkas check of an "infeasible" and final check in the original coordinates, each
    certificate checked on its own — and the certificates come in the order of ``models``.
    What the calls share is done once: the options, the gains' check against the common
    shapes, the region and relaxation, and the BLAS thread limit. How the programs are solved:

    * ``stack=True`` (default) with ``solver="auto"`` or ``"ipm"`` (and a back end offering the
      built-in IPM): the verification programs are solved together as stacks by the built-in
      IPM (`tstoolbox.lmi.engine.batch.solve_stacked`), so each certificate is the one of
      ``verify_pdc(models[i], K, region, relaxation=..., solver="ipm", ...)`` up to the
      stack's rounding (the same IPM rules and iteration counts; iterates equal to rounding —
      on the 1000 plants of ``benchmarks/bench_maps.py`` every verdict equal, margins within
      1.2e-9 relative). With ``solver="auto"`` an answer still "inaccurate" is then judged
      once more exactly as ``verify_pdc(models[i], K, ...)`` judges it (Clarabel for these tiny
      programs, the second opinion) and the better-ranked verdict is kept (feasible >
      infeasible > inaccurate; both proven by the same rules). So a verdict never depends on
      the stack: every "feasible" and "infeasible" is proven by its own certificate.
    * ``stack=False``, or another solver or back end: one `verify_pdc` pipeline per model,
      each certificate the one ``verify_pdc(models[i], K, region, ...)`` returns, bit for bit
      (the behaviour before the stack).

    Parameters
    ----------
    models : sequence of TSModel
        Non-empty; all with the states, inputs, rules and time domain of ``models[0]``.
    K : array (r, m, n)
        Vertex gains, ``u = Σ_j h_j K_j x``.
    region : Region, optional
        Default: the stability region of the models' time domain.
    relaxation : str or Relaxation
        As in `verify_pdc`.
    stack : bool
        Solve the programs as IPM stacks (above); False: one `verify_pdc` at a time.
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

    Returns
    -------
    list of Certificate
        One per model, in order.

    Raises
    ------
    InvalidInputError
        ``models`` empty or not a sequence of TSModel, or a model of another structure
        (named by its index, expected and received shapes).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, verify_many
    >>> B = np.array([[[0.0], [1.0]], [[0.0], [1.2]]])
    >>> K = np.array([[[-3.0, -0.8]], [[-2.5, -0.6]]])
    >>> plants = [TSModel.from_vertices(np.array([[[1.1, 0.1], [0.0, 0.9]],
    ...                                           [[1.0, 0.2], [0.1, 0.8 + e]]]), B, dt=0.05)
    ...           for e in (0.0, 0.01, 0.02)]
    >>> [c.status for c in verify_many(plants, K)]
    ['feasible', 'feasible', 'feasible']
    """
    t0 = time.perf_counter()
    opts = merge_options(verify_many, options, solve_options)
    if isinstance(models, TSModel) or not isinstance(models, Sequence) or not len(models):
        raise InvalidInputError(
            f"models must be a non-empty sequence of TSModel; received {models!r:.80}.")
    first = check_model(models[0], "models[0]")
    Kc = check_gains(first, K)
    shape = (first.n_states, first.n_inputs, first.n_vertices, first.dt)
    reg = as_region(region, first.is_discrete, closed_loop=True)
    rel = get_relaxation(relaxation)
    if not isinstance(stack, bool):
        raise InvalidInputError(f"stack must be True or False; received {stack!r}.")
    out: list[Certificate] = []
    with blas_single_thread():
        problems = []
        for i, model in enumerate(models):
            m = check_model(model, f"models[{i}]")
            got = (m.n_states, m.n_inputs, m.n_vertices, m.dt)
            if got != shape:
                raise InvalidInputError(
                    f"models[{i}] must have the structure of models[0] (states, inputs, vertices, dt) = "
                    f"{shape}; received {got}.")
            if stack:
                problems.append(VerifyPDCProblem(m, Kc, reg, rel))
                continue
            t_i = t0 if i == 0 else time.perf_counter()
            problem = VerifyPDCProblem(m, Kc, reg, rel)
            out.append(solve_problem(problem, opts, t_start=t_i).certificate)
        if stack:
            out = [sol.certificate for sol in solve_stacked(problems, opts)]
    return out


#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"VerifyPDC": ("VerifyPDCProblem", VerifyPDCProblem)})
