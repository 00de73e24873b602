"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.engine.svec`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .engine.svec import svec, svec_len, tril, unsvec, unsvec_blocks

__all__ = ["svec", "svec_len", "tril", "unsvec", "unsvec_blocks"]

warnings.warn("tstoolbox.lmi.svec is deprecated: import from "
              "tstoolbox.lmi.engine.svec (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
