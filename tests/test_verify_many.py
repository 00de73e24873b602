"""``verify_many`` (issue 25): one design against many plants, one certificate per model.

With ``stack=False`` each answer must be the one ``verify_pdc`` gives for that model alone
(verdict and margin, bit for bit); stacked (the default) the one of ``verify_pdc(...,
solver="ipm")`` up to the stack's rounding (same verdicts and iteration counts), an
"inaccurate" stacked answer judged again by the automatic path; in order, infeasible ones with
a passed Farkas check; bad input is refused by name. The BLAS thread limit of the pipeline is
entered once (its library scan cached) and is re-entrant.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.engine import batch, design, pipeline, threads

A0 = np.array([[[0.5, 1.0], [-1.0, -0.3]], [[0.2, 2.0], [-0.5, 0.1]],
               [[-0.4, 1.5], [-2.0, 0.3]]])
B0 = np.array([[[0.0], [1.0]], [[0.0], [1.5]], [[0.3], [0.8]]])
_STACK = batch.ipm_solve_batch


def _plants(n: int, seed: int) -> list[ts.TSModel]:
    rng = np.random.default_rng(seed)
    return [ts.TSModel.from_vertices(A0 * (1 + s * rng.standard_normal(A0.shape)),
                                     B0 * (1 + s * rng.standard_normal(B0.shape)))
            for s in np.linspace(0.0, 0.8, n)]


@pytest.fixture(scope="module")
def gains() -> np.ndarray:
    d = ts.pdc_synthesis(ts.TSModel.from_vertices(A0, B0), decay_rate=0.5)
    assert d.status == "feasible"
    return d.K


def _iterations(c) -> str:
    return c.solver_status.split("(")[1].split(" iterations")[0]


@pytest.fixture(scope="module")
def plants24() -> list[ts.TSModel]:
    return _plants(24, seed=3)


def test_unstacked_agrees_with_verify_pdc_one_at_a_time_bit_for_bit(
        gains: np.ndarray, plants24: list[ts.TSModel]) -> None:
    ms = plants24
    many = ts.verify_many(ms, gains, stack=False)
    one = [ts.verify_pdc(m, gains) for m in ms]
    assert len(many) == len(ms)
    statuses = [c.status for c in many]
    assert statuses == [c.status for c in one]
    assert {"feasible", "infeasible"} <= set(statuses)  # both kinds of answer are exercised
    for a, b in zip(many, one, strict=True):
        assert a.margin == b.margin
        assert a.problem == "verify_pdc"
        if a.status == "infeasible":
            assert a.dual is not None and a.dual.passed
        if a.status == "feasible":
            assert a.X is not None and np.array_equal(a.X, b.X)


def test_stacked_is_verify_pdc_with_the_ipm_up_to_rounding(
        gains: np.ndarray, plants24: list[ts.TSModel], monkeypatch: pytest.MonkeyPatch) -> None:
    """The default solves the 24 programs as one IPM stack; each certificate is judged on its
    own and equals ``verify_pdc(..., solver="ipm")`` but for the stack's rounding."""
    sizes: list[int] = []

    def spy(progs, **kw):
        sizes.append(len(progs))
        return _STACK(progs, **kw)

    monkeypatch.setattr(batch, "ipm_solve_batch", spy)
    many = ts.verify_many(plants24, gains)
    assert sizes == [len(plants24)]
    one = [ts.verify_pdc(m, gains, solver="ipm") for m in plants24]
    assert [c.status for c in many] == [c.status for c in one]
    assert {"feasible", "infeasible"} <= {c.status for c in many}
    for a, b in zip(many, one, strict=True):
        assert a.solver == b.solver == "native/ipm"
        assert _iterations(a) == _iterations(b)
        assert abs(a.margin - b.margin) <= 1e-6 * abs(b.margin)  # rounding, not another answer
        if a.status == "infeasible":
            assert a.dual is not None and a.dual.passed
        else:
            assert a.original_lmis and all(c.satisfied for c in a.original_lmis)
        assert 0 < a.total_time < 1.0 and a.solver_time <= a.total_time  # its own seconds


@pytest.mark.parametrize("stack", [False, True])
def test_region_relaxation_and_options_are_passed_on(gains: np.ndarray, stack: bool) -> None:
    ms = _plants(4, seed=5)
    region = ts.HalfPlane(0.2)
    many = ts.verify_many(ms, gains, region, relaxation="tuan", solver="ipm", stack=stack)
    one = [ts.verify_pdc(m, gains, region, relaxation="tuan", solver="ipm") for m in ms]
    assert [(c.status, c.solver, c.conditions, c.region) for c in many] == [
        (c.status, c.solver, c.conditions, c.region) for c in one]
    for a, b in zip(many, one, strict=True):
        assert (a.margin == b.margin) if not stack else (
            abs(a.margin - b.margin) <= 1e-6 * abs(b.margin))
    assert all(c.solver == "native/ipm" for c in many)


def _broken_stack(progs, **kw):
    """A stack whose every answer is unusable: no values, status "inaccurate"."""
    out = _STACK(progs, **kw)
    return [dataclasses.replace(r, status="inaccurate", y=None, duals=(None,) * len(r.duals))
            for r in out]


