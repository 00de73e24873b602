"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.engine.options`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .engine.options import DEFAULT_MARGIN, SolveOptions, merge_options

__all__ = ["DEFAULT_MARGIN", "SolveOptions", "merge_options"]

warnings.warn("tstoolbox.lmi.options is deprecated: import from "
              "tstoolbox.lmi.engine.options (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
