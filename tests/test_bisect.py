"""The certified bisection helper: brackets, proofs, inaccurate steps, expansion, tightening."""

from __future__ import annotations

import math

import pytest

from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.engine.bisect import bisect_certified


def oracle(threshold: float, sense: str = "min", inaccurate: tuple[float, float] = (0.0, 0.0)):
    calls: list[float] = []

    def solve(v: float):
        calls.append(v)
        if inaccurate[0] <= v <= inaccurate[1]:
            return "inaccurate", None
        ok = v >= threshold if sense == "min" else v <= threshold
        return ("feasible" if ok else "infeasible"), v

    return solve, calls


@pytest.mark.parametrize("threshold", [1e-9, 3e-3, 0.7, 2.0, 4e8])
def test_minimize_brackets_the_threshold(threshold: float) -> None:
    solve, _calls = oracle(threshold)
    r = bisect_certified(solve, lower=0.0, upper=math.inf, sense="min", rtol=1e-4,
                         start=1.0, max_solves=200, max_expand=30)
    assert r.found and r.converged and r.other_proved
    assert r.lower <= threshold <= r.upper == r.value
    assert r.upper - r.lower <= 1e-4 * r.upper
    # every step's verdict is consistent with the bracket
    for st in r.steps:
        assert (st.status == "feasible") == (st.value >= threshold)


@pytest.mark.parametrize("threshold", [-5.0, -1e-3, 0.25, 30.0])
def test_maximize_with_negative_values(threshold: float) -> None:
    solve, _ = oracle(threshold, "max")
    r = bisect_certified(solve, lower=-math.inf, upper=100.0, sense="max", rtol=1e-5,
                         atol=1e-9, start=1.0, max_solves=200)
    assert r.found and r.converged
    assert r.lower == r.value <= threshold <= r.upper


def test_inaccurate_steps_leave_the_other_end_unproved() -> None:
    solve, _ = oracle(1.0, inaccurate=(0.5, 0.99))
    r = bisect_certified(solve, lower=0.0, upper=4.0, sense="min", rtol=1e-3)
    assert r.found and r.value >= 1.0
    assert r.inaccurate_steps >= 1 and not r.other_proved
    assert "NOT proved" in r.describe("γ")


def test_tighten_is_used_and_never_loosens() -> None:
    solve, _calls = oracle(2.0)
    # the "decision matrices" of a feasible step at v certify (v + 2)/2 (closer to 2)
    r = bisect_certified(solve, lower=0.0, upper=64.0, sense="min", rtol=1e-6,
                         tighten=lambda pl, v: (v + 2.0) / 2.0)
    assert r.found and 2.0 <= r.value <= 2.0 * (1 + 1e-6)
    assert all(st.certified <= st.value for st in r.steps if st.status == "feasible")
    r2 = bisect_certified(solve, lower=0.0, upper=64.0, sense="min", rtol=1e-6,
                          tighten=lambda pl, v: v * 10)  # a worse value is ignored
    assert r2.value <= 64.0 and r2.found


def test_nothing_feasible_and_budget() -> None:
    r = bisect_certified(lambda v: ("infeasible", None), lower=0.0, upper=math.inf,
                         sense="min", start=1.0, max_solves=5)
    assert not r.found and math.isnan(r.value) and r.n_solves == 5
    assert "no certified" in r.describe()
    solve, _ = oracle(0.3)
    r = bisect_certified(solve, lower=0.0, upper=1.0, sense="min", rtol=1e-12, max_solves=3)
    assert r.found and not r.converged and "not closed" in r.note.lower()


def test_bad_arguments() -> None:
    with pytest.raises(InvalidInputError, match="sense"):
        bisect_certified(lambda v: ("feasible", None), lower=0, upper=1, sense="up")
    with pytest.raises(InvalidInputError, match="lower <= upper"):
        bisect_certified(lambda v: ("feasible", None), lower=2, upper=1)
    with pytest.raises(ValueError, match="status"):
        bisect_certified(lambda v: ("ok", None), lower=0, upper=1)


def test_a_certificate_beyond_inaccurate_steps_reopens_the_bracket() -> None:
    """Maximizing s with no certified start: the expansion goes to easier (smaller) values
    through "inaccurate" steps, and a feasible step's matrices certify (``tighten``) a value
    *above* those steps (found with the default solver chain on the pendubot's saturating
    domain: the reported bracket was [0.171, −1], upper end below the certified value, and the
    search stopped as "closed"). The inaccurate steps on the easy side of the certificate are
    then known to be feasible: the working end must go back to the last non-feasible value
    above the certified one, and the bisection must go on between them."""
    def solve(v: float):
        if v in (0.5, -1.0):  # the solver's trouble, on both sides of the true optimum 0.3
            return "inaccurate", None
        return ("feasible", v) if v <= 0.3 else ("infeasible", v)

    r = bisect_certified(solve, lower=-math.inf, upper=1.0, sense="max", rtol=1e-3,
                         start=0.5, tighten=lambda pl, v: 0.171, max_solves=40)
    assert r.found and r.lower <= r.upper, r
    assert r.value >= 0.171
    # the bisection went on above the certificate and found the optimum (0.3) to rtol
    assert abs(r.value - 0.3) <= 1e-3 * 0.3 + 1e-12 and r.value <= 0.3, r
