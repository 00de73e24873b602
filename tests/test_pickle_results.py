"""Every front end's result pickles: ``pickle.loads(pickle.dumps(r))`` has the same repr, summary
and arrays, read-only where they were (issue 21: "none can be pickled (cannot pickle
'mappingproxy')" — the read-only mappings of Certificate; tstoolbox/_pickling.py)."""

from __future__ import annotations

import dataclasses
import math
import pickle
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pytest

import tstoolbox as ts

A2 = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
AD = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
BD = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])


def _cont() -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, [[0.0], [1.0]])


def _disc() -> ts.TSModel:
    return ts.TSModel.from_vertices(AD, BD, dt=0.1, premises=[ts.Premise("z", (-1.0, 1.0))])


def _boxed() -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, [[0.0], [1.0]], validity=[(-1.0, 1.0), (-2.0, 2.0)])


def _fuzzy() -> Any:
    A = np.array([[[0.0, 1.0], [1.0, -1.0]], [[0.0, 1.0], [2.0, -1.0]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [0.5]]])
    return ts.fuzzy_lyapunov_synthesis(ts.TSModel.from_vertices(A, B), hdot_bound=1.0)


def _plant(a: float) -> ts.TSModel:  # module level: the feasibility map keeps it
    return ts.TSModel.from_vertices([[[a]], [[a - 1.0]]], [[1.0]])


def _jacobian() -> Any:
    import sympy as sp

    v, w, cur = sp.symbols("v w I")
    return ts.jacobian_model([v - v**3 / 3 - w + cur, 0.08 * (v + 0.7 - 0.8 * w)], [v, w], [cur],
                             {v: (-2.5, 2.5), w: (-1.5, 2.5)}, outputs=[v])


def _x1(x: np.ndarray, e: Any = None) -> np.ndarray:
    return x[..., 0]


def _simulation() -> Any:
    model = ts.TSModel(np.asarray(A2), np.array([[[0.0], [1.0]]] * 2),
                       premises=[ts.Premise("x1", (-1.0, 1.0), func=_x1)])
    return ts.simulate(model, lambda t, x: -3.0 * x[:, :1] - 2.0 * x[:, 1:], [[0.5, 0.0]],
                       T=1.0, output_dt=0.01, on_exit="continue")


def _descriptor() -> ts.TSDescriptorModel:
    c = ts.Premise("c", (0.5, 1.0))
    return ts.TSDescriptorModel([np.eye(2), np.diag([1.0, 2.0])], [[[0.0, 1.0], [1.0, 0.0]]],
                                [[0.0], [1.0]], e_premises=[c],
                                validity=[(-1.0, 1.0), (-1.0, 1.0)])


