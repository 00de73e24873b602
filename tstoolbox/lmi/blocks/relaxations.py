"""Relaxations: sufficient LMI conditions for ``Σ_i Σ_j h_i h_j Υ_ij ≺ 0`` for all memberships.

With the PDC law ``u = Σ_j h_j K_j x`` the closed loop is ``Σ_i Σ_j h_i h_j (A_i + B_i K_j)``
and, because the region LMI
([`tstoolbox.lmi.blocks.conditions.region_lmi`][tstoolbox.lmi.blocks.conditions.region_lmi]) is affine in the
closed-loop matrix for fixed ``X``, the region LMI of the blended closed loop equals
``Σ_i Σ_j h_i h_j Υ_ij`` with

    Υ_ij = L ⊗ X + M ⊗ (A_i X + B_i M_j) + Mᵀ ⊗ (A_i X + B_i M_j)ᵀ,   M_j = K_j X

(``Σ_ij h_i h_j = 1`` carries the ``L ⊗ X`` term). Each relaxation lists weighted combinations
``Σ w_ij Υ_ij ≺ 0``; every combination becomes one LMI per region part.

* ``"none"`` — ``Υ_ij ≺ 0`` for all ``i, j`` (r² LMIs; Wang, Tanaka & Griffin, IEEE TFS 4(1), 1996).
* ``"tanaka-wang"`` — the pairwise conditions ``Υ_ii ≺ 0``, ``Υ_ij + Υ_ji ≺ 0`` for *every*
  ``i < j`` (r(r+1)/2 LMIs; the PDC pair condition of Wang, Tanaka & Griffin, IEEE TFS 4(1),
  1996 and Tanaka & Wang 2001, ch. 2 — the ``Q = 0``, all-pairs special case of the relaxed
  theorem of Tanaka, Ikeda & Wang 1998, not that theorem itself; valid for any memberships).
  Sufficient: the sum is ``Σ_i h_i² Υ_ii + Σ_{i<j} h_i h_j (Υ_ij + Υ_ji)`` with
  ``h_i h_j ≥ 0``, ``Σ h_i² > 0``.
* ``"tanaka-ikeda-wang"`` — the relaxed theorem of Tanaka, Ikeda & Wang (IEEE TFS 6(2):250-265,
  1998; Tanaka & Wang 2001, ch. 2, "relaxed stability conditions"): when at most ``s`` of the
  ``h_i`` are nonzero at any time, a common slack ``Y ⪰ 0`` (the paper's ``Q``; of the Υ blocks'
  size) with ``Υ_ii + (s−1) Y ≺ 0`` and ``Υ_ij + Υ_ji ⪯ 2Y`` only for the pairs that fire
  together. Sufficient (see [TanakaIkedaWang][tstoolbox.lmi.blocks.relaxations.TanakaIkedaWang]).
* ``"tuan"`` — ``Υ_ii ≺ 0``, ``(2/(r−1)) Υ_ii + Υ_ij + Υ_ji ≺ 0`` for ``i ≠ j`` (Tuan, Apkarian,
  Narikiyo & Yamamoto, IEEE TFS 9(2), 2001, Thm. 2.2; r² LMIs). Sufficient: for any vector ζ,
  with ``a_i = −ζᵀΥ_iiζ > 0`` the two ordered conditions give
  ``ζᵀ(Υ_ij + Υ_ji)ζ < (2/(r−1)) min(a_i, a_j) ≤ (2/(r−1)) √(a_i a_j)``; with ``b_i = h_i √a_i``,
  ``ζᵀ(ΣΣ h_i h_j Υ_ij)ζ < −Σ b_i² + (1/(r−1))((Σ b_i)² − Σ b_i²) ≤ 0`` by Cauchy–Schwarz.
* ``"polya"`` — Pólya relaxation of degree ``d`` (Sala & Ariño, Fuzzy Sets Syst. 158(24),
  2007): multiply by ``(Σ_k h_k)^d = 1`` and ask every coefficient of the homogeneous polynomial
  of degree ``d + 2`` to be ``≺ 0``: for each multi-index ``α`` with ``|α| = d + 2``,
  ``Σ_{i,j : α − e_i − e_j ≥ 0} d! / (α − e_i − e_j)! · Υ_ij ≺ 0``. Degree 0 is Tanaka–Wang;
  the conditions become necessary as ``d → ∞``.
* ``"liu-zhang"`` — slack matrices ``X_ij`` (Liu & Zhang, IEEE TFS 11(6):830-839, 2003):
  ``Υ_ii ≺ X_ii``, ``Υ_ij + Υ_ji ⪯ X_ij + X_ijᵀ`` for ``i < j`` and the block matrix
  ``𝕏 = [X_ij]`` (``X_ji = X_ijᵀ``) ``≺ 0``. Sufficient: for ``ζ ≠ 0``,
  ``ζᵀ(ΣΣ h_i h_j Υ_ij)ζ = Σ_i h_i² ζᵀΥ_iiζ + Σ_{i<j} h_i h_j ζᵀ(Υ_ij + Υ_ji)ζ
  < (h ⊗ ζ)ᵀ 𝕏 (h ⊗ ζ) < 0``. Not a weighted combination of the Υ_ij: it declares its own
  variables and LMIs through [Relaxation.add_lmis][tstoolbox.lmi.Relaxation.add_lmis].
* ``"kim-lee"`` — Liu–Zhang with symmetric slack ``X_ij = X_ji`` (Kim & Lee, IEEE TFS 8(5),
  2000): ``Υ_ii ≺ X_ii``, ``Υ_ij + Υ_ji ⪯ 2X_ij``, ``[X_ij] ≺ 0``. Tanaka–Wang ⊆ Kim–Lee ⊆
  Liu–Zhang (see [KimLee][tstoolbox.lmi.blocks.relaxations.KimLee]).
* ``"fang"`` — the triple sum of Fang, Liu, Kau, Hong & Lee (IEEE TFS 14(3), 2006, Thm 5):
  ``Σ_ij h_i h_j Υ_ij = Σ_ijk h_i h_j h_k Υ_ij`` with one slack block matrix ``[X^(k)_ij] ≺ 0``
  per ``k``; Liu–Zhang ⊆ Fang and Pólya(1) ⊆ Fang (see
  [Fang][tstoolbox.lmi.blocks.relaxations.Fang]).

**Reductions (never solve what is implied).** ``Υ_ij + Υ_ji = Υ_ii + Υ_jj`` whenever
``(B_i − B_j)(K_i − K_j) = 0`` *exactly* — always when ``B_i = B_j`` — so such pairs are
implied by the diagonal conditions and dropped ("tanaka-wang", "tuan", "tanaka-ikeda-wang"; the
one rule of every front end is ``tstoolbox.lmi.blocks.combine.implied_pairs``). With a common ``B`` all pairs drop and
the conditions are the r diagonal ones (the closed loop is then ``Σ h_i (A_i + B K_i)``).
Identical LMIs are removed once built.

**Co-firing (issue 29).** When the model's memberships prove that rules ``i`` and ``j`` are
never active together (``h_i h_j ≡ 0`` over the premise box, ``TSModel.co_firing``; e.g. the
non-neighbouring levels of a triangular partition), every combination whose weights involve
``(i, j)`` is dropped by the front ends (``tstoolbox.lmi.blocks.combine.combos_for``), for
the relaxations whose proof survives it (``drops_non_cofiring``): "none", "tanaka-wang" and
"tuan" (the dropped terms of the double sum are zero; Tuan's Cauchy–Schwarz step bounds the
remaining cross terms by the same ``Σ_{i≠j} b_i b_j``), "polya" and "fang" (a dropped
coefficient multiplies a monomial ``h^α`` containing ``h_i h_j``, identically zero),
"liu-zhang" and "kim-lee" (the slack ``X_ij`` of a dropped pair multiplies ``h_i h_j = 0`` in
``(h ⊗ ζ)ᵀ 𝕏 (h ⊗ ζ)``, so it need not bound ``Υ_ij + Υ_ji``), and "tanaka-ikeda-wang",
which is given the model's pairs and ``s`` (the largest number of rules active at once).

Examples
--------
>>> [c.label for c in get_relaxation("tanaka-wang").combinations(2)]
['(0,0)', '(1,1)', '(0,1)+(1,0)']
>>> len(get_relaxation("tuan").combinations(3))
9
"""

