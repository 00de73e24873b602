"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.problems.lqr_verify`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .problems.lqr_verify import LQRVerifyResult, lqr_then_verify

__all__ = ["LQRVerifyResult", "lqr_then_verify"]

warnings.warn("tstoolbox.lmi.lqr is deprecated: import from "
              "tstoolbox.lmi.problems.lqr_verify (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
