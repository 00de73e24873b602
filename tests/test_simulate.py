"""simulate: checked against closed forms (matrix exponentials, exact discretizations, a known
exit time, a constant membership rate) and against hand-written loops, not against itself."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from tstoolbox import (
    InvalidInputError,
    OutOfBoundsError,
    PDCController,
    Premise,
    SimulationResult,
    TSModel,
    discretize,
    simulate,
    zoh,
)


def pendulum_like() -> tuple[TSModel, np.ndarray]:
    """x1' = x2, x2' = a(x1) x1 + u with a in [-1, 1] via the premise z = x1 on [-1, 1]."""
    z = Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    A = np.array([[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]]])
    K = np.array([[[-1.0, -2.0]], [[-3.0, -2.0]]])
    return TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[z]), K


def linear(dt: float | None = None) -> tuple[TSModel, np.ndarray]:
    A = np.array([[0.0, 1.0], [2.0, -0.5]])
    B = np.array([[0.0], [1.0]])
    return TSModel.from_vertices([A], B, dt=dt), np.array([[[-6.0, -3.0]]])


def test_sampled_linear_loop_equals_the_exact_discretization():
    model, K = linear()
    Ts = 0.05
    Ad, Bd = zoh(model.A[0], model.B[0], Ts)
    pdc = PDCController(discretize(model, Ts), K)
    x0 = np.array([[1.0, 0.0], [0.0, -2.0], [0.3, 0.7]])
    res = simulate(lambda x, u: x @ model.A[0].T + u @ model.B[0].T, pdc, x0, T=2.0)
    Acl = Ad + Bd @ K[0]
    want = np.stack([np.linalg.matrix_power(Acl, k) @ x0.T for k in range(41)], axis=1).T
    np.testing.assert_allclose(res.x, want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.u[:, 3], res.x[:, 3] @ K[0].T, atol=1e-12)
    assert res.dt == Ts and res.method == "rk4" and res.premises is None


def test_continuous_feedback_equals_the_matrix_exponential():
    model, K = linear()
    pdc = PDCController(model, K)
    res = simulate(model, pdc, [1.0, -1.0], T=1.0, output_dt=0.01, n_sub=5)
    Acl = model.A[0] + model.B[0] @ K[0]
    want = np.stack([expm(Acl * t) @ [1.0, -1.0] for t in res.t])
    np.testing.assert_allclose(res.x[0], want, atol=1e-9)
    assert res.dt is None and res.t.shape == (101,)
    # the same with solve_ivp
    res2 = simulate(model, pdc, [1.0, -1.0], T=1.0, output_dt=0.05, method="solve_ivp", rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(res2.x[0], want[::5], atol=1e-8)


def test_discrete_ts_plant_equals_a_hand_written_loop():
    model, K = pendulum_like()
    d = discretize(model, 0.1)
    pdc = PDCController(d, K)
    rng = np.random.default_rng(0)
    x0 = rng.uniform(-0.5, 0.5, size=(6, 2))
    res = simulate(d, pdc, x0, T=3.0)
    assert res.plant == "ts-discrete" and res.method == "discrete"
    for i in range(6):
        x = x0[i].copy()
        for k in range(30):
            h = d.memberships(x[0])
            Ah, Bh = d.blend_weights(h)
            u = sum(h[j] * K[j] @ x for j in range(2))
            np.testing.assert_allclose(res.u[i, k], u, atol=1e-12)
            x = Ah @ x + Bh @ u
            np.testing.assert_allclose(res.x[i, k + 1], x, atol=1e-12)


def test_batch_equals_single_runs_and_rk4_agrees_with_solve_ivp():
    model, K = pendulum_like()
    pdc = PDCController(discretize(model, 0.05), K)

    def f(x, u):  # a nonlinear plant the TS model does not describe exactly
        return np.stack([x[:, 1], np.sin(x[:, 0]) - 0.1 * x[:, 1] ** 3 + u[:, 0]], axis=1)

    rng = np.random.default_rng(1)
    x0 = rng.uniform(-0.8, 0.8, size=(5, 2))
    batch = simulate(f, pdc, x0, T=2.0)
    for i in (0, 3):
        one = simulate(f, pdc, x0[i], T=2.0)
        np.testing.assert_allclose(one.x[0], batch.x[i], atol=1e-13)
    ivp = simulate(f, pdc, x0, T=2.0, method="solve_ivp", rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ivp.x, batch.x, atol=1e-7)
    # step halving changes RK4 by far less than the tolerance claimed above
    fine = simulate(f, pdc, x0, T=2.0, n_sub=20)
    assert np.abs(fine.x - batch.x).max() < 1e-8


def test_exit_time_of_a_known_escape_and_the_three_exit_modes():
    # x' = x from 0.5 leaves |x| <= 1 at t = ln 2; the controller is zero.
    z = Premise("x", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    m = TSModel(np.ones((2, 1, 1)), np.ones((2, 1, 1)), premises=[z])
    pdc = PDCController(m, np.zeros((2, 1, 1)))
    x0 = [[0.5], [-0.25], [0.0]]
    res = simulate(m, pdc, x0, T=1.5, output_dt=0.01, n_sub=4)
    step = 0.0025
    assert res.left_box.tolist() == [True, True, False]
    assert np.log(2) <= res.exit_time[0] < np.log(2) + step + 1e-12
    assert np.log(4) <= res.exit_time[1] < np.log(4) + step + 1e-12
    k = int(np.ceil(res.exit_time[0] / 0.01))
    assert np.isnan(res.x[0, k:]).all() and np.isfinite(res.x[0, :k]).all()
    assert np.isnan(res.u[0, k:]).all()
    assert res.stayed_in_box.tolist() == [False, False, True]
    cont = simulate(m, pdc, x0, T=1.5, output_dt=0.01, n_sub=4, on_exit="continue")
    np.testing.assert_allclose(cont.x[:, -1, 0], np.asarray(x0)[:, 0] * np.exp(1.5), rtol=1e-9)
    np.testing.assert_array_equal(cont.exit_time, res.exit_time)
    with pytest.raises(OutOfBoundsError, match=r"trajectory 0 .* left the premise box at t = 0\.69"):
        simulate(m, pdc, x0, T=1.5, output_dt=0.01, on_exit="raise")
    # a start outside the box is an exit at t = 0
    out = simulate(m, pdc, [[1.5]], T=0.1, output_dt=0.01)
    assert out.exit_time.tolist() == [0.0] and np.isnan(out.x[0, 1:]).all()
    assert "1/1 left the premise box (first at t=0)" in repr(out)


def test_hdot_max_of_a_constant_rate():
    # z = x0 moving at speed 0.6 across [0, 3]: |dh_k/dt| = 0.6 / 3 = 0.2 for both vertices.
    z = Premise("x0", (0.0, 3.0), func=lambda x, e: x[..., 0])
    m = TSModel(np.zeros((2, 1, 1)), np.ones((2, 1, 1)), premises=[z])
    pdc = PDCController(m, np.zeros((2, 1, 1)))
    res = simulate(lambda x, u: np.full_like(x, 0.6) + 0 * u, pdc, [[0.5], [1.0]], T=2.0, dt=0.1)
    np.testing.assert_allclose(res.hdot_max, [0.2, 0.2], rtol=1e-9)
    # only in-box segments count: a fast run that leaves does not raise hdot_max beyond its
    # in-box rate, and a discrete plant reports |Δh| / dt
    d = TSModel(np.full((2, 1, 1), 0.5), np.zeros((2, 1, 1)), dt=0.5, premises=[z])
    rd = simulate(d, PDCController(d, np.zeros((2, 1, 1))), [[2.0]], T=1.0)
    np.testing.assert_allclose(rd.x[0, :, 0], [2.0, 1.0, 0.5])
    np.testing.assert_allclose(rd.hdot_max, [(1.0 / 3) / 0.5, (1.0 / 3) / 0.5])


def test_divergence_is_flagged_and_stopped():
    # x' = x² + u blows up at t = 1/x0 = 0.5 (no premises, zero controller)
    m = TSModel.from_vertices([[[0.0]]], [[1.0]])
    res = simulate(lambda x, u: x**2 + u, PDCController(m, [[0.0]]), [[2.0], [-1.0]], T=1.0, dt=0.01)
    assert res.diverged.tolist() == [True, False]
    assert np.isnan(res.x[0, -1]).all() and np.isfinite(res.x[1]).all()
    np.testing.assert_allclose(res.x[1, -1, 0], -1.0 / (1.0 + 1.0), rtol=1e-8)
    assert "1 diverged" in repr(res)


def test_actuator_hook_sees_time_since_sample_and_state():
    # actuator: the plant gets 2 u (s/Ts) inside each sample -> same as u on average for a
    # pure integrator x' = u: x[k+1] = x[k] + Ts u[k]
    Ts = 0.1
    m = TSModel.from_vertices([[[0.0]]], [[1.0]], dt=Ts)
    seen: list[float] = []

    def actuator(u, s, x):
        seen.append(s)
        assert x.shape == (3, 1)
        return 2.0 * u * (s / Ts)

    res = simulate(
        lambda x, u: u, PDCController(m, [[-1.0]]), [[1.0], [2.0], [-1.0]], T=1.0, actuator=actuator,
        n_sub=4,
    )
    want = np.asarray([1.0, 2.0, -1.0])[:, None] * (1 - Ts) ** np.arange(11)
    np.testing.assert_allclose(res.x[:, :, 0], want, atol=1e-12)
    assert min(seen) == 0.0 and max(seen) <= Ts + 1e-12


def test_callable_controller_with_time_and_its_sampling():
    calls: list[float] = []

    def law(t, x):
        calls.append(t)
        return -x * 0 + np.sin(t)  # open-loop input sin(t), sampled at 0.25 s

    res = simulate(lambda x, u: u, law, [0.0], T=1.0, dt=0.25)
    assert calls == [0.0, 0.25, 0.5, 0.75]  # once per sample, in order (the shape probe is sample 0)
    want = np.cumsum([0.0] + [0.25 * np.sin(t) for t in (0.0, 0.25, 0.5, 0.75)])
    np.testing.assert_allclose(res.x[0, :, 0], want, atol=1e-12)


def test_bad_requests_are_refused_early():
    model, K = pendulum_like()
    d = discretize(model, 0.05)
    pdc_d, pdc_c = PDCController(d, K), PDCController(model, K)
    f = lambda x, u: x  # noqa: E731
    with pytest.raises(InvalidInputError, match="contradicts the discrete controller's dt"):
        simulate(f, pdc_d, [0.1, 0.0], T=1.0, dt=0.1)
    with pytest.raises(InvalidInputError, match="whole multiple of dt"):
        simulate(f, pdc_d, [0.1, 0.0], T=1.01)
    with pytest.raises(InvalidInputError, match="continuous-time PDCController cannot drive"):
        simulate(d, pdc_c, [0.1, 0.0], T=1.0)
    with pytest.raises(InvalidInputError, match="shape"):
        simulate(lambda x, u: x[0], pdc_d, [[0.1, 0.0], [0.2, 0.0]], T=1.0)
    with pytest.raises(InvalidInputError, match="x0 must have shape"):
        simulate(model, pdc_c, [0.1, 0.0, 0.0], T=1.0)
    with pytest.raises(InvalidInputError, match="measures 2 signals"):
        simulate(f, pdc_c, [0.1, 0.0, 0.0], T=1.0)
    with pytest.raises(InvalidInputError, match="on_exit"):
        simulate(f, pdc_c, [0.1, 0.0], T=1.0, on_exit="clip")
    with pytest.raises(InvalidInputError, match="method"):
        simulate(f, pdc_c, [0.1, 0.0], T=1.0, method="euler")
    with pytest.raises(InvalidInputError, match="output_dt is for continuous"):
        simulate(f, pdc_d, [0.1, 0.0], T=1.0, output_dt=0.01)
    with pytest.raises(InvalidInputError, match="actuator applies to sampled"):
        simulate(f, pdc_c, [0.1, 0.0], T=1.0, actuator=lambda u, s, x: u)
    with pytest.raises(InvalidInputError, match="x0 must contain only finite"):
        simulate(f, pdc_c, [np.nan, 0.0], T=1.0)
    with pytest.raises(InvalidInputError, match="T must be a finite number > 0"):
        simulate(f, pdc_c, [0.1, 0.0], T=-1.0)
    with pytest.raises(InvalidInputError, match="n_sub"):
        simulate(f, pdc_c, [0.1, 0.0], T=1.0, n_sub=0)
    with pytest.raises(InvalidInputError, match="plant must be a callable"):
        simulate("plant", pdc_c, [0.1, 0.0], T=1.0)  # type: ignore[arg-type]


def test_result_is_frozen_with_a_readable_repr():
    model, K = pendulum_like()
    res = simulate(model, PDCController(discretize(model, 0.05), K), [0.2, 0.0], T=1.0)
    assert isinstance(res, SimulationResult)
    with pytest.raises(AttributeError):
        res.t = None  # type: ignore[misc]
    r = repr(res)
    assert r.startswith("SimulationResult(plant='ts', N=1, T=1, sampled at dt=0.05")
    assert "0/1 left the premise box" in r and "max|hdot|=" in r


def test_solve_ivp_batch_is_not_dragged_down_by_a_run_that_leaves_and_diverges():
    # x' = x³ (finite-time blow-up from 2 at t = 1/8) next to well-behaved runs; premise z = x.
    z = Premise("x", (-3.0, 3.0), func=lambda x, e: x[..., 0])
    m = TSModel(np.zeros((2, 1, 1)), np.ones((2, 1, 1)), premises=[z])
    pdc = PDCController(m, np.zeros((2, 1, 1)))
    f = lambda x, u: x**3 + u  # noqa: E731
    x0 = [[2.0], [0.1], [-0.2]]
    for on_exit in ("stop", "continue"):
        ivp = simulate(f, pdc, x0, T=1.0, dt=0.05, method="solve_ivp", rtol=1e-10, atol=1e-12, on_exit=on_exit)
        assert ivp.left_box.tolist() == [True, False, False]
        # the others follow x(t) = x0 / sqrt(1 - 2 x0² t)
        x0v = np.array([0.1, -0.2])
        want = x0v / np.sqrt(1 - 2 * x0v**2 * ivp.t[:, None])
        np.testing.assert_allclose(ivp.x[1:, :, 0], want.T, rtol=1e-8)
    assert ivp.diverged.tolist() == [True, False, False]  # "continue": it blew up
