"""python-control interop: TSModel.to_control / from_control, PDCController.to_iosys with
control.interconnect and control.input_output_response (compared with tstoolbox.simulate and
with closed forms)."""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy.linalg import expm

from tstoolbox import InvalidInputError, OutOfBoundsError, PDCController, Premise, TSModel, simulate


def model(dt: float | None = None, C=None) -> TSModel:
    z = Premise("p", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    A = np.array([[[0.0, 1.0], [-1.0, -0.2]], [[0.0, 1.0], [1.0, -0.2]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.5]]])
    if dt is not None:
        A = np.eye(2) + dt * A
        B = dt * B
    return TSModel(A, B, C, dt, premises=[z], state_names=["p", "v"], input_names=["f"])


K = np.array([[[-2.0, -2.0]], [[-4.0, -2.5]]])


def test_to_control_one_statespace_per_vertex():
    m = model()
    systems = m.to_control()
    assert len(systems) == 2
    for i, s in enumerate(systems):
        assert isinstance(s, control.StateSpace) and control.isctime(s) and s.dt == 0
        np.testing.assert_array_equal(s.A, m.A[i])
        np.testing.assert_array_equal(s.B, m.B[i])
        np.testing.assert_array_equal(s.C, np.eye(2))  # no C: identity outputs
        np.testing.assert_array_equal(s.D, np.zeros((2, 1)))
        assert s.state_labels == ["p", "v"] and s.input_labels == ["f"]
        assert s.output_labels == ["p", "v"] and s.name == f"vertex_{i}"
    # vertex poles through python-control equal numpy's eigenvalues of A_i
    np.testing.assert_allclose(np.sort_complex(systems[1].poles()), np.sort_complex(np.linalg.eigvals(m.A[1])))
    d = model(dt=0.1, C=[[1.0, 0.0]])
    ds = d.to_control()
    assert ds[0].dt == 0.1 and ds[0].C.tolist() == [[1.0, 0.0]] and ds[0].noutputs == 1


def test_from_control_round_trip_and_defaults():
    m = model(dt=0.1)
    back = TSModel.from_control(m.to_control(), premises=m.premises)
    np.testing.assert_array_equal(back.A, m.A)
    np.testing.assert_array_equal(back.B, m.B)
    assert back.C is None and back.dt == 0.1 and back.premises == m.premises
    assert back.state_names == ("p", "v") and back.input_names == ("f",)
    s = control.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[1.0, 0.0]], 0)
    one = TSModel.from_control([s])
    assert one.dt is None and one.C.shape == (1, 1, 2) and one.state_names is None
    assert TSModel.from_control(s).n_vertices == 1  # a single system is accepted


def test_from_control_refuses_what_a_ts_model_cannot_hold():
    s0 = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(InvalidInputError, match="nonzero feedthrough D"):
        TSModel.from_control([control.ss([[0.0]], [[1.0]], [[1.0]], [[2.0]])])
    with pytest.raises(InvalidInputError, match="one time base"):
        TSModel.from_control([s0, control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], 0.1)])
    with pytest.raises(InvalidInputError, match="dt = True"):
        TSModel.from_control([control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], True)])
    with pytest.raises(InvalidInputError, match="same numbers of states"):
        TSModel.from_control([s0, control.ss(np.eye(2), np.ones((2, 1)), np.eye(2), np.zeros((2, 1)))])
    with pytest.raises(InvalidInputError, match=r"systems\[0\] must be a control.StateSpace"):
        TSModel.from_control([control.tf([1], [1, 1])])
    with pytest.raises(InvalidInputError, match="vertices"):
        TSModel.from_control([s0, s0, s0], premises=[Premise("z", (0, 1))])


def ts_plant_iosys(m: TSModel) -> control.NonlinearIOSystem:
    """The blended TS plant written directly with python-control (independent of simulate)."""

    def upd(t, x, u, params):
        h = m.memberships(x[0], tol=np.inf)
        Ah, Bh = m.blend_weights(h)
        return Ah @ x + Bh @ u

    return control.nlsys(
        upd, None, inputs=["f"], outputs=["p", "v"], states=["p", "v"], name="plant",
        dt=0 if m.dt is None else m.dt,
    )


