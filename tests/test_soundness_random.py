"""The soundness suite (issue 9, point 8): seeded random TS models — continuous and discrete,
n 2–5, m 1–2, r 2–8, common and distinct B; open-loop stability, verification of per-vertex
LQR gains and PDC synthesis — bisected to their feasibility boundary (built-in IPM, falling back
to Clarabel/CVXOPT where it says "inaccurate") and solved just inside and just outside it with
every installed back end and solver.

Asserted: no "infeasible" where another solver has a certified feasible point, and no
"feasible" that fails an independent numpy check (the blended closed loop at vertices and
sampled memberships, `_soundness.independent_ok`). Plus the scaling family: time and input
scalings by 1e±10 leave the default solver's verdicts unchanged. The long version is
benchmarks/bench_soundness.py (numbers in docs/performance.md).
"""

from __future__ import annotations

import numpy as np
import pytest
from _soundness import COMBOS, independent_ok, random_case, run_case

from tstoolbox import TSModel

# seed % 3 picks the kind. The seeds cover each kind in both time domains, common and distinct
# B, n 2–5, r 2–8 (some synthesis seeds, e.g. 2, 5, 8, are not stabilizable by a common
# quadratic Lyapunov function at all — no boundary to test — and are not listed)
SEEDS = [0, 12, 1, 10, 22, 11, 14, 23]


@pytest.mark.parametrize("seed", SEEDS)
def test_no_contradicting_verdicts_near_the_boundary(seed: int) -> None:
    case = random_case(seed)
    out = run_case(case)
    assert out.bracket is not None, f"seed {seed}: no feasibility boundary found for {case}"
    assert not out.problems, "\n".join(out.problems)
    # the suite must exercise the verdicts it checks: feasible inside, infeasible outside
    assert out.statuses[("inside", "native/ipm")] == "feasible"
    assert "infeasible" in {v for (where, _), v in out.statuses.items() if where == "outside"}


def test_every_installed_solver_is_exercised() -> None:
    assert {s for _, s in COMBOS} >= {"ipm", "clarabel", "cvxopt"}
    assert {b for b, _ in COMBOS} >= {"native", "cvxpy"}


@pytest.mark.parametrize("seed", [0, 1, 4])
def test_scaling_family_keeps_the_verdicts(seed: int) -> None:
    case = random_case(seed)
    out = run_case(case, combos=[("native", "ipm")])
    assert out.bracket is not None
    good, bad = out.bracket
    m = case.model
    disc = m.is_discrete
    step = 0.05 * max(abs(good), abs(bad), 1.0)
    points = {"inside": good + step if disc else good - step,
              "outside": max(bad - step, 1e-3) if disc else bad + step}
    for c in (1e-10, 1e10):
        variants = []
        # input scaling u = c ũ: B → B/c, K → c K (every domain)
        variants.append((TSModel.from_vertices(m.A, m.B / c, dt=m.dt),
                         None if case.K is None else case.K * c, 1.0))
        if not disc:  # time scaling t = c τ: A, B → c A, c B, decay rates → c p
            variants.append((TSModel.from_vertices(m.A * c, m.B * c), case.K, c))
        for model, K, pscale in variants:
            scaled = type(case)(case.seed, model, case.kind, K)
            for where, p in points.items():
                ref = case.solve(p, "auto", "auto").status
                res = scaled.solve(p * pscale, "auto", "auto")
                assert res.status == ref, (seed, c, where, res.certificate.summary()
                                           if hasattr(res, "certificate") else res.summary())
                if res.status == "feasible":
                    cert = getattr(res, "certificate", res)
                    Kr = None if case.kind == "stability" else (
                        K if case.kind == "verify" else res.K)
                    assert independent_ok(scaled, p * pscale, np.asarray(cert.X), Kr)
