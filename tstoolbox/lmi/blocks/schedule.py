"""Scheduled and unscheduled vertices: which premises a gain (or a Lyapunov matrix) follows.

A robust design schedules its law on some premises (measured) and treats the others as
uncertainty; every vertex ``i`` of the model is then the pair ``(a, b)`` of its scheduled and
unscheduled vertex numbers (`schedule_indices`), shared by
[robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis] and
[robust_pdlf_synthesis][tstoolbox.robust_pdlf_synthesis].
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from ...errors import InvalidInputError
from ...model.tsmodel import TSModel, vertex_bits

__all__ = ["schedule_indices"]


def schedule_indices(model: TSModel, schedule: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Scheduled and unscheduled vertex index of each vertex: two (r,) integer arrays.

    Vertex ``i`` is the pair ``(a, b)``: ``a`` the binary number of its bits on the scheduled
    premises, ``b`` on the others (both in the model's premise order, first = most significant).

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise, TSModel
    >>> ps = [Premise(n, (-1.0, 1.0)) for n in ("z1", "z2")]
    >>> m = TSModel(np.zeros((4, 1, 1)), np.ones((4, 1, 1)), premises=ps)
    >>> [a.tolist() for a in schedule_indices(m, ["z2"])]
    [[0, 1, 0, 1], [0, 0, 1, 1]]
    """
    if model.premises is None:
        raise InvalidInputError(
            "schedule needs a model with premises (the names to schedule on); this TSModel has "
            "none: build it with premises=[Premise(...), ...].")
    if (isinstance(schedule, str) or not isinstance(schedule, Iterable)
            or not all(isinstance(s, str) for s in schedule)):
        raise InvalidInputError(
            f"schedule must be a sequence of premise names (str); received {schedule!r}.")
    names = [p.name for p in model.premises]
    unknown = [s for s in schedule if s not in names]
    if unknown:
        raise InvalidInputError(
            f"schedule names premises {unknown} that the model does not have; its premises are "
            f"{names}.")
    if len(set(schedule)) != len(schedule):
        raise InvalidInputError(f"schedule lists a premise twice: {list(schedule)}.")
    bits = vertex_bits(len(names))
    sched = [k for k, nm in enumerate(names) if nm in schedule]
    rest = [k for k in range(len(names)) if k not in sched]

    def number(cols: list[int]) -> np.ndarray:
        w = 2 ** np.arange(len(cols))[::-1]
        return (bits[:, cols] @ w).astype(np.intp) if cols else np.zeros(len(bits), np.intp)

    return number(sched), number(rest)
