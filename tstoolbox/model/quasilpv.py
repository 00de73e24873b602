"""Quasi-LPV models  x' = A(z) x + B(z) u  with bounded premises z."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import as_finite_array
from ..errors import InvalidInputError
from .premise import Premise

__all__ = ["QuasiLPV"]

MatrixFunction = Callable[[np.ndarray], Any]


def _as_function(value: Any, name: str) -> MatrixFunction:
    if callable(value):
        return value
    const = as_finite_array(value, name, ndim=2)
    return lambda z: const


@dataclass(frozen=True, eq=False)
class QuasiLPV:
    """A continuous-time quasi-LPV model ``x' = A(z) x + B(z) u``, ``y = C(z) x``.

    Parameters
    ----------
    A, B : callable or array
        ``A(z)`` returns an (n, n) array and ``B(z)`` an (n, m) array for a 1-D premise vector
        ``z`` ordered as ``premises``. A constant may be given as an array.
    premises : sequence of Premise
        The premise variables with their bounds (at least one).
    C : callable or array, optional
        ``C(z)`` returning a (q, n) array.
    state_names, input_names : sequence of str, optional

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise, QuasiLPV, sector_nonlinearity
    >>> z = Premise("sin_x1_over_x1", bounds=(-0.2172, 1.0))
    >>> model = QuasiLPV(lambda z: [[0.0, 1.0], [z[0], -1.0]], [[0.0], [1.0]], [z])
    >>> model.n_states, model.n_inputs
    (2, 1)
    >>> sector_nonlinearity(model).A[1]
    array([[ 0.,  1.],
           [ 1., -1.]])
    """

    A: Any
    B: Any
    premises: Sequence[Premise]
    C: Any = None
    state_names: Sequence[str] | None = None
    input_names: Sequence[str] | None = None
    n_states: int = field(init=False)
    n_inputs: int = field(init=False)

    def __post_init__(self) -> None:
        premises = tuple(self.premises) if self.premises is not None else ()
        if not premises:
            raise InvalidInputError(
                "premises must contain at least one tstoolbox.Premise; a model without premises "
                "is linear: use TSModel.from_vertices([A], [B]) instead."
            )
        for j, p in enumerate(premises):
            if not isinstance(p, Premise):
                raise InvalidInputError(
                    f"premises[{j}] must be a tstoolbox.Premise; received {type(p).__name__}."
                )
        object.__setattr__(self, "premises", premises)
        object.__setattr__(self, "A", _as_function(self.A, "A"))
        object.__setattr__(self, "B", _as_function(self.B, "B"))
        if self.C is not None:
            object.__setattr__(self, "C", _as_function(self.C, "C"))
        z0 = self.center
        A0 = self._call("A", z0)
        if A0.ndim != 2 or A0.shape[0] != A0.shape[1]:
            raise InvalidInputError(
                f"A(z) must return a square (n, n) array; received shape {A0.shape}."
            )
        n = A0.shape[0]
        B0 = self._call("B", z0)
        if B0.ndim != 2 or B0.shape[0] != n:
            raise InvalidInputError(
                f"B(z) must return an (n, m) = ({n}, m) array; received shape {B0.shape}."
            )
        if self.C is not None:
            C0 = self._call("C", z0)
            if C0.ndim != 2 or C0.shape[1] != n:
                raise InvalidInputError(
                    f"C(z) must return a (q, n) = (q, {n}) array; received {C0.shape}."
                )
        object.__setattr__(self, "n_states", int(n))
        object.__setattr__(self, "n_inputs", int(B0.shape[1]))
        for attr, size in (("state_names", n), ("input_names", B0.shape[1])):
            names = getattr(self, attr)
            if names is not None:
                names = tuple(str(s) for s in names)
                if len(names) != size:
                    raise InvalidInputError(
                        f"{attr} must have {size} entries; received {len(names)}."
                    )
                object.__setattr__(self, attr, names)

    def __repr__(self) -> str:
        return (
            f"QuasiLPV(n={self.n_states}, m={self.n_inputs}, "
            f"premises={[p.name for p in self.premises]})"
        )

    @property
    def n_premises(self) -> int:
        """Number of premises p."""
        return len(self.premises)

    @property
    def lower(self) -> np.ndarray:
        """Lower premise bounds, shape (p,)."""
        return np.array([p.lo for p in self.premises])

    @property
    def upper(self) -> np.ndarray:
        """Upper premise bounds, shape (p,)."""
        return np.array([p.hi for p in self.premises])

    @property
    def center(self) -> np.ndarray:
        """Centre of the premise box, shape (p,)."""
        return 0.5 * (self.lower + self.upper)

    def _call(self, which: str, z: np.ndarray) -> np.ndarray:
        fn = getattr(self, which)
        try:
            out = fn(np.asarray(z, dtype=float))
        except Exception as exc:
            raise InvalidInputError(
                f"{which}(z) raised {type(exc).__name__}: {exc} when called with z = {np.asarray(z).tolist()} "
                f"(a 1-D array ordered as premises {[p.name for p in self.premises]})."
            ) from exc
        return as_finite_array(out, f"{which}(z) at z = {np.asarray(z).tolist()}")

    def evaluate(self, z: Any) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(A(z), B(z))`` for one premise vector ``z`` of shape (p,)."""
        z = as_finite_array(z, "z", ndim=1)
        if z.shape != (self.n_premises,):
            raise InvalidInputError(f"z must have shape ({self.n_premises},); received {z.shape}.")
        A, B = self._call("A", z), self._call("B", z)
        if A.shape != (self.n_states, self.n_states) or B.shape != (self.n_states, self.n_inputs):
            raise InvalidInputError(
                f"A(z), B(z) changed shape at z = {z.tolist()}: received {A.shape}, {B.shape}, "
                f"expected {(self.n_states, self.n_states)}, {(self.n_states, self.n_inputs)}."
            )
        return A, B
