"""The default gain phase's solves (task "gain" of the fourth session).

The gain phase bisects ``k̄`` from phase one's gains down to the smallest certified one. Its
feasible answers held ``max‖M_j‖`` near the ``k̄`` asked (the max-margin solve uses the room it
is given), so on the Fang et al. (2006) Example 1 model the bisection halved ``k̄`` from 2801
to 152 before its bracket closed: 9 steps, 10 solves with phase one. Now the first feasible
step's answer is improved by one solve with ``k̄`` a decision variable at a fixed margin
(`optimize._minimized`), re-checked by the tightening rule, and the next step closes the
bracket below it (`bisect_certified(close_after=)`).
"""

from __future__ import annotations

import importlib.util
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.backends.native import NativeBackend
from tstoolbox.lmi.engine import optimize as opt_mod
from tstoolbox.lmi.engine.bisect import bisect_certified

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("relaxations_gs",
                                               ROOT / "benchmarks" / "relaxations.py")
assert _spec is not None and _spec.loader is not None
rx = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("relaxations_gs", rx)
_spec.loader.exec_module(rx)


def _counted(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    n = [0]
    orig = NativeBackend.solve

    def solve(self, *a, **k):  # type: ignore[no-untyped-def]
        n[0] += 1
        return orig(self, *a, **k)

    monkeypatch.setattr(NativeBackend, "solve", solve)
    return n


@pytest.fixture(scope="module")
def fang() -> ts.TSModel:
    return rx.fang_example1(5.0, 3.0)


@pytest.mark.filterwarnings("ignore::tstoolbox.FragileDesignWarning")
def test_fang_default_call_takes_few_solves(fang, monkeypatch):
    n = _counted(monkeypatch)
    d = ts.pdc_synthesis(fang, relaxation="liu-zhang")
    # phase one, the first step, its minimizing solve and the closing (Farkas) step; the
    # bisection took 9 steps (10 solves) before
    assert d.objective == "gain" and d.status == "feasible"
    assert n[0] <= 5, n[0]
    # what it certifies: every gain within the bound, with the share of phase one's margin
    assert d.gain_norms is not None and float(d.gain_norms.max()) <= d.gain_bound
    c = d.certificate
    assert c.required_margin >= 0.5 * d.phase_one_margin * (1 - 1e-12)
    assert all(x.satisfied for x in c.lmis + c.original_lmis)


@pytest.mark.filterwarnings("ignore::tstoolbox.FragileDesignWarning")
def test_a_wrong_minimizing_answer_certifies_nothing(fang, monkeypatch):
    """The minimizing solve's matrices are a candidate only: gains far too small (the closed
    loop unstable) are refused by the re-check, and the search goes on as before."""
    orig = opt_mod._minimized

    def wrong(*a, **k):  # type: ignore[no-untyped-def]
        vals = orig(*a, **k)
        return None if vals is None else {
            name: (1e-3 * v if name.startswith("M") else v) for name, v in vals.items()}

    monkeypatch.setattr(opt_mod, "_minimized", wrong)
    d = ts.pdc_synthesis(fang, relaxation="liu-zhang")
    assert d.status == "feasible" and "one more solve" not in d.certificate.message
    assert d.gain_norms is not None and float(d.gain_norms.max()) <= d.gain_bound
    c = d.certificate
    assert all(x.satisfied for x in c.lmis + c.original_lmis)
    # the hint's gains would certify k̄ ≈ 0.1; the bracket's proof says no k̄ < ~90 exists
    assert d.gain_bound > 50.0


def test_close_after_an_optimum_converges_in_one_more_step():
    calls: list[float] = []

    def solve(v: float) -> tuple[str, float]:
        calls.append(v)
        return ("feasible" if v >= 2.0 else "infeasible", v)

    def tighten(payload: float, v: float) -> float:
        return 2.05  # an optimizing solve's answer, near the optimum 2

    r = bisect_certified(solve, lower=0.0, upper=math.inf, sense="min", rtol=0.1,
                         tighten=tighten, start=100.0, close_after=lambda w: w == 2.05)
    assert r.converged and r.value == 2.05 and r.n_solves == 2
    assert calls[1] == pytest.approx(2.05 * (1 - 0.95 * 0.1))
    # without it: the arithmetic bisection from [0, 2.05]
    r2 = bisect_certified(solve, lower=0.0, upper=math.inf, sense="min", rtol=0.1,
                          tighten=tighten, start=100.0)
    assert r2.converged and r2.n_solves > 2
    # mirrored for a maximized scalar
    r3 = bisect_certified(lambda v: ("feasible" if v <= 2.0 else "infeasible", v),
                          lower=-math.inf, upper=10.0, sense="max", rtol=0.1,
                          tighten=lambda p, v: 1.95, start=0.01,
                          close_after=lambda w: w == 1.95)
    assert r3.converged and r3.n_solves == 2 and r3.value == 1.95
    assert np.isfinite(r3.proved_bound)


def test_a_hint_short_of_the_margin_moves_towards_the_step():
    """`_toward_margin`: a minimizing answer short of the relative margin is replaced by the
    point towards the step's answer that the convexity bound keeps at the margin. Here
    ``x − 1 ≺ 0`` has relative margin ``(1 − x)/(1 + x)``: 0.2 needs ``x ≤ 2/3``; the hint
    ``x = 0.9`` (margin 0.05) and the step ``x = 0`` give ``θ ≤ 0.8/1.08``."""
    from tstoolbox.lmi.engine.certificate import check_program
    from tstoolbox.lmi.engine.program import LMIProgram

    prog = LMIProgram()
    x = prog.symmetric("x", 1)
    prog.add("x < 1", x - np.eye(1), "strict")
    need = 0.2
    z = opt_mod._toward_margin(prog, {"x": np.array([[0.9]])}, {"x": np.array([[0.0]])}, need)
    checks, margin = check_program(prog, prog.vector(z), need)
    assert all(c.satisfied for c in checks) and margin >= need
    theta = opt_mod.TOWARD_SHARE * 0.8 / 1.08
    assert float(z["x"][0, 0]) == pytest.approx(theta * 0.9)
    # a hint with the margin is kept as it is
    h = {"x": np.array([[0.5]])}
    assert opt_mod._toward_margin(prog, h, {"x": np.array([[0.0]])}, need) is h


@pytest.mark.filterwarnings("ignore::tstoolbox.FragileDesignWarning")
def test_with_x0_the_gain_phase_keeps_its_bisection(fang, monkeypatch):
    """With x0 the X that the x0 set sizes makes ``k̄`` a loose proxy of the gains: its
    minimum (k̄ 2.7e5 here) gave gains no smaller than phase one's, where the bisection's
    certificate (k̄ 1.0e6) has smaller ones. No minimizing solve there."""
    called: list[int] = []
    orig = opt_mod._minimized

    def spy(*a, **k):  # type: ignore[no-untyped-def]
        called.append(1)
        return orig(*a, **k)

    monkeypatch.setattr(opt_mod, "_minimized", spy)
    x0 = np.array([0.1, 0.1])
    first = ts.pdc_synthesis(fang, relaxation="liu-zhang", x0=x0, objective="margin")
    d = ts.pdc_synthesis(fang, relaxation="liu-zhang", x0=x0)
    assert called == [] and d.objective == "gain" and math.isfinite(d.gain_bound)
    assert d.gain_norms is not None and first.gain_norms is not None
    assert d.gain_norms.max() < first.gain_norms.max()


def test_a_tightened_certificate_says_where_it_was_solved():
    # a state in units ×1e4 (and its input with it): the engine solves in scaled states, and
    # every certificate says so — the tightened one of a bisection too (it dropped the note)
    A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
    t = np.array([1.0, 1e4])
    m = ts.TSModel.from_vertices(A * t[None, None, :] / t[None, :, None], B / t[None, :, None],
                                 dt=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no validity region: a warning
        for res in (ts.pdc_synthesis(m, ts.Disk(0.0, 0.9)), ts.max_decay_rate(m, synthesis={})):
            desc = res.certificate.description
            assert res.status == "feasible" and "tightened" in desc, desc
            assert "solved in scaled states" in desc, desc
