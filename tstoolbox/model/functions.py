"""``φ(v) = g(v)/v`` for the odd nonlinearities ``g`` that vanish at 0: sympy functions without 0/0.

A nonlinearity ``g(v)`` of a *linear form* ``v = Σ_j c_j x_j`` of the states with ``g(0) = 0``
factors as ``g(v) = φ(v) v`` with ``φ`` bounded, and ``v`` then distributes over the states:
``g(v) = Σ_j (c_j φ(v)) x_j`` (the sector-nonlinearity factorization of Tanaka & Wang, *Fuzzy
Control Systems Design and Analysis*, Wiley 2001, ch. 2). sympy has ``sinc = sin(v)/v``; this
module adds, each continued by its limit 1 at ``v = 0``:

* ``tanhc(v) = tanh(v)/v``: even, decreasing in ``|v|`` from 1 to 0;
* ``atanc(v) = atan(v)/v``: even, decreasing in ``|v|`` from 1 to 0;
* ``exprel(v) = (exp(v) - 1)/v = ∫_0^1 exp(s v) ds``: positive and increasing (the name of
  ``scipy.special.exprel``).

sympy would fold ``(tanh(v)/v)·v`` back into ``tanh(v)``; these are opaque functions, so it
cannot. They evaluate in numpy through ``lambdify`` (``_imp_``), have interval enclosures
(`tstoolbox.model.interval`) and C printers (`tstoolbox.codegen.premises_c`).

Examples
--------
>>> import sympy as sp
>>> x = sp.Symbol("x")
>>> tanhc(0), atanc(0), exprel(0)
(1, 1, 1)
>>> f = sp.lambdify([x], tanhc(x) * x)
>>> float(f(0.5)) == float(__import__("numpy").tanh(0.5))
True
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

__all__ = ["QUOTIENTS", "atanc", "exprel", "quotient_of", "tanhc"]


def _np_tanhc(t: Any) -> Any:
    t = np.asarray(t, dtype=float)
    with np.errstate(all="ignore"):
        return np.where(t == 0.0, 1.0, np.tanh(t) / np.where(t == 0.0, 1.0, t))


def _np_atanc(t: Any) -> Any:
    t = np.asarray(t, dtype=float)
    with np.errstate(all="ignore"):
        return np.where(t == 0.0, 1.0, np.arctan(t) / np.where(t == 0.0, 1.0, t))


def _np_exprel(t: Any) -> Any:
    t = np.asarray(t, dtype=float)
    with np.errstate(all="ignore"):
        return np.where(t == 0.0, 1.0, np.expm1(t) / np.where(t == 0.0, 1.0, t))


class _Quotient(sp.Function):
    """``g(v)/v`` continued by 1 at 0 (subclasses set ``_g`` and ``_imp_``)."""

    _g: Any = None
    nargs = 1

    @classmethod
    def eval(cls, arg: Any) -> Any:
        if arg.is_zero:
            return sp.Integer(1)
        if arg.is_Number:  # a number: the value itself (g(a)/a)
            return cls._g(arg) / arg
        return None

    def _eval_rewrite_as_quotient(self, arg: Any, **kwargs: Any) -> Any:
        return type(self)._g(arg) / arg

    def _eval_evalf(self, prec: int) -> Any:
        a = self.args[0]._eval_evalf(prec)
        if a is None or not a.is_Number:  # symbolic argument: evalf its numbers only
            return self.func(a) if a is not None else None
        if a.is_zero:
            return sp.Float(1, prec)
        return (type(self)._g(a) / a)._eval_evalf(prec)

    def fdiff(self, argindex: int = 1) -> Any:
        v = self.args[0]
        return (sp.diff(type(self)._g(v), v) - self) / v

    def _eval_is_real(self) -> Any:
        return self.args[0].is_real


class tanhc(_Quotient):
    """``tanh(v)/v``, 1 at ``v = 0``."""

    _g = sp.tanh
    _imp_ = staticmethod(_np_tanhc)

    def _eval_is_positive(self) -> Any:
        return True if self.args[0].is_real else None


class atanc(_Quotient):
    """``atan(v)/v``, 1 at ``v = 0``."""

    _g = sp.atan
    _imp_ = staticmethod(_np_atanc)

    def _eval_is_positive(self) -> Any:
        return True if self.args[0].is_real else None


class exprel(_Quotient):
    """``(exp(v) - 1)/v``, 1 at ``v = 0``."""

    _g = staticmethod(lambda v: sp.exp(v) - 1)
    _imp_ = staticmethod(_np_exprel)

    def _eval_is_positive(self) -> Any:
        return True if self.args[0].is_real else None


#: The nonlinearity ``g`` whose quotient ``g(v)/v`` each function is.
QUOTIENTS: dict[Any, Any] = {sp.sin: sp.sinc, sp.tanh: tanhc, sp.atan: atanc}


def quotient_of(func: Any) -> Any:
    """The quotient function of ``sin``, ``tanh`` or ``atan`` (``None`` for others).

    Examples
    --------
    >>> quotient_of(sp.tanh)
    tanhc
    """
    return QUOTIENTS.get(func)
