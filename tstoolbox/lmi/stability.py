"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.blocks.conditions`, `tstoolbox.lmi.engine.inputs`, `tstoolbox.lmi.problems.stability`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .._exports import deprecated_names
from .blocks.conditions import lyapunov_variable
from .engine.inputs import check_model
from .problems.stability import QuadraticStabilityProblem, quadratic_stability

__all__ = ["QuadraticStabilityProblem", "check_model", "lyapunov_variable", "quadratic_stability"]

warnings.warn("tstoolbox.lmi.stability is deprecated: import from "
              "tstoolbox.lmi.blocks.conditions, tstoolbox.lmi.engine.inputs, tstoolbox.lmi.problems.stability (moved in issue 21)",
              DeprecationWarning, stacklevel=2)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {
    "QuadraticStability": ("QuadraticStabilityProblem", QuadraticStabilityProblem),
})