from __future__ import annotations

import copy
import itertools
import math
from typing import Any

import numpy as np

from ...errors import InvalidInputError
from ...model.memberships import membership_bounds
from ..engine.program import Aff, KronAff, LMIProgram, ScaleLaw, bmat, symmetrized
from ..engine.relaxation import Combination, Implied, Relaxation, never_implied, slack_law

__all__ = [
    "RELAXATIONS",
    "Combination",
    "Fang",
    "KimLee",
    "LiuZhang",
    "NoRelaxation",
    "Polya",
    "RegionWise",
    "Relaxation",
    "SalaArino",
    "TanakaIkedaWang",
    "TanakaWang",
    "Tuan",
    "diagonal",
    "get_relaxation",
    "register_relaxation"
]

_never = never_implied  # the default ``implied`` (Combination and Relaxation: engine.relaxation)


def diagonal(r: int) -> list[Combination]:
    """The r diagonal conditions ``Υ_ii ≺ 0`` (all a common-B closed loop needs)."""
    return [Combination(f"({i},{i})", ((i, i, 1.0),)) for i in range(r)]


_diag = diagonal


class NoRelaxation(Relaxation):
    """``Υ_ij ≺ 0`` for every ``i, j`` (the unrelaxed PDC conditions)."""

    drops_non_cofiring = True
    name = "none"
    reference = "Wang, Tanaka & Griffin, IEEE Trans. Fuzzy Syst. 4(1):14-23, 1996"
    description = "all r² terms Υ_ij ≺ 0 are required (unrelaxed)"

    def combinations(self, r: int, implied: Implied = _never) -> list[Combination]:
        out = _diag(r)
        for i, j in itertools.permutations(range(r), 2):
            out.append(Combination(f"({i},{j})", ((i, j, 1.0),)))
        return out


class TanakaWang(Relaxation):
    """The pairwise conditions: ``Υ_ii ≺ 0`` and ``Υ_ij + Υ_ji ≺ 0`` for every ``i < j``.

    What it is (issue 30): the PDC pair condition of Wang, Tanaka & Griffin (1996), as in
    Tanaka & Wang (2001), ch. 2 — every pair imposed, no slack. It is the ``Q = 0`` special case
    of the *relaxed* theorem of Tanaka, Ikeda & Wang (1998) with every pair firing together; the
    relaxed theorem itself, with its ``(s − 1) Q`` slack and only the pairs that fire together,
    is [TanakaIkedaWang][tstoolbox.lmi.blocks.relaxations.TanakaIkedaWang] (``"tanaka-ikeda-wang"``). The name
    ``"tanaka-wang"`` is kept (it is the default everywhere and in every certificate).
    """

    drops_non_cofiring = True
    name = "tanaka-wang"
    reference = ("Wang, Tanaka & Griffin, IEEE Trans. Fuzzy Syst. 4(1):14-23, 1996; Tanaka & "
                 "Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001, ch. 2 (the Q = 0, "
                 "all-pairs case of Tanaka, Ikeda & Wang 1998)")
    description = (
        "Υ_ii ≺ 0 and Υ_ij + Υ_ji ≺ 0 (i < j); sufficient because Σ_ij h_i h_j Υ_ij = "
        "Σ_i h_i² Υ_ii + Σ_{i<j} h_i h_j (Υ_ij + Υ_ji) with h_i h_j ≥ 0"
    )
    drops_implied_pairs = True

    def combinations(self, r: int, implied: Implied = _never) -> list[Combination]:
        out = _diag(r)
        for i, j in itertools.combinations(range(r), 2):
            if not implied(i, j):
                out.append(
                    Combination(f"({i},{j})+({j},{i})", ((i, j, 1.0), (j, i, 1.0)))
                )
        return out


def _max_clique(r: int, edges: frozenset[tuple[int, int]]) -> int:
    """Size of the largest clique of the graph on ``0 … r−1`` (Bron–Kerbosch with pivoting)."""
    nb: dict[int, set[int]] = {v: set() for v in range(r)}
    for i, j in edges:
        nb[i].add(j)
        nb[j].add(i)
    best = 1 if r else 0

    def expand(size: int, P: set[int], X: set[int]) -> None:
        nonlocal best
        if not P and not X:
            best = max(best, size)
            return
        if size + len(P) <= best:
            return
        u = max(P | X, key=lambda v: len(nb[v] & P))
        for v in list(P - nb[u]):
            expand(size + 1, P & nb[v], X & nb[v])
            P = P - {v}
            X = X | {v}

    expand(0, set(range(r)), set())
    return best


