"""Verdicts that read plainly (issue 29, item 4): the first line of a summary carries the
verdict and one margin, saying what it is relative to; the solver's own words never stand
beside the verdict as a contradicting second one."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.engine.certificate import solver_words

A = np.array([[[0.0, 1.0], [1.0, -1.0]], [[0.0, 1.0], [2.0, -1.0]]])
B = np.array([[[0.0], [1.0]], [[0.0], [1.5]]])


@pytest.fixture(scope="module")
def certs():
    m = ts.TSModel.from_vertices(A, B)
    feasible = ts.pdc_synthesis(m, decay_rate=1.0).certificate
    infeasible = ts.verify_pdc(m, np.zeros((2, 1, 2)))
    return feasible, infeasible


def _first(cert) -> str:
    return cert.summary().splitlines()[0]


def test_feasible_first_line_has_the_certified_margin_only(certs):
    cert, _ = certs
    line = _first(cert)
    assert cert.status == "feasible" and cert.original_lmis
    assert cert.certified_margin == cert.original_margin
    assert line.startswith("pdc_synthesis: FEASIBLE, certified margin ")
    assert f"certified margin {cert.original_margin:.3e} (relative to each LMI's size" in line
    assert len(re.findall(r"\d\.\d+e[-+]\d+", line)) == 1  # one number: the certified margin
    text = cert.summary()
    assert "achieved margin" not in text and "final check in the original" not in text
    assert f"[{cert.solver_status}]" not in text


def test_infeasible_with_an_iteration_limit_reads_as_a_proof(certs):
    _, cert = certs
    assert cert.status == "infeasible" and cert.dual.passed
    stopped = dataclasses.replace(cert, solver_status="inaccurate: iteration limit (100)")
    line = _first(stopped)
    assert line.startswith("verify_pdc: INFEASIBLE, no decision matrices satisfy the conditions "
                           f"with a relative margin above {cert.dual.margin_bound:.1e} "
                           "(checked Farkas bound)")
    text = stopped.summary()
    assert ("proved infeasible by a checked Farkas bound; the solver stopped at its iteration "
            "limit") in text
    head = "\n".join(text.splitlines()[:4])
    assert "inaccurate" not in head.lower() and "iteration limit (100)" not in text


def test_inaccurate_never_shows_the_solvers_optimal(certs):
    cert, _ = certs
    odd = dataclasses.replace(cert, status="inaccurate",
                              solver_status="optimal: dual bound -77.3 <= 0: no positive margin")
    text = odd.summary()
    assert _first(odd).startswith("pdc_synthesis: INACCURATE, no verdict")
    assert "optimal" not in text and "-77.3" not in text
    assert "the solver reported no solution, but its duals are no checked Farkas certificate" in text
    assert np.isnan(odd.certified_margin)


@pytest.mark.parametrize(("status", "raw", "bad"), [
    ("feasible", "inaccurate: iteration limit (100)", "infeasible"),
    ("feasible", "PrimalInfeasible", "infeasible"),
    ("infeasible", "Solved", "no verdict"),
    ("infeasible", "optimal: margin 0.218 above the target 0.00698", "0.218"),
    ("inaccurate", "Solved", "passes every check"),
])
def test_solver_words_agree_with_the_verdict(status, raw, bad):
    words = solver_words(status, raw)
    assert bad not in words
    assert ("passes every check" in words) == (status == "feasible")
    assert ("proved infeasible" in words) == (status == "infeasible")
    assert ("no verdict" in words) == (status == "inaccurate")


@pytest.mark.parametrize(("raw", "did"), [
    ("optimal: margin 0.0253 above the target 0.00356 (6 iterations, 0 in phase 1; "
     "36 of 46 LMIs structured)", "reported a solution"),
    ("inaccurate: iteration limit (100) (100 iterations, 0 in phase 1)",
     "stopped at its iteration limit"),
    ("MaxIterations", "stopped at its iteration limit"),
    ("solved_inaccurate: max_iters reached", "stopped at its iteration limit"),
])
def test_solver_words_tell_an_iteration_count_from_an_iteration_limit(raw, did):
    """The built-in IPM's report always counts its iterations; that is no iteration limit
    (every IPM design summary said "stopped at its iteration limit" before)."""
    assert did in solver_words("feasible", raw)


def test_an_ipm_design_summary_says_the_solver_reported_a_solution() -> None:
    design = ts.pdc_synthesis(ts.TSModel.from_vertices(
        [[[0.9, 0.2], [0.0, 0.8]], [[1.1, 0.3], [0.1, 0.7]]], [[[0.0], [1.0]], [[0.0], [1.2]]]),
        solver="ipm")
    assert "iterations" in design.certificate.solver_status
    text = design.summary()
    assert "the solver reported a solution, and it passes every check" in text
    assert "iteration limit" not in text

