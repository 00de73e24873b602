"""Symbolic front end: sympy equations to an exact TS model with proven premise bounds.

[from_sympy][tstoolbox.from_sympy] factorizes ``f(x, u) = A(x) x + B(x) u``, chooses the premises,
proves their bounds over the state box ([enclose][tstoolbox.model.interval.enclose]) and
returns a [SymbolicTSModel][tstoolbox.symbolic.SymbolicTSModel];
[diagnose][tstoolbox.symbolic.diagnose] says which vertices make a design impossible and which
premise is to blame. See docs/modelling.md.

Examples
--------
>>> from tstoolbox.symbolic import from_sympy, enclose
"""

from __future__ import annotations

from ..model.interval import RangeBound, UnboundedTermError, enclose
from .diagnose import Diagnosis, VertexCheck, diagnose
from .factorize import Factorization, NotFactorizableError
from .model import SymbolicInfo, SymbolicPremise, SymbolicTSModel, from_sympy

__all__ = [
    "Diagnosis",
    "Factorization",
    "NotFactorizableError",
    "RangeBound",
    "SymbolicInfo",
    "SymbolicPremise",
    "SymbolicTSModel",
    "UnboundedTermError",
    "VertexCheck",
    "diagnose",
    "enclose",
    "from_sympy",
]
