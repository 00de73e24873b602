"""The pendubot's designs pickle with their models (premise funcs are module-level callables, not
lambdas: before, `certified_lpv`'s heading rate, `linear_model`'s cos/sin and the unscheduled
robot premises were lambdas, so ``pickle.dumps(pendubot.certified_design())`` raised and the
toolbox designs inside dropped their models)."""

from __future__ import annotations

import pickle

import numpy as np
import pendubot
from pendubot.simulate import initial_state


def _same_law(a: object, b: object) -> None:
    x = initial_state(np.linspace(-0.1, 0.1, 5), np.linspace(0.05, -0.05, 5), np.zeros(5))
    la, lb = a.for_regulation(np.zeros(5)), b.for_regulation(np.zeros(5))  # type: ignore[attr-defined]
    assert np.array_equal(la(x[:, :8], x[:, 8]), lb(x[:, :8], x[:, 8]))


def test_certified_design_pickles(certified: pendubot.CertifiedDesign) -> None:
    back = pickle.loads(pickle.dumps(certified))
    assert repr(back) == repr(certified)
    assert back.design.model is not None  # the toolbox design kept its model
    x = np.random.default_rng(0).uniform(-0.5, 0.5, (6, 8))
    for p, q in zip(certified.model.premises, back.model.premises, strict=True):
        assert np.array_equal(p.func(x, None), q.func(x, None))
    _same_law(certified.controller, back.controller)


def test_paper_design_pickles(design: pendubot.PaperDesign) -> None:
    back = pickle.loads(pickle.dumps(design))
    assert repr(back) == repr(design) and np.array_equal(back.K, design.K)
    x, e = np.zeros((3, 9)), np.array([[0.0], [0.5], [-1.0]])
    for p, q in zip(design.model.premises, back.model.premises, strict=True):
        assert np.array_equal(p.func(x, e), q.func(x, e))


def test_robust_design_pickles(robust_delay: object) -> None:
    back = pickle.loads(pickle.dumps(robust_delay))
    assert repr(back) == repr(robust_delay) and back.status == "feasible"  # type: ignore[attr-defined]
    assert np.array_equal(back.K, robust_delay.K)  # type: ignore[attr-defined]
    for p, q in zip(robust_delay.family.premises, back.family.premises, strict=True):  # type: ignore[attr-defined]
        x = np.random.default_rng(1).uniform(-0.5, 0.5, (4, 10))
        assert np.array_equal(p.func(x, None), q.func(x, None))
