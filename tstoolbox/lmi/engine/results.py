"""Result glue shared by the front ends: where a certificate holds (validity and region
notes), the bracket status a bisection may use, and re-checking a certificate at a
tightened scalar (moved out of ``_combine``, issue 21).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ...model.regions import Disk, HalfPlane, Region
from ...model.tsmodel import TSModel
from .certificate import Certificate, CheckPlan, check_program
from .program import LMIProgram
from .relaxation import Relaxation

__all__ = [
    "bracket_status",
    "infeasible_reason",
    "recheck",
    "region_note",
    "rules_note",
    "solved_program",
    "validity_note"
]


def recheck(cert: Certificate, prog: LMIProgram, values: dict[str, np.ndarray],
            margin: float, description: str, original: bool = True,
            solved: tuple[LMIProgram, dict[str, np.ndarray]] | None = None) -> Certificate | None:
    """The certificate with its LMIs rebuilt in ``prog`` (the problem at a tightened scalar)
    from ``values`` (the same decision matrices), or None when they fail the margin rule.

    Both checks are redone: the plain one and (``original=True``, when the certificate had
    one) the Jacobi-equilibrated one of the final check (see
    [check_program][tstoolbox.lmi.engine.certificate.check_program]). ``solved`` — the tightened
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
    plan = CheckPlan()  # the two checks: one program unless ``solved`` is given
    checks, m = check_program(ps, ys, margin, plan=plan)
    if not all(c.satisfied for c in checks):
        return None
    if not original:
        return dataclasses.replace(cert, lmis=checks, margin=m, description=description)
    ochecks, om = check_program(prog, y, margin, equilibrate=True, plan=plan)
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
    [TanakaIkedaWang][tstoolbox.lmi.blocks.relaxations.TanakaIkedaWang]).
    """
    owner = relaxation
    if isinstance(relaxation, (list, tuple)):
        owner = relaxation[0].owner if relaxation and relaxation[0].owner is not None else None
    extra = owner.assumption(model.n_vertices) if isinstance(owner, Relaxation) else None
    base = _validity_note(model)
    rules = rules_note(model, relaxation if isinstance(relaxation, (list, tuple)) else None)
    if rules:
        base = f"{base} {rules}"
    return base if extra is None else f"{base} {extra}"


def rules_note(model: TSModel, combos: Any = None) -> str:
    """The model's rules by name and, when some pairs never fire together, its co-firing
    structure and whether the conditions (``combos``, when given) imposed only those pairs
    ("" for a model without premises).

    Examples
    --------
    >>> from tstoolbox import Premise, TSModel
    >>> m = TSModel.from_vertices([[[0.0]]] * 2, [[1.0]], premises=[Premise("z", (-1, 1))])
    >>> rules_note(m)
    'Rules (premise z): 0 low, 1 high.'
    """
    if not model.premises:
        return ""
    names = ", ".join(f"{i} {n}" for i, n in enumerate(model.rule_names))
    who = "/".join(q.name for q in model.premises)
    text = f"Rules (premise{'s' if len(model.premises) > 1 else ''} {who}): {names}."
    cof = model.co_firing
    if bool(cof.all()):
        return text
    r = model.n_vertices
    n_pairs = int(np.triu(cof, 1).sum())
    text += (f" {n_pairs} of the {r * (r - 1) // 2} pairs of rules can fire together (at "
             f"most s = {model.max_active} rules at once; from the memberships over the "
             "premise box, TSModel.co_firing)")
    if combos is not None:
        used = {(min(i, j), max(i, j)) for c in combos for i, j, _ in c.weights if i != j}
        extra = sum(1 for i, j in used if not cof[i, j])
        text += (": the conditions impose only those" if extra == 0 else
                 f": the conditions also impose {extra} pairs that never fire together")
    return text + "."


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
