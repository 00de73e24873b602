"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.engine.program`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .engine.program import (
    Aff,
    KronAff,
    LMIProgram,
    ScaleLaw,
    StandardForm,
    Variable,
    bmat,
    kron,
    kron_coefficients,
    law_power,
    side_diagonal,
)

__all__ = [
    "Aff", "KronAff", "LMIProgram", "ScaleLaw", "StandardForm", "Variable", "bmat", "kron",
    "kron_coefficients", "law_power", "side_diagonal"
]

warnings.warn("tstoolbox.lmi.program is deprecated: import from "
              "tstoolbox.lmi.engine.program (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
