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


def _diag_model(A: np.ndarray, B: np.ndarray, bounds: tuple[float, float]) -> ts.TSModel:
    return ts.TSModel(A, B, premises=[ts.Premise("z", bounds)])


_A_SADDLE = np.array([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]])


@pytest.mark.parametrize("scale", [1e-9, 1.0, 1e9])
def test_diagnose_stabilizability_does_not_depend_on_the_input_units(scale: float) -> None:
    from tstoolbox.symbolic import diagnose

    B = np.array([[[0.0], [1.0]], [[0.0], [2.0]]]) * scale
    d = diagnose(_diag_model(_A_SADDLE, B, (0.0, 1.0)))
    assert d.status == "feasible"
    assert all(v.stabilizable for v in d.vertices), d.message
    assert "unstabilizable" not in d.message
    # a really uncontrollable mode stays detected in any input units
    B_bad = np.array([[[0.0], [1.0]], [[0.0], [0.0]]]) * scale
    d = diagnose(_diag_model(_A_SADDLE, B_bad, (0.0, 1.0)))
    assert [v.stabilizable for v in d.vertices] == [True, False], d.message


def test_diagnose_blames_an_input_gain_that_crosses_zero() -> None:
    from tstoolbox.symbolic import diagnose

    B = np.array([[[0.0], [1.0]], [[0.0], [-1.0]]])  # b(z) = [0; -z] on z in [-1, 1]
    d = diagnose(_diag_model(_A_SADDLE, B, (-1.0, 1.0)))
    assert d.status != "feasible"
    assert d.culprits == ("z",)
    assert "crosses zero" in d.message and "no common sign" in d.message
    assert "z ≈ 0 " in d.message, d.message
    # the same sign over the range: nothing to blame on the input gain
    B_pos = np.array([[[0.0], [1.0]], [[0.0], [3.0]]])
    d = diagnose(_diag_model(_A_SADDLE, B_pos, (-1.0, 1.0)))
    assert "crosses zero" not in d.message
