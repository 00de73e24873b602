"""Batched solves (issue 25): same-structure programs solved as one stack by the built-in IPM.

`ipm_solve_batch` runs the IPM's rules per problem (steps, stopping, iteration limits), so
each answer of a stack is the answer of that problem alone; `run_batched` and
`feasibility_map(batch=True)` certify every answer on its own. The model is Fang et al.
(2006), Example 1 (three rules, two states), with Liu–Zhang: solved by the built-in IPM, and
both verdicts occur on its grid.
"""

from __future__ import annotations

import functools
import re

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.backends import ipm as ipm_mod
from tstoolbox.lmi.backends import ipm_batch
from tstoolbox.lmi.engine import batch as batch_mod
from tstoolbox.lmi.engine import pipeline
from tstoolbox.lmi.engine.certificate import check_program
from tstoolbox.lmi.problems.pdc import PDCProblem

#: (a, b) points of the Fang grid, seeded: Liu–Zhang feasible at some, infeasible at others
RNG = np.random.default_rng(25)
POINTS = [(float(a), float(b)) for a, b in zip(RNG.choice(np.arange(2.0, 9.5, 0.5), 8),
                                               RNG.choice(np.arange(0.0, 9.5, 0.5), 8),
                                               strict=True)]


def fang(a: float, b: float) -> ts.TSModel:
    A = [[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]], [[-a, -4.33], [0.0, 0.05]]]
    B = [[[1.0], [0.0]], [[8.0], [0.0]], [[-b + 6.0], [-1.0]]]
    return ts.TSModel.from_vertices(A, B)


def _programs(points: list[tuple[float, float]]) -> list:
    """Each point's first program, as the pipeline builds it (scaled)."""
    out = []
    for a, b in points:
        run = pipeline._Run(PDCProblem(fang(a, b), None, "liu-zhang"), ts.SolveOptions(), 0.0)
        ready = batch_mod._prepare(run, pipeline.first_scaling(run))
        assert ready is not None  # the built-in IPM's, of one structure
        out.append(ready[1])
    return out


def _iterations(design) -> str:
    """"N iterations, M in phase 1" of the IPM's status line."""
    m = re.search(r"\((\d+ iterations, \d+ in phase 1)", design.certificate.solver_status)
    assert m is not None
    return m.group(1)


