"""export_c_header(..., Ts=) refuses a design not certified at that sample time (issue 29
item 2), naming the fix; the fix, applied, exports."""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts


def _model() -> ts.TSModel:
    A = np.array([[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]]])
    z = ts.Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    return ts.TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[z],
                      validity=[(-1.0, 1.0), (-5.0, 5.0)])


def test_continuous_design_refused_then_fixed_by_verify_sampled(tmp_path):
    model = _model()
    # the margin design: certified at 0.01 s by verify_sampled (max_sample_time 0.014 s); the
    # default's gain phase, keeping half the margin, gives one verify_sampled certifies at no Ts
    des = ts.pdc_synthesis(model, ts.HalfPlane(0.5), max_gain=20.0, objective="margin")
    assert des.status == "feasible"
    ts.export_c_header(model, des, tmp_path / "cont.h")  # no Ts: the continuous law, as before
    with pytest.raises(ts.InvalidInputError, match=r"sample_time=0\.01.*") as err:
        ts.export_c_header(model, des, tmp_path / "a.h", Ts=0.01)
    assert "verify_sampled(model, K, 0.01)" in str(err.value)
    with pytest.raises(ts.InvalidInputError, match="not a sampled controller certified"):
        ts.export_c_header(model, des.K, tmp_path / "a.h", Ts=0.01)
    fix = ts.verify_sampled(model, des, 0.01)       # the fix the message names
    assert fix.status == "feasible"
    text = ts.export_c_header(model, fix, tmp_path / "b.h", Ts=0.01).read_text()
    assert "#define PDC_TS 1e-02f" in text and "Ts = 0.01 s, zero-order hold" in text
    with pytest.raises(ts.InvalidInputError, match=r"certified at Ts = 0\.01"):
        ts.export_c_header(model, fix, tmp_path / "c.h", Ts=0.04)   # another sample time


def test_sample_time_design_exports_and_infeasible_is_refused(tmp_path):
    model = _model()
    des = ts.pdc_synthesis(model, sample_time=0.05)
    assert des.status == "feasible"
    text = ts.export_c_header(model, des, tmp_path / "s.h", Ts=0.05).read_text()
    assert "#define PDC_TS 5e-02f" in text
    assert "#define PDC_TS " not in ts.render_c_header(model, des)  # without Ts: as before
    bad = ts.verify_sampled(model, des, 5.0)          # far too slow: not certified
    assert bad.status != "feasible"
    with pytest.raises(ts.InvalidInputError, match="sample_time=5"):
        ts.export_c_header(model, bad, tmp_path / "t.h", Ts=5.0)
    with pytest.raises(ts.InvalidInputError, match="Ts must be"):
        ts.export_c_header(model, des, tmp_path / "t.h", Ts=-1.0)


def test_discrete_model_ts_must_be_its_dt(tmp_path):
    model = ts.discretize(_model(), 0.05)
    des = ts.pdc_synthesis(model)
    ts.export_c_header(model, des, tmp_path / "d.h", Ts=0.05)
    with pytest.raises(ts.InvalidInputError, match=r"dt = 0\.05"):
        ts.export_c_header(model, des, tmp_path / "d.h", Ts=0.1)


def test_header_of_a_delayed_model_says_the_delay_and_the_past_commands(tmp_path):
    # discretize(..., input_delay=): x = (x_k, u_{k-1}); the header must say that the last
    # states are past commands the caller keeps, not only "zoh discretization"
    model = _model()
    plain = ts.discretize(model, 0.1)
    delayed = ts.discretize(model, 0.1, input_delay=0.1)
    K = np.array([[[-1.0, -2.0, -0.1]], [[-1.5, -2.0, -0.2]]])
    text = ts.export_c_header(delayed, K, tmp_path / "d.h").read_text()
    head = " ".join(line.lstrip(" *") for line in text[:text.index("*/")].splitlines())
    assert "zoh discretization with an input delay of 0.1 s" in head
    assert "x ends with the past commands u[k-D]..u[k-1], which the caller keeps" in " ".join(head.split())
    assert "x[2] u1[k-1]" in head, head
    assert all(len(line) <= 96 for line in text.splitlines())
    # an undelayed model's line is as before
    text0 = ts.export_c_header(plain, K[..., :2], tmp_path / "p.h").read_text()
    assert " * Sample time:        Ts = 0.1 s (zoh discretization)\n" in text0
