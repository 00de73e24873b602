"""Analysis front ends (kept as an import location): quadratic stability and PDC verification.

The theorems live in their own modules: [stability][tstoolbox.lmi.stability] and
[verify][tstoolbox.lmi.verify].
"""

from __future__ import annotations

from .stability import QuadraticStability, quadratic_stability
from .verify import VerifyPDC, pdc_conditions, verify_pdc

__all__ = ["QuadraticStability", "VerifyPDC", "pdc_conditions", "quadratic_stability",
           "verify_pdc"]