@pytest.fixture
def sizes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The size of every IPM stack solved during the test (a spy on ``ipm_solve_batch``)."""
    out: list[int] = []
    real = batch_mod.ipm_solve_batch

    def spy(progs, **kw):
        out.append(len(progs))
        return real(progs, **kw)

    monkeypatch.setattr(batch_mod, "ipm_solve_batch", spy)
    return out


@pytest.fixture(scope="module")
def one_at_a_time() -> list:
    return [ts.pdc_synthesis(fang(a, b), relaxation="liu-zhang", objective="margin")
            for a, b in POINTS]


@pytest.fixture(scope="module")
def batched() -> list:
    calls = [functools.partial(ts.pdc_synthesis, fang(a, b), relaxation="liu-zhang",
                               objective="margin") for a, b in POINTS]
    out = batch_mod.run_batched(calls)
    assert all(ok for ok, _, _ in out)
    return [d for _, d, _ in out]


def test_batched_verdicts_are_those_of_one_call_at_a_time(one_at_a_time, batched) -> None:
    statuses = [d.status for d in one_at_a_time]
    assert {"feasible", "infeasible"} <= set(statuses)  # the seeded points test both
    assert [d.status for d in batched] == statuses
    # the stack ran the IPM's rules per problem: the same iterations as each solve alone
    assert [_iterations(d) for d in batched] == [_iterations(d) for d in one_at_a_time]
    # and it was a stack: the dense path of every LMI ("0 of … structured")
    assert all("; 0 of" in d.certificate.solver_status for d in batched)


def test_every_batched_feasible_passes_the_certificate(batched) -> None:
    """A feasible answer from the stack is a checked design: every LMI rebuilt in the original
    coordinates passes the margin rule, and the vertex closed loops are stable; an infeasible
    one has a passed Farkas check."""
    for (a, b), d in zip(POINTS, batched, strict=True):
        c = d.certificate
        if d.status == "feasible":
            assert c.original_lmis and all(x.satisfied for x in c.original_lmis)
            assert c.original_margin >= c.required_margin
            m = fang(a, b)
            assert np.all(np.linalg.eigvals(m.A + m.B @ d.K).real < 0)
        else:
            assert d.status == "infeasible" and c.dual is not None and c.dual.passed


def test_each_answer_of_a_stack_is_that_problem_alone() -> None:
    """Per-problem steps and stopping: an infeasible member, and members that stop at other
    iterations, leave every answer as its own solve gives it (status, iterations, point)."""
    progs = _programs(POINTS[:5])
    stack = ipm_batch.ipm_solve_batch(progs, y0s=[p.initial_vector() for p in progs])
    alone = [ipm_mod.ipm_solve(p, y0=p.initial_vector(), structure="dense") for p in progs]
    assert len({r.iterations for r in alone}) > 1  # they stop at different iterations
    for s, r, p in zip(stack, alone, progs, strict=True):
        assert (s.status, s.iterations, s.phase1_iterations) == (r.status, r.iterations,
                                                                 r.phase1_iterations)
        # the same path up to rounding (the batched products round differently, and the
        # last iterations of an interior-point method amplify it)
        assert np.linalg.norm(s.y - r.y) <= 1e-3 * np.linalg.norm(r.y)
        checks, _ = check_program(p, s.y, 1e-7)
        checks_alone, _ = check_program(p, r.y, 1e-7)
        assert [c.satisfied for c in checks] == [c.satisfied for c in checks_alone]


def test_a_failing_member_does_not_poison_the_others(one_at_a_time) -> None:
    """A call that raises gets its exception back; the others their own answers."""
    calls = [functools.partial(ts.pdc_synthesis, fang(a, b), relaxation="liu-zhang",
                               objective="margin") for a, b in POINTS[:4]]
    calls.insert(2, functools.partial(ts.pdc_synthesis, fang(*POINTS[0]), relaxation="nope"))
    out = batch_mod.run_batched(calls)
    assert [ok for ok, _, _ in out] == [True, True, False, True, True]
    assert isinstance(out[2][1], InvalidInputError)
    assert [d.status for ok, d, _ in out if ok] == [d.status for d in one_at_a_time[:4]]


def test_a_stack_that_fails_as_a_whole_leaves_each_call_to_its_own_solve(
        monkeypatch: pytest.MonkeyPatch, one_at_a_time) -> None:
    def broken(*args, **kwargs):
        raise FloatingPointError("boom")

    monkeypatch.setattr(batch_mod, "ipm_solve_batch", broken)
    calls = [functools.partial(ts.pdc_synthesis, fang(a, b), relaxation="liu-zhang",
                               objective="margin") for a, b in POINTS[:3]]
    out = batch_mod.run_batched(calls)
    assert [d.status for _, d, _ in out] == [d.status for d in one_at_a_time[:3]]
    assert all("LMIs structured" in d.certificate.solver_status for _, d, _ in out)


def test_programs_of_another_structure_are_refused_by_the_stack() -> None:
    p1 = _programs(POINTS[:1])[0]
    run = pipeline._Run(PDCProblem(fang(*POINTS[0]), None, "tanaka-wang"), ts.SolveOptions(),
                        0.0)
    d = pipeline.first_scaling(run)
    prog = pipeline.LMIProgram(t_cap=1.0)
    run.problem.build(prog, run.d0 if d is None else d.apply(run.d0))
    assert ipm_batch.structure_key(prog) != ipm_batch.structure_key(p1)
    with pytest.raises(ValueError, match="structure"):
        ipm_batch.ipm_solve_batch([p1, prog])


def test_feasibility_map_batched_equals_one_call_at_a_time(
        one_at_a_time, sizes: list[int]) -> None:
    """``batch=True`` (the default) stacks the solves of a map and gives its verdicts."""
    grid = {"a": [POINTS[0][0], POINTS[1][0]], "b": [POINTS[0][1], POINTS[1][1]]}
    kw = dict(executor="serial", progress=False)
    on = ts.feasibility_map(fang, grid, "liu-zhang", **kw)
    assert sizes == [4]
    off = ts.feasibility_map(fang, grid, "liu-zhang", batch=False, **kw)
    assert sizes == [4]  # nothing stacked
    np.testing.assert_array_equal(on.status, off.status)
    assert on.status[0, 0, 0] == one_at_a_time[0].status
    assert on.status[0, 1, 1] == one_at_a_time[1].status
    assert np.all(on.solver_time <= on.total_time)
    with pytest.raises(InvalidInputError, match="batch must be True or False"):
        ts.feasibility_map(fang, grid, "liu-zhang", batch="yes", **kw)


def test_the_small_riccati_solver_agrees_with_scipy() -> None:
    """The vertex LQR reference of a design (``PDCDesign.lqr_gain_norms``) comes from the
    Hamiltonian's stable subspace (issue 25: a tenth of scipy's time): the same solution, and
    scipy's own answer (and error) where that subspace is not the stabilizing one."""
    from scipy import linalg

    from tstoolbox.lmi.problems.pdc import _care_small

    rng = np.random.default_rng(3)
    for n, m in ((2, 1), (3, 2), (4, 1)):
        for _ in range(5):
            A, B = rng.standard_normal((n, n)) * 3, rng.standard_normal((n, m))
            P = _care_small(A, B)
            P0 = linalg.solve_continuous_are(A, B, np.eye(n), np.eye(m))
            assert np.abs(P - P0).max() <= 1e-9 * np.abs(P0).max()
    A, B = np.array([[1.0, 0.0], [0.0, 2.0]]), np.array([[1.0], [0.0]])  # not stabilizable
    with pytest.raises((np.linalg.LinAlgError, ValueError)):
        linalg.solve_continuous_are(A, B, np.eye(2), np.eye(1))
    with pytest.raises((np.linalg.LinAlgError, ValueError)):
        _care_small(A, B)


