"""The IPM's stop at the point's own margin (`ipm._lifted`, issue 25).

The iterate's margin variable ``t`` lies below the margin its other variables achieve; the
solver raises it to the target when that point is strictly feasible and stops there, one or
more Newton steps before its ``t`` would have got there. These tests check, with numbers of
their own (the LMIs' dense values and ``eigvalsh``, not the solver's slacks or the certificate):
the raised point is strictly feasible with that margin, it is the iterate of the unchanged
path, a margin above the point's own one is refused, and the batched IPM stops each problem
where its own solve does.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from tstoolbox.lmi.backends import ipm as ipm_mod
from tstoolbox.lmi.backends import ipm_batch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from bench_lmi import _capture_program, random_model

SEEDS = range(6)


def _programs(n: int, r: int) -> list:
    """The benchmark's PDC syntheses (Tanaka–Wang, disk region) as the back end receives them."""
    return [_capture_program(random_model(n, r, seed)) for seed in SEEDS]


@pytest.fixture(scope="module")
def solved() -> list:
    """(program, answer) of every model; every LMI weight is 1 here."""
    out = []
    for n, r in ((2, 2), (2, 4), (3, 4), (4, 8)):
        for p in _programs(n, r):
            assert all(lmi.t_weight == 1.0 for lmi in p.lmis if lmi.kind == "strict")
            out.append((p, ipm_mod.ipm_solve(p, y0=p.initial_vector())))
    return out


def _own_margin(prog, y: np.ndarray) -> tuple[float, float]:
    """(min over strict LMIs of λ_min(−F_k(y)) / w_k, min over the others of λ_min(−F_k(y)))."""
    x = y[: prog.n_vars]
    strict, other = [], []
    for lmi in prog.lmis:
        F = np.asarray(lmi.expr.value(x), dtype=float)
        lam = float(np.linalg.eigvalsh(-0.5 * (F + F.T))[0])
        (strict if lmi.kind == "strict" else other).append(
            lam / lmi.t_weight if lmi.kind == "strict" else lam)
    return min(strict), min(other, default=np.inf)


def test_raised_stops_are_strictly_feasible_at_their_margin(solved) -> None:
    raised = [(p, r) for p, r in solved if ipm_mod.RAISED in r.reason]
    assert len(raised) >= 5, [r.reason for _, r in solved]
    for p, r in raised:
        assert r.status == "optimal" and r.phase1_iterations == 0
        t = float(r.y[-1])
        own, other = _own_margin(p, r.y)
        assert own >= t > 0, (own, t, r.reason)  # the margin claimed is the point's own
        assert other >= 0.0
        assert t < p.t_cap


def test_a_raised_stop_is_the_unchanged_path_one_step_earlier(solved) -> None:
    """The same iterate as the solve without early stops after as many steps, only its ``t``
    raised: the rule changes where the solve stops, not the path (and the plain rule would
    not have stopped there: that ``t`` is below the target)."""
    raised = [(p, r) for p, r in solved if ipm_mod.RAISED in r.reason]
    for p, r in raised[:6]:
        ref = ipm_mod.ipm_solve(p, y0=p.initial_vector(), early_stop=False,
                                max_iter=r.iterations - 1)
        assert ref.status == "inaccurate" and "iteration limit" in ref.reason
        np.testing.assert_array_equal(ref.y[:-1], r.y[:-1])
        target = float(r.reason.split("above the target ")[1].split()[0])
        assert ref.y[-1] < target <= r.y[-1] * (1 + 1e-2)  # printed to 3 digits
        assert f"{ref.y[-1]:.3g}" in r.reason


