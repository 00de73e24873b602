"""Regression tests of defects found by fuzzing (issue 27, item 6; tests/fuzz/)."""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import InvalidInputError, SolveOptions


@pytest.mark.parametrize("margin", [1.0, 2.0, 1e3])
def test_a_relative_margin_of_one_or_more_is_refused(margin: float) -> None:
    # λ_max(F) ≤ −μ s with s ≥ ‖F‖ cannot hold for μ > 1 (and only trivially at μ = 1)
    with pytest.raises(InvalidInputError, match=r"margin must be a relative margin.*0 < margin < 1"
                       r".*received"):
        SolveOptions(margin=margin)
    A = np.array([[[-1.0, 0.0], [0.0, -2.0]]])
    with pytest.raises(InvalidInputError, match="0 < margin < 1"):
        ts.quadratic_stability(ts.TSModel.from_vertices(A, np.zeros((1, 2, 1))), margin=margin)
    assert SolveOptions(margin=0.5).margin == 0.5
