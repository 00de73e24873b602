"""simulate with exogenous inputs and real-loop blocks (issue 26 item 1): disturbances, the
measured L2 gain against a certified γ, observer-based output feedback, delay, saturation,
sensor noise, references and states propagated alongside a TS plant. Checked against closed
forms and hand-written loops."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tstoolbox as ts
from tstoolbox import InvalidInputError, PDCController, TSModel, simulate


def pendulum_model(X1: float = 1.0) -> TSModel:
    """x1' = x2, x2' = sin(x1) + u (+ w): premise sin(x1)/x1 on |x1| <= X1."""
    z = ts.Premise("s", (np.sinc(X1 / np.pi), 1.0), func=lambda x, e: np.sinc(x[..., 0] / np.pi))
    A = np.array([[[0.0, 1.0], [np.sinc(X1 / np.pi), 0.0]], [[0.0, 1.0], [1.0, 0.0]]])
    return TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[z],
                   validity=[(-X1, X1), (-3.0, 3.0)])


def f_w(x, u, w):
    return np.stack([x[:, 1], np.sin(x[:, 0]) + u[:, 0] + w[:, 0]], axis=1)


def test_measured_l2_gain_of_a_nonlinear_run_is_below_the_certified_gamma():
    model = pendulum_model()
    Bw, Cz, Dzu = np.array([[0.0], [1.0]]), np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0], [0.1]])
    hinf = ts.hinf_synthesis(model, Bw=Bw, Cz=Cz, Dzu=Dzu, region=ts.Disk(-20.0, 20.0), gamma_rtol=1e-2)
    assert hinf.status == "feasible"
    # a large input near the worst frequency: x1 reaches ~0.88 rad, where sin(x1) is far from x1
    w = lambda t: 90.0 * np.sin(3.0 * t) * (t < np.pi)  # noqa: E731  (continuous: sin 3π = 0)
    run = simulate(f_w, PDCController(model, hinf), [0.0, 0.0], T=6.0, disturbance=w,
                   output_dt=0.005, n_sub=2)
    assert not run.left_validity.any() and np.abs(run.x[0, :, 0]).max() > 0.8
    ratio = run.l2_gain(Cz, Dzu)[0]
    assert 0.9 * hinf.gamma < ratio <= hinf.gamma
    # the same integrals by hand (fine solve_ivp reference of the same loop)
    pdc = PDCController(model, hinf)

    def rhs(t, x):
        u = pdc(x)
        return f_w(x[None], u[None], np.array([[w(t)]]))[0]

    ref = solve_ivp(rhs, (0.0, 6.0), [0.0, 0.0], t_eval=run.t, rtol=1e-10, atol=1e-12, max_step=0.005)
    np.testing.assert_allclose(run.x[0], ref.y.T, rtol=0, atol=1e-5 * np.abs(ref.y).max())


def test_disturbance_through_the_ts_model_Bw_callable_and_samples():
    m = TSModel.from_vertices([[[-1.0]]], [[1.0]])
    zero = lambda t, x: 0 * x  # noqa: E731
    run = simulate(m, zero, [0.0], T=2.0, disturbance=lambda t: 1.0, Bw=[[2.0]], output_dt=0.01)
    np.testing.assert_allclose(run.x[0, :, 0], 2.0 * (1 - np.exp(-run.t)), atol=1e-9)
    # samples held on the record intervals: w = 1 on [0, 1), 0 after -> x(2) = 2(1 - e^-1) e^-1
    K = 200
    w = np.where(np.arange(K) < 100, 1.0, 0.0)
    run = simulate(m, zero, [0.0], T=2.0, disturbance=w, Bw=[[2.0]], output_dt=0.01)
    assert run.w_held and run.w.shape == (1, K + 1, 1)
    assert run.x[0, -1, 0] == pytest.approx(2 * (1 - np.exp(-1.0)) * np.exp(-1.0), rel=1e-9)
    # a discrete TS plant: x[k+1] = 0.5 x[k] + w[k]
    d = TSModel.from_vertices([[[0.5]]], [[1.0]], dt=0.1)
    run = simulate(d, zero, [0.0], T=0.3, disturbance=np.ones(3), Bw=[[1.0]])
    np.testing.assert_allclose(run.x[0, :, 0], [0.0, 1.0, 1.5, 1.75])
    with pytest.raises(InvalidInputError, match="needs Bw"):
        simulate(m, zero, [0.0], T=1.0, disturbance=lambda t: 1.0)
    with pytest.raises(InvalidInputError, match="samples must have shape"):
        simulate(m, zero, [0.0], T=2.0, disturbance=np.ones(7), Bw=[[1.0]], output_dt=0.01)


def test_observer_based_loop_with_y_equal_cx_converges_and_matches_a_hand_written_loop():
    model = pendulum_model()
    C = np.array([[1.0, 0.0]])  # the angle is measured; the premise is a function of it
    of = ts.output_feedback_synthesis(model, C, controller={"decay_rate": 1.0, "max_gain": 1000.0},
                                      observer={"decay_rate": 3.0, "max_gain": 1000.0})
    assert of.status == "feasible"
    zfun = lambda y: np.sinc(y / np.pi)  # noqa: E731
    ctl = ts.ObserverController(of, model, premise_fn=zfun)
    f = lambda x, u: np.stack([x[:, 1], np.sin(x[:, 0]) + u[:, 0]], axis=1)  # noqa: E731
    run = simulate(f, ctl, [[0.5, 0.0], [-0.3, 0.4]], T=8.0, measurement=C, output_dt=0.01, n_sub=2)
    assert run.xhat.shape == run.x.shape and not run.left_box.any()
    assert np.abs(run.x[:, -1]).max() < 1e-3 and np.abs(run.x[:, -1] - run.xhat[:, -1]).max() < 1e-3
    assert np.abs(run.x[:, 0] - run.xhat[:, 0]).max() > 0.2  # the estimate started wrong (at 0)
    K, L = np.asarray(of.K), np.asarray(of.L)

    def hand(t, s):
        x, xh = s[:2], s[2:]
        s1 = zfun(x[0])
        h = np.array([(1 - s1) / (1 - model.premises[0].lo), 0.0])
        h[1] = 1 - h[0]
        u = np.tensordot(h, K, 1) @ xh
        A, B, Lh = (np.tensordot(h, M, 1) for M in (model.A, model.B, L))
        return np.concatenate([f(x[None], u[None])[0], A @ xh + B @ u + Lh @ (C @ x - C @ xh)])

    ref = solve_ivp(hand, (0.0, 8.0), [0.5, 0.0, 0.0, 0.0], t_eval=run.t, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(np.hstack([run.x[0], run.xhat[0]]), ref.y.T, atol=1e-6)


def test_discrete_observer_is_updated_once_per_sample():
    m = TSModel.from_vertices([[[1.0, 0.1], [0.0, 1.0]]], [[0.0], [0.1]], dt=0.1)
    C = np.array([[1.0, 0.0]])
    of = ts.output_feedback_synthesis(m, C, controller={"decay_rate": 1.0}, observer={"decay_rate": 2.0})
    ctl = ts.ObserverController(of, m)
    run = simulate(m, ctl, [1.0, 0.0], T=5.0, measurement=C)
    K, L = np.asarray(of.K)[0], np.asarray(of.L)[0]
    x, xh = np.array([1.0, 0.0]), np.zeros(2)
    for k in range(30):
        np.testing.assert_allclose(run.x[0, k], x, atol=1e-12)
        np.testing.assert_allclose(run.xhat[0, k], xh, atol=1e-12)
        u = K @ xh
        x, xh = m.A[0] @ x + m.B[0] @ u, m.A[0] @ xh + m.B[0] @ u + L @ (C @ x - C @ xh)
    assert np.abs(run.x[0, -1]).max() < 0.05


def test_delay_whole_and_fractional_and_saturation():
    # integrator x' = u with the open-loop command u_k = k + 1 at t_k = k·dt (dt = 1)
    law = lambda t, x: np.full_like(x, t + 1.0)  # noqa: E731
    f = lambda x, u: u  # noqa: E731
    run = simulate(f, law, [0.0], T=4.0, dt=1.0, delay=1)
    # applied: 0, 1, 2, 3 -> x = 0, 0, 1, 3, 6
    np.testing.assert_allclose(run.x[0, :, 0], [0, 0, 1, 3, 6], atol=1e-12)
    assert run.u_applied[0, :, 0].tolist() == [0.0, 1.0, 2.0, 3.0]
    run = simulate(f, law, [0.0], T=4.0, dt=1.0, delay=0.25, n_sub=4)
    # on [k, k + 1/4): u_{k-1}, then u_k: x(k+1) - x(k) = (k)/4 + 3(k+1)/4
    want = np.concatenate([[0.0], np.cumsum([k / 4 + 3 * (k + 1) / 4 for k in range(4)])])
    np.testing.assert_allclose(run.x[0, :, 0], want, atol=1e-12)
    with pytest.raises(InvalidInputError, match="n_sub"):
        simulate(f, law, [0.0], T=4.0, dt=1.0, delay=0.3, n_sub=4)
    with pytest.raises(InvalidInputError, match="sampled loop"):
        simulate(f, law, [0.0], T=4.0, delay=1)
    run = simulate(f, law, [0.0], T=4.0, dt=1.0, saturation=2.5)
    np.testing.assert_allclose(run.x[0, :, 0], [0, 1, 3, 5.5, 8.0], atol=1e-12)
    assert run.saturated.tolist() == [True] and run.u[0, -1, 0] == 4.0
    run = simulate(f, law, [0.0], T=2.0, dt=1.0, saturation=(-1.0, 10.0))
    assert run.saturated.tolist() == [False]


def test_sensor_noise_is_seeded_and_recorded():
    C = np.array([[1.0, 0.0]])
    m = TSModel.from_vertices([[[0.0, 1.0], [0.0, 0.0]]], [[0.0], [1.0]])
    law = lambda t, y: -2.0 * y  # noqa: E731
    a = simulate(m, law, [[1.0, 0.0], [0.5, 0.0]], T=1.0, dt=0.1, measurement=C, noise=0.01, seed=3)
    b = simulate(m, law, [[1.0, 0.0], [0.5, 0.0]], T=1.0, dt=0.1, measurement=C, noise=0.01, seed=3)
    c = simulate(m, law, [[1.0, 0.0], [0.5, 0.0]], T=1.0, dt=0.1, measurement=C, noise=0.01, seed=4)
    np.testing.assert_array_equal(a.x, b.x)
    assert not np.array_equal(a.x, c.x)
    noise = a.y[:, :, 0] - a.x[:, :-1, 0]
    want = np.random.default_rng(3).standard_normal((10, 2, 1)) * 0.01
    np.testing.assert_allclose(noise, want[:, :, 0].T, atol=1e-14)
    np.testing.assert_allclose(a.u[:, :, 0], -2.0 * a.y[:, :, 0])
    with pytest.raises(InvalidInputError, match="noise needs a sampled loop"):
        simulate(m, law, [1.0, 0.0], T=1.0, measurement=C, noise=0.01)


def test_reference_pdc_gains_act_on_the_tracking_error():
    m = TSModel.from_vertices([[[0.0]]], [[1.0]])
    pdc = PDCController(m, [[[-2.0]]])
    run = simulate(m, pdc, [0.0], T=5.0, reference=lambda t: 1.0, output_dt=0.01)
    np.testing.assert_allclose(run.x[0, :, 0], 1 - np.exp(-2 * run.t), atol=1e-9)
    np.testing.assert_allclose(run.u[0, :, 0], -2.0 * (run.x[0, :-1, 0] - 1.0))


def test_states_propagated_alongside_a_ts_plant():
    # x' = -x + u (TS), heading ψ' = x: ψ(t) = ∫ x = 1 - e^{-t} from x0 = 1, ψ0 = 0
    m = TSModel.from_vertices([[[-1.0]]], [[1.0]])
    run = simulate(m, lambda t, s: 0 * s[:, :1], [1.0, 0.0], T=2.0, output_dt=0.01,
                   extra_states=lambda s, u: s[:, :1])
    np.testing.assert_allclose(run.x[0, :, 1], 1 - np.exp(-run.t), atol=1e-9)
    with pytest.raises(InvalidInputError, match="extra_states"):
        simulate(m, lambda t, s: 0 * s[:, :1], [1.0], T=1.0, extra_states=lambda s, u: s)


def test_cost_integral_of_a_sampled_loop_uses_the_held_input():
    m = TSModel.from_vertices([[[0.0]]], [[1.0]])
    run = simulate(m, lambda t, x: np.ones_like(x), [0.0], T=1.0, dt=0.5)
    # ∫ u² = 1 exactly (held), ∫ x² = ∫ t² = 1/3 by trapezoid on 0, .5, 1: 0.375
    assert run.cost([[0.0]], [[1.0]])[0] == pytest.approx(1.0)
    assert run.cost([[1.0]])[0] == pytest.approx(0.375)


def test_solve_ivp_with_a_disturbance_per_run_and_a_stopped_run():
    # x' = u + w with w different per run (N, K, q samples); run 0 leaves the box and stops
    z = ts.Premise("x", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    m = TSModel(np.zeros((2, 1, 1)), np.ones((2, 1, 1)), premises=[z])
    pdc = PDCController(m, np.zeros((2, 1, 1)))
    K = 20
    w = np.stack([np.full((K, 1), 2.0), np.full((K, 1), 0.5), np.full((K, 1), -0.25)])
    f = lambda x, u, w: u + w  # noqa: E731
    for method in ("rk4", "solve_ivp"):
        run = simulate(f, pdc, [[0.0], [0.0], [0.0]], T=1.0, output_dt=0.05, disturbance=w,
                       method=method)
        assert run.left_box.tolist() == [True, False, False]
        np.testing.assert_allclose(run.x[1:, :, 0], np.array([[0.5], [-0.25]]) * run.t, atol=1e-9)


def test_observer_controller_with_estimated_premises_and_bad_requests():
    model = pendulum_model()
    C = np.array([[1.0, 0.0]])
    of = ts.output_feedback_synthesis(model, C, controller={"decay_rate": 1.0, "max_gain": 1000.0},
                                      observer={"decay_rate": 3.0, "max_gain": 1000.0})
    est = ts.ObserverController(of, model, premises="estimated", xhat0=[0.1, 0.0])
    f = lambda x, u: np.stack([x[:, 1], np.sin(x[:, 0]) + u[:, 0]], axis=1)  # noqa: E731
    run = simulate(f, est, [0.5, 0.0], T=8.0, output_dt=0.01, n_sub=2)  # measurement: design C
    assert run.xhat[0, 0].tolist() == [0.1, 0.0]
    assert np.abs(run.x[0, -1]).max() < 1e-3
    # the estimated-premise loop differs from the measured-premise one (memberships from x̂)
    meas = ts.ObserverController(of, model, premise_fn=lambda y: np.sinc(y / np.pi), xhat0=[0.1, 0.0])
    run_m = simulate(f, meas, [0.5, 0.0], T=8.0, output_dt=0.01, n_sub=2)
    assert np.abs(run.x - run_m.x).max() > 1e-4
    with pytest.raises(InvalidInputError, match="premise_fn"):
        ts.ObserverController(of, model)
    with pytest.raises(InvalidInputError, match="premises must be one of"):
        ts.ObserverController(of, model, premises="guessed")
    with pytest.raises(InvalidInputError, match="no gains K and L"):
        ts.ObserverController(ts.pdc_synthesis(model), model)
    with pytest.raises(InvalidInputError, match="xhat0"):
        ts.ObserverController(of, model, premise_fn=np.cos, xhat0=[0.0])
    with pytest.raises(InvalidInputError, match="reference"):
        simulate(f, meas, [0.5, 0.0], T=1.0, reference=lambda t: 0.0)
    with pytest.raises(InvalidInputError, match="measures p = 1"):
        simulate(f, meas, [0.5, 0.0], T=1.0, measurement=np.eye(2))


def test_estimated_premises_are_evaluated_where_the_design_says():
    """An estimated-premise design's certificate assumes ẑ = z(Π(x̂)), the projection on the
    premises' box (estimated_output_feedback_synthesis): the controller uses its premise_state."""
    import dataclasses

    model = pendulum_model()
    C = np.array([[1.0, 0.0]])
    of = ts.output_feedback_synthesis(model, C, controller={"decay_rate": 1.0, "max_gain": 1000.0},
                                      observer={"decay_rate": 3.0, "max_gain": 1000.0})

    @dataclasses.dataclass
    class Projected:  # the gains of `of`, and a projection on |x1| <= 0.5
        K: np.ndarray
        L: np.ndarray
        observer: object

        def premise_state(self, xh):
            return np.clip(xh, [-0.5, -3.0], [0.5, 3.0])

    h_of, _, _ = ts.ObserverController(Projected(of.K, of.L, of.observer), model,
                                       premises="estimated")._kernels()
    plain, _, _ = ts.ObserverController(of, model, premises="estimated")._kernels()
    xh = np.array([[0.9, 0.0], [0.3, 0.0]])
    y = np.zeros((2, 1))
    np.testing.assert_allclose(h_of(y, xh), plain(y, np.array([[0.5, 0.0], [0.3, 0.0]])), rtol=1e-15)
    assert np.abs(h_of(y, xh) - plain(y, xh)).max() > 1e-2