def test_to_iosys_closes_the_loop_with_interconnect_continuous():
    m = model()
    pdc = PDCController(m, K)
    sys = pdc.to_iosys()
    assert isinstance(sys, control.NonlinearIOSystem) and sys.nstates == 0
    assert sys.input_labels == ["p", "v"] and sys.output_labels == ["f"]
    np.testing.assert_allclose(sys.output(0.0, [], [0.3, -0.2]), pdc([0.3, -0.2]))
    cl = control.interconnect([ts_plant_iosys(m), sys], inplist=[], outlist=["p", "v"])
    t = np.linspace(0.0, 2.0, 101)
    resp = control.input_output_response(
        cl, t, 0.0, [0.6, 0.0], solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12}
    )
    ours = simulate(m, pdc, [0.6, 0.0], T=2.0, output_dt=0.02, n_sub=10)
    np.testing.assert_allclose(resp.states.T, ours.x[0], atol=1e-8)
    # a linear sanity check of the same machinery: one vertex, matrix exponential
    lin = TSModel.from_vertices([m.A[0]], m.B[0], state_names=["p", "v"], input_names=["f"])
    cl_lin = control.interconnect(
        [lin.to_control()[0], PDCController(lin, K[0]).to_iosys()], inplist=[], outlist=["p", "v"]
    )
    r = control.input_output_response(cl_lin, t[:11], 0.0, [1.0, 0.0], solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-13})
    Acl = m.A[0] + m.B[0] @ K[0]
    np.testing.assert_allclose(r.states[:, -1], expm(Acl * t[10]) @ [1.0, 0.0], atol=1e-8)


def test_to_iosys_discrete_matches_simulate_and_refuses_out_of_bounds():
    d = model(dt=0.05)
    pdc = PDCController(d, K)
    sys = pdc.to_iosys(name="ctrl")
    assert sys.dt == 0.05 and sys.name == "ctrl"
    cl = control.interconnect([ts_plant_iosys(d), sys], inplist=[], outlist=["p", "v"])
    t = np.arange(41) * 0.05
    resp = control.input_output_response(cl, t, 0.0, [0.5, 0.1])
    ours = simulate(d, pdc, [0.5, 0.1], T=2.0)
    np.testing.assert_allclose(resp.states.T, ours.x[0], atol=1e-12)
    with pytest.raises(OutOfBoundsError):
        control.input_output_response(cl, t, 0.0, [1.5, 0.0])
    loose = control.interconnect(
        [ts_plant_iosys(d), pdc.to_iosys(check=False)], inplist=[], outlist=["p", "v"]
    )
    assert np.isfinite(control.input_output_response(loose, t, 0.0, [1.5, 0.0]).states).all()


# ------------------------------------------------- the blended TS model, disturbances, observers
def test_tsmodel_to_iosys_is_the_blended_model():
    m = model(C=[[1.0, 0.0]])
    sys = m.to_iosys(Bw=[[0.0], [1.0]], disturbance_names=["d"])
    assert isinstance(sys, control.NonlinearIOSystem) and sys.nstates == 2 and sys.dt == 0
    assert sys.state_labels == ["p", "v"] and sys.input_labels == ["f", "d"]
    x, u, w = np.array([0.4, -0.3]), 0.7, 0.2
    Ah, Bh = m.blend(x[0])
    np.testing.assert_allclose(sys.dynamics(0.0, x, [u, w]), Ah @ x + Bh[:, 0] * u + [0.0, w], rtol=1e-14)
    np.testing.assert_allclose(sys.output(0.0, x, [u, w]), [x[0]])
    with pytest.raises(OutOfBoundsError):
        sys.dynamics(0.0, [1.5, 0.0], [0.0, 0.0])
    assert np.isfinite(m.to_iosys(check=False).dynamics(0.0, [1.5, 0.0], [0.0])).all()
    with pytest.raises(InvalidInputError, match="Bw must have shape"):
        m.to_iosys(Bw=np.ones((3, 1)))
    with pytest.raises(InvalidInputError, match="func"):
        TSModel(m.A, m.B, premises=[Premise("p", (-1.0, 1.0))]).to_iosys()


def _w(t):
    return 0.4 * np.sin(1.3 * t) + 0.2 * np.cos(0.4 * t)