def _scipy_dlqr(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    from scipy import linalg

    n, m = B.shape
    P = linalg.solve_discrete_are(A, B, np.eye(n), np.eye(m))
    return np.linalg.solve(np.eye(m) + B.T @ P @ B, B.T @ P @ A)


def test_the_batched_discrete_riccati_solver_agrees_with_scipy() -> None:
    """The discrete vertex LQR reference comes from the doubling algorithm over all vertices at
    once (``_dlqr_small``): scipy's gains, stable and unstable vertices alike; a vertex with
    no stabilizing solution is left to scipy, whose error makes the reference None as before."""
    from tstoolbox.lmi.problems.pdc import _dlqr_small, _lqr_norms

    rng = np.random.default_rng(4)
    for n, m, scale in ((2, 1, 0.5), (3, 2, 1.0), (5, 1, 1.5), (8, 2, 0.4)):
        A, B = rng.standard_normal((6, n, n)) * scale, rng.standard_normal((6, n, m))
        K, ok = _dlqr_small(A, B)
        assert ok.all()
        assert np.abs(np.linalg.eigvals(A[0])).max() > 1 or scale < 1  # unstable ones too
        for Ki, a, b in zip(K, A, B, strict=True):
            K0 = _scipy_dlqr(a, b)
            assert np.abs(Ki - K0).max() <= 1e-8 * np.abs(K0).max()
    # a vertex whose unstable mode (2) is not reachable: no stabilizing solution
    A = np.array([[[0.9, 0.1], [0.0, 0.5]], [[2.0, 0.0], [0.0, 0.5]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.0]]])
    K, ok = _dlqr_small(A, B)
    assert ok.tolist() == [True, False]
    np.testing.assert_allclose(K[0], _scipy_dlqr(A[0], B[0]), rtol=1e-9, atol=1e-12)
    assert _lqr_norms(ts.TSModel.from_vertices(A, B, dt=0.1)) is None
    good = ts.TSModel.from_vertices(A[:1].repeat(2, axis=0) * [[[1.0]], [[1.1]]], B, dt=0.1)
    np.testing.assert_allclose(_lqr_norms(good), [np.linalg.norm(_scipy_dlqr(a, b), 2) for a, b
                                                  in zip(good.A, good.B, strict=True)], rtol=1e-9)


