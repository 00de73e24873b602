"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.problems.nonquadratic`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .problems.nonquadratic import NonQuadraticDesign, NonQuadraticSynthesis, nonquadratic_synthesis

__all__ = ["NonQuadraticDesign", "NonQuadraticSynthesis", "nonquadratic_synthesis"]

warnings.warn("tstoolbox.lmi.nonquadratic is deprecated: import from "
              "tstoolbox.lmi.problems.nonquadratic (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