class TanakaIkedaWang(Relaxation):
    """The relaxed theorem of Tanaka, Ikeda & Wang (1998): ``(s − 1) Y`` slack, firing pairs only.

    Theorem (Tanaka, Ikeda & Wang, IEEE TFS 6(2):250-265, 1998; Tanaka & Wang 2001, ch. 2,
    "relaxed stability conditions", there with ``G_ij`` and ``P``, ``Q``). Suppose that at
    every time at most ``s`` of the memberships ``h_i`` are nonzero, and let ``E`` be the pairs
    ``i < j`` that can be nonzero together (``h_i h_j ≢ 0``). If a common ``Y ⪰ 0`` (the size of
    the ``Υ`` blocks) satisfies

        Υ_ii + (s − 1) Y ≺ 0  (every i),        Υ_ij + Υ_ji − 2Y ⪯ 0  ((i, j) ∈ E),

    then ``Σ_i Σ_j h_i h_j Υ_ij ≺ 0`` for every such membership. Proof: pairs outside ``E``
    have ``h_i h_j = 0``, so with ``k ≤ s`` nonzero memberships

        Σ_ij h_i h_j Υ_ij = Σ_i h_i² Υ_ii + Σ_{(i,j) ∈ E} h_i h_j (Υ_ij + Υ_ji)
                          ≺ −[(s − 1) Σ_i h_i² − 2 Σ_{i<j} h_i h_j] Y ⪯ 0,

    because ``(k − 1) Σ h_i² − 2 Σ_{i<j} h_i h_j = Σ_{i<j} (h_i − h_j)² ≥ 0`` over the ``k``
    nonzero ones and ``(s − 1) ≥ (k − 1)``; the first step is strict since ``Σ h_i² > 0``. For
    the continuous Lyapunov region, ``Υ_ij = G_ij X + X G_ijᵀ`` and the congruence by
    ``P = X⁻¹`` gives the paper's conditions with ``Q = P Y P`` (``G_ii^T P + P G_ii + (s−1) Q ≺
    0``, ``((G_ij + G_ji)/2)^T P + P (·) ⪯ Q``); for the other front ends (regions, bounded
    real lemma, observers, fuzzy Lyapunov) the same proof holds for their ``Υ_ij``.

    All LMIs are declared strict (``Y ≻ 0``, the pair conditions ``≺ 2Y``): the same feasible
    set's interior — from a solution of the paper's conditions, ``Y + εI`` solves the strict
    ones for small ``ε`` — so nothing is lost but the margin. A pair implied by the diagonal
    (``Υ_ij + Υ_ji = Υ_ii + Υ_jj``, see ``tstoolbox.lmi.blocks.combine.implied_pairs``) is dropped:
    ``Υ_ii + Υ_jj ≺ −2(s−1) Y ⪯ 2Y``. With ``s = 1`` (one rule at a time) only ``Υ_ii ≺ 0``
    remain.

    Parameters
    ----------
    fire_together : iterable of (i, j), optional
        The pairs of rules (0-based) that can be active at the same time; default: every pair
        (any memberships — the only structure a TS model of this toolbox implies: its sector
        premises make every ``h_i`` positive inside the premise bounds, so ``s = r``).
    s : int, optional
        The largest number of rules active at the same time. Default: the largest clique of
        the ``fire_together`` graph (rules active together pairwise fire together, so this is
        an upper bound on the true ``s`` and sound); ``r`` without ``fire_together``. A given
        ``s`` must be ``≥ 1``, at most that clique size and at most ``r``, and ``≥ 2`` when a
        pair fires together.

    Examples
    --------
    Three triangular rules on a line (rule 1 overlaps rules 0 and 2, which never overlap):

    >>> tiw = TanakaIkedaWang(fire_together=[(0, 1), (1, 2)])
    >>> tiw.label, [c.label for c in tiw.combinations(3)]
    ('tanaka-ikeda-wang(s=2)', ['(0,0)', '(1,1)', '(2,2)', '(0,1)+(1,0)', '(1,2)+(2,1)'])
    """

    drops_non_cofiring = True
    name = "tanaka-ikeda-wang"
    reference = ("Tanaka, Ikeda & Wang, IEEE Trans. Fuzzy Syst. 6(2):250-265, 1998; Tanaka & "
                 "Wang 2001, ch. 2 (relaxed stability conditions)")
    drops_implied_pairs = True
    prefix = "TIW"

    def __init__(self, fire_together: Any = None, s: int | None = None) -> None:
        #: where the firing structure came from: "given" (by the user) or "model" (the
        #: model's memberships, ``TSModel.co_firing``; set by the front ends)
        self.source = "given"
        if fire_together is None:
            self.fire_together: frozenset[tuple[int, int]] | None = None
        else:
            pairs = set()
            try:
                items = list(fire_together)
            except TypeError as exc:
                raise InvalidInputError(
                    "fire_together must be an iterable of index pairs (i, j); received "
                    f"{fire_together!r}.") from exc
            for p in items:
                ok = (isinstance(p, (tuple, list)) and len(p) == 2
                      and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                              for v in p) and p[0] != p[1])
                if not ok:
                    raise InvalidInputError(
                        "fire_together must hold pairs (i, j) of distinct 0-based rule indices "
                        f"(ints >= 0); received the entry {p!r}.")
                pairs.add((min(p), max(p)))
            self.fire_together = frozenset(pairs)
        if s is not None and (not isinstance(s, int) or isinstance(s, bool) or s < 1):
            raise InvalidInputError(
                f"s (the largest number of rules active together) must be an int >= 1; "
                f"received {s!r}.")
        self.s = s
        #: (r, s) of the rules the combinations were built for (set by `combinations`)
        self.resolved: tuple[int, int] | None = None
        self.description = (
            "Tanaka–Ikeda–Wang relaxed conditions Υ_ii + (s−1)Y ≺ 0 and Υ_ij + Υ_ji ⪯ 2Y for "
            "the pairs that fire together, with a common slack Y ⪰ 0 (at most s rules active "
            "at a time)")

    def structure(self, r: int) -> tuple[int, list[tuple[int, int]]]:
        """``(s, pairs)`` for ``r`` rules, validated: the pairs ``i < j`` that fire together."""
        if self.fire_together is None:
            pairs = list(itertools.combinations(range(r), 2))
        else:
            bad = [p for p in self.fire_together if p[1] >= r]
            if bad:
                raise InvalidInputError(
                    f"fire_together names rule {bad[0][1]}, but the model has r = {r} rules "
                    f"(indices 0 … {r - 1}); received {sorted(self.fire_together)}.")
            pairs = sorted(self.fire_together)
        clique = _max_clique(r, frozenset(pairs))
        if self.s is None:
            return clique, pairs
        if self.s > r:
            raise InvalidInputError(
                f"s = {self.s} exceeds the number of rules r = {r}.")
        if self.s > clique:
            raise InvalidInputError(
                f"s = {self.s}, but at most {clique} rules can be active together under "
                f"fire_together (its largest set of pairwise overlapping rules); give s <= "
                f"{clique} or more pairs.")
        if pairs and self.s < 2:
            raise InvalidInputError(
                f"s = {self.s} says one rule at a time, but fire_together lists pairs that are "
                f"active together ({pairs[:3]}…); give s >= 2 or fire_together=[].")
        return self.s, pairs

    def assumption(self, r: int | None = None) -> str | None:
        """The firing structure the certificate assumes, or None when it assumes nothing
        (``s = r`` and every pair: any memberships)."""
        if r is None:
            if self.resolved is None:
                return None
            r = self.resolved[0]
        s, pairs = self.structure(r)
        if s >= r and len(pairs) == r * (r - 1) // 2:
            return None
        return (f"The {self.name} conditions assume that at most s = {s} memberships are "
                f"nonzero at any time and that only the pairs {pairs} are nonzero together "
                + ("(computed from the model's memberships over the premise box, "
                   "TSModel.co_firing)." if self.source == "model" else
                   "(given to TanakaIkedaWang; not checked against the model): the certificate "
                   "says nothing about memberships outside that structure."))

    def s_for(self, r: int) -> int:
        """The ``s`` used for ``r`` rules."""
        return self.structure(r)[0]

    @property
    def label(self) -> str:
        """``"tanaka-ikeda-wang(s=…)"`` (``s`` when known without ``r``)."""
        if self.s is not None:
            return f"{self.name}(s={self.s})"
        if self.fire_together is not None:
            r = 1 + max((j for _, j in self.fire_together), default=0)
            return f"{self.name}(s={_max_clique(r, self.fire_together)})"
        return f"{self.name}(s=r)"

    def combinations(self, r: int, implied: Implied = _never) -> list[Combination]:
        s, pairs = self.structure(r)
        # the combinations carry (r, s): a builder may drop duplicate combinations, so the
        # number of rules cannot be read back from the terms handed to add_lmis
        owner = TanakaIkedaWang(self.fire_together, self.s)
        owner.source = self.source
        owner.resolved = (r, s)
        out = [Combination(c.label, c.weights, owner=owner) for c in diagonal(r)]
        for i, j in pairs:
            if not implied(i, j):
                out.append(Combination(f"({i},{j})+({j},{i})", ((i, j, 1.0), (j, i, 1.0)),
                                       owner=owner))
        return out

    def add_lmis(self, prog: LMIProgram, terms: list[tuple[Combination, Aff]], *, tag: str,
                 formula: str = "", scale: ScaleLaw | None = None) -> None:
        if not terms:
            return
        size = terms[0][1].shape[0]
        owner = terms[0][0].owner
        resolved = getattr(owner, "resolved", None)
        if not isinstance(owner, TanakaIkedaWang) or resolved is None:
            raise ValueError("TanakaIkedaWang.add_lmis needs the combinations of its "
                             "combinations(r)")
        _, s = resolved
        Y = prog.symmetric(f"{self.prefix}[{tag}] Y", size, scale=slack_law(terms, scale))
        prog.add(f"{tag} TIW Y > 0", -Y, "strict", "Y ≻ 0 (the slack Q of Tanaka, Ikeda & Wang)")
        for combo, F in terms:
            ij = sorted({(i, j) for i, j, _ in combo.weights})
            if len(ij) == 1 and ij[0][0] == ij[0][1]:
                i = ij[0][0]
                if s > 1:
                    prog.add(f"{tag} TIW {combo.label}", F + (s - 1) * Y, "strict",
                             f"Υ_{i},{i} + {s - 1}·Y ≺ 0{formula}")
                else:
                    prog.add(f"{tag} TIW {combo.label}", F, "strict", f"Υ_{i},{i} ≺ 0{formula}")
            elif len(ij) == 2 and ij[0] == (ij[1][1], ij[1][0]):
                i, j = ij[0]
                prog.add(f"{tag} TIW {combo.label}", F - 2.0 * Y, "strict",
                         f"Υ_{i},{j} + Υ_{j},{i} − 2Y ≺ 0{formula}")
            else:  # pragma: no cover - combinations() never produces this
                raise ValueError(f"TanakaIkedaWang cannot use combination {combo.label}")

    def __repr__(self) -> str:
        ft = None if self.fire_together is None else sorted(self.fire_together)
        return f"TanakaIkedaWang(fire_together={ft!r}, s={self.s!r})"


