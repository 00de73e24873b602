"""Deprecated import location (issue 21): moved to `tstoolbox.lmi.engine.certificate`.

Kept for one release; importing it raises a DeprecationWarning.
"""

from __future__ import annotations

import warnings

from .engine.certificate import (
    DEFAULT_MARGIN,
    Certificate,
    CertificateFields,
    DualCheck,
    LMICheck,
    Verdict,
    check_program,
    dual_check,
    solver_advice,
    solver_words,
    verdict,
)

__all__ = [
    "DEFAULT_MARGIN", "Certificate", "CertificateFields", "DualCheck", "LMICheck",
    "Verdict", "check_program", "dual_check", "solver_advice", "solver_words", "verdict"
]

warnings.warn("tstoolbox.lmi.certificate is deprecated: import from "
              "tstoolbox.lmi.engine.certificate (moved in issue 21)",
              DeprecationWarning, stacklevel=2)
