"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.blocks.conditions`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .blocks.conditions import add_combination_lmis, region_lmi

__all__ = ["add_combination_lmis", "region_lmi"]

warnings.warn("tstoolbox.lmi.conditions is deprecated: import from "
              "tstoolbox.lmi.blocks.conditions (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
