"""'inaccurate' only for want of relative margin: one re-solve maximizing the relative margin."""

import numpy as np
import pytest

from tstoolbox import TSModel, pdc_synthesis
from tstoolbox.lmi.engine.certificate import DEFAULT_MARGIN
from tstoolbox.lmi.engine.program import LMIProgram


def three_rule(a: float, b: float) -> TSModel:
    # the model family of tests/test_sweep.py
    A = [[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]], [[-a, -4.33], [0.0, 0.05]]]
    B = [[[1.0], [0.0]], [[8.0], [0.0]], [[-b + 6.0], [-1.0]]]
    return TSModel.from_vertices(A, B)


@pytest.mark.parametrize("solver", ["ipm", "clarabel"])
def test_relaxations_feasible_where_no_relaxation_is(solver):
    # unscaled, the absolute-margin optimum of Tanaka–Wang / Tuan had relative margins ≈ 6e-8
    # (< 1e-7 required) although the "none" solution (margin 4e-7) solves both
    m = three_rule(2.0, -50.0)
    none = pdc_synthesis(m, relaxation="none", solver=solver, scaling=None)
    assert none.status == "feasible"
    for rel in ("tanaka-wang", "tuan"):
        # the margin phase (the gain phase requires a share of its margin instead)
        d = pdc_synthesis(m, relaxation=rel, solver=solver, scaling=None, objective="margin")
        c = d.certificate
        assert c.required_margin == DEFAULT_MARGIN
        assert d.status == "feasible", c.summary()
        assert c.margin >= c.required_margin and c.original_margin >= c.required_margin
        assert np.linalg.eigvals(m.A + m.B @ d.K).real.max() < 0


def test_margin_weights_enter_the_standard_form_and_validate():
    prog = LMIProgram()
    X = prog.symmetric("X", 2)
    prog.add("a", -X, "strict")
    prog.add("b", X - np.eye(2), "normalization")
    sf = prog.standard_form()
    np.testing.assert_array_equal(sf.A[:, sf.t_index].toarray().ravel(), [1, 0, 1, 0, 0, 0])
    prog.set_margin_weights([0.25, 3.0])
    sf = prog.standard_form()
    np.testing.assert_array_equal(sf.A[:, sf.t_index].toarray().ravel(), [0.25, 0, 0.25, 0, 0, 0])
    with pytest.raises(ValueError):
        prog.set_margin_weights([1.0, 0.0])
