"""Exceptions raised by tstoolbox.

Every error derives from [`TSToolboxError`][tstoolbox.TSToolboxError], so
``except tstoolbox.TSToolboxError`` catches them all. Messages name the argument, what was expected
and what was received, and where a fix needs explanation they point to the documentation page
(``docs/...``) that gives it.

Examples
--------
>>> import tstoolbox
>>> try:
...     tstoolbox.Premise("z", bounds=(1.0, 1.0))
... except tstoolbox.TSToolboxError as err:
...     print(type(err).__name__)
InvalidInputError
"""

from __future__ import annotations

__all__ = [
    "FragileDesignWarning",
    "InvalidInputError",
    "NotMultiAffineError",
    "OutOfBoundsError",
    "SolverError",
    "TSToolboxError",
    "UnstabilizableError",
]


class TSToolboxError(Exception):
    """Base class of every exception raised by tstoolbox."""


class InvalidInputError(TSToolboxError, ValueError):
    """An argument has the wrong shape, type, range, or contains NaN/inf."""


class NotMultiAffineError(TSToolboxError, ValueError):
    """A quasi-LPV matrix is not affine in one premise, so no exact sector TS model exists.

    The fix is to introduce the offending nonlinear term as a new premise variable
    (see ``docs/modelling.md``, section "When the model is not multi-affine").
    """


class OutOfBoundsError(TSToolboxError, ValueError):
    """A premise value lies outside the sector bounds the TS model was built for."""


class UnstabilizableError(TSToolboxError, ValueError):
    """A vertex (A_i, B_i) has an uncontrollable mode that is not stable, so no gain exists."""


class SolverError(TSToolboxError, RuntimeError):
    """An LMI solver could not be run (not installed, crashed, or returned no values)."""


class FragileDesignWarning(UserWarning):
    """A result whose verdict is checked but that may be unusable: gains far larger than the
    model's own scale, a certificate that holds by a hair, a nearly singular Lyapunov matrix, a
    bracket end not proved, or no known state region where the certificate holds.

    Issued once by the front end that made the result; the same messages are in the result's
    ``warnings`` and under "Warnings" in its ``summary()``, each naming the option that addresses
    it (``max_gain=``, a region, ``x_bound=``, a validity box). See docs/verdicts.md, "Fragile
    results". Silence it with ``warnings.simplefilter("ignore", FragileDesignWarning)``.
    """
