"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.problems.observer`, `tstoolbox.lmi.problems.output_feedback`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .problems.observer import (
    ObserverDesign,
    ObserverProblem,
    observer_region_lmi,
    observer_synthesis,
)
from .problems.output_feedback import (
    OutputFeedbackDesign,
    augmented_model,
    output_feedback_synthesis,
)

__all__ = [
    "ObserverDesign", "ObserverProblem", "OutputFeedbackDesign", "augmented_model",
    "observer_region_lmi", "observer_synthesis", "output_feedback_synthesis"
]

warnings.warn("tstoolbox.lmi.observer is deprecated: import from "
              "tstoolbox.lmi.problems.observer, tstoolbox.lmi.problems.output_feedback (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
