"""Fuzz: bad inputs to the public functions — wrong shapes, NaN/inf, empty or unbounded premise
bounds, Ts ≤ 0, wrong types. Invariant (issue 27, item 6): a public function either accepts the
input or raises a `TSToolboxError` (`InvalidInputError` is also a ValueError); no raw
numpy/scipy/cvxpy/sympy exception and no TypeError/AttributeError/IndexError escapes."""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp
from fuzz_support import FUZZ, toolbox_call
from hypothesis import given
from hypothesis import strategies as st

import tstoolbox as ts

NUMBERS = [0.0, -1.0, 1e-300, 1e39, 1e308, float("nan"), float("inf"), -float("inf"), True, 2.0]
JUNK = [None, "x", b"x", [], (), {}, [[1.0]], [1.0, 2.0], np.array([]), np.zeros((0, 2)),
        np.ones((2, 2, 2)), 1j, object(), ["a", "b"], np.array([1.0, np.nan])]
SCALARS = NUMBERS + JUNK
BOUNDS = [(-1.0, 1.0), (1.0, 1.0), (2.0, 1.0), (float("nan"), 1.0), (-float("inf"), 1.0),
          (0.0, float("inf")), (0.0, 1e39), (-1e39, 1e39), (0.0,), (0.0, 1.0, 2.0), "ab", None,
          (1.0, 1.0 + 1e-15), ("a", 1.0), [0.0, 1.0], np.array([0.0, 1.0]), (1j, 2.0)]


def _arrays(shape: tuple[int, ...]) -> Any:
    """Arrays near the expected ``shape``: itself, NaN/inf entries, other shapes, junk."""
    good = np.ones(shape)
    nan, inf = good.copy(), good.copy()
    nan.flat[0], inf.flat[-1] = np.nan, np.inf
    return st.sampled_from([
        good, nan, inf, good[..., :-1] if shape[-1] > 1 else np.ones((*shape[:-1], 2)),
        good[None], good.reshape(-1), np.zeros((0, *shape[1:])), good.astype(complex) * 1j,
        good.astype(str), good.tolist(), *JUNK,
    ])


def _model(r: int = 2, n: int = 2, m: int = 1, dt: float | None = None) -> ts.TSModel:
    A = np.array([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [-2.0, -0.5]]])[:r, :n, :n]
    B = np.array([[[0.0], [1.0]], [[0.0], [1.5]]])[:r, :n, :m]
    if dt is not None:
        A = np.eye(n) + dt * A
        B = dt * B
    return ts.TSModel(A, B, dt=dt, premises=[ts.Premise("z", (-1.0, 1.0))])


@FUZZ(max_examples=60)
@given(_arrays((2, 2, 2)), _arrays((2, 2, 1)), st.sampled_from([None, 0.1, *SCALARS]),
       st.sampled_from(BOUNDS), st.sampled_from([None, np.ones((1, 2)), *JUNK[:6]]))
def test_tsmodel_constructors_refuse_bad_data(A: Any, B: Any, dt: Any, bounds: Any,
                                              C: Any) -> None:
    prem = toolbox_call(ts.Premise, "z", bounds)
    premises = None if isinstance(prem, Exception) else [prem]
    toolbox_call(ts.TSModel, A, B, C, dt, premises)
    toolbox_call(ts.TSModel.from_vertices, A, B, C, dt, premises=premises)
    toolbox_call(ts.Premise, bounds, (-1.0, 1.0))  # a name of the wrong type


@FUZZ(max_examples=30)
@given(st.sampled_from([*SCALARS, 0.1, 1e-12]), st.sampled_from(["zoh", "euler", "tustin", "x",
                                                                    None, 3]),
       st.sampled_from([0.0, -0.1, 0.05, float("nan"), "a", None, 0.25, 1e39]))
def test_discretize_refuses_bad_sample_times(Ts: Any, method: Any, delay: Any) -> None:
    model = _model()
    if isinstance(Ts, float) and Ts == 1e-300:  # valid and slow (the sampling-error checks at 10⁻³⁰⁰ s)
        Ts = 1e-30
    toolbox_call(ts.discretize, model, Ts, method)
    toolbox_call(ts.discretize, model, 0.1, "zoh", input_delay=delay)
    toolbox_call(ts.discretize, _model(dt=0.1), Ts)  # already discrete


_REGIONS = [None, ts.HalfPlane(0.5), ts.Disk(-1.0, 0.5), "disk", 3.0, ts.Disk(0.0, 0.5)]


