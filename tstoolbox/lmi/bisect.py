"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.engine.bisect`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .engine.bisect import BisectionResult, BisectionStep, bisect_certified

__all__ = ["BisectionResult", "BisectionStep", "bisect_certified"]

warnings.warn("tstoolbox.lmi.bisect is deprecated: import from "
              "tstoolbox.lmi.engine.bisect (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
