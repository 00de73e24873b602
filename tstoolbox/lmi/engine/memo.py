"""Results that depend only on a model's numbers, remembered by those exact numbers.

A warm call of a small synthesis (issue 25) chose the units of the same model twice, solved
the same Riccati hint and the same r vertex LQR problems as the call before it. A
[DataMemo][tstoolbox.lmi.engine.memo.DataMemo] keeps such results under a key made of the
exact data they read: each array's shape and bytes (float64, C order) and the flags. Equal
keys, the same numbers; any other data, its own computation. An error is never remembered (it
is raised again on every call), and callers copy what they hand out, so nobody can change
what is remembered through an array they received.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

__all__ = ["MEMO_MAX", "DataMemo"]

#: entries a memo holds; it is cleared when full (the workloads it serves repeat one model)
MEMO_MAX = 64

_T = TypeVar("_T")
_MISS = object()


class DataMemo:
    """A capped memo keyed by exact data.

    Parameters
    ----------
    max_entries : int
        Cleared when it holds this many.

    Examples
    --------
    >>> import numpy as np
    >>> memo = DataMemo()
    >>> calls = []
    >>> f = lambda A: memo.get(DataMemo.key(A), lambda: calls.append(1) or float(A.sum()))
    >>> f(np.eye(2)), f(np.eye(2)), f(2 * np.eye(2)), len(calls)
    (2.0, 2.0, 4.0, 2)
    """

    def __init__(self, max_entries: int = MEMO_MAX) -> None:
        self.max_entries = int(max_entries)
        self._store: dict[tuple, Any] = {}

    @staticmethod
    def key(*parts: Any) -> tuple:
        """The key of ``parts``: arrays by shape and bytes (float64, C order), the rest as is
        (flags, sizes: hashable)."""
        out: list[Any] = []
        for p in parts:
            if isinstance(p, np.ndarray):
                a = np.ascontiguousarray(p, dtype=float)
                out += [a.shape, a.tobytes()]
            else:
                out.append(p)
        return tuple(out)

    def get(self, key: tuple, compute: Callable[[], _T]) -> _T:
        """The value remembered under ``key``, or ``compute()`` (then remembered)."""
        hit = self._store.get(key, _MISS)
        if hit is _MISS:
            hit = compute()
            if len(self._store) >= self.max_entries:
                self._store.clear()
            self._store[key] = hit
        return hit
