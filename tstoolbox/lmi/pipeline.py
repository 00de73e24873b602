"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.engine.pipeline`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .engine.pipeline import Solution, blas_single_thread, solve_problem

__all__ = ["Solution", "blas_single_thread", "solve_problem"]

warnings.warn("tstoolbox.lmi.pipeline is deprecated: import from "
              "tstoolbox.lmi.engine.pipeline (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
