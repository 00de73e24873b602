"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.engine.problem`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .engine.problem import ROLES, Problem, StateData

__all__ = ["ROLES", "Problem", "StateData"]

warnings.warn("tstoolbox.lmi.problem is deprecated: import from "
              "tstoolbox.lmi.engine.problem (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
