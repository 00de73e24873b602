"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.problems.pdc`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .._exports import deprecated_names
from .problems.pdc import PDCDesign, PDCProblem, pdc_synthesis

__all__ = ["PDCDesign", "PDCProblem", "pdc_synthesis"]

warnings.warn("tstoolbox.lmi.synthesis is deprecated: import from "
              "tstoolbox.lmi.problems.pdc (moved in issue 21)",
              DeprecationWarning, stacklevel=2)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"PDCSynthesis": ("PDCProblem", PDCProblem)})
