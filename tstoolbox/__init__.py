"""tstoolbox: Takagi–Sugeno convex modelling and PDC/LMI control design.

Start with :class:`Premise` and :class:`QuasiLPV` to describe a nonlinear model with bounded
premises, :func:`sector_nonlinearity` to get its exact TS model, and :func:`discretize` for a
sampled-data design. Run ``python -m tstoolbox --help`` for where to go next.
"""

from __future__ import annotations

from .discretize import discretize, zoh
from .errors import (
    InvalidInputError,
    NotMultiAffineError,
    OutOfBoundsError,
    SolverError,
    TSToolboxError,
    UnstabilizableError,
)
from .premise import Premise
from .quasilpv import QuasiLPV
from .sector import sector_nonlinearity
from .tsmodel import DiscretizationInfo, TSModel, vertex_bits

__version__ = "0.1.0"

__all__ = [
    "DiscretizationInfo",
    "InvalidInputError",
    "NotMultiAffineError",
    "OutOfBoundsError",
    "Premise",
    "QuasiLPV",
    "SolverError",
    "TSModel",
    "TSToolboxError",
    "UnstabilizableError",
    "__version__",
    "discretize",
    "sector_nonlinearity",
    "vertex_bits",
    "zoh",
]
