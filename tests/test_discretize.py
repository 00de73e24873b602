"""discretize: per-vertex ZOH/Euler against python-control and scipy, the frozen-blend report and
the one-step error against the sampled plant (premises moving during the sample)."""

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import cont2discrete

from tstoolbox import InvalidInputError, Premise, QuasiLPV, TSModel, discretize, sector_nonlinearity
from tstoolbox.model.discretize import sampling_error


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
    assert d.discretization.matches_frozen_blend and d.discretization.method == "euler"


def test_zoh_generally_not_exact_and_B_becomes_vertex_dependent():
    # B is constant in continuous time, A depends on z: B_d = ∫exp(A s)ds B varies by vertex.
    z = Premise("z", (-1.0, 1.0))
    lpv = QuasiLPV(lambda q: [[0.0, 1.0], [q[0], -0.5]], [[0.0], [1.0]], [z])
    ts = sector_nonlinearity(lpv)
    assert ts.common_B
    d = discretize(ts, 0.1)
    info = d.discretization
    assert not info.matches_frozen_blend and info.max_deviation > 1e-6
    assert info.input_matrix_varies and not d.common_B


def test_zoh_exact_when_dependence_is_nilpotent():
    # Premise enters only a row that nothing else reads (like the pendubot's x, y kinematics):
    # exp is then affine in z and per-vertex ZOH equals the frozen-premise ZOH of the blend.
    z = Premise("c", (-1.0, 1.0))
    lpv = QuasiLPV(
        lambda q: [[0.0, q[0], 0.0], [0.0, -1.0, 1.0], [0.0, -2.0, -0.3]],
        [[0.0], [0.0], [1.0]],
        [z],
    )
    d = discretize(sector_nonlinearity(lpv), 0.01)
    assert d.discretization.matches_frozen_blend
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


# Lateral position y' = V sin θ and heading θ' = −a θ + u, premise z = sin θ / θ on |θ| ≤ 1.4:
# A(z) = [[0, V z], [0, −a]] has exp(A(z) t) affine in z, so per-vertex ZOH matches the
# frozen-premise blend to rounding (the old "exact=True") — but θ moves during the sample.
V_LAT, A_HEAD = 1.0, 2.0
THETA_MAX = 1.4


def heading_model() -> TSModel:
    z = Premise("sinc", (np.sin(THETA_MAX) / THETA_MAX, 1.0),
                func=lambda x, e: np.sinc(x[..., 1] / np.pi))
    lpv = QuasiLPV(lambda q: [[0.0, V_LAT * q[0]], [0.0, -A_HEAD]], [[0.0], [1.0]], [z])
    return sector_nonlinearity(lpv).replace(validity=[(-1.0, 1.0), (-THETA_MAX, THETA_MAX)])


def plant_step(x0, u, Ts):
    """The nonlinear plant itself (no TS model, no premises), integrated by scipy's DOP853."""
    sol = solve_ivp(lambda t, x: [V_LAT * np.sin(x[1]), -A_HEAD * x[1] + u], (0.0, Ts), x0,
                    method="DOP853", rtol=1e-12, atol=1e-14)
    return sol.y[:, -1]


def independent_error(d: TSModel, states, inputs, Ts):
    """max_k ‖D(x̂⁺ − x⁺)‖/‖D x⁺‖ with the discrete model's frozen-premise prediction x̂⁺."""
    scale = np.max(np.abs(states), axis=0)
    errs = []
    for x0, u in zip(states, inputs, strict=True):
        th = x0[1]
        zval = np.sin(th) / th if th != 0 else 1.0
        w1 = (zval - np.sin(THETA_MAX) / THETA_MAX) / (1.0 - np.sin(THETA_MAX) / THETA_MAX)
        h = np.array([1.0 - w1, w1])
        hat = np.tensordot(h, d.A, 1) @ x0 + np.tensordot(h, d.B, 1) @ np.atleast_1d(u)
        xp = plant_step(x0, u, Ts)
        errs.append(np.linalg.norm((hat - xp) / scale) / np.linalg.norm(xp / scale))
    return max(errs)


