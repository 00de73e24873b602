"""Shared argument checks: shapes, finiteness, scalars. Internal."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InvalidInputError

__all__ = ["MAX_ABS", "as_finite_array", "as_finite_scalar", "as_positive_scalar", "check_shape",
           "output_path"]


#: Largest magnitude accepted in model matrices and gains: products of two such entries still
#: fit a double (1e200), and no LMI term built from them overflows. Scaling a problem by
#: 1e±10 stays far inside this range.
MAX_ABS = 1e100


def _real_array(value: Any, name: str) -> np.ndarray:
    """``value`` as a float array; complex input with a nonzero imaginary part is refused."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be a numeric array; received {type(value).__name__} ({exc})."
        ) from None
    if np.iscomplexobj(raw):
        imag = np.abs(np.imag(raw))
        if np.any(imag > 0):
            first = tuple(int(i) for i in np.argwhere(imag > 0)[0]) if raw.ndim else ()
            raise InvalidInputError(
                f"{name} must be real; received a complex array with imaginary part "
                f"{float(np.imag(raw)[first] if raw.ndim else np.imag(raw))!r} at index {first} "
                "(it would be truncated to its real part, which is never what is meant)."
            )
        raw = np.real(raw)
    try:
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be a numeric array; received {type(value).__name__} ({exc})."
        ) from None


def as_finite_array(
    value: Any, name: str, *, ndim: int | tuple[int, ...] | None = None,
    max_abs: float | None = None,
) -> np.ndarray:
    """Return ``value`` as a float array, raising a clear error for non-numeric or non-finite data.

    Complex input is refused unless its imaginary part is exactly zero. ``max_abs`` (e.g.
    ``MAX_ABS`` for model matrices and gains) refuses entries larger in magnitude.

    Examples
    --------
    >>> as_finite_array([1, 2], "x").tolist()
    [1.0, 2.0]
    >>> as_finite_array([1 + 2j], "x")
    Traceback (most recent call last):
    ...
    tstoolbox.errors.InvalidInputError: x must be real; received a complex array with imaginary part 2.0 at index (0,) (it would be truncated to its real part, which is never what is meant).
    """
    arr = _real_array(value, name)
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else ndim
        if arr.ndim not in allowed:
            want = " or ".join(f"{d}-D" for d in allowed)
            raise InvalidInputError(
                f"{name} must be {want}; received an array of shape {arr.shape} ({arr.ndim}-D)."
            )
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        first = tuple(int(i) for i in bad[0]) if arr.ndim else ()
        raise InvalidInputError(
            f"{name} must contain only finite numbers; received {arr[first] if arr.ndim else arr} "
            f"at index {first} ({len(bad)} non-finite entr{'y' if len(bad) == 1 else 'ies'})."
        )
    if max_abs is not None and arr.size and float(np.abs(arr).max()) > max_abs:
        big = float(np.abs(arr).max())
        first = tuple(int(i) for i in np.argwhere(np.abs(arr) == big)[0]) if arr.ndim else ()
        raise InvalidInputError(
            f"{name} has an entry of magnitude {big:.3g} at index {first}; entries must be at "
            f"most {max_abs:.0e} in magnitude (products of such numbers overflow double "
            "precision in the LMI data). Rescale the units of the states, inputs or time."
        )
    return arr


def output_path(path: Any, name: str = "path") -> Path:
    """A file path to write: its parent directory is created, or a clear error says why not.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = output_path(pathlib.Path(d) / "sub" / "out.h")
    ...     p.parent.is_dir()
    True
    """
    try:
        target = Path(path)
    except TypeError:
        raise InvalidInputError(
            f"{name} must be a str or os.PathLike; received {type(path).__name__}."
        ) from None
    if target.is_dir():
        raise InvalidInputError(
            f"{name} must name a file; received the directory {str(target)!r}."
        )
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidInputError(
            f"{name} {str(target)!r}: its directory {str(target.parent)!r} cannot be created "
            f"({exc.strerror or exc}); choose a path in a writable directory."
        ) from None
    if not os.access(target.parent, os.W_OK):
        raise InvalidInputError(
            f"{name} {str(target)!r}: the directory {str(target.parent)!r} is not writable; "
            "choose a path in a writable directory."
        )
    return target


def check_shape(arr: np.ndarray, expected: tuple[int | None, ...], name: str) -> None:
    """Check ``arr.shape`` against ``expected`` (``None`` = any size along that axis)."""
    ok = arr.ndim == len(expected) and all(
        e is None or e == s for e, s in zip(expected, arr.shape, strict=True)
    )
    if not ok:
        shown = "(" + ", ".join("*" if e is None else str(e) for e in expected) + ")"
        raise InvalidInputError(f"{name} must have shape {shown}; received shape {arr.shape}.")


def _as_float(value: Any, name: str) -> float:
    if isinstance(value, complex | np.complexfloating):
        if value.imag != 0:
            raise InvalidInputError(f"{name} must be a real number; received {value!r}.")
        value = value.real
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"{name} must be a real number; received {value!r} ({type(value).__name__})."
        ) from None


def as_finite_scalar(value: Any, name: str) -> float:
    """Return ``value`` as a finite float (any sign), else raise naming ``name``."""
    x = _as_float(value, name)
    if not np.isfinite(x):
        raise InvalidInputError(f"{name} must be finite; received {value!r}.")
    return x


def as_positive_scalar(value: Any, name: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float > 0 (or >= 0) of at most `MAX_ABS`, else raise
    naming ``name`` (a bound or γ of 1e308 overflowed in the LMI data: squares, norms)."""
    x = _as_float(value, name)
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        want = ">= 0" if allow_zero else "> 0"
        raise InvalidInputError(f"{name} must be a finite number {want}; received {value!r}.")
    if x > MAX_ABS:
        raise InvalidInputError(
            f"{name} must be at most {MAX_ABS:.0e} (products of such numbers overflow double "
            f"precision in the LMI data); received {value!r}. Rescale the units of the states, "
            "inputs or time, or give a smaller bound.")
    return x
