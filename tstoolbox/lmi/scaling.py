"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.engine.scaling`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .engine.scaling import (
    DECADES,
    StateScaling,
    balanced_states,
    choose_scaling,
    choose_unit_scaling,
    lyapunov_hint,
    osborne,
    riccati_hint,
    scaling_from_values,
)

__all__ = [
    "DECADES", "StateScaling", "balanced_states", "choose_scaling", "choose_unit_scaling",
    "lyapunov_hint", "osborne", "riccati_hint", "scaling_from_values"
]

warnings.warn("tstoolbox.lmi.scaling is deprecated: import from "
              "tstoolbox.lmi.engine.scaling (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
