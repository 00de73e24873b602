"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.problems.nonquadratic`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .._exports import deprecated_names
from .problems.nonquadratic import NonQuadraticDesign, NonQuadraticProblem, nonquadratic_synthesis

__all__ = ["NonQuadraticDesign", "NonQuadraticProblem", "nonquadratic_synthesis"]

warnings.warn("tstoolbox.lmi.nonquadratic is deprecated: import from "
              "tstoolbox.lmi.problems.nonquadratic (moved in issue 21)",
              DeprecationWarning, stacklevel=2)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {
    "NonQuadraticSynthesis": ("NonQuadraticProblem", NonQuadraticProblem),
})