@FUZZ(max_examples=50)
@given(st.sampled_from(_REGIONS + JUNK[:5]), st.sampled_from(["decay_rate", "max_gain", "margin",
                                                             "m_bound", "x_bound", "x0",
                                                             "input_bound", "relaxation",
                                                             "solver", "backend", "scaling"]),
       st.sampled_from([*SCALARS, "tanaka-wang", "ipm", -0.5]), st.booleans())
def test_pdc_synthesis_refuses_bad_options(region: Any, option: Any, value: Any,
                                           discrete: bool) -> None:
    model = _model(dt=0.1 if discrete else None)
    toolbox_call(ts.pdc_synthesis, model, region, **{option: value})
    toolbox_call(ts.quadratic_stability, model, region)
    toolbox_call(ts.pdc_synthesis, model, value)  # the value as the region


@FUZZ(max_examples=40)
@given(_arrays((2, 1, 2)), st.sampled_from(_REGIONS), st.booleans())
def test_verify_pdc_and_headers_refuse_bad_gains(K: Any, region: Any, discrete: bool) -> None:
    model = _model(dt=0.1 if discrete else None)
    toolbox_call(ts.verify_pdc, model, K, region)
    toolbox_call(ts.render_c_header, model, K)
    toolbox_call(ts.render_c_header, model, np.ones((2, 1, 2)), K)  # K as the prefix
    toolbox_call(ts.max_decay_rate, model, K, max_solves=2)


@FUZZ(max_examples=40)
@given(st.sampled_from(BOUNDS), st.sampled_from(SCALARS), st.sampled_from(SCALARS))
def test_regions_and_premises_refuse_bad_numbers(bounds: Any, a: Any, b: Any) -> None:
    toolbox_call(ts.Disk, a, b)
    toolbox_call(ts.HalfPlane, a)
    toolbox_call(ts.VerticalStrip, a, b)
    toolbox_call(ts.ConicSector, a)
    prem = toolbox_call(ts.Premise, "z", bounds)
    if isinstance(prem, ts.Premise):  # a premise the toolbox accepts can make a model and header
        m = toolbox_call(ts.TSModel, _model().A, _model().B, premises=[prem])
        if isinstance(m, ts.TSModel):
            toolbox_call(ts.render_c_header, m, np.ones((2, 1, 2)))
            toolbox_call(ts.pdc_synthesis, m)


x1, x2, u = sp.symbols("x1 x2 u")
_EXPRS = [x2, sp.sin(x1), sp.exp(30 * x1) * x1, x1 / x2, sp.sqrt(x1), sp.log(x1), x1**2 * u,
          sp.Abs(x1), sp.nan, sp.oo * x1, sp.tanh(x1) + u, sp.Symbol("w") * x1, 1 / (x1 - 0.5),
          sp.Piecewise((x1, x1 > 0), (2 * x1, True)), sp.sin(x2 + x1 / 2)]
_BOXES = [{x1: (-1, 1), x2: (-1, 1)}, {x1: (1, -1), x2: (-1, 1)}, {x1: (-1, 1)},
          {x1: (0, float("inf")), x2: (-1, 1)}, {x1: (float("nan"), 1), x2: (-1, 1)},
          {x1: (-1e39, 1e39), x2: (-1, 1)}, {x1: (-1, 1), x2: (0.5, 0.5)}, {"x1": (-1, 1)},
          {x1: ("a", 1), x2: (-1, 1)}]


@FUZZ(max_examples=40)
@given(st.sampled_from(_EXPRS), st.sampled_from(_EXPRS), st.sampled_from(_BOXES),
       st.sampled_from(["auto", None, [], [x1], "x", [sp.sin(x1)]]))
def test_from_sympy_refuses_what_it_cannot_model(e1: Any, e2: Any, box: Any,
                                                 premises: Any) -> None:
    res = toolbox_call(ts.from_sympy, [e1, e2 + u], [x1, x2], [u], box, premises=premises,
                       n_checks=50)
    if isinstance(res, ts.SymbolicTSModel):  # accepted: the model's own self-check held
        assert res.n_states == 2


@FUZZ(max_examples=40)
@given(st.sampled_from(["hinf_synthesis", "hinf_analysis", "observer_synthesis",
                        "guaranteed_cost_synthesis", "fuzzy_lyapunov_synthesis",
                        "nonquadratic_synthesis", "robust_pdc_synthesis", "lqr_then_verify",
                        "min_disk_radius", "domain_synthesis", "augment_integral"]),
       _arrays((2, 1)), st.sampled_from([*SCALARS, 1.0]), st.booleans())