@pytest.mark.parametrize("Ts, expected", [(0.5, 0.138), (0.2, 0.023)])
def test_frozen_blend_match_is_not_exactness_for_the_plant(Ts, expected):
    m = heading_model()
    d = discretize(m, Ts)
    info = d.discretization
    assert info.matches_frozen_blend and info.max_deviation < 1e-12
    # the premise-freezing error, estimated at 32 seeded states of the validity region ...
    assert info.one_step_error == pytest.approx(expected, abs=5e-4)
    assert "sampled plant" in info.one_step_note
    # ... agrees with an independent simulation of the nonlinear plant at the same states
    rng = np.random.default_rng(7)
    states = rng.uniform([-1.0, -THETA_MAX], [1.0, THETA_MAX], size=(12, 2))
    inputs = rng.uniform(-1.0, 1.0, size=12)
    e = sampling_error(m, Ts, states=states, inputs=inputs[:, None])
    ref = independent_error(d, states, inputs, Ts)
    assert e.max_relative == pytest.approx(ref, rel=0.02)
    assert e.n_points == 12 and e.n_excluded == 0
    # and it shrinks with the sample time (roughly ∝ Ts²)
    assert sampling_error(m, Ts / 10, states=states).max_relative < e.max_relative / 20


def test_sampling_error_euler_contains_the_truncation_error():
    m = heading_model()
    x0 = np.array([[0.3, 1.0]])
    e = sampling_error(m, 0.2, "euler", states=x0)
    ref = independent_error(discretize(m, 0.2, method="euler"), x0, [0.0], 0.2)
    assert e.max_relative == pytest.approx(ref, rel=0.02)
    assert e.max_relative > sampling_error(m, 0.2, states=x0).max_relative


def test_exact_attribute_is_deprecated():
    d = discretize(heading_model(), 0.1)
    with pytest.warns(DeprecationWarning, match="matches_frozen_blend"):
        assert d.discretization.exact is d.discretization.matches_frozen_blend


def test_one_step_error_not_estimated_without_the_plant():
    d = discretize(random_model(), 0.1)  # no premises: the plant is not known
    assert d.discretization.one_step_error is None
    assert "no premises" in d.discretization.one_step_note
    m = heading_model().replace(validity=None)
    info = discretize(m, 0.1).discretization
    assert info.one_step_error is None and "validity region" in info.one_step_note
    with pytest.raises(InvalidInputError, match="no premises"):
        sampling_error(random_model(), 0.1, states=np.zeros((1, 4)))
    with pytest.raises(InvalidInputError, match="validity region"):
        sampling_error(m, 0.1)


def test_sampling_error_errors():
    m = heading_model()
    with pytest.raises(InvalidInputError, match="states must have shape"):
        sampling_error(m, 0.1, states=np.zeros((2, 3)))
    with pytest.raises(InvalidInputError, match="inputs must have shape"):
        sampling_error(m, 0.1, states=np.zeros((2, 2)), inputs=np.zeros((3, 1)))
    with pytest.raises(InvalidInputError, match=r"states\[0\].*outside its bounds"):
        sampling_error(m, 0.1, states=[[0.0, 2.0]])
    with pytest.raises(InvalidInputError, match="Ts"):
        sampling_error(m, 0.0, states=np.zeros((1, 2)))
    with pytest.raises(InvalidInputError, match="method"):
        sampling_error(m, 0.1, "tustin", states=np.zeros((1, 2)))
    nofunc = TSModel.from_vertices(m.A, m.B, premises=[Premise("z", (0.5, 1.0))])
    with pytest.raises(InvalidInputError, match="func"):
        sampling_error(nofunc, 0.1, states=np.zeros((1, 2)))
