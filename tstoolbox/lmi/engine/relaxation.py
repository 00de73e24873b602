"""The relaxation interface the engine knows: a `Combination` of the ``Υ_ij`` and the abstract
`Relaxation` (the concrete relaxations are vocabulary: [tstoolbox.lmi.blocks.relaxations]).

Moved out of ``relaxations`` (issue 21) so that the engine imports no block.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from .program import Aff, LMIProgram, ScaleLaw, block_law

__all__ = ["Combination", "Implied", "Relaxation", "never_implied", "slack_law"]

Implied = Callable[[int, int], bool]


def slack_law(terms: Sequence[tuple[Combination, Aff]], scale: ScaleLaw | None) -> ScaleLaw:
    """The law of a relaxation's slack matrices over ``terms``: ``scale`` when given, else the
    law the block builder marked the blocks with (`tstoolbox.lmi.engine.program.with_law`:
    the region LMIs, the bounded real lemma), else ``("T", "T")`` (``I_q ⊗ T``, a region-type
    block of a state matrix ``X = T X̃ T`` in unscaled time)."""
    if scale is not None:
        return scale
    law = block_law(terms[0][1]) if terms else None
    return ("T", "T") if law is None else law


def never_implied(i: int, j: int) -> bool:
    """The default ``implied``: no pair is implied."""
    return False


@dataclass(frozen=True)
class Combination:
    """One LMI ``Σ w Υ_ij ≺ 0``: ``weights`` holds ``(i, j, w)`` with 0-based ``i, j``."""

    label: str
    weights: tuple[tuple[int, int, float], ...]
    #: set by a relaxation that adds its own variables and LMIs (Liu–Zhang): a builder that
    #: receives only the combinations hands the built matrices to ``owner.add_lmis``
    owner: Relaxation | None = field(default=None, compare=False, repr=False)

    @property
    def total(self) -> float:
        return float(sum(w for _, _, w in self.weights))

    @property
    def formula(self) -> str:
        parts = []
        for i, j, w in self.weights:
            coef = "" if w == 1 else f"{w:g}·"
            parts.append(f"{coef}Υ_{i},{j}")
        return " + ".join(parts) + " ≺ 0"


class Relaxation(ABC):
    """Abstract relaxation: a list of weighted combinations of the Υ_ij.

    A subclass sets ``name`` (the one name used everywhere: the ``relaxation=`` argument,
    ``Certificate.conditions``, sweep labels), ``reference`` and ``description`` (a sentence
    saying why its conditions suffice), and implements `combinations`. ``drops_implied_pairs``
    says whether `combinations` honours ``implied(i, j)`` (pairs whose two cross terms are
    implied by the diagonal ones). A user subclass works in every front end.

    Examples
    --------
    >>> from tstoolbox.lmi.blocks.relaxations import Relaxation, Combination, diagonal
    >>> class DiagonalOnly(Relaxation):   # sufficient only when every pair is implied
    ...     name = "diagonal-only"
    ...     description = "Υ_ii ≺ 0 only"
    ...     def combinations(self, r, implied=lambda i, j: False):
    ...         return diagonal(r)
    >>> DiagonalOnly().label, len(DiagonalOnly().combinations(3))
    ('diagonal-only', 3)
    """

    name: str = ""
    reference: str = ""
    description: str = ""
    drops_implied_pairs: bool = False
    #: may a front end drop every combination that involves a pair ``(i, j)`` of rules that
    #: never fire together (``h_i h_j ≡ 0``, ``TSModel.co_firing``)? True only where the
    #: relaxation's proof survives it (each built-in one says why); False for a user
    #: relaxation unless it says so.
    drops_non_cofiring: bool = False
    #: the pairs ``(i, j)``, ``i < j``, a front end dropped because they never fire together
    #: (set on a copy of the relaxation by ``tstoolbox.lmi.blocks.combine.combos_for``): a
    #: relaxation with LMIs of its own checks that every other pair is there
    absent: frozenset[tuple[int, int]] = frozenset()

    @abstractmethod
    def combinations(self, r: int, implied: Implied = never_implied) -> list[Combination]:
        """The combinations for ``r`` vertices; ``implied(i, j)`` flags redundant pairs."""

    @property
    def label(self) -> str:
        """Short label for tables and sweeps (the name, with parameters if any)."""
        return self.name

    #: may a builder drop combinations whose LMIs are identical? (not when each one is tied to
    #: slack variables of its own)
    dedup: bool = True

    def add_lmis(self, prog: LMIProgram, terms: list[tuple[Combination, Aff]], *, tag: str,
                 formula: str = "", scale: ScaleLaw | None = None) -> None:
        """Add the LMIs for one family ``Σ_ij h_i h_j Υ_ij ≺ 0`` (one region part, one k …).

        A builder computes ``Σ w_ij Υ_ij`` for every combination and hands the list here;
        ``tag`` makes LMI and variable names unique within ``prog``. ``scale`` is the law by
        which a matrix of the blocks' shape maps back from a scaled solve
        (``Υ = left · Υ̃ · right``, ``tstoolbox.lmi.engine.program.ScaleLaw``); None (the
        default): the law the blocks were marked with by the block that built them
        (`slack_law`) — ``(I_q ⊗ T, I_q ⊗ T, p − 1)`` for the region LMIs of an ``X`` of law
        ``(T, T, p)``, the same with ``T⁻¹`` for the observer's ``P``-form, a block-diagonal
        law for the bounded real lemma. Default: one
        strict LMI ``Σ w_ij Υ_ij ≺ 0`` per combination (``scale`` unused). A relaxation with its
        own decision variables ([LiuZhang][tstoolbox.lmi.LiuZhang]) overrides this, declares
        them with ``scale`` and sets ``dedup = False``.
        """
        for combo, F in terms:
            prog.add(f"{tag} {combo.label}", F, "strict", f"{combo.formula}{formula}",
                     symmetric=True)

    def assumption(self, r: int | None = None) -> str | None:
        """What the conditions assume about the memberships beyond ``h_i ≥ 0``, ``Σ h_i = 1``
        (a sentence for the certificate's "where it holds"), or None (nothing: the default)."""
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
