"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.problems.decay`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .._exports import deprecated_names
from .problems.decay import (
    DecayRateDesign,
    certified_decay_rate,
    certified_radius,
    max_decay_rate,
    min_disk_radius,
)

__all__ = [
    "DecayRateDesign", "certified_decay_rate", "certified_radius", "max_decay_rate",
    "min_disk_radius"
]

warnings.warn("tstoolbox.lmi.decay is deprecated: import from "
              "tstoolbox.lmi.problems.decay (moved in issue 21)",
              DeprecationWarning, stacklevel=2)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"DecayRateResult": ("DecayRateDesign", DecayRateDesign)})