def test_disturbance_loop_discrete_matches_simulate():
    d = model(dt=0.05)
    pdc = PDCController(d, K)
    Bw = [[0.0], [0.05]]
    cl = control.interconnect([d.to_iosys(Bw=Bw), pdc.to_iosys()], inplist=["w[0]"], outlist=["p", "v"])
    t = np.arange(41) * 0.05
    resp = control.input_output_response(cl, t, _w(t)[None], [0.5, 0.1])
    ours = simulate(d, pdc, [0.5, 0.1], T=2.0, disturbance=_w(t[:-1])[:, None], Bw=Bw)
    np.testing.assert_allclose(resp.states.T, ours.x[0], atol=1e-12)
    assert np.abs(ours.x[0] - simulate(d, pdc, [0.5, 0.1], T=2.0).x[0]).max() > 1e-2  # w acts


def test_disturbance_loop_continuous_matches_simulate():
    m = model()
    pdc = PDCController(m, K)
    # w = 0.4 sin(1.3 t) from an exosystem in the interconnection (a smooth input: python-control
    # interpolates sampled inputs linearly, simulate would have to mimic the kinks)
    exo = control.nlsys(lambda t, x, u, p: [1.3 * x[1], -1.3 * x[0]], lambda t, x, u, p: [0.4 * x[0]],
                        states=2, inputs=0, outputs=["w[0]"], name="exo")
    cl = control.interconnect([m.to_iosys(Bw=[[0.0], [1.0]]), pdc.to_iosys(), exo], inplist=[],
                              outlist=["p", "v"])
    t = np.linspace(0.0, 2.0, 101)
    resp = control.input_output_response(cl, t, 0.0, [0.6, 0.0, 0.0, 1.0],
                                         solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
    ours = simulate(m, pdc, [0.6, 0.0], T=2.0, output_dt=0.02, n_sub=10,
                    disturbance=lambda s: np.array([0.4 * np.sin(1.3 * s)]), Bw=[[0.0], [1.0]])
    np.testing.assert_allclose(resp.states[:2].T, ours.x[0], atol=1e-8)
    assert np.abs(ours.x[0] - simulate(m, pdc, [0.6, 0.0], T=2.0, output_dt=0.02).x[0]).max() > 1e-2


def _observer_loop(dt):
    from tstoolbox import ObserverController, output_feedback_synthesis

    m = model(dt=dt, C=[[1.0, 0.0]]).replace(validity=[(-1.0, 1.0), (-5.0, 5.0)])
    rate = (0.5, 1.5) if dt is None else (None, None)
    # bounded gains: no loop mode so fast that RK4 at 2 ms would be the error measured
    kw = ({"controller": {"decay_rate": rate[0], "max_gain": 20.0},
           "observer": {"decay_rate": rate[1], "max_gain": 20.0}} if dt is None else {})
    of = output_feedback_synthesis(m, [[1.0, 0.0]], **kw)
    assert of.status == "feasible"
    ctl = ObserverController(of, m, premise_fn=lambda y: y[:, :1], xhat0=[0.1, -0.2])
    return m, ctl


@pytest.mark.parametrize("dt", [None, 0.05])
def test_observer_loop_to_iosys_matches_simulate(dt):
    m, ctl = _observer_loop(dt)
    sys = ctl.to_iosys()
    assert sys.nstates == 2 and sys.state_labels == ["p_hat", "v_hat"]
    assert sys.input_labels == ["y[0]"] and sys.output_labels == ["f"]
    cl = control.interconnect([m.to_iosys(), sys], inplist=[], outlist=["y[0]", "f"])
    x0 = [0.6, 0.0]
    if dt is None:
        t = np.linspace(0.0, 2.0, 101)
        resp = control.input_output_response(cl, t, 0.0, [*x0, 0.1, -0.2],
                                             solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
        ours = simulate(m, ctl, x0, T=2.0, output_dt=0.02, n_sub=10)
        tol = 1e-8
    else:
        t = np.arange(61) * dt
        resp = control.input_output_response(cl, t, 0.0, [*x0, 0.1, -0.2])
        ours = simulate(m, ctl, x0, T=3.0)
        tol = 1e-12
    np.testing.assert_allclose(resp.states[:2].T, ours.x[0], atol=tol)
    np.testing.assert_allclose(resp.states[2:].T, ours.xhat[0], atol=tol)
    assert np.abs(resp.states[:2, 0] - resp.states[2:, 0]).max() > 0.1  # the estimate starts off
    with pytest.raises(OutOfBoundsError):
        sys.output(0.0, [0.0, 0.0], [1.5])
    assert np.isfinite(ctl.to_iosys(check=False).output(0.0, [0.0, 0.0], [1.5])).all()
