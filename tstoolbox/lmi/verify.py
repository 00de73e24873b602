"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.blocks.combine`, `tstoolbox.lmi.engine.inputs`, `tstoolbox.lmi.problems.verify`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .._exports import deprecated_names
from .blocks.combine import identical_B, pdc_conditions
from .engine.inputs import check_gains
from .problems.verify import VerifyPDCProblem, verify_many, verify_pdc

__all__ = ["VerifyPDCProblem", "check_gains", "identical_B", "pdc_conditions", "verify_many",
           "verify_pdc"]

warnings.warn("tstoolbox.lmi.verify is deprecated: import from "
              "tstoolbox.lmi.blocks.combine, tstoolbox.lmi.engine.inputs, tstoolbox.lmi.problems.verify (moved in issue 21)",
              DeprecationWarning, stacklevel=2)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"VerifyPDC": ("VerifyPDCProblem", VerifyPDCProblem)})
