"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.blocks.lemmas`, `tstoolbox.lmi.problems.hinf`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .._exports import deprecated_names
from .blocks.lemmas import bounded_real_lmi
from .problems.hinf import (
    HinfAnalysisProblem,
    HinfDesign,
    HinfProblem,
    frozen_hinf_norms,
    hinf_analysis,
    hinf_norm,
    hinf_synthesis,
)

__all__ = [
    "HinfAnalysisProblem",
    "HinfDesign",
    "HinfProblem",
    "bounded_real_lmi",
    "frozen_hinf_norms",
    "hinf_analysis",
    "hinf_norm",
    "hinf_synthesis"
]

warnings.warn("tstoolbox.lmi.hinf is deprecated: import from "
              "tstoolbox.lmi.blocks.lemmas, tstoolbox.lmi.problems.hinf (moved in issue 21)",
              DeprecationWarning, stacklevel=2)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"HinfResult": ("HinfDesign", HinfDesign)})