class Tuan(Relaxation):
    """``Υ_ii ≺ 0`` and ``(2/(r−1)) Υ_ii + Υ_ij + Υ_ji ≺ 0`` for ``i ≠ j``."""

    drops_non_cofiring = True
    name = "tuan"
    reference = (
        "Tuan, Apkarian, Narikiyo & Yamamoto, IEEE Trans. Fuzzy Syst. 9(2):324-332, 2001, Thm 2.2"
    )
    description = "Υ_ii ≺ 0 and (2/(r−1)) Υ_ii + Υ_ij + Υ_ji ≺ 0 (i ≠ j), Tuan et al. (2001)"
    drops_implied_pairs = True

    def combinations(self, r: int, implied: Implied = _never) -> list[Combination]:
        out = _diag(r)
        if r < 2:
            return out
        w = 2.0 / (r - 1)
        for i, j in itertools.permutations(range(r), 2):
            if not implied(min(i, j), max(i, j)):
                out.append(
                    Combination(
                        f"{w:g}·({i},{i})+({i},{j})+({j},{i})",
                        ((i, i, w), (i, j, 1.0), (j, i, 1.0)),
                    )
                )
        return out


class Polya(Relaxation):
    """Pólya relaxation of degree ``degree`` (0 = Tanaka–Wang)."""

    drops_non_cofiring = True
    name = "polya"
    reference = "Sala & Ariño, Fuzzy Sets and Systems 158(24):2671-2686, 2007"

    def __init__(self, degree: int = 1) -> None:
        if not isinstance(degree, int) or isinstance(degree, bool) or degree < 0:
            raise InvalidInputError(f"Polya degree must be an int >= 0; received {degree!r}.")
        self.degree = degree
        self.description = (
            f"Pólya conditions of degree {degree}: every coefficient of "
            f"(Σ h_k)^{degree} Σ_ij h_i h_j Υ_ij is ≺ 0")

    @property
    def label(self) -> str:
        """``"polya(d)"``."""
        return f"polya({self.degree})"

    def combinations(self, r: int, implied: Implied = _never) -> list[Combination]:
        d = self.degree
        out = []
        for alpha in itertools.combinations_with_replacement(range(r), d + 2):
            a = [0] * r
            for k in alpha:
                a[k] += 1
            weights = []
            for i in range(r):
                for j in range(r):
                    rest = list(a)
                    rest[i] -= 1
                    rest[j] -= 1
                    if min(rest) < 0:
                        continue
                    w = math.factorial(d) / math.prod(math.factorial(x) for x in rest)
                    weights.append((i, j, float(w)))
            label = "α=" + "".join(str(x) for x in a)
            out.append(Combination(label, tuple(weights)))
        return out

    def __repr__(self) -> str:
        return f"Polya(degree={self.degree})"


class _SlackPairs(Relaxation):
    """The slack-matrix pattern shared by Liu–Zhang and Kim–Lee (not a relaxation by itself).

    Both use the combinations ``(i,i)`` and ``(i,j)+(j,i)`` (``i < j``) and add
    ``Υ_ii − X_ii ≺ 0``, one condition per pair and ``𝕏 = [X_ij] ≺ 0``; a subclass says how
    the slack is declared (`_declare_slack`), what the pair condition is
    (`_pair_formula`), its LMI tag (``_short``), its name in errors (``_who``) and the formula
    of ``𝕏`` (``_big_formula``).
    """

    drops_non_cofiring = True
    dedup = False
    _short = ""
    _who = ""
    _big_formula = ""

    def combinations(self, r: int, implied: Implied = _never) -> list[Combination]:
        out = [Combination(c.label, c.weights, owner=self) for c in diagonal(r)]
        for i, j in itertools.combinations(range(r), 2):
            out.append(Combination(f"({i},{j})+({j},{i})", ((i, j, 1.0), (j, i, 1.0)),
                                   owner=self))
        return out

    def _declare_slack(self, prog: LMIProgram, tag: str, r: int, s: int,
                       scale: ScaleLaw) -> dict[tuple[int, int], Any]:
        """Declare the slack blocks; ``X[i, j]`` for every ``i, j < r`` (``X[j, i] = X[i, j]ᵀ``)."""
        raise NotImplementedError  # pragma: no cover - every subclass defines it

    def add_lmis(self, prog: LMIProgram, terms: list[tuple[Combination, Aff]], *, tag: str,
                 formula: str = "", scale: ScaleLaw | None = None) -> None:
        if not terms:
            return
        s = terms[0][1].shape[0]
        r = 1 + max(max(i, j) for c, _ in terms for i, j, _ in c.weights)
        Xs = self._declare_slack(prog, tag, r, s, slack_law(terms, scale))
        # factored (`KronAff`: the blocks' own factors, each slack one more term) for blocks of
        # `FACTORED_MIN_BLOCK` rows and `FACTORED_MIN_RULES` rules and more; else dense
        factored = _factored(s, r, terms)
        var = {ij: _only_variable(X) for ij, X in Xs.items()} if factored else {}
        eye = np.eye(s)[None]
        seen = set()
        # dense: every block combined with its slack, the blocks symmetrized here (the factored
        # ones in batches) and the LMIs added as symmetric — the same arrays as symmetrizing
        # each LMI: a slack term (entries 0, −1, −2, symmetric) is its own symmetrization
        blocks = [F for _, F in terms] if factored else symmetrized([F for _, F in terms])
        for (combo, _), F in zip(terms, blocks, strict=True):
            ij = sorted({(i, j) for i, j, _ in combo.weights})
            i, j = ij[0]
            name = f"{tag} {self._short} {combo.label}"
            if len(ij) == 1 and i == j:
                law = f"Υ_{i},{i} − X_{i},{i} ≺ 0{formula}"
                if factored:  # − X_ii = H + Hᵀ with H = −½ X_ii
                    assert isinstance(F, KronAff)
                    prog.add(name, KronAff(F.const, {**F.factors, var[i, i]: (-0.5 * eye, eye)}),
                             "strict", law, symmetric=True)
                else:
                    prog.add(name, F - Xs[i, i], "strict", law, symmetric=True)
            elif len(ij) == 2 and ij == [(i, j), (j, i)]:
                # − X_ij − X_jiᵀ: Liu–Zhang's − X_ij − X_ijᵀ, Kim–Lee's − 2 X_ij (X_ji = X_ij)
                law = self._pair_formula(i, j, formula)
                if factored:  # = H + Hᵀ with H = −X_ij
                    assert isinstance(F, KronAff)
                    prog.add(name, KronAff(F.const, {**F.factors, var[i, j]: (-1.0 * eye, eye)}),
                             "strict", law, symmetric=True)
                else:
                    prog.add(name, F - Xs[i, j] - Xs[j, i], "strict", law, symmetric=True)
            else:  # pragma: no cover - combinations() never produces this
                raise ValueError(f"{self._who} cannot use combination {combo.label}")
            seen.add((i, j))
        want = {(i, j) for i in range(r) for j in range(i, r)} - set(self.absent)
        if not want <= seen:
            raise ValueError(f"{self._who}.add_lmis needs every (i, i) and (i, j), i < j, "
                             "combination (but the pairs that never fire together)")
        if factored:
            prog.add(f"{tag} {self._short} 𝕏", _block_matrix(var, r, s), "strict",
                     self._big_formula, symmetric=True)
            return
        big = bmat([[Xs[i, j] for j in range(r)] for i in range(r)])  # symmetric: entries 0, 1
        prog.add(f"{tag} {self._short} 𝕏", big, "strict", self._big_formula, symmetric=True)

    def _pair_formula(self, i: int, j: int, formula: str) -> str:
        """The pair condition's formula, ``Υ_ij + Υ_ji − … ≺ 0`` (``i < j``)."""
        raise NotImplementedError  # pragma: no cover - every subclass defines it


def _only_variable(X: Aff) -> Any:
    """The one variable of a declared slack block ``X`` (``prog.symmetric``/``prog.full``)."""
    (v,) = X.variables()
    return v


def _block_matrix(var: dict, r: int, s: int) -> KronAff:
    """``𝕏 = [X_ij]`` (``X_ji = X_ijᵀ``, or ``X_ij`` for a symmetric one) factored by selectors:
    ``H = (e_i ⊗ I) X_ij (e_j ⊗ I)ᵀ`` for ``i < j``, half of it for ``i = j``; ``var[i, j]``
    (``i ≤ j``) the variables."""
    E = np.eye(r * s).reshape(r * s, r, s).transpose(1, 0, 2)  # E[i] = e_i ⊗ I_s
    f = {var[i, j]: ((0.5 if i == j else 1.0) * E[i][None], E[j][None])
         for i in range(r) for j in range(i, r)}
    return KronAff(np.zeros((r * s, r * s)), f)


