"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.problems.lqr_verify`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .._exports import deprecated_names
from .problems.lqr_verify import LQRVerifyDesign, lqr_then_verify

__all__ = ["LQRVerifyDesign", "lqr_then_verify"]

warnings.warn("tstoolbox.lmi.lqr is deprecated: import from "
              "tstoolbox.lmi.problems.lqr_verify (moved in issue 21)",
              DeprecationWarning, stacklevel=2)

#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = deprecated_names(__name__, {"LQRVerifyResult": ("LQRVerifyDesign", LQRVerifyDesign)})
