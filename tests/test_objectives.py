"""The engine's certified objective routine (issue 21 item 2) and bisections that cannot lie
(issue 27 item 7): a bracket end is proved only by a proof about that very problem,
"inaccurate" steps never move a proved end, ``converged`` only on a proved end."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.engine.bisect import bisect_certified
from tstoolbox.lmi.engine.optimize import Objective, optimize
from tstoolbox.lmi.problems.hinf import hinf_norm


def test_max_decay_rate_proves_nothing_that_k0_refutes() -> None:
    """Issue 27: no PDC design stabilizes this model (B changes sign), and on main every
    synthesis step at α < 0 designed for HalfPlane(0): its Farkas proof (about α = 0) was
    reported as "α ≤ −3.4e7 proved", while K = 0 certifies α = −1.7e7."""
    m = ts.TSModel.from_vertices([[[0, 1], [1, 0]], [[0, 1], [2, 0]]],
                                 [[[0], [1]], [[0], [-1]]])
    assert ts.verify_pdc(m, np.zeros((2, 1, 2)), ts.HalfPlane(-1.7e7)).status == "feasible"
    res = ts.max_decay_rate(m)
    b = res.bracket
    assert not (res.other_proved and res.upper < -1.7e7), res.summary()
    assert b.proved_bound >= -1.7e7  # what is proved: no design certifies α ≥ 0
    assert b.changed_steps > 0 and any(st.about == 0.0 for st in b.steps)


def test_one_vertex_hinf_converged_means_within_gamma_rtol() -> None:
    """Issue 27: one vertex, badly scaled A (entries 1e5 and 1e-5). On main an inaccurate
    step moved the lower end and the result said converged with γ 2.3e-3 above the norm
    (gamma_rtol = 1e-3)."""
    A = np.array([[-1.0, 1e5], [-1e-5, -2.0]])
    Bw, Cz = np.array([[1.0], [1.0]]), np.array([[1.0, 1.0]])
    m = ts.TSModel.from_vertices([A], np.zeros((2, 1)))
    res = ts.hinf_analysis(m, np.zeros((1, 1, 2)), Bw=Bw, Cz=Cz, gamma_rtol=1e-3)
    import control

    true = float(control.norm(control.ss(A, Bw, Cz, 0), p="inf"))
    assert true == pytest.approx(hinf_norm(A, Bw, Cz, np.zeros((1, 1))), rel=1e-5)
    assert res.gamma >= true * (1 - 1e-6)  # a certified bound
    assert res.bracket.proved_bound <= true * (1 + 1e-6)  # the frozen norm bounds γ below
    if res.bracket.converged:
        assert res.gamma <= true * (1 + 1e-3) * (1 + 1e-6), res.summary()
    else:
        assert "NOT" in res.summary()


def _oracle(threshold: float, inaccurate: tuple[float, float] = (0.0, 0.0),
            changed_below: float = -math.inf):
    """Minimize: feasible iff v ≥ threshold. Values in ``inaccurate`` answer "inaccurate";
    below ``changed_below`` the problem is solved at ``changed_below`` (a harder one)."""

    def solve(v: float):
        if inaccurate[0] <= v <= inaccurate[1]:
            return "inaccurate", None
        if v < changed_below:
            w = changed_below
            return ("feasible" if w >= threshold else "infeasible"), w, w
        return ("feasible" if v >= threshold else "infeasible"), v

    return solve


def test_inaccurate_steps_never_move_the_proved_end() -> None:
    # everything between 0.5 and 0.999 is "inaccurate": the working end reaches 0.999 but
    # the proof stays at the caller's necessary bound 0.25
    r = bisect_certified(_oracle(1.0, inaccurate=(0.5, 0.9999)), lower=0.25, upper=4.0,
                         sense="min", rtol=1e-3)
    assert r.found and r.value >= 1.0
    assert r.proved_bound == 0.25 and not r.other_proved
    assert not r.converged and "NOT converged" in r.note
    assert "proved bound 0.25" in r.describe("γ")


def test_a_changed_problem_proves_its_own_value_only() -> None:
    # maximize α (feasible iff α ≤ −5); every α < 0 is solved as α = 0 (a harder problem)
    def solve(a: float):
        w = max(a, 0.0)
        return ("feasible" if w <= -5.0 else "infeasible"), None, w

    r = bisect_certified(solve, lower=-math.inf, upper=math.inf, sense="max", rtol=1e-3,
                         start=-1.0, max_solves=8)
    assert not r.found and r.proved_bound == 0.0  # "α < 0 impossible" is NOT proved
    assert r.changed_steps == r.n_solves  # start=−1: every step was changed
    with pytest.raises(ValueError, match="easier side"):
        bisect_certified(lambda a: ("infeasible", None, a - 1.0), lower=-math.inf,
                         upper=1.0, sense="max")


def test_objective_is_checked() -> None:
    with pytest.raises(InvalidInputError, match="sense"):
        Objective("γ", "smallest", lambda v: None)
    with pytest.raises(InvalidInputError, match="scale"):
        Objective("γ", "minimize", lambda v: None, scale=0.0)
    m = ts.TSModel.from_vertices([[[-1.0]]], [[1.0]])
    from tstoolbox.lmi.problems.verify import VerifyPDCProblem

    with pytest.raises(InvalidInputError, match="declares no objective"):
        optimize(VerifyPDCProblem(m, np.zeros((1, 1, 1)), None), ts.SolveOptions(), rtol=1e-3)
