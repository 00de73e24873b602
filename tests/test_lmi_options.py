"""Options of the LMI front ends: one SolveOptions object plus keyword shorthands, checked up front."""

import inspect
import time

import numpy as np
import pytest

from tstoolbox import (
    Disk,
    InvalidInputError,
    SolveOptions,
    TSModel,
    lqr_then_verify,
    pdc_synthesis,
    quadratic_stability,
    verify_pdc,
)

A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
MODEL = TSModel.from_vertices(A, B, dt=0.1)
K = np.array([[[-3.0, -2.0]], [[-3.0, -2.0]]])

CALLS = {
    "pdc_synthesis": (pdc_synthesis, (MODEL,)),
    "verify_pdc": (verify_pdc, (MODEL, K)),
    "quadratic_stability": (quadratic_stability, (MODEL,)),
    "lqr_then_verify": (lqr_then_verify, (MODEL, np.eye(2), np.eye(1))),
}


@pytest.mark.parametrize("name", sorted(CALLS))
def test_options_object_and_shorthands_in_the_signature(name):
    func, _ = CALLS[name]
    params = inspect.signature(func).parameters
    assert params["options"].kind is inspect.Parameter.KEYWORD_ONLY
    assert any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    assert "SolveOptions" in (func.__doc__ or "")


@pytest.mark.parametrize("name", sorted(CALLS))
def test_options_object_and_shorthand_reach_the_solver(name):
    func, args = CALLS[name]
    res = func(*args, options=SolveOptions(solver="clarabel"))
    assert res.certificate.solver == "native/clarabel" if hasattr(res, "certificate") else \
        res.solver == "native/clarabel"
    res = func(*args, options=SolveOptions(solver="clarabel"), solver="ipm")  # shorthand wins
    solver = res.certificate.solver if hasattr(res, "certificate") else res.solver
    assert solver == "native/ipm"
    with pytest.raises(InvalidInputError, match=r"options must be a tstoolbox\.SolveOptions"):
        func(*args, options={"solver": "ipm"})


@pytest.mark.parametrize("name", sorted(CALLS))
def test_misspelt_option_is_named_with_the_valid_ones(name):
    func, args = CALLS[name]
    t = time.perf_counter()
    with pytest.raises(InvalidInputError) as err:
        func(*args, margn=1e-6)
    assert time.perf_counter() - t < 0.5  # rejected before any solve
    msg = str(err.value)
    assert "unknown option" in msg and "'margn'" in msg and "did you mean 'margin'" in msg
    assert "backend" in msg and "solver_settings" in msg


def test_synthesis_lists_its_own_options_and_rejects_before_solving():
    with pytest.raises(InvalidInputError) as err:
        pdc_synthesis(MODEL, Disk(0, 0.9), decay=0.5, foo=1)
    msg = str(err.value)
    assert "'decay' (did you mean 'decay_rate'?)" in msg and "'foo'" in msg
    for opt in ("decay_rate", "x0", "input_bound", "max_gain", "m_bound", "x_bound"):
        assert opt in msg


@pytest.mark.parametrize("bad", [dict(backend="mosek"), dict(solver="sedumi"),
                                 dict(backend="picos", solver="scs")])
def test_bad_backend_or_solver_fails_before_building(bad, monkeypatch):
    import tstoolbox.lmi.problems.pdc as syn

    def boom(*a, **k):
        raise AssertionError("built a program before checking the options")

    monkeypatch.setattr(syn, "add_combination_lmis", boom)
    monkeypatch.setattr(syn.PDCProblem, "build", boom)
    with pytest.raises(InvalidInputError, match=r"backend|solver"):
        pdc_synthesis(MODEL, **bad)


def test_lqr_then_verify_rejects_bad_solver_before_dlqr(monkeypatch):
    import control

    def boom(*a, **k):
        raise AssertionError("dlqr ran before the options were checked")

    monkeypatch.setattr(control, "dlqr", boom)
    with pytest.raises(InvalidInputError, match="solver"):
        lqr_then_verify(MODEL, np.eye(2), np.eye(1), solver="sedumi")
    with pytest.raises(InvalidInputError, match="relaxation"):
        lqr_then_verify(MODEL, np.eye(2), np.eye(1), relaxation="tanaka")
