"""Code generation for embedded targets: C99 headers of TS/PDC controllers.

:func:`export_c_header` writes a self-contained header (``static const float`` gains, the sector
memberships and a ``static inline`` PDC law); :func:`monomial_gains` is the exact rewrite of
``Σ_i h_i(z) K_i`` in the monomial basis that makes the generated law cheap on an FPU-less MCU.
See ``docs/embedded.md``.

>>> from tstoolbox.codegen import export_c_header, monomial_gains
"""

from __future__ import annotations

from .c_header import C_KEYWORDS, export_c_header, render_c_header
from .monomial import (
    FLOAT32_UNIT_ROUNDOFF,
    MonomialGains,
    hadamard_matrix,
    monomial_gains,
    transform_matrix,
)

__all__ = [
    "C_KEYWORDS",
    "FLOAT32_UNIT_ROUNDOFF",
    "MonomialGains",
    "export_c_header",
    "hadamard_matrix",
    "monomial_gains",
    "render_c_header",
    "transform_matrix",
]
