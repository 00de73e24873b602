"""Every public function that takes ``**kwargs`` refuses unknown keywords (python-control's
``kwargs_test`` pattern): a misspelt option must never be silently ignored.

A public callable with a ``**`` parameter must have sample arguments in ``SAMPLES`` below; the
first test fails for one that has none, so a new front end cannot skip this check.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
import sympy as sp

import tstoolbox
from tstoolbox import InvalidInputError

A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
MODEL = tstoolbox.TSModel.from_vertices(A, B, dt=0.1)
K = np.array([[[-3.0, -2.0]], [[-3.0, -2.0]]])

def _plant(a: float) -> tstoolbox.TSModel:
    return tstoolbox.TSModel.from_vertices(A * a, B, dt=0.1)


BW = np.array([[0.0], [1.0]])
CZ = np.array([[1.0, 0.0]])
C = np.array([[1.0, 0.0]])

SYM = tstoolbox.from_sympy([sp.Symbol("x2"), -sp.sin(sp.Symbol("x1")) + sp.Symbol("u")],
                           sp.symbols("x1 x2"), [sp.Symbol("u")], {"x1": (-1, 1), "x2": (-1, 1)})

DESC = tstoolbox.TSDescriptorModel(
    [np.eye(2), np.diag([1.0, 2.0])], [[[0.0, 1.0], [1.0, 0.0]]], [[0.0], [1.0]],
    e_premises=[tstoolbox.Premise("c", (0.5, 1.0))], validity=[(-1.0, 1.0), (-1.0, 1.0)])

#: name -> (positional, keyword) sample arguments of a valid call
SAMPLES: dict[str, tuple[tuple, dict]] = {
    "pdc_synthesis": ((MODEL,), {}),
    "tradeoff": ((MODEL,), {"values": [50.0]}),
    "verify_pdc": ((MODEL, K), {}),
    "verify_many": (([MODEL], K), {}),
    "quadratic_stability": ((MODEL,), {}),
    "lqr_then_verify": ((MODEL, np.eye(2), np.eye(1)), {}),
    "feasibility_map": ((_plant, {"a": [1.0]}, ["tanaka-wang"]), {}),
    "hinf_analysis": ((MODEL, K), {"Bw": BW, "Cz": CZ}),
    "hinf_synthesis": ((MODEL,), {"Bw": BW, "Cz": CZ}),
    "max_decay_rate": ((MODEL, K), {}),
    "min_disk_radius": ((MODEL, K), {}),
    "observer_synthesis": ((MODEL, C), {}),
    "verify_observer": ((MODEL, C, [[4.0], [8.0]]), {}),
    "estimated_observer_synthesis": ((SYM, [[0.0, 1.0]]), {}),
    "estimated_output_feedback_synthesis": ((SYM, [[0.0, 1.0]]), {}),
    "output_feedback_synthesis": ((MODEL, C), {}),
    "domain_synthesis": ((MODEL,), {}),
    "nonquadratic_synthesis": ((MODEL,), {}),
    "robust_pdc_synthesis": ((MODEL.replace(premises=(tstoolbox.Premise("z", (-1, 1)),)),
                              []), {}),
    "robust_pdlf_synthesis": ((MODEL.replace(premises=(tstoolbox.Premise("z", (-1, 1)),)),
                               []), {}),
    "fuzzy_lyapunov_synthesis": ((tstoolbox.TSModel.from_vertices(A - 2 * np.eye(2), B), 1.0),
                                 {}),
    "guaranteed_cost_synthesis": ((tstoolbox.TSModel.from_vertices(A - 2 * np.eye(2), B),
                                   np.eye(2), np.eye(1)), {}),
    "static_output_feedback_synthesis": ((MODEL, [[1.0, 1.0]]), {}),
    "norm_bounded_pdc_synthesis": ((MODEL, tstoolbox.NormBounded([[0.0], [0.1]],
                                                                 [[0.5, 0.0]])), {}),
    "verify_sampled": ((tstoolbox.TSModel.from_vertices(A - 2 * np.eye(2), B), K, 0.1), {}),
    "max_sample_time": ((tstoolbox.TSModel.from_vertices(A - 2 * np.eye(2), B), K), {}),
    "sampled_pdc_synthesis": ((tstoolbox.TSModel.from_vertices(A - 2 * np.eye(2), B), 0.1), {}),
    "descriptor_pdc_synthesis": ((DESC,), {}),
    "verify_descriptor_pdc": ((DESC, [[[-3.0, -3.0]], [[-3.0, -3.0]]]), {}),
    "descriptor_nonpdc_synthesis": ((DESC,), {}),
    "diagnose": ((tstoolbox.TSModel(A, B, premises=[tstoolbox.Premise("z", (0.0, 1.0))],
                                    dt=0.1),), {}),
}


def _public_callables() -> list[tuple[str, object]]:
    out = []
    for name in tstoolbox.__all__:
        obj = getattr(tstoolbox, name)
        if inspect.isfunction(obj):
            out.append((name, obj))
    return out


def _takes_var_keyword(func: object) -> bool:
    try:
        params = inspect.signature(func).parameters.values()  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False
    return any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params)


def test_every_kwargs_function_has_a_sample_call():
    missing = [n for n, f in _public_callables() if _takes_var_keyword(f) and n not in SAMPLES]
    assert not missing, (
        f"public functions with **kwargs and no sample call in tests/test_kwargs.py: {missing}")


@pytest.mark.parametrize("name", sorted(SAMPLES))
def test_unknown_keyword_is_refused_with_a_suggestion(name):
    func = getattr(tstoolbox, name)
    with pytest.raises(InvalidInputError) as err:
        args, kwargs = SAMPLES[name]
        func(*args, **kwargs, solvr="ipm")
    msg = str(err.value)
    assert "'solvr'" in msg and "did you mean 'solver'" in msg and "valid options" in msg


@pytest.mark.parametrize("name", [n for n, f in _public_callables() if not _takes_var_keyword(f)])
def test_functions_without_kwargs_refuse_unknown_keywords_by_signature(name):
    func = getattr(tstoolbox, name)
    params = inspect.signature(func).parameters
    assert "bogus_option_xyz" not in params