def test_premises_of_a_ts_plant_read_the_states_propagated_alongside():
    """extra_states reach the plant's premises as e (the pendubot's heading): x[k+1] =
    Σ h_i(cos ψ) a_i x + u, ψ[k+1] = ψ + 0.3, against a hand-written loop."""
    z = ts.Premise("cos_psi", (-1.0, 1.0), func=lambda x, e: np.cos(np.asarray(e)[..., 0]))
    m = TSModel(np.array([[[0.5]], [[0.9]]]), np.ones((2, 1, 1)), dt=0.1, premises=[z])
    run = simulate(m, lambda t, s: -0.2 * s[:, :1], [[1.0, 0.0], [-2.0, 1.0]], T=2.0,
                   extra_states=lambda s, u: s[:, 1:] + 0.3)
    for x0, psi0, got in zip((1.0, -2.0), (0.0, 1.0), run.x, strict=True):
        x, psi = x0, psi0
        for k in range(20):
            np.testing.assert_allclose(got[k], [x, psi], rtol=1e-14)
            w1 = (np.cos(psi) + 1.0) / 2.0
            x, psi = ((1 - w1) * 0.5 + w1 * 0.9) * x - 0.2 * x, psi + 0.3
    assert not run.left_box.any() and run.premises.shape == (2, 21, 1)
    np.testing.assert_allclose(run.premises[1, :, 0], np.cos(1.0 + 0.3 * np.arange(21)), rtol=1e-13)
