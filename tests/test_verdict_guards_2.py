"""Guards of the verdict logic added by issue 30 (second part of ``test_verdict_guards.py``).

Each test is a behaviour test aimed at one mutant class of ``tools/mutation.py`` that the rest
of the suite does not notice; the mutants are named in each docstring.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from tstoolbox import TSModel, domain_synthesis

A_OBS = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]


def test_domain_bisection_does_not_trust_a_bare_infeasible(monkeypatch):
    """domain_synthesis maximises the scale s: a bare "infeasible" (no passed Farkas check)
    may move the upper end of the s bracket, never prove it (mutant
    ``domain-bisection-bare-status``)."""
    import tstoolbox.lmi.problems.domain as domain_mod

    m = TSModel.from_vertices(A_OBS, [[[0.0], [1.0]], [[0.0], [1.5]]],
                              validity=[(-1.0, 1.0), (-2.0, 2.0)])
    honest = domain_synthesis(m, rtol=1e-2, max_solves=12)
    assert honest.status == "feasible"
    cut = 0.5 * honest.scale
    real = domain_mod.solve_problem

    def fake(problem, opts, t_start=None):
        sol = real(problem, opts, t_start=t_start)
        if problem.s > cut:  # a bare claim, here even false (s = honest.scale is certified)
            cert = dataclasses.replace(sol.certificate, status="infeasible", dual=None)
            sol = dataclasses.replace(sol, certificate=cert)
        return sol

    monkeypatch.setattr(domain_mod, "solve_problem", fake)
    monkeypatch.setattr(domain_mod, "recheck", lambda *a, **k: None)  # no tightening jump
    res = domain_synthesis(m, rtol=1e-2, max_solves=12)
    assert any(s.status == "inaccurate" for s in res.bracket.steps)
    assert res.scale <= cut * (1 + 1e-9)
    assert not res.bracket.other_proved
