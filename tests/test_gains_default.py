"""Gains a user can implement by default (issue 29 item 1): ``pdc_synthesis``'s gain phase and
``tradeoff``.

- the docs' examples designed with the defaults (benchmarks/gains.py, the table of
  docs/design.md "Gains you can implement"): the new default's max ‖K‖ is at most the old
  default's (``objective="margin"``), and its design converges on the nonlinear plant with the
  input held at the docs' sample time;
- ``objective="margin"`` is the first phase exactly (the pipeline on ``PDCProblem``);
- the gain phase's design is checked independently (``verify_pdc`` on its gains, ‖K_i‖ ≤ k̄);
- a gain phase that certifies nothing returns phase one with a note (never a worse verdict);
- the verdicts and the gain reduction do not depend on input and time units;
- ``tradeoff``: one certified point per bound, monotone, plotted.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.engine.optimize import Optimum
from tstoolbox.lmi.engine.options import SolveOptions
from tstoolbox.lmi.engine.pipeline import solve_problem
from tstoolbox.lmi.problems import pdc as pdc_module

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("bench_gains", ROOT / "benchmarks" / "gains.py")
assert _spec is not None and _spec.loader is not None
gains = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("bench_gains", gains)  # (dataclasses look their module up)
_spec.loader.exec_module(gains)

A = np.array([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, -0.5]]])
B = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])


@pytest.fixture(scope="module")
def examples():
    return gains.examples()


@pytest.mark.parametrize("index", [0, 1, 2])
def test_docs_examples_default_gains_smaller_and_held_runs_converge(examples, index):
    r = gains.row(examples[index])
    assert r.new_status == "feasible" and r.old_status == "feasible"
    assert r.new <= r.old, (r.example.name, r.new, r.old)
    assert r.converged, (r.example.name, r.final)
    # within the range a user implements: the order of the vertex LQR gains (Q = I, R = I)
    assert r.new <= 5.0 * r.lqr, (r.example.name, r.new, r.lqr)


def test_margin_objective_is_phase_one_exactly():
    m = ts.TSModel.from_vertices(A, B)
    d = ts.pdc_synthesis(m, objective="margin")
    direct = solve_problem(pdc_module.PDCProblem(m), SolveOptions())
    assert d.objective == "margin" and d.gain_note == "" and math.isnan(d.gain_bound)
    np.testing.assert_array_equal(d.K, direct.certificate.K)


def test_gain_phase_design_checked_independently():
    m = ts.TSModel.from_vertices(A, B)
    old = ts.pdc_synthesis(m, objective="margin")
    new = ts.pdc_synthesis(m)
    assert new.objective == "gain" and new.status == "feasible"
    assert np.all(new.gain_norms <= new.gain_bound * (1 + 1e-9))
    assert new.gain_norms.max() < 0.1 * old.gain_norms.max()    # 224 → 3.5 on this model
    assert ts.verify_pdc(m, new.K).status == "feasible"
    X = np.asarray(new.X)
    assert np.linalg.eigvalsh(X)[0] >= 1 - 1e-7                # X ⪰ I of the gain bound
    s = new.summary()
    assert "gain phase: ‖K_i‖ ≤ k̄" in s and "vertex LQR" in s and "‖A_i‖/‖B_i‖" in s
    assert new.phase_one_margin > 0 and new.certificate.margin >= 0.5 * min(
        old.certificate.margin, old.certificate.certified_margin) * (1 - 1e-9)


def test_failed_gain_phase_returns_phase_one_with_note(monkeypatch):
    m = ts.TSModel.from_vertices(A, B)
    old = ts.pdc_synthesis(m, objective="margin")

    def nothing(objective, options, **kw):  # a search that certifies no gain bound
        prob = objective.at(1e-3)
        sol = solve_problem(prob, options)
        return Optimum(math.nan, sol.certificate, prob, None, sol)

    monkeypatch.setattr(pdc_module, "optimize", nothing)
    d = ts.pdc_synthesis(m)
    assert d.status == "feasible" and d.objective == "gain"
    np.testing.assert_array_equal(d.K, old.K)
    assert "phase-one (margin) design is returned" in d.gain_note
    assert "phase-one (margin) design is returned" in d.summary()


@pytest.mark.parametrize(("s", "c"), [(1e-6, 1e6), (1e6, 1e-6)])
def test_gain_phase_independent_of_units(s, c):
    ref = ts.pdc_synthesis(ts.TSModel.from_vertices(A, B))
    d = ts.pdc_synthesis(ts.TSModel.from_vertices(c * A, c * s * B))  # time and input units
    assert d.status == ref.status == "feasible" and d.objective == "gain"
    assert d.gain_norms.max() * s == pytest.approx(ref.gain_norms.max(), rel=1e-3)


@pytest.mark.parametrize(("kw", "word"), [({"objective": "gains"}, "objective"),
                                          ({"margin_share": 0.0}, "margin_share"),
                                          ({"margin_share": 1.5}, "margin_share")])
def test_bad_objective_options_refused_by_name(kw, word):
    with pytest.raises(InvalidInputError, match=word):
        ts.pdc_synthesis(ts.TSModel.from_vertices(A, B), **kw)


def test_tradeoff_points_certified_monotone_and_plotted():
    import matplotlib

    matplotlib.use("Agg")
    m = ts.TSModel.from_vertices(A, B)
    t = ts.tradeoff(m, values=[50.0, 5.0, 10.0], measure="decay_rate", rtol=1e-2)
    np.testing.assert_array_equal(t.gain_bounds, [5.0, 10.0, 50.0])
    assert t.statuses == ("feasible",) * 3
    assert np.all(np.diff(t.values) >= -1e-2 * np.abs(t.values[1:]))
    assert np.all(t.gain_norms <= t.gain_bounds * (1 + 1e-9))
    for d, k in zip(t.designs, t.gain_bounds, strict=True):
        assert ts.verify_pdc(m, d.K, ts.HalfPlane(0.99 * d.decay_rate)).status == "feasible", k
    ax = t.plot()
    assert ax.get_xscale() == "log" and "gain bound" in ax.get_xlabel()
    tm = ts.tradeoff(m, values=[0.01, 10.0])          # margin; k̄ = 0.01 cannot stabilize
    assert tm.statuses[1] == "feasible" and tm.values[1] > 0
    assert tm.statuses[0] != "feasible" and math.isnan(tm.values[0])
    assert "k̄ = 10: feasible" in tm.summary()


@pytest.mark.parametrize("values", [[], [1.0, -2.0], [np.inf]])
def test_tradeoff_bad_values_refused(values):
    with pytest.raises(InvalidInputError, match="values"):
        ts.tradeoff(ts.TSModel.from_vertices(A, B), values=values)


def test_max_gain_and_a_given_m_bound_are_both_imposed() -> None:
    """A given m_bound is part of the problem also with max_gain (it was silently dropped
    there: the max_gain branch imposed only ‖M_j‖ ≤ k̄); and the default gain phase, which
    normalizes X ⪰ I, is skipped when m_bound is given (a bound on M = K X of the margin
    design's normalization), with a note — the returned M = K X obeys the bound."""
    rng = np.random.default_rng(1)
    A, B = rng.normal(size=(2, 2, 2)), rng.normal(size=(2, 2, 2))
    model = ts.TSModel(A, B, premises=[ts.Premise("z", (-1.0, 1.0))])
    d = ts.pdc_synthesis(model, max_gain=50.0, m_bound=5.0, objective="margin")
    assert d.status == "feasible"
    M = np.einsum("imn,nk->imk", d.K, d.X)
    assert max(float(np.linalg.norm(Mj, 2)) for Mj in M) <= 5.0 * (1 + 1e-9)
    assert max(float(np.linalg.norm(Kj, 2)) for Kj in d.K) <= 50.0 * (1 + 1e-9)
    g = ts.pdc_synthesis(model, m_bound=5.0)  # default objective
    assert g.status == "feasible" and "gain phase skipped" in g.gain_note
    Mg = np.einsum("imn,nk->imk", g.K, g.X)
    assert max(float(np.linalg.norm(Mj, 2)) for Mj in Mg) <= 5.0 * (1 + 1e-9)
