"""One x0 rule for every synthesis (`blocks.bounds.check_x0`): pdc_synthesis and
robust_pdlf_synthesis had two validators with different rules — pdc's ``np.allclose`` symmetry
test is absolute (atol 1e-8), so at small state units it passed a matrix that is not symmetric
(and then used its lower triangle); pdlf's elementwise ``rtol=1e-12`` refused an ellipsoid whose
tiny off-diagonal entries carry ordinary rounding. The rule now is relative to the matrix's size,
so a verdict does not change with the units (1e±10), and a zero point is refused by both."""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.blocks.bounds import check_x0

AD = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
BD = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])


def _model() -> ts.TSModel:
    return ts.TSModel.from_vertices(AD, BD, dt=0.1, premises=[ts.Premise("z", (-1.0, 1.0))],
                                    validity=[(-1.0, 1.0), (-2.0, 2.0)])


@pytest.mark.parametrize("scale", [1e-10, 1e-8, 1.0, 1e10])
def test_symmetry_is_judged_relative_to_the_matrix(scale: float) -> None:
    skew = scale * np.array([[1.0, 1e-6], [0.0, 1.0]])  # relative asymmetry 1e-6: not rounding
    for call in (lambda: ts.pdc_synthesis(_model(), x0=skew),
                 lambda: ts.robust_pdlf_synthesis(_model(), [], x0=skew)):
        with pytest.raises(ts.InvalidInputError, match="must be symmetric"):
            call()
    # an ellipsoid whose off-diagonal entries differ by rounding only (1e-16 of the matrix)
    S = scale * np.array([[1.0, 1e-9], [1e-9 * (1 + 1e-7), 0.5]])
    out = check_x0(S, 2)
    assert np.array_equal(out, out.T) and np.abs(out - S).max() <= 1e-12 * np.abs(S).max()


def test_a_zero_point_is_refused_by_every_front_end() -> None:
    for call in (lambda: ts.pdc_synthesis(_model(), x0=[0.0, 0.0]),
                 lambda: ts.robust_pdlf_synthesis(_model(), [], x0=[0.0, 0.0])):
        with pytest.raises(ts.InvalidInputError, match="must be nonzero"):
            call()


def test_shapes_and_definiteness() -> None:
    assert check_x0(None, 2) is None and check_x0(0.3, 2) == 0.3
    with pytest.raises(ts.InvalidInputError, match=r"received shape \(3,\)"):
        check_x0([1.0, 2.0, 3.0], 2)
    with pytest.raises(ts.InvalidInputError, match="positive definite"):
        check_x0(np.diag([1.0, -1e-3]), 2)
    with pytest.raises(ts.InvalidInputError, match="x0"):
        check_x0(-1.0, 2)
