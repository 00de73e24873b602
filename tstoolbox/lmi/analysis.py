"""Analysis front ends (kept as an import location): quadratic stability and PDC verification.

The theorems live in their own modules: [stability][tstoolbox.lmi.problems.stability] and
[verify][tstoolbox.lmi.problems.verify].
"""

from __future__ import annotations

from .blocks.combine import pdc_conditions
from .problems.stability import QuadraticStability, quadratic_stability
from .problems.verify import VerifyPDC, verify_pdc

__all__ = ["QuadraticStability", "VerifyPDC", "pdc_conditions", "quadratic_stability",
           "verify_pdc"]
