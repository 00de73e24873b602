"""Back ends: same verdicts everywhere, auto selection, checked certificates and duals."""

import control
import numpy as np
import pytest

from tstoolbox import Disk, InvalidInputError, TSModel, pdc_synthesis, verify_pdc
from tstoolbox.lmi.backends import BACKENDS, Backend, resolve
from tstoolbox.lmi.engine.certificate import check_program, dual_check
from tstoolbox.lmi.engine.program import LMIProgram, bmat

COMBOS = [
    ("native", "ipm"),
    ("native", "clarabel"),
    ("native", "cvxopt"),
    ("cvxpy", "clarabel"),
    ("cvxpy", "scs"),
    ("cvxpy", "cvxopt"),
    ("picos", "cvxopt"),
]


def _model():
    A = np.array([[[1.1, 0.1], [0.0, 0.9]], [[1.0, 0.2], [0.1, 0.8]], [[1.05, 0.15], [0.1, 0.9]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.2]], [[0.0], [0.9]]])
    A = np.eye(2) + 0.05 * (A - np.eye(2))  # sampled, dt = 0.05
    B = 0.05 * B
    K = np.stack([-control.dlqr(A[i], B[i], np.eye(2), np.eye(1))[0] for i in range(3)])
    return TSModel.from_vertices(A, B, dt=0.05), K


@pytest.mark.parametrize(("backend", "solver"), COMBOS)
def test_same_verdict_on_every_backend(backend, solver):
    model, K = _model()
    ok = verify_pdc(model, K, Disk(0, 1.0), backend=backend, solver=solver)
    assert ok.status == "feasible", ok.summary()
    assert ok.solver == f"{backend}/{solver}"
    bad = verify_pdc(model, K, Disk(0, 0.98), backend=backend, solver=solver)
    assert bad.status == "infeasible", bad.summary()
    assert bad.dual is not None and bad.dual.passed  # a checked Farkas certificate
    if solver == "scs":
        return  # first-order: a synthesis to certificate accuracy takes SCS ~15 s here
    d = pdc_synthesis(model, Disk(0, 0.9), backend=backend, solver=solver)
    assert d.status == "feasible", d.summary()
    assert np.abs(d.closed_loop_poles).max() < 0.9


def test_auto_picks_native_ipm_and_names_are_checked():
    be, s = resolve("auto", "auto")
    assert (be.name, s) == ("native", "ipm")
    assert resolve("auto", "auto", n_rows=50, max_block=4)[1] == "clarabel"  # tiny: measured
    assert resolve("auto", "auto", n_rows=5000, max_block=16)[1] == "ipm"
    assert resolve("auto", "scs")[0].name == "cvxpy"
    assert resolve("picos", "auto")[1] == "cvxopt"
    assert isinstance(BACKENDS["cvxpy"], Backend)
    with pytest.raises(InvalidInputError, match="backend"):
        resolve("yalmip", "auto")
    with pytest.raises(InvalidInputError, match="not offered"):
        resolve("native", "scs")


def test_ipm_reaches_the_same_optimal_margin_as_clarabel():
    # max t s.t. [[−X, A X], [X Aᵀ, −X]] + tI ⪯ 0, −X + tI ⪯ 0, X ⪯ I: run to full accuracy
    A = np.array([[0.6, 0.3], [-0.2, 0.7]])
    prog = LMIProgram()
    X = prog.symmetric("X", 2)
    prog.add("disk", bmat([[-X, A @ X], [X @ A.T, -X]]), "strict")
    prog.add("X>0", -X, "strict")
    prog.add("norm", X - np.eye(2), "normalization")
    prog.initial["X"] = 0.5 * np.eye(2)
    t_ipm = BACKENDS["native"].solve(prog, "ipm", settings={"early_stop": False}).t
    t_cla = BACKENDS["native"].solve(prog, "clarabel").t
    # the margin only on the strict LMIs (X ⪯ I stays X ⪯ I), like every other back end: the
    # same optimum (before issue 16 the IPM solved X ⪯ (1 − t) I, i.e. t_cla / (1 + t_cla))
    assert t_ipm == pytest.approx(t_cla, rel=1e-5)
    assert 0 < t_ipm < 1


def test_tampered_values_fail_the_check():
    model, K = _model()
    c = verify_pdc(model, K, Disk(0, 1.0))
    from tstoolbox.lmi.engine.program import LMIProgram
    from tstoolbox.lmi.problems.verify import VerifyPDCProblem

    problem = VerifyPDCProblem(model, K, Disk(0, 1.0))
    prog = LMIProgram()
    problem.build(prog, problem.data())
    res = BACKENDS["native"].solve(prog, "ipm")
    checks, margin = check_program(prog, res.y, 1e-7)
    assert margin == pytest.approx(c.margin, rel=0.5) and all(x.satisfied for x in checks)
    y = res.y.copy()
    y[:3] = [1.0, 5.0, 1.0]  # X = [[1, 5], [5, 1]] is indefinite
    checks, margin = check_program(prog, y, 1e-7)
    assert margin < 0 and not all(x.satisfied for x in checks)
    # a feasible problem's duals are no Farkas certificate
    d = dual_check(prog, res.duals)
    assert d is None or not d.passed


def test_a_named_solver_asks_no_back_end_after_the_first_that_offers_it(monkeypatch):
    """``solver="ipm"`` with ``backend="auto"``: native offers it, so cvxpy's installed-solver
    list (about 3 ms per look-up, twice per call: most of a small verify_pdc) is not read
    (issue 25)."""
    from tstoolbox.lmi.backends import cvxpy_backend

    def no_lookup():
        raise AssertionError("cvxpy's solver list was read for a solver native offers")

    monkeypatch.setattr(cvxpy_backend, "sdp_solvers", no_lookup)
    be, solver = resolve("auto", "ipm")
    assert (be.name, solver) == ("native", "ipm")
    assert resolve("auto", "cvxopt")[0].name == "native"