def test_other_front_ends_refuse_bad_data(front: str, arr: Any, scalar: Any,
                                          discrete: bool) -> None:
    model = _model(dt=0.1 if discrete else None)
    K = np.array([[[-1.0, -1.0]], [[-1.0, -1.0]]])
    calls = {
        "hinf_synthesis": lambda: ts.hinf_synthesis(model, Bw=arr, Cz=np.eye(2), gamma=scalar,
                                                    max_solves=2),
        "hinf_analysis": lambda: ts.hinf_analysis(model, K, Bw=np.ones((2, 1)), Cz=arr.T
                                                  if isinstance(arr, np.ndarray) else arr,
                                                  gamma_rtol=scalar, max_solves=2),
        "observer_synthesis": lambda: ts.observer_synthesis(model, arr.T if isinstance(
            arr, np.ndarray) else arr, decay_rate=scalar),
        "guaranteed_cost_synthesis": lambda: ts.guaranteed_cost_synthesis(
            model, arr, scalar, max_solves=2),
        "fuzzy_lyapunov_synthesis": lambda: ts.fuzzy_lyapunov_synthesis(model, arr),
        "nonquadratic_synthesis": lambda: ts.nonquadratic_synthesis(model, g_bound=scalar),
        "robust_pdc_synthesis": lambda: ts.robust_pdc_synthesis(model, arr),
        "lqr_then_verify": lambda: ts.lqr_then_verify(model, arr, scalar, max_solves=2),
        "min_disk_radius": lambda: ts.min_disk_radius(model, K, center=scalar, max_solves=2),
        "domain_synthesis": lambda: ts.domain_synthesis(model, arr, max_solves=2),
        "augment_integral": lambda: ts.augment_integral(model, arr),
    }
    toolbox_call(calls[front])


@FUZZ(max_examples=30)
@given(_arrays((2,)), st.sampled_from([*SCALARS, 0.5]), st.sampled_from(
    ["rk4", "euler", "x", None, 3]), st.sampled_from([None, 0.01, *NUMBERS[:6], "a"]))
def test_simulate_and_controllers_refuse_bad_data(x0: Any, T: Any, method: Any, dt: Any) -> None:
    model = _model()
    K = np.array([[[-1.0, -1.0]], [[-1.0, -1.5]]])
    ctl = toolbox_call(ts.PDCController, model, K, lambda x: x[..., :1])
    if isinstance(ctl, ts.PDCController):
        toolbox_call(ts.simulate, model, ctl, x0, T, dt=dt, method=method)
    toolbox_call(ts.PDCController, model, x0)
    toolbox_call(ts.PDCController, model, K, T)


def _lpv_fns(kind: str) -> tuple[Any, Any]:
    good_A = lambda z: np.array([[0.0, 1.0], [-1.0 - z[0], -1.0]])  # noqa: E731
    good_B = lambda z: np.array([[0.0], [1.0]])  # noqa: E731
    bad = {
        "good": (good_A, good_B),
        "shape": (lambda z: np.ones(3), good_B),
        "nan": (lambda z: np.full((2, 2), np.nan), good_B),
        "raises": (lambda z: 1 / 0, good_B),
        "string": (lambda z: "A", good_B),
        "B shape": (good_A, lambda z: np.ones((3, 1))),
        "not affine": (lambda z: np.array([[0.0, 1.0], [np.sin(5 * z[0]), -1.0]]), good_B),
        "none": (lambda z: None, good_B),
    }
    return bad[kind]


@FUZZ(max_examples=30)
@given(st.sampled_from(["good", "shape", "nan", "raises", "string", "B shape", "not affine",
                        "none"]), st.sampled_from(BOUNDS[:8]))
def test_sector_nonlinearity_refuses_bad_quasi_lpv(kind: str, bounds: Any) -> None:
    A, B = _lpv_fns(kind)
    prem = toolbox_call(ts.Premise, "z", bounds)
    if not isinstance(prem, ts.Premise):
        return
    lpv = toolbox_call(ts.QuasiLPV, A, B, [prem])
    if isinstance(lpv, ts.QuasiLPV):
        toolbox_call(ts.sector_nonlinearity, lpv, n_checks=8)
