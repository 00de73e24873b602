"""Issue 22 item 2: the measured-premise observer and output feedback refuse a premise that
depends on unmeasured states (symbolically from ``premise.expr``, numerically from
``premise.func``), naming the premise, the state and the alternative."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.blocks.premises import unmeasured_premises

# Tanaka & Wang (2001) truck–trailer, v = −1, t = 2, t0 = 0.5, l = 2.8, L = 5.5
A_, B_, C_, D_ = -0.7273, -1.4286, -4.0, -0.1818
Y = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])          # y = (x2, x3): x1 unmeasured


@pytest.fixture(scope="module")
def truck() -> ts.TSModel:
    x1, x2, x3, u = sp.symbols("x1 x2 x3 u")
    return ts.from_sympy([-A_ * x1 + B_ * u, A_ * x1, C_ * sp.sin(x2 + D_ * x1)], [x1, x2, x3],
                         [u], {x1: (-1, 1), x2: (-1.5, 1.5), x3: (-3, 3)})


@pytest.mark.parametrize("design", ["output_feedback_synthesis", "observer_synthesis"])
def test_truck_trailer_repro_refused(truck: ts.TSModel, design: str) -> None:
    with pytest.raises(InvalidInputError) as exc:
        getattr(ts, design)(truck, Y)
    msg = str(exc.value)
    assert design in msg
    assert "'sinc_x1_x2'" in msg and "unmeasured state(s) x1" in msg
    assert 'premises="estimated"' in msg


def test_measured_premise_accepted(truck: ts.TSModel) -> None:
    # y = (x2 + d x1, x3): the premise's argument is measured, neither x1 nor x2 alone
    Cm = np.array([[D_, 1.0, 0.0], [0.0, 0.0, 1.0]])
    d, = unmeasured_premises(truck, Cm)
    assert d.measured is True and d.method == "symbolic"
    assert unmeasured_premises(truck, Y)[0].measured is False
    obs = ts.observer_synthesis(truck, Cm, decay_rate=0.1)
    assert obs.status == "feasible"


def _model(func, C_names=("x1", "x2")) -> ts.TSModel:
    z = ts.Premise("z", (-1.0, 1.0), func=func)
    A = [[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [-2.0, -1.0]]]
    return ts.TSModel.from_vertices(A, [[0.0], [1.0]], premises=[z],
                                    validity=ts.ValidityRegion.box([(-1.0, 1.0), (-1.0, 1.0)]))


def test_numeric_detector_premise_of_y_only_vs_unmeasured() -> None:
    C1 = np.array([[1.0, 0.0]])
    of_y = _model(lambda x, e: np.sin(x[..., 0]))
    of_x2 = _model(lambda x, e: np.sin(x[..., 1]))
    weak = _model(lambda x, e: np.sin(x[..., 0] + 1e-4 * x[..., 1]))   # a weak dependence
    assert unmeasured_premises(of_y, C1)[0].measured is True
    for m in (of_x2, weak):
        d, = unmeasured_premises(m, C1)
        assert (d.measured, d.states, d.method) == (False, ("x2",), "numeric")
    # a measured combination: y = x1 + x2, z = sin(x1 + x2) is measured, sin(x1) is not
    Cs = np.array([[1.0, 1.0]])
    assert unmeasured_premises(_model(lambda x, e: np.sin(x[..., 0] + x[..., 1])), Cs)[0].measured
    d, = unmeasured_premises(of_y, Cs)
    assert d.measured is False and d.states == ("x1", "x2")
    with pytest.raises(InvalidInputError, match="'z' depends on the unmeasured state"):
        ts.observer_synthesis(of_x2, C1)
    assert ts.observer_synthesis(of_y, C1).status == "feasible"


def test_premise_without_func_refused_unless_stated_measured() -> None:
    z = ts.Premise("z", (-1.0, 1.0))
    m = ts.TSModel.from_vertices([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [-2.0, -1.0]]],
                                 [[0.0], [1.0]], premises=[z])
    C1 = np.array([[1.0, 0.0]])
    with pytest.raises(InvalidInputError, match=r"'z' cannot be checked.*premises=\"measured\""):
        ts.observer_synthesis(m, C1)
    with pytest.raises(InvalidInputError, match="'z' cannot be checked"):
        ts.output_feedback_synthesis(m, C1)
    assert ts.observer_synthesis(m, C1, premises="measured").status == "feasible"
    with pytest.raises(InvalidInputError, match="premises must be"):
        ts.observer_synthesis(m, C1, premises="yes")