def test_large_programs_and_stacks_beyond_memory_are_solved_alone(
        monkeypatch: pytest.MonkeyPatch, one_at_a_time) -> None:
    """Above `STACK_MAX_VARS` variables a program keeps the IPM's Kronecker path (no stack);
    a stack that would not fit in memory is refused before anything large is allocated."""
    from tstoolbox.errors import SolverError

    progs = _programs(POINTS[:2])
    monkeypatch.setattr(ipm_batch, "available_memory", lambda: 1000)
    with pytest.raises(SolverError, match="GiB"):
        ipm_batch.ipm_solve_batch(progs)
    monkeypatch.undo()
    calls_made: list[int] = []
    monkeypatch.setattr(batch_mod, "ipm_solve_batch",
                        lambda progs, **kw: calls_made.append(len(progs)))
    monkeypatch.setattr(batch_mod, "STACK_MAX_VARS", progs[0].n_vars + 1)
    out = batch_mod.run_batched([functools.partial(
        ts.pdc_synthesis, fang(a, b), relaxation="liu-zhang", objective="margin")
        for a, b in POINTS[:2]])
    assert calls_made == []
    assert [d.status for _, d, _ in out] == [d.status for d in one_at_a_time[:2]]


def test_an_infeasible_verdict_skips_the_final_check_it_cannot_change(one_at_a_time) -> None:
    """The final check in the original coordinates can only turn "feasible" into
    "inaccurate"; after a checked Farkas certificate it is not made (issue 25: a fifth of an
    infeasible small call). A feasible verdict still has it."""
    infeasible = [d for d in one_at_a_time if d.status == "infeasible"]
    feasible = [d for d in one_at_a_time if d.status == "feasible"]
    assert infeasible and feasible
    for d in infeasible:
        c = d.certificate
        assert c.dual is not None and c.dual.passed and c.variables  # a point was returned
        assert c.original_lmis == () and np.isnan(c.original_margin)
        assert "in the original coordinates" not in c.summary()
    for d in feasible:
        assert d.certificate.original_lmis


def _bounded_lyapunov(a: float, c: float):
    """``A X + X Aᵀ ≺ 0``, ``I ⪯ X ⪯ c I`` (both non-strict): phase 1 first (X = 0 is no
    interior point of ``X ⪰ I``); no interior point at all when ``c < 1``."""
    from tstoolbox.lmi.engine.program import LMIProgram

    prog = LMIProgram()
    X = prog.symmetric("X", 2)
    A = np.array([[a, 1.0], [0.0, -1.0]])
    prog.add("Lyapunov", A @ X + X @ A.T, kind="strict")
    prog.add("X >= I", np.eye(2) - X, kind="nonstrict")
    prog.add("X <= c I", X - c * np.eye(2), kind="nonstrict")
    return prog


def test_phase_one_and_its_verdicts_per_problem_in_a_stack() -> None:
    """Members that need phase 1 — one whose non-strict LMIs have no interior point, others
    going on to phase 2 with the iterations phase 1 left them — answer as alone."""
    progs = [_bounded_lyapunov(a, c) for a, c in ((-1.0, 0.5), (-1.0, 4.0), (-0.2, 30.0),
                                                  (0.5, 4.0), (-3.0, 1.5))]
    for max_iter in (40, 6):  # 6: iteration limits, in phase 1 and in phase 2 (6 − its phase 1)
        stack = ipm_batch.ipm_solve_batch(progs, max_iter=max_iter)
        alone = [ipm_mod.ipm_solve(p, structure="dense", max_iter=max_iter) for p in progs]
        assert all(r.phase1_iterations > 0 for r in alone)
        if max_iter == 40:
            assert alone[0].status == "infeasible" and "phase 1" in alone[0].reason
            assert {r.status for r in alone[1:]} == {"optimal"}
        else:
            assert [r.status for r in alone].count("inaccurate") >= 2
        for s, r in zip(stack, alone, strict=True):
            assert (s.status, s.reason, s.iterations, s.phase1_iterations) == (
                r.status, r.reason, r.iterations, r.phase1_iterations)
            assert np.linalg.norm(s.y - r.y) <= 1e-6 * max(np.linalg.norm(r.y), 1.0)


