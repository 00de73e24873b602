"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.problems.pdc`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .problems.pdc import PDCDesign, PDCSynthesis, pdc_synthesis

__all__ = ["PDCDesign", "PDCSynthesis", "pdc_synthesis"]

warnings.warn("tstoolbox.lmi.synthesis is deprecated: import from "
              "tstoolbox.lmi.problems.pdc (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
