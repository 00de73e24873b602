"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.blocks.conditions`, `tstoolbox.lmi.engine.inputs`, `tstoolbox.lmi.problems.domain`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .blocks.conditions import ellipsoid_in_polytope_lmis
from .engine.inputs import x0_validity_guard
from .problems.domain import (
    DomainDesign,
    DomainOfAttraction,
    DomainProblem,
    domain_of_attraction,
    domain_synthesis,
    shape_units,
)

__all__ = [
    "DomainDesign", "DomainOfAttraction", "DomainProblem", "domain_of_attraction",
    "domain_synthesis", "ellipsoid_in_polytope_lmis", "shape_units", "x0_validity_guard"
]

warnings.warn("tstoolbox.lmi.domain is deprecated: import from "
              "tstoolbox.lmi.blocks.conditions, tstoolbox.lmi.engine.inputs, tstoolbox.lmi.problems.domain (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
