"""discretize: per-vertex ZOH/Euler against python-control and scipy, and the exactness report."""

import control
import numpy as np
import pytest
from scipy.signal import cont2discrete

from tstoolbox import InvalidInputError, Premise, QuasiLPV, TSModel, discretize, sector_nonlinearity


def random_model(seed=0, r=4, n=4, m=2):
    rng = np.random.default_rng(seed)
    return TSModel.from_vertices(rng.normal(size=(r, n, n)), rng.normal(size=(r, n, m)))


def test_zoh_matches_control_c2d_per_vertex():
    model = random_model()
    d = discretize(model, 0.05)
    assert d.dt == 0.05
    for i in range(model.n_vertices):
        sysd = control.c2d(control.ss(model.A[i], model.B[i], np.eye(4), 0), 0.05, method="zoh")
        np.testing.assert_allclose(d.A[i], sysd.A, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(d.B[i], sysd.B, rtol=1e-11, atol=1e-12)


def test_euler_matches_scipy():
    model = random_model(1)
    d = discretize(model, 0.01, method="euler")
    for i in range(model.n_vertices):
        Ad, Bd, *_ = cont2discrete((model.A[i], model.B[i], np.eye(4), 0), 0.01, method="euler")
        np.testing.assert_allclose(d.A[i], Ad, atol=1e-14)
        np.testing.assert_allclose(d.B[i], Bd, atol=1e-14)
    assert d.discretization.exact and d.discretization.method == "euler"


def test_zoh_generally_not_exact_and_B_becomes_vertex_dependent():
    # B is constant in continuous time, A depends on z: B_d = ∫exp(A s)ds B varies by vertex.
    z = Premise("z", (-1.0, 1.0))
    lpv = QuasiLPV(lambda q: [[0.0, 1.0], [q[0], -0.5]], [[0.0], [1.0]], [z])
    ts = sector_nonlinearity(lpv)
    assert ts.common_B
    d = discretize(ts, 0.1)
    info = d.discretization
    assert not info.exact and info.max_deviation > 1e-6
    assert info.input_matrix_varies and not d.common_B


def test_zoh_exact_when_dependence_is_nilpotent():
    # Premise enters only a row that nothing else reads (like the pendubot's x, y kinematics):
    # exp is then affine in z and per-vertex ZOH is exact.
    z = Premise("c", (-1.0, 1.0))
    lpv = QuasiLPV(
        lambda q: [[0.0, q[0], 0.0], [0.0, -1.0, 1.0], [0.0, -2.0, -0.3]],
        [[0.0], [0.0], [1.0]],
        [z],
    )
    d = discretize(sector_nonlinearity(lpv), 0.01)
    assert d.discretization.exact
    assert d.discretization.max_deviation < 1e-12
    assert d.discretization.input_matrix_varies  # first row of B_d depends on z


def test_discretize_errors():
    model = random_model()
    with pytest.raises(InvalidInputError, match="Ts must be a finite number > 0"):
        discretize(model, 0.0)
    with pytest.raises(InvalidInputError, match="Ts"):
        discretize(model, -0.1)
    with pytest.raises(InvalidInputError, match="Ts"):
        discretize(model, float("nan"))
    with pytest.raises(InvalidInputError, match="method"):
        discretize(model, 0.1, method="tustin")
    with pytest.raises(InvalidInputError, match="already discrete"):
        discretize(discretize(model, 0.1), 0.1)
    with pytest.raises(InvalidInputError, match="TSModel"):
        discretize("model", 0.1)