#: Fang points where Liu–Zhang's largest decay rate is certified (a = 2, 4 at b = 0) and where
#: no PDC design exists (b = 3): feasible and infeasible bisections side by side
DECAY_GRID = {"a": [2.0, 4.0], "b": [0.0, 3.0]}


def _decay(model: ts.TSModel):
    return ts.max_decay_rate(model, relaxation="liu-zhang", rtol=0.1)


def _steps(design) -> list[tuple[float, str, float]]:
    return [(st.value, st.status, st.certified) for st in design.bracket.steps]


@pytest.fixture(scope="module")
def decay_one_at_a_time() -> list:
    return [_decay(fang(a, b)) for a in DECAY_GRID["a"] for b in DECAY_GRID["b"]]


def test_bisections_advance_in_lockstep_with_the_brackets_of_one_call_at_a_time(
        decay_one_at_a_time, sizes: list[int]) -> None:
    """``lockstep=True``: every bisection step of every point is one stack (points leave as
    their brackets close) and each bracket is the one of the call alone: the same steps and
    verdicts, values equal up to the stack's rounding."""
    calls = [functools.partial(_decay, fang(a, b)) for a in DECAY_GRID["a"]
             for b in DECAY_GRID["b"]]
    out = batch_mod.run_batched(calls, lockstep=True)
    n_steps = [len(d.bracket.steps) for d in decay_one_at_a_time]
    assert min(n_steps) >= 10
    # the k-th steps of all points still bisecting are one stack (a lone step is solved alone)
    live = [sum(n > k for n in n_steps) for k in range(max(n_steps))]
    assert sizes == [c for c in live if c >= 2]
    for (ok, d, _), o in zip(out, decay_one_at_a_time, strict=True):
        assert ok
        assert (d.status, d.other_proved, d.bracket.converged) == (
            o.status, o.other_proved, o.bracket.converged)
        a, b = _steps(d), _steps(o)
        assert [s[1] for s in a] == [s[1] for s in b]
        np.testing.assert_allclose([s[0] for s in a], [s[0] for s in b], rtol=1e-9)
        np.testing.assert_allclose([s[2] for s in a], [s[2] for s in b], rtol=1e-9)
        np.testing.assert_allclose([d.lower, d.upper], [o.lower, o.upper], rtol=1e-9)
        if d.status == "feasible":
            assert d.certificate.status == "feasible"
            np.testing.assert_allclose(d.decay_rate, o.decay_rate, rtol=1e-9)
    assert {d.status for _, d, _ in out} == {"feasible", "infeasible"}
    with pytest.raises(InvalidInputError, match="lockstep must be True or False"):
        batch_mod.run_batched(calls[:1], lockstep=1)


def test_feasibility_map_bisects_in_lockstep(decay_one_at_a_time, sizes: list[int]) -> None:
    """A map whose method bisects stacks every step of its points (issue 25 item 2)."""
    fm = ts.feasibility_map(fang, DECAY_GRID, {"decay": _decay}, executor="serial",
                            progress=False)
    assert sizes[0] == 4 and len(sizes) > 10
    assert fm.status[0].ravel().tolist() == [d.status for d in decay_one_at_a_time]


def test_lockstep_rounds_with_a_call_that_fails_half_way(one_at_a_time, sizes: list[int]) -> None:
    """Each call's k-th solve in the k-th stack; a call that raises after its second solve
    leaves with its exception and the others go on; results in order."""

    def three(k: int, fail: bool):
        def call():
            out = []
            for j in range(3):
                if fail and j == 2:
                    raise ValueError(f"call {k} fails")
                out.append(ts.pdc_synthesis(fang(*POINTS[k]), relaxation="liu-zhang",
                                            objective="margin"))
            return out
        return call

    res = batch_mod.run_batched([three(0, False), three(1, True), three(2, False)],
                                lockstep=True)
    assert sizes == [3, 3, 2]
    assert [ok for ok, _, _ in res] == [True, False, True]
    assert isinstance(res[1][1], ValueError) and "call 1 fails" in str(res[1][1])
    for k in (0, 2):
        assert [d.status for d in res[k][1]] == [one_at_a_time[k].status] * 3
        assert all(_iterations(d) == _iterations(one_at_a_time[k]) for d in res[k][1])
