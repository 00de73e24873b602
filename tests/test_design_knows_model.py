"""Issue 27 item 4: results know their model. ``domain_of_attraction(design)``,
``diagnose(design)``, ``export_c_header(design, path)`` and ``simulate(design, x0, T)`` take the
design alone (``Design.model``, recorded by ``front_end``); the output-feedback loop has its own
domain of attraction in (x, e); a header writes the design's radius and the user's bounds."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError

A2 = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]


def _x1(x: np.ndarray, e: object = None) -> np.ndarray:  # module level: pickles
    return x[..., 0]


def _boxed() -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, [[0.0], [1.0]], validity=[(-1.0, 1.0), (-2.0, 2.0)])


def pendulum_model(X1: float = 1.0) -> ts.TSModel:
    """x1' = x2, x2' = sin(x1) + u: premise sin(x1)/x1 on |x1| <= X1."""
    z = ts.Premise("s", (np.sinc(X1 / np.pi), 1.0), func=lambda x, e: np.sinc(x[..., 0] / np.pi))
    A = np.array([[[0.0, 1.0], [np.sinc(X1 / np.pi), 0.0]], [[0.0, 1.0], [1.0, 0.0]]])
    return ts.TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[z],
                      validity=[(-X1, X1), (-3.0, 3.0)])


def test_domain_of_attraction_of_a_design_alone_equals_the_one_with_model():
    m = _boxed()
    d = ts.pdc_synthesis(m, max_gain=20.0)
    assert d.model is m
    alone, given = ts.domain_of_attraction(d), ts.domain_of_attraction(d, model=m)
    assert alone.level == given.level and alone.validity is m.validity
    stripped = d.certificate  # the nested certificate records no model: model= is asked for
    with pytest.raises(InvalidInputError, match="a design made on \\(or model=\\)"):
        ts.domain_of_attraction(stripped)


def test_the_model_travels_through_pickle_and_save_when_it_can(tmp_path):
    z = ts.Premise("x1", (-1.0, 1.0), func=_x1)
    m = ts.TSModel.from_vertices(A2, [[0.0], [1.0]], premises=[z], validity=[(-1.0, 1.0),
                                                                             (-2.0, 2.0)])
    d = ts.pdc_synthesis(m, max_gain=20.0)
    back = pickle.loads(pickle.dumps(d))
    np.testing.assert_array_equal(back.model.A, m.A)
    assert ts.domain_of_attraction(back).level == ts.domain_of_attraction(d).level
    # a premise func pickle cannot write (a lambda): the result still pickles, without it
    lam = m.replace(premises=[ts.Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])])
    d2 = ts.pdc_synthesis(lam, max_gain=20.0)
    assert pickle.loads(pickle.dumps(d2)).model is None
    # the file format has no functions: saved without the model, which is then asked for
    loaded = ts.load(ts.save(d, tmp_path / "d.npz"))
    assert loaded.model is None and loaded.summary() == d.summary()
    with pytest.raises(InvalidInputError, match="model="):
        ts.domain_of_attraction(loaded)
    assert ts.domain_of_attraction(loaded, model=m).level == ts.domain_of_attraction(d).level
    # a model without functions is saved with the design
    plain = ts.pdc_synthesis(_boxed(), max_gain=20.0)
    again = ts.load(ts.save(plain, tmp_path / "p.npz"))
    np.testing.assert_array_equal(again.model.A, plain.model.A)
    assert ts.domain_of_attraction(again).level == ts.domain_of_attraction(plain).level


def test_export_diagnose_and_simulate_take_the_design_alone(tmp_path):
    z = ts.Premise("x1", (-1.0, 1.0), func=_x1)
    m = ts.TSModel.from_vertices(A2, [[[0.0], [1.0]], [[0.0], [0.8]]], premises=[z],
                                 validity=[(-1.0, 1.0), (-2.0, 2.0)])
    d = ts.pdc_synthesis(m, max_gain=20.0)
    a = ts.export_c_header(d, tmp_path / "a.h").read_text()
    b = ts.export_c_header(m, d, tmp_path / "b.h").read_text()
    assert a == b
    c = ts.export_c_header(d, tmp_path / "c.h", "ctl").read_text()
    assert "ctl_control" in c
    diag = ts.diagnose(d)
    assert diag.status == "feasible" and diag.status == ts.diagnose(m).status
    run = ts.simulate(d, [[0.3, 0.0]], 5.0, output_dt=0.05)
    ref = ts.simulate(m, ts.PDCController(m, d), [[0.3, 0.0]], 5.0, output_dt=0.05)
    np.testing.assert_array_equal(run.x, ref.x)
    run_kw = ts.simulate(d, [[0.3, 0.0]], T=5.0, output_dt=0.05)
    np.testing.assert_array_equal(run_kw.x, ref.x)
    # every argument by keyword (was: TypeError, "missing 1 required positional argument")
    run_kws = ts.simulate(d, x0=[[0.3, 0.0]], T=5.0, output_dt=0.05)
    np.testing.assert_array_equal(run_kws.x, ref.x)
    np.testing.assert_array_equal(ts.simulate(plant=d, x0=[[0.3, 0.0]], T=5.0,
                                              output_dt=0.05).x, ref.x)
    with pytest.raises(InvalidInputError, match="simulate needs T"):
        ts.simulate(d, x0=[[0.3, 0.0]])
    with pytest.raises(InvalidInputError, match=r"needs a controller for the plant TSModel"):
        ts.simulate(m, x0=[[0.3, 0.0]], T=5.0)
    with pytest.raises(InvalidInputError, match="simulate needs T"):
        ts.simulate(m, ts.PDCController(m, d), [[0.3, 0.0]])


def test_output_feedback_has_a_joint_domain_that_simulation_confirms():
    model = pendulum_model()
    C = np.array([[1.0, 0.0]])
    of = ts.output_feedback_synthesis(model, C, controller={"decay_rate": 1.0, "max_gain": 1000.0},
                                      observer={"decay_rate": 3.0, "max_gain": 1000.0})
    assert of.status == "feasible"
    doa = ts.domain_of_attraction(of)  # was: "P must be (2, 2); received (4, 4)"
    assert doa.P.shape == (4, 4) and doa.level > 0
    ext = doa.extent()
    assert ext[0] <= 1.0 + 1e-9 and ext[1] <= 3.0 + 1e-9  # inside the validity region of x
    # with a stated bound on e the level set is also inside |e_i| <= e_bound
    small = ts.domain_of_attraction(of, e_bound=0.05)
    assert small.level < doa.level and np.all(small.extent()[2:] <= 0.05 + 1e-9)
    with pytest.raises(InvalidInputError, match="e_bound must be a positive"):
        ts.domain_of_attraction(of, e_bound=-1.0)
    with pytest.raises(InvalidInputError, match="drop e_bound"):
        ts.domain_of_attraction(of.controller, e_bound=1.0)
    # from the boundary of the level set (x0, e0 = x0 − x̂0), the plant with its observer
    # stays in the level set and converges
    rng = np.random.default_rng(3)
    d = rng.standard_normal((4, 4))
    d *= np.sqrt(doa.level / np.einsum("ki,ij,kj->k", d, doa.P, d))[:, None] * (1 - 1e-9)
    f = lambda x, u: np.stack([x[:, 1], np.sin(x[:, 0]) + u[:, 0]], axis=1)  # noqa: E731
    for s0 in d:
        ctl = ts.ObserverController(of, model, premise_fn=lambda y: np.sinc(y / np.pi),
                                    xhat0=s0[:2] - s0[2:])
        run = ts.simulate(f, ctl, s0[None, :2], T=8.0, measurement=C, output_dt=0.02, n_sub=2)
        s = np.concatenate([run.x[0], run.x[0] - run.xhat[0]], axis=1)
        V = np.einsum("ki,ij,kj->k", s, doa.P, s)
        assert not run.left_box.any()
        assert V.max() <= doa.level * (1 + 1e-6)
        assert np.abs(s[-1]).max() < 1e-3


def test_a_disk_design_header_writes_its_radius_and_the_users_bounds(tmp_path):
    A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
    m = ts.TSModel.from_vertices(A, B, dt=0.1, premises=[ts.Premise("z", (-1.0, 1.0))],
                                 validity=[(-1.0, 1.0), (-1.0, 1.0)])
    d = ts.pdc_synthesis(m, ts.Disk(0, 0.99), input_bound=5.0, x0=[0.1, 0.1])
    text = ts.export_c_header(d, tmp_path / "h.h").read_text()
    assert "not recorded" not in text
    line = {ln.split(":")[0].strip(" */"): ln for ln in text.splitlines() if ":" in ln}
    assert "0.99" in line["Radius"]
    assert "input_bound = 5" in line["Bounds"] and "x0 = [0.1, 0.1]" in line["Bounds"]
    assert "constraints" not in line["Bounds"] and "bound (x" not in line["Bounds"]


def test_a_guaranteed_cost_from_an_x0_whose_level_set_leaves_the_validity_region_is_flagged():
    """J ≤ x0ᵀPx0 holds for the plant only if {xᵀPx ≤ x0ᵀPx0} stays in the validity region
    (V decreases along the loop); the result says when it does not, and the advice (a smaller
    x0: the level scales with ‖x0‖², P does not depend on it) removes the warning."""
    m = _boxed()
    x0 = np.array([0.9, 1.5])
    with pytest.warns(ts.FragileDesignWarning, match="leaves the validity region"):
        d = ts.guaranteed_cost_synthesis(m, np.eye(2), np.eye(1), x0=x0)
    assert d.status == "feasible"
    c, room = float(x0 @ d.P @ x0), m.validity.max_level(d.P)
    assert c > room
    small = x0 * 0.95 * np.sqrt(room / c)
    d2 = ts.guaranteed_cost_synthesis(m, np.eye(2), np.eye(1), x0=small)
    assert d2.status == "feasible" and m.validity.max_level(d2.P) >= small @ d2.P @ small
    assert not any("leaves the validity region" in w for w in d2.warnings)
