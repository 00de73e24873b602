"""LMI analysis and design for TS models: regions, PDC verification and synthesis, LQR-then-verify.

Everything returns a checked :class:`Certificate` (see :mod:`tstoolbox.lmi.certificate`).
"""

from __future__ import annotations

from .analysis import quadratic_stability, verify_pdc
from .backends import Backend
from .certificate import Certificate, LMICheck
from .lqr import LQRVerifyResult, lqr_then_verify
from .relaxations import NoRelaxation, Polya, Relaxation, TanakaWang, Tuan
from .synthesis import PDCDesign, pdc_synthesis

__all__ = [
    "Backend",
    "Certificate",
    "LMICheck",
    "LQRVerifyResult",
    "NoRelaxation",
    "PDCDesign",
    "Polya",
    "Relaxation",
    "TanakaWang",
    "Tuan",
    "lqr_then_verify",
    "pdc_synthesis",
    "quadratic_stability",
    "verify_pdc",
]
