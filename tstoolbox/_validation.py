"""Shared argument checks: shapes, finiteness, scalars. Internal."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InvalidInputError

__all__ = ["as_finite_array", "as_finite_scalar", "as_positive_scalar", "check_shape"]


def as_finite_array(
    value: Any, name: str, *, ndim: int | tuple[int, ...] | None = None
) -> np.ndarray:
    """Return ``value`` as a float array, raising a clear error for non-numeric or non-finite data."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be a numeric array; received {type(value).__name__} ({exc})."
        ) from None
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
    return arr


def check_shape(arr: np.ndarray, expected: tuple[int | None, ...], name: str) -> None:
    """Check ``arr.shape`` against ``expected`` (``None`` = any size along that axis)."""
    ok = arr.ndim == len(expected) and all(
        e is None or e == s for e, s in zip(expected, arr.shape, strict=True)
    )
    if not ok:
        shown = "(" + ", ".join("*" if e is None else str(e) for e in expected) + ")"
        raise InvalidInputError(f"{name} must have shape {shown}; received shape {arr.shape}.")


def _as_float(value: Any, name: str) -> float:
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
    """Return ``value`` as a finite float > 0 (or >= 0), else raise naming ``name``."""
    x = _as_float(value, name)
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        want = ">= 0" if allow_zero else "> 0"
        raise InvalidInputError(f"{name} must be a finite number {want}; received {value!r}.")
    return x
