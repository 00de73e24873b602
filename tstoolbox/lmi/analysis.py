"""Analysis front ends (kept as an import location): quadratic stability and PDC verification.

The theorems live in their own modules: [stability][tstoolbox.lmi.problems.stability] and
[verify][tstoolbox.lmi.problems.verify].
"""

from __future__ import annotations

from .._exports import deprecated_names
from .blocks.combine import pdc_conditions
from .problems.stability import QuadraticStabilityProblem, quadratic_stability
from .problems.verify import VerifyPDCProblem, verify_pdc

__all__ = ["QuadraticStabilityProblem", "VerifyPDCProblem", "pdc_conditions", "quadratic_stability",
           "verify_pdc"]

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {
    "QuadraticStability": ("QuadraticStabilityProblem", QuadraticStabilityProblem),
    "VerifyPDC": ("VerifyPDCProblem", VerifyPDCProblem),
})