def _factored(s: int, r: int, terms: list[tuple[Combination, Aff]]) -> bool:
    """Whether a slack relaxation builds its LMIs factored (`FACTORED_MIN_BLOCK`,
    `FACTORED_MIN_RULES`; the blocks themselves factored)."""
    return (s >= FACTORED_MIN_BLOCK and r >= FACTORED_MIN_RULES
            and all(isinstance(F, KronAff) for _, F in terms))


#: `_SlackPairs` (Liu–Zhang, Kim–Lee) and `Fang` keep their LMIs factored (`KronAff`) for Υ
#: blocks of at least `FACTORED_MIN_BLOCK` rows (s) and at least `FACTORED_MIN_RULES` rules
#: (r): their r (r + 1) / 2 slack variables (per 𝕏) of s² entries then enter the built-in IPM's Schur complement
#: by their selectors, not as dense coefficient arrays (𝕏 alone carries (r s)² × r (r + 1) s² / 2
#: numbers: 1.3e7 at s = 8, r = 8). With smaller blocks or fewer rules the dense path was the
#: faster one (its cost grows like r⁶ s⁶; the factored path's per pair of slack variables is
#: mostly fixed): end to end 0.15–0.95× from s = 8, r = 4 on, 1.4–1.9× at r = 2, slower at
#: s = 4 (docs/performance.md, "Eleventh session").
FACTORED_MIN_BLOCK = 8
FACTORED_MIN_RULES = 4


class LiuZhang(_SlackPairs):
    """Liu–Zhang slack-matrix relaxation: ``Υ_ii ≺ X_ii``, ``Υ_ij + Υ_ji ⪯ X_ij + X_ijᵀ``, ``𝕏 ≺ 0``.

    For ``r`` vertices and blocks of size ``s`` it declares ``X_ii`` (symmetric) and ``X_ij``,
    ``i < j`` (full), all ``s × s``, and adds ``r(r+1)/2`` LMIs of size ``s`` plus one of size
    ``r s``. Pairs are never dropped as implied (the slack ``X_ij`` must still be bounded by
    ``Υ_ij + Υ_ji``). All its LMIs are strict here (the paper's non-strict pair conditions
    with a strict ``𝕏 ≺ 0`` are implied by the strict ones; strictness only costs the margin).
    Each ``X_ij`` transforms like its Υ block under a state scaling (``Υ = D Υ̃ D`` gives
    ``X_ij = D X̃_ij D`` and ``𝕏 = (I_r ⊗ D) 𝕏̃ (I_r ⊗ D)``, the same conditions): declared with
    the builder's ``scale`` law — ``("T", "T")`` (``D = I_q ⊗ T``) for region LMIs,
    ``("Tinv", "Tinv")`` for the observer, ``diag(T, I, I)`` / ``diag(T, I, T, I)`` for the
    bounded real lemma (Liu & Zhang 2003 use the same slack matrices for their H∞ designs;
    here the ``Υ_ij`` are the bounded-real-lemma blocks of ``tstoolbox.lmi.problems.hinf``).

    Contains Tanaka–Wang (``X_ii = Υ_ii / 2``, ``X_ij = 0``); it is *not* a superset of Tuan in
    general (docs/theory.md), though it is on the classic three-rule map.

    Examples
    --------
    >>> [c.label for c in LiuZhang().combinations(3)]
    ['(0,0)', '(1,1)', '(2,2)', '(0,1)+(1,0)', '(0,2)+(2,0)', '(1,2)+(2,1)']
    """

    name = "liu-zhang"
    reference = "Liu & Zhang, IEEE Trans. Fuzzy Syst. 11(6):830-839, 2003"
    description = ("Liu–Zhang conditions Υ_ii ≺ X_ii, Υ_ij + Υ_ji ⪯ X_ij + X_ijᵀ (i < j) and "
                   "[X_ij] ≺ 0 with slack matrices X_ij")
    dedup = False
    prefix = "LZ"

    _short = "LZ"
    _who = "LiuZhang"
    _big_formula = "𝕏 = [X_ij] ≺ 0 (X_ji = X_ijᵀ)"

    def _declare_slack(self, prog: LMIProgram, tag: str, r: int, s: int,
                       scale: ScaleLaw) -> dict[tuple[int, int], Any]:
        Xs: dict[tuple[int, int], Any] = {}
        for i in range(r):
            Xs[i, i] = prog.symmetric(f"{self.prefix}[{tag}] X{i},{i}", s, scale=scale)
        for i, j in itertools.combinations(range(r), 2):
            Xs[i, j] = prog.full(f"{self.prefix}[{tag}] X{i},{j}", s, s, scale=scale)
            Xs[j, i] = Xs[i, j].T
        return Xs

    def _pair_formula(self, i: int, j: int, formula: str) -> str:
        return f"Υ_{i},{j} + Υ_{j},{i} − X_{i},{j} − X_{i},{j}ᵀ ≺ 0{formula}"


class KimLee(_SlackPairs):
    """Kim–Lee slack-matrix relaxation: symmetric ``X_ij = X_ji`` collected in one block LMI.

    Conditions (Kim & Lee, "New approaches to relaxed quadratic stability condition of fuzzy
    control systems", IEEE Trans. Fuzzy Syst. 8(5):523-534, 2000, in the ``Υ_ij`` form of
    this module): symmetric slack matrices ``X_ii`` and ``X_ij = X_ji`` (``i < j``), all of
    the ``Υ`` blocks' size ``s``, with

        Υ_ii ≺ X_ii,        Υ_ij + Υ_ji ⪯ 2 X_ij  (i < j),        𝕏 = [X_ij] ≺ 0   (r s × r s).

    Why sufficient: for ``ζ ≠ 0`` and memberships ``h`` (``h_i ≥ 0``, ``Σ h_i = 1``),

        ζᵀ(Σ_ij h_i h_j Υ_ij)ζ = Σ_i h_i² ζᵀΥ_iiζ + Σ_{i<j} h_i h_j ζᵀ(Υ_ij + Υ_ji)ζ
                               < Σ_i h_i² ζᵀX_iiζ + 2 Σ_{i<j} h_i h_j ζᵀX_ijζ
                               = (h ⊗ ζ)ᵀ 𝕏 (h ⊗ ζ) < 0,

    the first inequality strict because ``Σ h_i² > 0``. Place in the hierarchy (each claim is
    a substitution, so an inclusion of feasible sets at every plant):

    * Kim–Lee ⊇ Tanaka–Wang: ``X_ii = Υ_ii / 2``, ``X_ij = 0`` solves it from a Tanaka–Wang
      solution (``Υ_ii ≺ Υ_ii/2`` as ``Υ_ii ≺ 0``; ``𝕏`` is block-diagonal ``≺ 0``).
    * Kim–Lee ⊆ Liu–Zhang: it *is* Liu–Zhang with the off-diagonal slack restricted to
      symmetric blocks (``X_ij + X_ijᵀ = 2 X_ij``). Liu & Zhang (2003) drop that restriction.
    * No inclusion with Tuan or Pólya is claimed (Liu–Zhang itself contains neither in
      general, see [LiuZhang][tstoolbox.lmi.LiuZhang]).

    All LMIs are strict (the paper's non-strict pair conditions with a strict ``𝕏 ≺ 0`` are
    implied up to the margin). The slack blocks transform like the ``Υ`` blocks under the
    state scaling (``X_ij = D X̃_ij Dᵀ`` for ``Υ = D Υ̃ Dᵀ``), so they are declared with the
    builder's ``scale`` law exactly as Liu–Zhang's; every front end that accepts Liu–Zhang
    (PDC and its regions, ``verify_pdc``, H∞, observers, domain, decay, fuzzy Lyapunov …)
    accepts this one through the same [Relaxation.add_lmis][tstoolbox.lmi.Relaxation.add_lmis].
    Pairs are never dropped as implied (the slack must still be bounded).

    Examples
    --------
    >>> [c.label for c in KimLee().combinations(2)]
    ['(0,0)', '(1,1)', '(0,1)+(1,0)']
    """

    name = "kim-lee"
    reference = "Kim & Lee, IEEE Trans. Fuzzy Syst. 8(5):523-534, 2000"
    description = ("Kim–Lee conditions Υ_ii ≺ X_ii, Υ_ij + Υ_ji ⪯ 2X_ij (i < j) and [X_ij] ≺ 0 "
                   "with symmetric slack matrices X_ij = X_ji")
    dedup = False
    prefix = "KL"

    _short = "KL"
    _who = "KimLee"
    _big_formula = "𝕏 = [X_ij] ≺ 0 (X_ij = X_ji symmetric)"

    def _declare_slack(self, prog: LMIProgram, tag: str, r: int, s: int,
                       scale: ScaleLaw) -> dict[tuple[int, int], Any]:
        Xs: dict[tuple[int, int], Any] = {}
        for i, j in itertools.combinations_with_replacement(range(r), 2):
            Xs[i, j] = prog.symmetric(f"{self.prefix}[{tag}] X{i},{j}", s, scale=scale)
            Xs[j, i] = Xs[i, j]
        return Xs

    def _pair_formula(self, i: int, j: int, formula: str) -> str:
        return f"Υ_{i},{j} + Υ_{j},{i} − 2X_{i},{j} ≺ 0{formula}"