def test_an_inaccurate_stacked_answer_gets_the_automatic_path(
        gains: np.ndarray, monkeypatch: pytest.MonkeyPatch) -> None:
    """solver="auto": an "inaccurate" answer of the stack is judged again as verify_pdc judges
    it alone and the better verdict kept; with solver="ipm" named it stays the stack's."""
    ms = _plants(4, seed=7)
    monkeypatch.setattr(batch, "ipm_solve_batch", _broken_stack)
    one = [ts.verify_pdc(m, gains) for m in ms]
    # the pipeline's own last step (the equivariant retry, step 9) already rescues the stack's
    # "inaccurate" answers: the verdicts are verify_pdc's …
    retried = ts.verify_many(ms, gains)
    assert [c.status for c in retried] == [c.status for c in one]
    assert all("equivariant" in c.message for c in retried)
    # … and without that step, verify_many's own fallback: verify_pdc's certificates
    monkeypatch.setattr(pipeline, "_retry_equivariant",
                        lambda run, problem, sol, scaling, t0: (sol, scaling))
    auto = ts.verify_many(ms, gains)
    assert [c.status for c in auto] == [c.status for c in one]
    assert {c.status for c in auto} != {"inaccurate"}
    for a, b in zip(auto, one, strict=True):
        assert a.solver == b.solver and a.margin == b.margin
        assert "Solved in a stack of same-structure problems" in a.message
    named = ts.verify_many(ms, gains, solver="ipm")
    assert {c.status for c in named} == {"inaccurate"}
    assert not any("Solved in a stack" in c.message for c in named)


def test_other_solvers_and_back_ends_are_solved_one_at_a_time(
        gains: np.ndarray, monkeypatch: pytest.MonkeyPatch) -> None:
    def no_stack(progs, **kw):
        raise AssertionError("stacked")

    monkeypatch.setattr(batch, "ipm_solve_batch", no_stack)
    ms = _plants(3, seed=2)
    for kw in ({"solver": "clarabel"}, {"backend": "cvxpy"}, {"stack": False}):
        many = ts.verify_many(ms, gains, **kw)
        one = [ts.verify_pdc(m, gains, **{k: v for k, v in kw.items() if k != "stack"})
               for m in ms]
        assert [(c.status, c.margin, c.solver) for c in many] == [
            (c.status, c.margin, c.solver) for c in one]


def test_refusals(gains: np.ndarray) -> None:
    ms = _plants(2, seed=1)
    with pytest.raises(InvalidInputError, match="models must be a non-empty sequence"):
        ts.verify_many([], gains)
    with pytest.raises(InvalidInputError, match="models must be a non-empty sequence"):
        ts.verify_many(ms[0], gains)
    with pytest.raises(InvalidInputError, match=r"models\[1\] must be a tstoolbox.TSModel"):
        ts.verify_many([ms[0], "plant"], gains)
    other = ts.TSModel.from_vertices(A0, B0, dt=0.1)
    with pytest.raises(InvalidInputError, match=r"models\[1\] must have the structure"):
        ts.verify_many([ms[0], other], gains)
    with pytest.raises(InvalidInputError, match="solvr"):
        ts.verify_many(ms, gains, solvr="ipm")
    with pytest.raises(InvalidInputError, match="stack must be True or False; received 'yes'"):
        ts.verify_many(ms, gains, stack="yes")


def test_blas_limit_is_cached_and_reentrant() -> None:
    pytest.importorskip("threadpoolctl")
    with pipeline.blas_single_thread():
        ctl = threads._blas_controller()
        assert ctl is threads._blas_controller()  # no new library scan
        blas = [c for c in ctl.lib_controllers if c.user_api == "blas"]
        assert blas and all(c.num_threads == 1 for c in blas)
        with pipeline.blas_single_thread():  # nested: nothing to restore early
            pass
        assert all(c.num_threads == 1 for c in blas)


def test_the_whole_solve_runs_with_one_blas_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    """The scaling hint (a Riccati/Lyapunov solve) too: with two BLAS threads it cost 15 ms of
    CPU on a 2-state model instead of 0.5 ms (issue 25)."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    seen: list[int] = []
    hint = pipeline._hint

    def spy(problem, d):
        ctl = threadpoolctl.ThreadpoolController()
        seen.extend(c.num_threads for c in ctl.lib_controllers if c.user_api == "blas")
        return hint(problem, d)

    monkeypatch.setattr(pipeline, "_hint", spy)
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        cert = ts.verify_pdc(ts.TSModel.from_vertices(A0, B0), np.zeros((3, 1, 2)))
    assert cert.status in ("feasible", "infeasible", "inaccurate")
    assert seen and set(seen) == {1}


def test_every_front_end_runs_with_one_blas_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    """The limit is put around the whole front end by ``front_end`` (issue 25), not only around
    the solve: the design's own checks (``Design.checked``: fragility, reference gains) ran
    with two OpenBLAS threads before."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    seen: list[int] = []
    checked = design.Design.checked

    def spy(self, *args, **kwargs):
        ctl = threadpoolctl.ThreadpoolController()
        seen.extend(c.num_threads for c in ctl.lib_controllers if c.user_api == "blas")
        return checked(self, *args, **kwargs)

    monkeypatch.setattr(design.Design, "checked", spy)
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        ts.pdc_synthesis(ts.TSModel.from_vertices(A0, B0), objective="margin")
    assert seen and set(seen) == {1}
