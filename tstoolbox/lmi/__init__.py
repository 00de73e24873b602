"""LMI analysis and design for TS models: regions, PDC verification and synthesis, LQR-then-verify.

Everything returns a checked :class:`Certificate` (see :mod:`tstoolbox.lmi.certificate`).
"""

from __future__ import annotations

from .analysis import quadratic_stability, verify_pdc
from .backends import Backend
from .certificate import Certificate, LMICheck
from .lqr import LQRVerifyResult, lqr_then_verify
from .relaxations import NoRelaxation, Polya, Relaxation, TanakaWang, Tuan

__all__ = [
    "Backend",
    "Certificate",
    "LMICheck",
    "LQRVerifyResult",
    "NoRelaxation",
    "Polya",
    "Relaxation",
    "TanakaWang",
    "Tuan",
    "lqr_then_verify",
    "quadratic_stability",
    "verify_pdc",
]
