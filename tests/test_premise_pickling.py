"""Models the toolbox builds keep premises that pickle (plain ``pickle``, as ``dask`` and
``multiprocessing`` ship them): `with_parameters`' unscheduled premises, `augment_integral`'s and
`discretize(input_delay=)`'s premises read from the augmented state. Before, the first two were
closures (``Can't pickle local object '_constant.<locals>.func'``), so no design on a
`with_parameters` family kept its model when pickled (`Design` drops a model that does not
pickle)."""

from __future__ import annotations

import pickle

import numpy as np

import tstoolbox as ts


def _plant(k: float) -> ts.TSModel:
    A = np.array([[[0.0, 1.0], [-k, -1.0]], [[0.0, 1.0], [-k, -2.0]]])
    z = ts.Premise("z", (-1.0, 1.0), func=np.negative)  # a module-level func: picklable
    return ts.TSModel.from_vertices(A, [[0.0], [1.0]], premises=[z])


def _same_premises(a: ts.TSModel, b: ts.TSModel, n: int) -> None:
    x = np.random.default_rng(0).uniform(-1, 1, (7, n))
    for p, q in zip(a.premises, b.premises, strict=True):
        assert p.name == q.name and p.bounds == q.bounds
        assert np.array_equal(p.func(x, None), q.func(x, None))


def test_with_parameters_family_pickles() -> None:
    fam = ts.with_parameters(_plant, {"k": (0.5, 2.0)})
    back = pickle.loads(pickle.dumps(fam))
    assert np.array_equal(back.A, fam.A)
    _same_premises(fam, back, 2)
    assert np.array_equal(back.premises[1].func(np.zeros((3, 2)), None), np.full(3, 1.25))


def test_augmented_models_pickle() -> None:
    disc = ts.discretize(_plant(1.0), 0.1, input_delay=0.1)
    integ = ts.augment_integral(_plant(1.0), [[1.0, 0.0]])
    for m in (disc, integ):
        _same_premises(m, pickle.loads(pickle.dumps(m)), m.n_states)


def test_robust_design_on_a_parameter_family_pickles() -> None:
    fam = ts.with_parameters(_plant, {"k": (0.5, 2.0)})
    fam = fam.replace(validity=[(-1.0, 1.0), (-1.0, 1.0)])
    d = ts.robust_pdc_synthesis(fam, ["z"])
    assert d.status == "feasible"
    back = pickle.loads(pickle.dumps(d))
    assert repr(back) == repr(d) and np.array_equal(back.K, d.K)
    # the design keeps its model (a Design drops a model that does not pickle: it did here)
    assert back.model is not None
    _same_premises(d.model, back.model, 2)