FRONT_ENDS: dict[str, Callable[[], Any]] = {
    "pdc_synthesis": lambda: ts.pdc_synthesis(_disc(), ts.Disk(0, 0.95)),
    "verify_pdc": lambda: ts.verify_pdc(_disc(), ts.pdc_synthesis(_disc()).K),
    "quadratic_stability": lambda: ts.quadratic_stability(
        ts.TSModel.from_vertices([[[-1.0]], [[-2.0]]], [[1.0]])),
    "hinf_analysis": lambda: ts.hinf_analysis(
        ts.TSModel.from_vertices([[[-1.0]], [[-2.0]]], [[1.0]]), np.zeros((2, 1, 1)),
        Bw=[[1.0]], Cz=[[1.0]]),
    "hinf_synthesis": lambda: ts.hinf_synthesis(
        _cont(), Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0], [0.0, 0.0]], Dzu=[[0.0], [0.1]],
        gamma_rtol=1e-2),
    "observer_synthesis": lambda: ts.observer_synthesis(_cont(), [[1.0, 0.0]], decay_rate=1.0),
    "verify_observer": lambda: ts.verify_observer(_cont(), [[1.0, 0.0]], [[4.0], [8.0]]),
    "output_feedback_synthesis": lambda: ts.output_feedback_synthesis(
        ts.TSModel.from_vertices(A2, [[[0.0], [1.0]], [[0.0], [0.8]]]), [[1.0, 0.0]],
        controller={"decay_rate": 0.5}, observer={"decay_rate": 2.0}),
    "max_decay_rate": lambda: ts.max_decay_rate(
        ts.TSModel.from_vertices([[[0.0, 1.0], [-2.0, -3.0]]], [[0.0], [1.0]]),
        np.zeros((1, 1, 2))),
    "min_disk_radius": lambda: ts.min_disk_radius(
        ts.TSModel.from_vertices([[[0.5, 0.1], [0.0, 0.3]]], np.zeros((2, 1)), dt=0.1),
        np.zeros((1, 1, 2))),
    "domain_of_attraction": lambda: ts.domain_of_attraction(
        ts.pdc_synthesis(_boxed(), max_gain=20.0), model=_boxed()),
    "domain_synthesis": lambda: ts.domain_synthesis(_boxed(), input_bound=10.0, rtol=1e-2),
    "saturating_domain": lambda: ts.lmi.saturating_domain(_boxed(), 3.0, rtol=1e-2),
    "domain_of_attraction (saturation)": lambda: ts.domain_of_attraction(
        ts.pdc_synthesis(_boxed(), max_gain=20.0), model=_boxed(), saturation=3.0, rtol=1e-2),
    "fuzzy_lyapunov_synthesis": _fuzzy,
    "nonquadratic_synthesis": lambda: ts.nonquadratic_synthesis(_disc()),
    "robust_pdlf_synthesis": lambda: ts.robust_pdlf_synthesis(_disc(), [], ts.Disk(0, 0.99)),
    "guaranteed_cost_synthesis": lambda: ts.lmi.guaranteed_cost_synthesis(
        _disc(), np.eye(2), np.eye(1), x0=[1.0, 0.5], rtol=1e-2),
    "static_output_feedback_synthesis": lambda: ts.static_output_feedback_synthesis(
        _disc(), [[1.0, 1.0]], complement=[[1.0, 0.0]], premises="measured"),
    "norm_bounded_pdc_synthesis": lambda: ts.norm_bounded_pdc_synthesis(
        _cont(), ts.NormBounded([[0.0], [1.0]], [[0.3, 0.0]], [[0.2]])),
    "lqr_then_verify": lambda: ts.lqr_then_verify(
        ts.TSModel.from_vertices(AD, BD, dt=0.1), np.eye(2), np.eye(1)),
    "feasibility_map": lambda: ts.feasibility_map(
        _plant, {"a": [-1.0, 0.5]}, {"open loop": ts.quadratic_stability, "PDC": "tanaka-wang"},
        executor="serial", progress=False),
    "simulate": _simulation,
    "verify_sampled": lambda: ts.verify_sampled(_cont(), np.array([[[-2.0, -3.0]]] * 2), 0.1),
    "sampled_pdc_synthesis": lambda: ts.sampled_pdc_synthesis(_cont(), 0.05, delay=0.02),
    "tradeoff": lambda: ts.tradeoff(_disc(), ts.Disk(0, 0.95), values=[5.0, 50.0]),
    "descriptor_pdc_synthesis": lambda: ts.descriptor_pdc_synthesis(_descriptor()),
    "verify_descriptor_pdc": lambda: ts.verify_descriptor_pdc(
        _descriptor(), np.array([[[-3.0, -3.0]]] * 2)),
    "descriptor_nonpdc_synthesis": lambda: ts.descriptor_nonpdc_synthesis(_descriptor()),
    "max_sample_time": lambda: ts.max_sample_time(
        ts.TSModel.from_vertices([[[0.0, 1.0], [0.0, 0.0]]], [[0.0], [1.0]]),
        [[[-1.0, -1.5]]], rtol=0.05),
}

#: results whose model (a JacobianTSModel: sympy expressions) pickles but has no file format:
#: ``save`` drops it (Design.model), tests/test_saving.py checks that
ON_SYMBOLIC_MODELS: dict[str, Callable[[], Any]] = {
    "observer_synthesis (mean value)": lambda: ts.observer_synthesis(
        _jacobian(), [[1.0, 0.0]], common_gain=True, decay_rate=0.05),
    "verify_observer (mean value)": lambda: ts.verify_observer(
        _jacobian(), [[1.0, 0.0]], [[3.0], [0.0]]),
}


def _assert_same(a: Any, b: Any, where: str, depth: int = 0) -> None:
    assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
    if depth > 6:
        return
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert a.flags.writeable == b.flags.writeable, f"{where}: read-only flag"
        if a.dtype.kind in "fc":
            assert np.array_equal(a, b, equal_nan=True), where
        else:
            assert np.array_equal(a, b), where
    elif dataclasses.is_dataclass(a) and not isinstance(a, type):
        for f in dataclasses.fields(a):
            _assert_same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}", depth + 1)
    elif isinstance(a, Mapping):
        assert list(a) == list(b), where
        for k in a:
            _assert_same(a[k], b[k], f"{where}[{k!r}]", depth + 1)
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{where}[{k}]", depth + 1)
    elif isinstance(a, float):
        assert a == b or (math.isnan(a) and math.isnan(b)), where
    elif isinstance(a, int | str | bool | complex) or a is None:
        assert a == b, where


@pytest.mark.parametrize("name", sorted(FRONT_ENDS) + sorted(ON_SYMBOLIC_MODELS))
def test_result_pickles_round_trip(name: str) -> None:
    result = {**FRONT_ENDS, **ON_SYMBOLIC_MODELS}[name]()
    back = pickle.loads(pickle.dumps(result))
    assert repr(back) == repr(result)
    if hasattr(result, "summary"):
        assert back.summary() == result.summary()
    _assert_same(result, back, name)
    cert = getattr(result, "certificate", None)
    if cert is not None:  # the read-only mappings stay read-only
        with pytest.raises(TypeError):
            back.certificate.extra["x"] = 1  # type: ignore[index]
        assert type(back.certificate.variables) is type(cert.variables)