def _triples(r: int) -> list[tuple[int, int, int]]:
    """The multisets ``{i, j, k}`` of ``0 … r−1`` as sorted triples (``C(r+2, 3)`` of them)."""
    return list(itertools.combinations_with_replacement(range(r), 3))


def _orderings(alpha: tuple[int, int, int]) -> list[tuple[int, int, int]]:
    """The distinct ordered triples ``(i, j, k)`` whose multiset is ``alpha``."""
    return sorted({(a, b, c) for a, b, c in itertools.permutations(alpha)})


class Fang(Relaxation):
    """Fang et al.'s triple-sum relaxation: ``Σ h_i h_j h_k`` with slack ``X^(k)_ij`` per ``k``.

    After Fang, Liu, Kau, Hong & Lee, "A new LMI-based approach to relaxed quadratic
    stabilization of T–S fuzzy control systems", IEEE Trans. Fuzzy Syst. 14(3):386-397, 2006,
    Theorem 5, in the ``Υ_ij`` form of this module (derived here, not transcribed).

    **The sums.** Because ``Σ_k h_k = 1``,

        Σ_ij h_i h_j Υ_ij = Σ_ijk h_i h_j h_k Υ_ij = Σ_α h^α Γ_α,   Γ_α = Σ_{(i,j,k) ∈ π(α)} Υ_ij,

    where ``α`` runs over the multisets ``{i, j, k}`` (``C(r+2, 3)`` of them), ``π(α)`` over
    their distinct orderings and ``h^α = h_i h_j h_k ≥ 0``.

    **The slack.** For every ``k`` a block matrix ``𝕏_k = [X^(k)_ij]_{i,j}`` (``X^(k)_ji =
    X^(k)_ijᵀ``, ``X^(k)_ii`` symmetric, blocks of the ``Υ`` size). The conditions are

        Γ_α − Σ_{(i,j,k) ∈ π(α)} X^(k)_ij ≺ 0   (every multiset α),     𝕏_k ≺ 0   (every k).

    (The sum of the slack over ``π(α)`` is symmetric: an ordering ``(i, j, k)`` with ``i ≠ j``
    comes with ``(j, i, k)``.)

    **Why sufficient.** For ``ζ ≠ 0``, with ``Σ_α h^α |π(α)| = (Σ h)³ = 1`` some ``h^α > 0``:

        ζᵀ(Σ_ij h_i h_j Υ_ij)ζ = Σ_α h^α ζᵀΓ_αζ < Σ_α h^α Σ_{π(α)} ζᵀX^(k)_ijζ
                               = Σ_k h_k (h ⊗ ζ)ᵀ 𝕏_k (h ⊗ ζ) ≤ 0.

    **Place in the hierarchy** (substitutions, hence inclusions at every plant):

    * Fang ⊇ Liu–Zhang: ``X^(k)_ij = X_ij`` for every ``k``; then ``𝕏_k = 𝕏 ≺ 0`` and each
      multiset condition is a sum of Liu–Zhang conditions — ``{i,i,i}``: ``Υ_ii − X_ii``;
      ``{i,i,j}``: ``(Υ_ii − X_ii) + (Υ_ij + Υ_ji − X_ij − X_ijᵀ)``; ``{i,j,l}`` distinct: the
      three pair conditions. Hence also Fang ⊇ Kim–Lee ⊇ Tanaka–Wang.
    * Fang ⊇ Pólya(1): ``Γ_α`` is exactly the Pólya coefficient of degree 1; take
      ``X^(k)_ij = −ε δ_ij I`` (``𝕏_k = −εI ≺ 0``) with ``ε`` small.
    * Fang vs Tuan: no inclusion is claimed (as for Liu–Zhang).

    It declares ``r · r(r+1)/2`` slack blocks and ``C(r+2, 3)`` LMIs of the ``Υ`` size plus
    ``r`` of size ``r s``. All strict. The slack transforms like the ``Υ`` blocks under the
    state scaling and is declared with the builder's ``scale`` law (as Liu–Zhang's), so every
    front end that takes Liu–Zhang takes this one. Nothing is dropped as implied.

    Examples
    --------
    >>> c = Fang().combinations(2)
    >>> [x.label for x in c]
    ['{0,0,0}', '{0,0,1}', '{0,1,1}', '{1,1,1}']
    >>> c[1].weights   # Γ_{0,0,1} = Υ_00 + Υ_01 + Υ_10
    ((0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0))
    """

    drops_non_cofiring = True
    name = "fang"
    reference = ("Fang, Liu, Kau, Hong & Lee, IEEE Trans. Fuzzy Syst. 14(3):386-397, 2006, "
                 "Theorem 5")
    description = ("Fang et al. triple-sum conditions: Σ_{π(α)} (Υ_ij − X^(k)_ij) ≺ 0 for every "
                   "multiset α = {i,j,k} and [X^(k)_ij]_ij ≺ 0 for every k")
    dedup = False
    prefix = "FANG"

    def __init__(self) -> None:
        #: combination label → multiset ``(i, j, k)`` (set by `combinations`)
        self.alphas: dict[str, tuple[int, int, int]] = {}
        #: number of rules the combinations were built for
        self.resolved: int | None = None

    def combinations(self, r: int, implied: Implied = _never) -> list[Combination]:
        owner = Fang()
        owner.absent = self.absent
        owner.resolved = r
        out = []
        for alpha in _triples(r):
            counts: dict[tuple[int, int], float] = {}
            for i, j, _k in _orderings(alpha):
                counts[i, j] = counts.get((i, j), 0.0) + 1.0
            label = "{" + ",".join(str(v) for v in alpha) + "}"
            owner.alphas[label] = alpha
            out.append(Combination(label, tuple((i, j, w) for (i, j), w in sorted(counts.items())),
                                   owner=owner))
        return out

    def add_lmis(self, prog: LMIProgram, terms: list[tuple[Combination, Aff]], *, tag: str,
                 formula: str = "", scale: ScaleLaw | None = None) -> None:
        if not terms:
            return
        owner = terms[0][0].owner
        if not isinstance(owner, Fang) or owner.resolved is None:
            raise ValueError("Fang.add_lmis needs the combinations of its combinations(r)")
        r = owner.resolved
        s = terms[0][1].shape[0]
        X: dict[tuple[int, int, int], Any] = {}
        scale = slack_law(terms, scale)
        for k in range(r):
            for i, j in itertools.combinations_with_replacement(range(r), 2):
                name = f"{self.prefix}[{tag}] X{i},{j}|{k}"
                if i == j:
                    X[i, i, k] = prog.symmetric(name, s, scale=scale)
                else:
                    X[i, j, k] = prog.full(name, s, s, scale=scale)
                    X[j, i, k] = X[i, j, k].T
        # factored as Liu–Zhang's (`_factored`): each slack appearance −X^(k)_ij one more term
        factored = _factored(s, r, terms)
        eye = np.eye(s)[None]
        seen = set()
        for combo, F in terms:
            alpha = owner.alphas.get(combo.label)
            if alpha is None:  # pragma: no cover - combinations() never produces this
                raise ValueError(f"Fang cannot use combination {combo.label}")
            if factored:  # −Σ_π X^(k)_ij, symmetrized: H = −½ X^(k)_ij per appearance
                assert isinstance(F, KronAff)
                count: dict[Any, int] = {}
                for i, j, k in _orderings(alpha):
                    v = _only_variable(X[min(i, j), max(i, j), k])
                    count[v] = count.get(v, 0) + 1
                G: Aff = KronAff(F.const, {**F.factors,
                                           **{v: (-0.5 * c * eye, eye) for v, c in count.items()}})
            else:
                G = F
                for i, j, k in _orderings(alpha):
                    G = G - X[i, j, k]
            prog.add(f"{tag} FANG {combo.label}", G, "strict",
                     f"Γ_{combo.label} − Σ_π X^(k)_ij ≺ 0 (Γ = {combo.formula[:-4]}){formula}")
            seen.add(alpha)
        absent = set(owner.absent)
        want = {a for a in _triples(r)
                if not any((x, y) in absent for x, y in itertools.combinations(a, 2))}
        if not want <= seen:
            raise ValueError("Fang.add_lmis needs the combination of every multiset {i,j,k} "
                             "(but those with two rules that never fire together)")
        for k in range(r):
            big = (_block_matrix({(i, j): _only_variable(X[i, j, k]) for i in range(r)
                                  for j in range(i, r)}, r, s) if factored
                   else bmat([[X[i, j, k] for j in range(r)] for i in range(r)]))
            prog.add(f"{tag} FANG 𝕏{k}", big, "strict", f"𝕏_{k} = [X^({k})_ij] ≺ 0")


