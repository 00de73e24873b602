"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.blocks.lemmas`, `tstoolbox.lmi.problems.hinf`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .blocks.lemmas import bounded_real_lmi
from .problems.hinf import (
    HinfAnalysisProblem,
    HinfProblem,
    HinfResult,
    frozen_hinf_norms,
    hinf_analysis,
    hinf_norm,
    hinf_synthesis,
)

__all__ = [
    "HinfAnalysisProblem", "HinfProblem", "HinfResult", "bounded_real_lmi",
    "frozen_hinf_norms", "hinf_analysis", "hinf_norm", "hinf_synthesis"
]

warnings.warn("tstoolbox.lmi.hinf is deprecated: import from "
              "tstoolbox.lmi.blocks.lemmas, tstoolbox.lmi.problems.hinf (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
