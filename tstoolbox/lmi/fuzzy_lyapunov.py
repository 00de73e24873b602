"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.problems.fuzzy_lyapunov`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .._exports import deprecated_names
from .problems.fuzzy_lyapunov import (
    FuzzyLyapunovDesign,
    FuzzyLyapunovProblem,
    fuzzy_lyapunov_synthesis,
)

__all__ = ["FuzzyLyapunovDesign", "FuzzyLyapunovProblem", "fuzzy_lyapunov_synthesis"]

warnings.warn("tstoolbox.lmi.fuzzy_lyapunov is deprecated: import from "
              "tstoolbox.lmi.problems.fuzzy_lyapunov (moved in issue 21)",
              DeprecationWarning, stacklevel=2)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {
    "FuzzyLyapunovSynthesis": ("FuzzyLyapunovProblem", FuzzyLyapunovProblem),
})