class SalaArino(Relaxation):
    """Membership-shape relaxation: proven bounds of ``h_i`` and ``h_i h_j`` as multiplier terms.

    After Sala & Ariño, "Relaxed stability and performance conditions for Takagi–Sugeno fuzzy
    systems with knowledge on membership function overlap", IEEE Trans. Syst. Man Cybern. B
    37(3):727-732, 2007 (the idea: what is known of the memberships' overlap enters the
    conditions through multipliers, S-procedure fashion); derived here for this module's
    ``Υ_ij``, not transcribed.

    **The knowledge.** Over the model's region (the validity box of sympy memberships, the
    premise box of a sector-product model) the toolbox *proves* bounds
    ``a_i ≤ h_i ≤ b_i`` and ``α_ij ≤ h_i h_j ≤ β_ij`` (``i ≤ j``) by interval arithmetic
    ([membership_bounds][tstoolbox.model.memberships.membership_bounds]; the classic one:
    ``h_1 h_2 = w(1 − w) ≤ 1/4`` for one sector premise). With ``σ = Σ_k h_k = 1`` each is a
    quadratic form ``g(h) = hᵀ G h ≥ 0``:

        h_i σ − a_i σ² ≥ 0,   b_i σ² − h_i σ ≥ 0,   h_i h_j − α_ij σ² ≥ 0,   β_ij σ² − h_i h_j ≥ 0,

    ``G_kl = ½(δ_ik + δ_il) − a_i``, ``b_i − ½(δ_ik + δ_il)``,
    ``½(δ_ik δ_jl + δ_jk δ_il) − α_ij``, ``β_ij − ½(δ_ik δ_jl + δ_jk δ_il)`` (``i < j``; only
    the bounds that say more than ``informative`` beyond ``0 ≤ h_i ≤ 1``,
    ``0 ≤ h_i h_j ≤ 1/4``, see `multipliers`).

    **The conditions.** One multiplier ``S_g ≻ 0`` (of the ``Υ`` blocks' size) per bound and

        Υ'_ij = Υ_ij + Σ_g G^g_ij S_g,

    on which the shape-independent ``base`` relaxation (default Liu–Zhang) is imposed.

    **Why sufficient.** For ``ζ ≠ 0`` and ``h = h(x)``, ``x`` in the region: ``g(h) ≥ 0``, so
    ``ζᵀ(Σ h_i h_j Υ_ij)ζ = ζᵀ(Σ h_i h_j Υ'_ij)ζ − Σ_g g(h) ζᵀS_gζ ≤ ζᵀ(Σ h_i h_j Υ'_ij)ζ < 0``,
    the last by the base relaxation (valid for any memberships, these included). It holds
    where the bounds do: in the region (the certificate says so).

    **Place in the hierarchy.** ⊇ ``base`` (``S_g → 0``; the multipliers are strict, so up to
    the margin), hence with the default ⊇ Liu–Zhang ⊇ Kim–Lee ⊇ Tanaka–Wang, and with
    ``base="fang"`` ⊇ Fang ⊇ Pólya(1). [RegionWise][tstoolbox.lmi.blocks.relaxations.RegionWise] splits the region
    into cells with per-cell bounds and multipliers, one common ``X``: ``RegionWise(cells=1)``
    is this relaxation, and ``RegionWise(cells=2k)`` ⊇ ``RegionWise(cells=k)`` (every child
    cell's bounds are at least as tight as its parent's, and tightening a bound by ``δ`` adds
    ``−δ S_g`` to every ``Υ'_kl``, which keeps every base combination, all of non-negative
    weights, negative: the parent's solution solves the child's conditions, with the
    multipliers of the bounds that only the child finds informative taken small — up to the
    margin, as for the base).

    Front ends pass the model (``combos_for(..., model=)``); a model whose memberships cannot
    be bounded (a Python callable, partitions, no premises) is refused naming the
    alternative. It declares, per cell, at most ``2r + r(r−1)`` multipliers and the base's
    slack.

    Examples
    --------
    >>> SalaArino().label, SalaArino("fang").label
    ('sala-arino', 'sala-arino(base=fang)')
    """

    name = "sala-arino"
    reference = ("Sala & Ariño, IEEE Trans. Syst. Man Cybern. B 37(3):727-732, 2007 (membership "
                 "overlap knowledge as multipliers)")
    description = ("membership-shape conditions: the base relaxation on Υ_ij + Σ_g G^g_ij S_g "
                   "with multipliers S_g ≻ 0 of the proven bounds of h_i and h_i h_j over the "
                   "model's region")
    dedup = False
    drops_non_cofiring = False
    #: the number of cells per side of the region (RegionWise sets it)
    cells = 1
    #: the front ends bind the model's memberships (``combos_for``)
    needs_memberships = True
    prefix = "SA"

    def __init__(self, base: str | Relaxation = "liu-zhang") -> None:
        b = get_relaxation(base)
        if getattr(b, "needs_memberships", False):
            raise InvalidInputError(
                f"base must be a shape-independent relaxation ('liu-zhang', 'fang', "
                f"'tanaka-wang', ...); received {b.label!r}.")
        self.base = b
        #: the proven bounds per cell (set by `bind`)
        self.bounds: tuple[Any, ...] | None = None
        self.resolved: int | None = None
        self.where = ""

    @property
    def label(self) -> str:
        extra = [] if self.base.name == "liu-zhang" else [f"base={self.base.label}"]
        if type(self) is not SalaArino:
            extra.insert(0, f"cells={self.cells}")
        return self.name + (f"({', '.join(extra)})" if extra else "")

    def __repr__(self) -> str:
        return f"{type(self).__name__}(base={self.base.label!r})"

    def bind(self, model: Any, r: int) -> SalaArino:
        """A copy carrying the proven bounds of ``model``'s memberships (its ``r`` rules)."""
        if model is None or model.n_vertices != r:
            raise InvalidInputError(
                f"relaxation={self.label!r} uses the model's memberships, and this front end "
                "does not pass them (its Υ_ij are not indexed by the model's rules); use a "
                "shape-independent relaxation here ('fang', 'liu-zhang', 'polya').")
        out = copy.copy(self)
        out.bounds = tuple(membership_bounds(model, self.cells))
        out.where = ("the validity box" if getattr(model, "membership", None) is not None
                     else "the premise box")
        out.resolved = r
        return out

    def combinations(self, r: int, implied: Implied = _never) -> list[Combination]:
        if self.bounds is None:
            raise InvalidInputError(
                f"relaxation={self.label!r} needs the model's memberships: it is resolved by "
                "a front end given the model (pdc_synthesis, verify_pdc, ...), not alone.")
        owner = copy.copy(self)
        owner.resolved = r
        return [Combination(f"({i},{j})", ((i, j, 1.0),), owner=owner)
                for i in range(r) for j in range(r)]

    def assumption(self, r: int | None = None) -> str | None:
        return (f"The {self.label} conditions use the model's own memberships: they hold for "
                f"the memberships of the model at points of {self.where or 'its region'} "
                f"(their bounds over {len(self.bounds or ())} cell(s) proven by interval "
                "arithmetic), not for arbitrary memberships.")

    #: a bound enters only when it says more than ``τ`` beyond what every membership
    #: satisfies (``0 ≤ h_i ≤ 1``, ``0 ≤ h_i h_j ≤ 1/4`` for ``i ≠ j``): each multiplier is a
    #: strict LMI, and near-trivial ones only cost the margin. The rule is monotone (a
    #: tighter bound never drops out), which the cells' inclusion needs.
    informative = 1e-3

    def multipliers(self, cell: Any, r: int) -> list[tuple[str, np.ndarray]]:
        """The quadratic forms ``G`` (r × r) of the informative bounds of one cell, labelled."""
        ones = np.ones((r, r))
        eye = np.eye(r)
        tau = self.informative
        out = []
        for i in range(r):
            half = 0.5 * (np.outer(eye[i], np.ones(r)) + np.outer(np.ones(r), eye[i]))
            if cell.lo[i] > tau:
                out.append((f"h{i} ≥ {cell.lo[i]:.3g}", half - cell.lo[i] * ones))
            if cell.hi[i] < 1.0 - tau:
                out.append((f"h{i} ≤ {cell.hi[i]:.3g}", cell.hi[i] * ones - half))
        for i, j in itertools.combinations(range(r), 2):
            E = 0.5 * (np.outer(eye[i], eye[j]) + np.outer(eye[j], eye[i]))
            if cell.plo[i, j] > tau / 4:
                out.append((f"h{i}h{j} ≥ {cell.plo[i, j]:.3g}", E - cell.plo[i, j] * ones))
            if cell.phi[i, j] < (1.0 - tau) / 4:
                out.append((f"h{i}h{j} ≤ {cell.phi[i, j]:.3g}", cell.phi[i, j] * ones - E))
        return out

    def add_lmis(self, prog: LMIProgram, terms: list[tuple[Combination, Aff]], *, tag: str,
                 formula: str = "", scale: ScaleLaw | None = None) -> None:
        if not terms:
            return
        owner = terms[0][0].owner
        if not isinstance(owner, SalaArino) or owner.bounds is None or owner.resolved is None:
            raise ValueError("SalaArino.add_lmis needs the combinations of a bound relaxation")
        r = owner.resolved
        U = {(c.weights[0][0], c.weights[0][1]): F for c, F in terms}
        if set(U) != {(i, j) for i in range(r) for j in range(r)}:
            raise ValueError("SalaArino.add_lmis needs every Υ_ij (i, j < r)")
        s = terms[0][1].shape[0]
        law = slack_law(terms, scale)
        for c, cell in enumerate(owner.bounds):
            Up = dict(U)
            for k, (what, G) in enumerate(owner.multipliers(cell, r)):
                S = prog.symmetric(f"{self.prefix}[{tag}] S{c}.{k}", s, scale=law)
                prog.add(f"{tag} SA cell{c} S{k}", -S, "strict",
                         f"S ≻ 0 (multiplier of {what} on cell {c})")
                for i in range(r):
                    for j in range(r):
                        if G[i, j] != 0.0:
                            Up[i, j] = Up[i, j] + float(G[i, j]) * S
            combos = owner.base.combinations(r)
            built = []
            for combo in combos:
                F: Aff | None = None
                for i, j, w in combo.weights:
                    term = Up[i, j] * w
                    F = term if F is None else F + term
                assert F is not None
                built.append((combo, F))
            base_owner = combos[0].owner if combos and combos[0].owner is not None else owner.base
            base_owner.add_lmis(prog, built, tag=f"{tag} SA cell{c}",
                                formula=f" (Υ' = Υ + Σ G S, cell {c}){formula}", scale=law)