def test_a_margin_above_the_points_own_is_refused() -> None:
    """`_lifted` against ``eigvalsh`` of the exact slacks: just below the point's own margin
    it raises ``t``, just above it refuses (for every iterate of one solve)."""
    prog = _programs(4, 8)[1]
    groups, N, _ = ipm_mod._build(prog, "auto")
    groups = [*groups, ipm_mod._cap(prog.t_cap, 0, N)]
    t_idx = N - 2
    checked = 0
    for k in range(1, 12):
        r = ipm_mod.ipm_solve(prog, y0=prog.initial_vector(), early_stop=False, max_iter=k)
        y = np.zeros(N)
        y[: r.y.size] = r.y
        t = float(y[t_idx])
        Zs, Hds = ipm_mod._slacks_hd(groups, y, t_idx, False)
        own = min(float((np.linalg.eigvalsh(Z[g.wt > 0])[:, 0] / g.wt[g.wt > 0]).min())
                  for g, Z in zip(groups, Zs, strict=True) if np.any(g.wt > 0))
        best = t + own  # the cap's block included: t may not pass t_cap either
        if own <= 1e-9 * abs(best):
            continue
        up = ipm_mod._lifted(groups, y, Zs, Hds, t, best + 1e-6 * abs(best), t_idx)
        assert up is None
        down = ipm_mod._lifted(groups, y, Zs, Hds, t, best - 1e-3 * own, t_idx)
        assert down is not None
        yl, Zl = down
        assert yl[t_idx] == best - 1e-3 * own
        np.testing.assert_array_equal(yl[:t_idx], y[:t_idx])
        assert all(float(np.linalg.eigvalsh(Z)[:, 0].min()) > 0 for Z in Zl)
        for g, Z in zip(groups, Zl, strict=True):  # the exact slacks of the raised point
            np.testing.assert_array_equal(Z, ipm_mod._slack(g, yl, t_idx, False))
        checked += 1
    assert checked >= 5
    assert ipm_mod._lifted(groups, y, Zs, Hds, t, None, t_idx) is None


def test_the_stack_raises_and_stops_each_problem_as_its_own_solve() -> None:
    progs = _programs(3, 4)
    stack = ipm_batch.ipm_solve_batch(progs, y0s=[p.initial_vector() for p in progs])
    alone = [ipm_mod.ipm_solve(p, y0=p.initial_vector(), structure="dense") for p in progs]
    assert sum(ipm_mod.RAISED in r.reason for r in alone) >= 3
    for s, r, p in zip(stack, alone, progs, strict=True):
        assert (s.status, s.iterations) == (r.status, r.iterations)
        assert (ipm_mod.RAISED in s.reason) == (ipm_mod.RAISED in r.reason)
        if ipm_mod.RAISED in s.reason:
            own, other = _own_margin(p, s.y)
            assert own >= s.y[-1] > 0 and other >= 0


def test_the_goal_is_the_smallest_margin_that_stops() -> None:
    """`_lift_goal` against a scan of `_early_stop` above ``t``: the goal stops, nothing
    between ``t`` and it does (the marginal threshold included: crossing it changes the
    dual-bound fraction from 0.98 to 0.5)."""
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(300):
        sbar = float(10.0 ** rng.uniform(-2, 2))
        target = ipm_mod.TARGET_REL * sbar * float(rng.choice([0.05, 1.0, 3.0]))
        pobj = float(sbar * 10.0 ** rng.uniform(-6, -2))
        pinf = float(rng.choice([1e-9, 1e-3]))
        t = float(pobj * rng.uniform(-1.0, 1.0))
        if ipm_mod._early_stop(t, target, pobj, pinf, sbar, 0.0):
            continue  # the solve stops at t itself: no goal is asked for
        goal = ipm_mod._lift_goal(t, target, pobj, pinf, sbar, 0.0)
        grid = t + (np.linspace(0.0, 1.0, 4001)[1:] ** 2) * (4 * max(target, pobj) - t)
        stops = [c for c in grid if ipm_mod._early_stop(c, target, pobj, pinf, sbar, 0.0)]
        if goal is None:
            assert not stops
            continue
        hits += 1
        assert goal > t and ipm_mod._early_stop(goal, target, pobj, pinf, sbar, 0.0)
        assert not stops or stops[0] >= goal * (1 - 1e-12)
    assert hits > 100
