"""The one svec convention of the toolbox (scaled lower triangle, row-major).

A symmetric ``s×s`` matrix ``Z`` is stored as the entries ``Z[i, j]`` with ``i ≥ j`` in
row-major order, off-diagonal entries times ``√2`` so that ``svec(A) · svec(B) = ⟨A, B⟩``.
This equals the *upper* triangle in column-major order — Clarabel's and SCS's convention — so
the standard form, the certificate's Farkas check and the back ends share it.

Examples
--------
>>> import numpy as np
>>> Z = np.array([[1.0, 2.0], [2.0, 3.0]])
>>> v = svec(Z)
>>> v.round(4)
array([1.    , 2.8284, 3.    ])
>>> bool(np.allclose(unsvec(v, 2), Z)), bool(np.isclose(v @ v, np.sum(Z * Z)))
(True, True)
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["svec", "svec_len", "tril", "unsvec", "unsvec_blocks"]  # (einsum: engine-internal)

SQRT2 = float(np.sqrt(2.0))


@lru_cache(maxsize=64)
def tril(s: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(i, j, scale)`` of the svec of an s×s matrix (``scale`` is 1 or √2); read-only."""
    i, j = np.tril_indices(s)
    scale = np.where(i == j, 1.0, SQRT2)
    for a in (i, j, scale):
        a.setflags(write=False)
    return i, j, scale


_PATHS: dict[tuple, list] = {}


def einsum(spec: str, *ops: np.ndarray) -> np.ndarray:
    """``np.einsum(spec, *ops, optimize=True)`` with the contraction order found once per
    ``(spec, shapes)`` (issue 25: ``einsum_path`` cost more than the products of a small
    problem). The same order, hence the same numbers, as ``optimize=True``."""
    key = (spec, *(o.shape for o in ops))
    path = _PATHS.get(key)
    if path is None:
        if len(_PATHS) > 4096:
            _PATHS.clear()
        path = _PATHS[key] = np.einsum_path(spec, *ops, optimize=True)[0]
    return np.einsum(spec, *ops, optimize=path)


def svec_len(s: int) -> int:
    """Length of the svec of an s×s matrix."""
    return s * (s + 1) // 2


def svec(Z: np.ndarray) -> np.ndarray:
    """svec of one symmetric matrix (symmetrized first)."""
    Z = np.asarray(Z, dtype=float)
    s = Z.shape[0]
    Z = 0.5 * (Z + Z.T)
    i, j, scale = tril(s)
    return Z[i, j] * scale


def unsvec(v: np.ndarray, s: int) -> np.ndarray:
    """The symmetric s×s matrix of an svec."""
    i, j, scale = tril(s)
    x = np.asarray(v, dtype=float) / scale
    Z = np.zeros((s, s))
    Z[i, j] = x
    Z[j, i] = x
    return Z


def unsvec_blocks(vec: np.ndarray, sizes: list[int] | np.ndarray) -> list[np.ndarray]:
    """Consecutive svec blocks of the given sizes → full symmetric matrices."""
    out = []
    r0 = 0
    for s in sizes:
        n = svec_len(int(s))
        out.append(unsvec(vec[r0 : r0 + n], int(s)))
        r0 += n
    return out