class RegionWise(SalaArino):
    """Region-wise membership bounds: the region split into ``cells`` per side, one common X.

    After Narimani & Lam, "Relaxed LMI-based stability conditions for Takagi–Sugeno fuzzy
    control systems using regional-membership-function-shape-dependent analysis approach",
    IEEE Trans. Fuzzy Syst. 17(5):1221-1228, 2009: the premise space (here the region of
    [SalaArino][tstoolbox.lmi.blocks.relaxations.SalaArino]: the validity box along the states
    the memberships depend on, or the premise box) is split into ``cells^d`` cells; on each
    the membership bounds are proven separately and the conditions of ``SalaArino`` are
    imposed with their own multipliers and base slack, all with the one ``X`` (and the one
    set of gains) of the design. Sufficient: every state of the region lies in some cell,
    where that cell's bounds hold. ``RegionWise(cells=1)`` is ``SalaArino``;
    ``RegionWise(cells=2k)`` ⊇ ``RegionWise(cells=k)`` (see ``SalaArino``).

    Examples
    --------
    >>> RegionWise(cells=4).label
    'region-wise(cells=4)'
    """

    name = "region-wise"
    reference = ("Narimani & Lam, IEEE Trans. Fuzzy Syst. 17(5):1221-1228, 2009 (regional "
                 "membership-function-shape-dependent analysis)")
    description = ("region-wise membership-shape conditions: per cell of the region, the "
                   "sala-arino conditions with that cell's proven membership bounds, one "
                   "common X")
    prefix = "RW"

    def __init__(self, cells: int = 2, base: str | Relaxation = "liu-zhang") -> None:
        if not isinstance(cells, (int, np.integer)) or isinstance(cells, bool) or cells < 1:
            raise InvalidInputError(
                f"RegionWise: cells (the number of cells per side of the region) must be an "
                f"int >= 1; received {cells!r}.")
        super().__init__(base)
        self.cells = int(cells)

    def __repr__(self) -> str:
        return f"RegionWise(cells={self.cells}, base={self.base.label!r})"


#: The relaxations known by name (`register_relaxation` adds one).
RELAXATIONS: dict[str, type[Relaxation]] = {
    "none": NoRelaxation,
    "tanaka-wang": TanakaWang,
    "tanaka-ikeda-wang": TanakaIkedaWang,
    "tuan": Tuan,
    "polya": Polya,
    "liu-zhang": LiuZhang,
    "kim-lee": KimLee,
    "fang": Fang,
    "sala-arino": SalaArino,
    "region-wise": RegionWise,
}
_NAMES = RELAXATIONS


def register_relaxation(cls: type[Relaxation]) -> type[Relaxation]:
    """Make ``cls`` (a Relaxation subclass with a ``name``) available by name everywhere.

    Usable as a class decorator; a Relaxation *instance* can always be passed directly.
    """
    if not (isinstance(cls, type) and issubclass(cls, Relaxation)) or not cls.name:
        raise InvalidInputError(
            f"register_relaxation needs a Relaxation subclass with a name; received {cls!r}.")
    RELAXATIONS[cls.name.lower()] = cls
    return cls


def get_relaxation(relaxation: str | Relaxation) -> Relaxation:
    """Resolve a relaxation name (``"none"``, ``"tanaka-wang"``, ``"tanaka-ikeda-wang"``,
    ``"tuan"``, ``"polya"``, …); by name, ``"tanaka-ikeda-wang"`` assumes any memberships
    (``s = r``): give ``TanakaIkedaWang(fire_together=…, s=…)`` for a sparser firing structure."""
    if isinstance(relaxation, Relaxation):
        return relaxation
    if isinstance(relaxation, str) and relaxation.lower() in RELAXATIONS:
        return RELAXATIONS[relaxation.lower()]()
    raise InvalidInputError(
        f"relaxation must be one of {sorted(RELAXATIONS)} or a Relaxation instance; "
        f"received {relaxation!r}."
    )
