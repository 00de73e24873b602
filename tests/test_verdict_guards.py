"""Guards of the verdict logic (issue 30, item 7): the tests that kill the mutants of
``tools/mutation.py``.

Every test states a property of a verdict, a margin, a bound or a region predicate and checks it
against an independent computation (the documented formula, sampled points, a frozen loop), so
that a single-point change of the logic that judges a certificate is noticed. All are fast
(tiny programs, at most one or two solves).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tstoolbox import (
    ConicSector,
    Disk,
    HalfPlane,
    TSModel,
    VerticalStrip,
    hinf_analysis,
    quadratic_stability,
    verify_pdc,
)
from tstoolbox.lmi.backends.base import SolveResult
from tstoolbox.lmi.blocks.combine import add_relaxed, combos_for
from tstoolbox.lmi.blocks.relaxations import NoRelaxation, Polya, TanakaWang, Tuan
from tstoolbox.lmi.engine.bisect import bisect_certified
from tstoolbox.lmi.engine.certificate import (
    DUAL_TOL,
    LMICheck,
    _backward_error,
    _psd_variables,
    check_program,
    dual_check,
    verdict,
)
from tstoolbox.lmi.engine.options import DEFAULT_MARGIN
from tstoolbox.lmi.engine.program import Aff, LMIProgram
from tstoolbox.lmi.engine.results import bracket_status, recheck
from tstoolbox.lmi.problems.verify import VerifyPDCProblem, pdc_conditions
from tstoolbox.model.regions import decay_region, stabilizing_region

RM = DEFAULT_MARGIN


# ----------------------------------------------------------------------------- helpers
def _scalar_prog(lmis):
    """Program in scalar variables: ``lmis`` is a list of (kind, const, {name: coef})."""
    prog = LMIProgram()
    names = sorted({n for _, _, c in lmis for n in c})
    var = {n: prog.symmetric(n, 1) for n in names}
    for k, (kind, const, coefs) in enumerate(lmis):
        e = Aff(np.array([[float(const)]]))
        for n, a in coefs.items():
            e = e + var[n] * a
        prog.add(f"L{k}", e, kind)
    return prog


def _y(prog, **vals):
    return prog.vector({k: np.array([[v]]) for k, v in vals.items()})


def _result(y=None, duals=None, status="optimal"):
    return SolveResult(status=status, y=y, solver="native/test", solver_time=0.0,
                       build_time=0.0, raw_status=status, duals=duals)


def _any_certificate():
    m = TSModel.from_vertices([[[-1.0]], [[-2.0]]], [[[1.0]], [[1.0]]])
    return quadratic_stability(m)


# ----------------------------------------------------------------------------- margin rule
def test_margin_rule_is_relative_and_signed():
    """``λ_max(F) ≤ −margin · λ_max(|F_0| + Σ |F_k||y_k|)``, with the absolute values of y."""
    prog = _scalar_prog([("strict", -3.0, {"x": -1.0})])  # F = −3 − x
    checks, margin = check_program(prog, _y(prog, x=-1.0), RM)  # F = −2, terms 3 + 1
    assert checks[0].max_eig == pytest.approx(-2.0)
    assert checks[0].scale == pytest.approx(4.0)
    assert margin == pytest.approx(0.5)
    assert checks[0].satisfied
    # negative, but by less than the relative margin: not satisfied
    prog = _scalar_prog([("strict", -1.0, {"x": 1.0})])  # F = x − 1
    c, m = check_program(prog, _y(prog, x=1.0 - 1e-9), RM)
    assert c[0].max_eig < 0 and not c[0].satisfied and m == pytest.approx(5e-10, rel=1e-3)
    c, _ = check_program(prog, _y(prog, x=1.0 - 1e-6), RM)
    assert c[0].satisfied


def test_nonstrict_lmi_must_hold_and_normalization_is_not_required():
    prog = _scalar_prog([("nonstrict", -1.0, {"x": 1.0})])  # x ⪯ 1
    assert not check_program(prog, _y(prog, x=1.0 + 1e-3), RM)[0][0].satisfied
    assert check_program(prog, _y(prog, x=1.0 + 1e-9), RM)[0][0].satisfied  # + margin·scale
    assert check_program(prog, _y(prog, x=0.5), RM)[0][0].satisfied
    chk = LMICheck("n", "normalization", 1, max_eig=5.0, scale=1.0, required=RM)
    assert chk.satisfied
    for kind in ("strict", "nonstrict"):
        assert not LMICheck("v", kind, 1, max_eig=1.0, scale=1.0, required=RM).satisfied


def test_verdict_needs_every_lmi_including_the_nonstrict_ones():
    # x > 0 strict holds comfortably; the performance bound x ⪯ 1 fails at x = 2
    prog = _scalar_prog([("strict", 0.0, {"x": -1.0}), ("nonstrict", -1.0, {"x": 1.0})])
    v = verdict(prog, _result(_y(prog, x=2.0)), RM)
    assert v.status != "feasible"
    v = verdict(prog, _result(_y(prog, x=0.5)), RM)
    assert v.status == "feasible"
    assert v.margin == pytest.approx(1.0)  # the achieved margin is that of the strict LMIs
    # two strict LMIs, one of which fails
    prog = _scalar_prog([("strict", 0.0, {"x": -1.0}), ("strict", -1.0, {"x": 1.0})])
    assert verdict(prog, _result(_y(prog, x=3.0)), RM).status != "feasible"
    assert verdict(prog, _result(_y(prog, x=0.5)), RM).status == "feasible"


def test_default_margin_is_seven_orders_above_rounding():
    assert DEFAULT_MARGIN == 1e-7 and DUAL_TOL == DEFAULT_MARGIN
    prog = _scalar_prog([("strict", -1.0, {"x": 1.0})])
    # relative margin 5e-9: below the default, never "feasible"
    assert verdict(prog, _result(_y(prog, x=1.0 - 1e-8)), DEFAULT_MARGIN).status != "feasible"


def test_verdict_without_values_never_trusts_the_solver_word():
    prog = _scalar_prog([("strict", 1.0, {"x": -1.0}), ("strict", -0.9, {"x": 1.0})])  # x>1, x<0.9
    v = verdict(prog, _result(None, None, status="infeasible"), RM)
    assert v.status == "inaccurate" and v.dual is None
    good = [np.eye(1), np.eye(1)]
    v = verdict(prog, _result(None, good, status="infeasible"), RM)
    assert v.status == "infeasible" and v.dual.passed
    # duals that are no certificate (a feasible system: 1 < x < 1 + 4e-5)
    prog = _scalar_prog([("strict", 1.0, {"x": -1.0}), ("strict", -(1 + 4e-5), {"x": 1.0})])
    v = verdict(prog, _result(None, good, status="infeasible"), RM)
    assert v.status == "inaccurate" and v.dual is not None and not v.dual.passed
    # values that fail, duals that fail: inaccurate, not infeasible
    v = verdict(prog, _result(_y(prog, x=5.0), good, status="infeasible"), RM)
    assert v.status == "inaccurate"


def test_equilibrated_check_is_a_sign_exact_congruence():
    """``D⁻¹ F D⁻¹`` keeps the sign of F; and its margin does not change under ``C F C``."""
    rng = np.random.default_rng(7)
    for _ in range(60):
        n = int(rng.integers(2, 5))
        Q = rng.standard_normal((n, n))
        F = Q @ Q.T * rng.choice([-1.0, 1.0]) + rng.standard_normal() * np.eye(n)
        F = 0.5 * (F + F.T)
        C = np.diag(10.0 ** rng.uniform(-4, 4, n))
        prog = LMIProgram()
        prog.add("F", Aff(F), "strict")
        prog.add("CFC", Aff(C @ F @ C), "strict")
        y = np.zeros(1)
        plain, _ = check_program(prog, y, RM)
        eq, _ = check_program(prog, y, RM, equilibrate=True)
        for p, e in zip(plain, eq, strict=True):
            assert np.sign(p.max_eig) == np.sign(e.max_eig)
        assert eq[0].relative == pytest.approx(eq[1].relative, rel=1e-6, abs=1e-12)


# ----------------------------------------------------------------------------- Farkas bound
def test_exact_farkas_certificate_passes():
    # x > 1 and x < 0.9: Z = (1, 1) gives c0 = 1 − 0.9 > 0, no residual
    prog = _scalar_prog([("strict", 1.0, {"x": -1.0}), ("strict", -0.9, {"x": 1.0})])
    d = dual_check(prog, [np.eye(1), np.eye(1)])
    assert d.passed and d.margin_bound == 0.0
    # homogeneous: x > 0 and x < 0
    prog = _scalar_prog([("strict", 0.0, {"x": -1.0}), ("strict", 0.0, {"x": 1.0})])
    d = dual_check(prog, [np.eye(1), 2 * np.eye(1)])
    assert d.passed and d.margin_bound == 0.0


@pytest.mark.parametrize("delta", [4e-5, 1e-6, 3e-7])
def test_farkas_constant_part_bounds_the_margin(delta):
    """1 < x < 1 + δ is feasible with relative margin ≈ δ/4: the dual Z = (1, 1) proves
    ``margin ≤ δ/(2 + δ)`` (c₀ = −δ, T₀ = 2 + δ), never "infeasible" at the 1e-7 tolerance."""
    prog = _scalar_prog([("strict", 1.0, {"x": -1.0}), ("strict", -(1.0 + delta), {"x": 1.0})])
    _, true_margin = check_program(prog, _y(prog, x=1.0 + delta / 2), RM)
    d = dual_check(prog, [np.eye(1), np.eye(1)])
    assert d.margin_bound == pytest.approx(delta / (2.0 + delta), rel=1e-6)
    assert d.margin_bound >= true_margin
    assert d.value == pytest.approx(-delta / (2.0 + delta), rel=1e-6)
    assert not d.passed


def test_homogeneous_bound_with_a_nonstrict_constant_is_no_certificate():
    # x > 0 (strict, homogeneous) with the performance bound x ⪯ 1: feasible
    prog = _scalar_prog([("strict", 0.0, {"x": -1.0}), ("nonstrict", -1.0, {"x": 1.0})])
    d = dual_check(prog, [np.eye(1), np.eye(1)])
    assert d is None or (not d.passed and d.margin_bound == math.inf)
    v = verdict(prog, _result(None, [np.eye(1), np.eye(1)], status="infeasible"), RM)
    assert v.status == "inaccurate"


def test_nonstrict_duals_alone_are_no_certificate():
    # x > 0 strict; x = y through two non-strict LMIs: feasible. Duals only on the latter.
    prog = _scalar_prog([("strict", 0.0, {"x": -1.0}), ("nonstrict", 0.0, {"x": 1.0, "y": -1.0}),
                         ("nonstrict", 0.0, {"x": -1.0, "y": 1.0})])
    d = dual_check(prog, [np.zeros((1, 1)), np.eye(1), np.eye(1)])
    assert d is None or not d.passed


def test_nonstrict_terms_are_not_counted_as_margin():
    """1 − x ≺ 0 (strict) with x + 100 (y1 − y2) ⪯ 501 + δ and y1 − y2 = 5 (non-strict):
    feasible with margin ≈ δ/2. The dual (1, 1, 0, 100) proves margin ≤ δ: the non-strict
    LMIs' large constant terms (501, 5) must not enter T₀."""
    delta = 1e-5
    prog = _scalar_prog([
        ("strict", 1.0, {"x": -1.0}),
        ("nonstrict", -(501.0 + delta), {"x": 1.0, "y1": 100.0, "y2": -100.0}),
        ("nonstrict", -5.0, {"y1": 1.0, "y2": -1.0}),
        ("nonstrict", 5.0, {"y1": -1.0, "y2": 1.0}),
    ])
    y = _y(prog, x=1.0 + delta, y1=5.0, y2=0.0)
    checks, true_margin = check_program(prog, y, RM)
    assert all(c.satisfied for c in checks) and true_margin > 10 * RM
    d = dual_check(prog, [np.eye(1), np.eye(1), np.zeros((1, 1)), 100 * np.eye(1)])
    assert d.margin_bound >= true_margin
    assert d.margin_bound == pytest.approx(delta, rel=1e-3)
    assert not d.passed


def _reference_bound(prog, zplus_blocks):
    """The documented ε* of `DualCheck` from dense coefficients (independent of the code)."""
    n = prog.n_vars
    strict = [lmi.kind == "strict" for lmi in prog.lmis]
    r = np.zeros(n)
    T = np.zeros(n)
    c0 = t0 = 0.0
    for lmi, Z, s in zip(prog.lmis, zplus_blocks, strict, strict=True):
        e = lmi.expr
        c0 += float(np.sum(Z * e.const))
        if s:
            t0 += float(np.sum(np.abs(Z) * np.abs(e.const)))
        for p in range(n):
            y = np.zeros(n + 1)
            y[p] = 1.0
            Fp = e.value(y) - e.const
            r[p] += float(np.sum(Z * Fp))
            if s:
                T[p] += float(np.sum(np.abs(Z) * np.abs(Fp)))

    def ratio(num, den):
        return max((0.0 if a == 0 else (math.inf if b == 0 else a / b))
                   for a, b in zip(num, den, strict=True))

    plain = ratio(np.abs(r), T)
    rf, tf = np.abs(r), T.copy()
    for off, pairs in _psd_variables(prog):
        for o, (a, b) in zip(off, pairs, strict=True):
            rf[a] += 0.5 * rf[o]
            rf[b] += 0.5 * rf[o]
            rf[o] = 0.0
            tf[o] = 0.0
    residual = min(plain, ratio(rf, tf)) if plain > 0 else plain
    e0 = max(-c0 / t0, 0.0) if t0 > 0 else (0.0 if c0 >= 0 else math.inf)
    return max(residual, e0), residual


def _svec(Zs, sizes):
    from tstoolbox.lmi.engine.certificate import svec_blocks

    return svec_blocks(Zs, sizes)


def test_backward_error_matches_the_documented_bound_with_psd_fold():
    """The bound of a given PSD candidate, including the fold ``|V_ab| ≤ (V_aa + V_bb)/2``
    of a PSD variable's off-diagonal residual into *both* diagonal entries, against a
    dense reference computation."""
    rng = np.random.default_rng(3)
    for trial in range(40):
        prog = LMIProgram()
        X = prog.symmetric("X", 2)
        Y = prog.symmetric("Y", 1)
        W = prog.symmetric("W", 1)  # (every third trial) only in the non-strict LMI
        C = np.diag(rng.uniform(0.0, 1.0, 2))
        prog.add("X > C", Aff(C) - X, "strict")  # C − X ≺ 0, C ⪰ 0: X is a PSD variable
        A = rng.standard_normal((2, 2))
        e1, e2 = np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]])
        YI = e1 @ Y @ e1.T + e2 @ Y @ e2.T
        if trial % 4 < 2:
            prog.add("strict2", A @ X + X @ A.T + YI - np.eye(2) * rng.uniform(0, 2), "strict")
            prog.add("perf", Y + W * float(trial % 3 == 0) - rng.uniform(0, 3) * np.eye(1),
                     "nonstrict")
        else:  # the strict terms do not touch X₁₂, a non-strict one does: only the fold
            # charges its residual, to X₁₁ and X₂₂ (with their very different term sizes)
            a = rng.uniform(0.1, 10.0, 2)
            if trial % 4 == 2:  # the certificate barely touches X₁₁ (or X₂₂)
                a[(trial // 4) % 2] = 1e-3
            prog.add("strict2", a[0] * (e1.T @ X @ e1) + a[1] * (e2.T @ X @ e2) + Y
                     - rng.uniform(0, 2) * np.eye(1), "strict")
            prog.add("perf", Y + e1.T @ X @ e2 - rng.uniform(0, 3) * np.eye(1), "nonstrict")
        sf = prog.standard_form()
        Zs = []
        for lmi in prog.lmis:
            Q = rng.standard_normal((lmi.size, lmi.size))
            Z = Q @ Q.T
            if lmi.size == 2 and trial % 4 == 2:
                Z = np.diag(np.diag(Z))
            elif lmi.size == 2 and trial % 2:
                Z[1, 1] *= 1e-6  # barely touched diagonal entry: the fold matters there
                Z[0, 1] = Z[1, 0] = 0.5 * math.sqrt(Z[0, 0] * Z[1, 1])
            Zs.append(Z)
        if trial % 4 == 2:  # … so the fold of the X₁₂ residual decides the bound
            small = np.ones(2)
            small[(trial // 4) % 2] = 1e-3
            Zs[0] = np.diag(small) * rng.uniform(0.5, 2.0)
        z = _svec(Zs, sf.sizes)
        Ay = sf.A[:, : sf.t_index].tocsc()
        kinds = np.array([lmi.kind for lmi in prog.lmis])
        strict = kinds == "strict"
        sizes = np.asarray(sf.sizes)
        offsets = np.concatenate([[0], np.cumsum(sizes * (sizes + 1) // 2)]).astype(int)
        block_of_row = np.repeat(np.arange(len(sizes)), np.diff(offsets))
        trace = np.array([np.trace(Z) for Z in Zs])
        chk = _backward_error(Ay, abs(Ay), sf.b, z, trace, strict, strict[block_of_row], 0.0,
                              0.0, DUAL_TOL, "test", _psd_variables(prog))
        bound, residual = _reference_bound(prog, Zs)
        assert chk.residual == pytest.approx(residual, rel=1e-9)
        assert chk.margin_bound == pytest.approx(bound, rel=1e-9)


def test_psd_fold_only_for_variables_kept_psd():
    """``−I − X ≺ 0`` does not keep X PSD (C = −I): no fold for it; ``I − X ≺ 0`` does."""
    for c, folded in ((-1.0, False), (0.0, True), (1.0, True)):
        prog = LMIProgram()
        X = prog.symmetric("X", 2)
        prog.add("X > cI", c * np.eye(2) - X, "strict")
        assert bool(_psd_variables(prog)) is folded


# ----------------------------------------------------------------------------- bisection
def _monotone(threshold, inaccurate=()):
    def solve(v):
        for a, b in inaccurate:
            if a < v < b:
                return "inaccurate", v
        return ("feasible" if v >= threshold else "infeasible"), v
    return solve


@pytest.mark.parametrize("lower", [0.0, 0.01, 1.0, -5.0])
def test_bisection_value_is_certified_and_bracket_proved(lower):
    res = bisect_certified(_monotone(2.0), lower=lower, upper=math.inf, sense="min", rtol=1e-4,
                           start=3.0)
    assert res.found and res.converged and res.other_proved
    assert res.value >= 2.0 and res.value == res.upper
    assert res.lower <= 2.0 <= res.upper and res.upper - res.lower <= 1e-4 * 2.1
    assert all(s.status == "feasible" for s in res.steps if s.value >= 2.0)


@pytest.mark.parametrize("threshold, lower, upper", [(0.02, 1e-4, 0.5), (2e3, 1.0, 1e6),
                                                     (-0.02, -0.5, -1e-4)])
def test_bisection_steps_stay_inside_the_bracket(threshold, lower, upper):
    """Geometric midpoints for ends of one sign more than a factor 4 apart, each inside."""
    res = bisect_certified(_monotone(threshold), lower=lower, upper=upper, sense="min",
                           rtol=1e-3)
    assert res.converged and res.other_proved and res.value >= threshold
    assert all(lower < s.value < upper for s in res.steps)
    assert res.n_solves <= 25


def test_bisection_max_sense_mirrors():
    res = bisect_certified(lambda a: ("feasible" if a <= 0.7 else "infeasible", a),
                           lower=-1.0, upper=math.inf, sense="max", rtol=1e-4, start=1.0)
    assert res.found and res.other_proved and res.value <= 0.7
    assert res.lower == res.value and res.lower <= 0.7 <= res.upper
    assert res.upper - res.lower <= 1e-4 * 0.8


def test_bisection_inaccurate_steps_unprove_the_other_end():
    res = bisect_certified(_monotone(2.0, inaccurate=[(1.0, 2.0)]), lower=0.0, upper=10.0,
                           sense="min", rtol=1e-3)
    assert res.found and res.value >= 2.0
    assert res.inaccurate_steps > 0 and not res.other_proved
    assert "NOT proved" in res.describe()


def test_bisection_unbounded_other_end_is_not_proved():
    res = bisect_certified(_monotone(-1e9), lower=-math.inf, upper=5.0, sense="min",
                           rtol=1e-3, max_solves=3)
    assert res.found and math.isinf(res.lower) and not res.other_proved


def test_bisection_tighten_only_to_better_values():
    res = bisect_certified(_monotone(2.0), lower=0.0, upper=10.0, sense="min", rtol=1e-3,
                           tighten=lambda pl, v: v * 1.5)  # a worse value: ignored
    assert res.found and res.value >= 2.0 and res.converged
    res = bisect_certified(_monotone(2.0), lower=0.0, upper=10.0, sense="min", rtol=1e-3,
                           tighten=lambda pl, v: max(2.0, 0.99 * v))
    assert res.value >= 2.0 and res.converged


def test_bracket_status_needs_a_passed_farkas_check():
    cert = _any_certificate()
    assert bracket_status(cert) == "feasible"
    bare = dataclasses.replace(cert, status="infeasible", dual=None)
    assert bracket_status(bare) == "inaccurate"
    prog = _scalar_prog([("strict", 1.0, {"x": -1.0}), ("strict", -(1 + 4e-5), {"x": 1.0})])
    failed = dual_check(prog, [np.eye(1), np.eye(1)])
    assert failed is not None and not failed.passed
    assert bracket_status(dataclasses.replace(cert, status="infeasible", dual=failed)) == (
        "inaccurate")
    prog = _scalar_prog([("strict", 1.0, {"x": -1.0}), ("strict", -0.9, {"x": 1.0})])
    ok = dual_check(prog, [np.eye(1), np.eye(1)])
    assert bracket_status(dataclasses.replace(cert, status="infeasible", dual=ok)) == (
        "infeasible")
    assert bracket_status(dataclasses.replace(cert, status="inaccurate")) == "inaccurate"


# ----------------------------------------------------------------------------- implied pairs
def test_combos_for_implied_pairs_by_exact_equality():
    tw = TanakaWang()
    B = np.array([[[1.0]], [[1.0 + 1e-15]]])
    combos, cond = combos_for(tw, 2, [B])
    assert cond == "tanaka-wang" and len(combos) == 3  # the pair (0,1)+(1,0) is kept
    combos, cond = combos_for(tw, 2, [np.array([[[1.0]], [[1.0]]])])
    assert cond == "diagonal" and len(combos) == 2


def test_combos_for_compares_every_cross_stack():
    tw = TanakaWang()
    B = np.ones((2, 1, 1))
    Dzu = np.array([[[0.5]], [[0.5 + 1e-12]]])
    combos, cond = combos_for(tw, 2, [B, Dzu])
    assert cond == "tanaka-wang" and len(combos) == 3
    combos, cond = combos_for(tw, 2, [Dzu, B])
    assert cond == "tanaka-wang" and len(combos) == 3


def test_combos_for_drops_only_the_implied_pairs():
    tw = TanakaWang()
    B = np.array([[[1.0]], [[1.0]], [[2.0]]])  # 0 and 1 agree, 2 differs
    combos, cond = combos_for(tw, 3, [B])
    labels = {c.label for c in combos}
    assert cond == "tanaka-wang"
    assert labels == {"(0,0)", "(1,1)", "(2,2)", "(0,2)+(2,0)", "(1,2)+(2,1)"}


def _pair_model(b2: float = 1.0 + 1e-4):
    """ẋ = a_i x + b_i u with b = (1, 1 + 1e-4), K = (1, 0): both vertex loops are −1e-5,
    the pair term (B_1 − B_2)(K_1 − K_2) = −1e-4, and at h = (½, ½) the loop is +1.5e-5.
    (``b2 = 1``: the same vertex loops with a common B, where the diagonal conditions are
    exact — what dropping the pair would certify.)"""
    d = 1e-5
    m = TSModel.from_vertices([[[-d - 1.0]], [[-d]]], [[[1.0]], [[b2]]])
    K = np.array([[[1.0]], [[0.0]]])
    h = 0.5
    Ah = h * (m.A[0] + m.A[1]) + (h * (m.B[0] + m.B[1])) @ (h * (K[0] + K[1]))
    assert bool(Ah[0, 0] > 0) is (b2 != 1.0)  # the frozen loop at the mid membership
    return m, K


def test_verify_pdc_keeps_a_pair_that_differs_by_a_small_relative_amount():
    m, K = _pair_model()
    _, combos, _, n_implied = pdc_conditions(m, K, TanakaWang())
    assert n_implied == 0 and len(combos) == 3
    assert verify_pdc(m, K).status != "feasible"
    assert verify_pdc(*_pair_model(1.0)).status == "feasible"  # the diagonal ones hold


def test_hinf_analysis_keeps_a_pair_that_differs_by_a_small_relative_amount():
    m, K = _pair_model()
    res = hinf_analysis(m, K, Bw=[[1.0]], Cz=[[1e-5]], gamma=2.0)
    assert res.status != "feasible" and not np.isfinite(res.gamma)
    # the diagonal conditions alone would certify γ = 2 (the vertex loops' norm is 1)
    ok = hinf_analysis(*_pair_model(1.0), Bw=[[1.0]], Cz=[[1e-5]], gamma=2.0)
    assert ok.status == "feasible" and ok.conditions == "diagonal"


@pytest.mark.parametrize("s", [1e-13, 1e-6, 1.0, 1e6, 1e13])
def test_implied_pairs_do_not_depend_on_input_units(s):
    """``B × s``, ``K / s`` is the same closed loop: the pair that makes it unstable at
    h = (½, ½) must be imposed at every s (issue 30, item 1: an absolute tolerance in
    hinf_analysis dropped it at B ~ 1e-13). Fails until the shared exact rule is merged."""
    m0, K0 = _pair_model()
    m = TSModel.from_vertices(m0.A, m0.B * s)
    K = K0 / s
    assert verify_pdc(m, K).status != "feasible"
    res = hinf_analysis(m, K, Bw=[[1.0]], Cz=[[1e-5]], gamma=2.0)
    assert res.conditions != "diagonal" and res.status != "feasible"


def test_hinf_analysis_pairs_follow_dzu_with_a_common_b():
    """B = 0 (common), Dzu = (1, −1), K = (1, −1), Cz = −1: z = (−1 + (h₁ − h₂)²) x with
    ẋ = −x + w: the L2 gain is 1 at h = (½, ½) but 0 at both vertices. Only the pair
    condition sees that; a certificate of γ = 0.5 would be false."""
    m = TSModel.from_vertices([[[-1.0]], [[-1.0]]], [[[0.0]], [[0.0]]])
    res = hinf_analysis(m, [[[1.0]], [[-1.0]]], Bw=[[1.0]], Cz=[[-1.0]],
                        Dzu=[[[1.0]], [[-1.0]]], gamma=0.5)
    assert res.status != "feasible"
    assert res.frozen_norms.max() == pytest.approx(1.0, rel=1e-4)


def test_hinf_lower_bracket_end_is_below_the_true_norm():
    # one vertex, 1/(s + 1): H∞ norm exactly 1
    m = TSModel.from_vertices([[[-1.0]]], [[[1.0]]])
    res = hinf_analysis(m, [[[0.0]]], Bw=[[1.0]], Cz=[[1.0]])
    assert res.status == "feasible" and res.lower_proved
    assert res.gamma_lower <= 1.0 <= res.gamma <= 1.0 + 2e-3


# ----------------------------------------------------------------------------- combinations
def test_add_relaxed_builds_the_weighted_sums():
    """Each LMI is ``Σ_(i,j,w) w Υ_ij`` with the relaxation's weights (Tuan: 2/(r−1))."""
    rng = np.random.default_rng(1)
    r = 3
    U = {(i, j): rng.standard_normal((2, 2)) for i in range(r) for j in range(r)}
    U = {k: v + v.T for k, v in U.items()}
    for relax in (Tuan(), Polya(2), TanakaWang(), NoRelaxation()):
        prog = LMIProgram()
        X = prog.symmetric("X", 2)
        combos = relax.combinations(r)
        add_relaxed(prog, "T", combos, lambda i, j, X=X: X * 0.0 + U[(i, j)], "test")
        assert len(prog.lmis) == len(combos)
        y = np.zeros(prog.n_vars + 1)
        for lmi, c in zip(prog.lmis, combos, strict=True):
            want = sum(w * U[(i, j)] for i, j, w in c.weights)
            np.testing.assert_allclose(lmi.expr.value(y), want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("relax", [TanakaWang(), Tuan(), NoRelaxation(), Polya(2)])
def test_region_lmis_of_verify_pdc_are_the_weighted_sums(relax):
    """The built region LMIs equal ``Σ w (W-weighted L⊗X + M⊗G_ij X + Mᵀ⊗(G_ij X)ᵀ)``."""
    rng = np.random.default_rng(5)
    r, n = 3, 2
    A = 0.3 * rng.standard_normal((r, n, n))
    B = rng.standard_normal((r, n, 1))
    K = 0.2 * rng.standard_normal((r, 1, n))
    m = TSModel.from_vertices(A, B, dt=0.1)
    region = Disk(0.1, 0.8)
    prob = VerifyPDCProblem(m, K, region, relax)
    prog = LMIProgram()
    prob.build(prog, prob.data())
    L, M = region.characteristic_matrices()
    Q = rng.standard_normal((n, n))
    Xv = Q @ Q.T + np.eye(n)
    y = prog.vector({"X": Xv})
    by_label = {lmi.name: lmi for lmi in prog.lmis}
    for c in prob.combos:
        want = np.zeros((2 * n, 2 * n))
        for i, j, w in c.weights:
            GX = (A[i] + B[i] @ K[j]) @ Xv
            want += w * (np.kron(L, Xv) + np.kron(M, GX) + np.kron(M.T, GX.T))
        name = f"region {region!r} {c.label}"
        assert name in by_label
        np.testing.assert_allclose(by_label[name].expr.value(y), want, rtol=1e-10, atol=1e-12)


def _relaxation_sound(relax, r, rng, n_draws=4000):
    """Scalar Υ_ij with Υ_ii = −1 and random cross terms: whenever every combination of
    ``relax`` is < 0, ``Σ h_i h_j Υ_ij < 0`` at sampled memberships h."""
    U = rng.uniform(-4.0, 4.0, size=(n_draws, r, r))
    idx = np.arange(r)
    U[:, idx, idx] = -1.0
    ok = np.ones(n_draws, dtype=bool)
    for c in relax.combinations(r):
        s = sum(w * U[:, i, j] for i, j, w in c.weights)
        ok &= s < 0
    H = rng.dirichlet(np.ones(r), size=400)
    H = np.concatenate([H, np.full((1, r), 1.0 / r), np.eye(r),
                        0.5 * (np.eye(r)[:, None] + np.eye(r)[None, :]).reshape(-1, r)])
    vals = np.einsum("hi,dij,hj->dh", H, U[ok], H)
    return int(ok.sum()), float(vals.max(initial=-np.inf))


@pytest.mark.parametrize("relax", [TanakaWang(), Tuan(), Polya(1), Polya(2), NoRelaxation()])
@pytest.mark.parametrize("r", [2, 3])
def test_relaxation_conditions_are_sufficient_on_sampled_memberships(relax, r):
    n_ok, worst = _relaxation_sound(relax, r, np.random.default_rng(11 + r))
    assert n_ok > 10  # the conditions do hold for some draws
    assert worst < 0.0


def test_relaxation_combination_sets():
    """The combination sets and weights (Tuan: 2/(r − 1), i.e. 1 for r = 3 and 2 for r = 2)."""
    assert len(NoRelaxation().combinations(3)) == 9
    assert {c.label for c in TanakaWang().combinations(3, lambda i, j: (i, j) == (0, 1))} == {
        "(0,0)", "(1,1)", "(2,2)", "(0,2)+(2,0)", "(1,2)+(2,1)"}
    tuan = Tuan().combinations(3, lambda i, j: (i, j) == (0, 1))
    assert len(tuan) == 3 + 4
    assert all(math.isclose(w, 1.0) for c in tuan[3:] for i, j, w in c.weights if i != j)
    assert all(math.isclose(w, 1.0) for c in tuan[3:] for i, j, w in c.weights if i == j)
    assert len(Tuan().combinations(2)) == 4
    assert [c.total for c in Tuan().combinations(2)] == [1.0, 1.0, 4.0, 4.0]


@pytest.mark.parametrize("d", [0, 1, 2, 3])
@pytest.mark.parametrize("r", [2, 3])
def test_polya_combinations_are_the_coefficients_of_the_polynomial(d, r):
    """``(Σ_k h_k)^d Σ_ij h_i h_j Υ_ij = Σ_α (Σ_(i,j,w) w Υ_ij) h^α`` for any h ≥ 0 (not
    normalized) and Υ: the combinations of degree d are exactly its coefficients."""
    rng = np.random.default_rng(10 * d + r)
    combos = Polya(d).combinations(r)
    alphas = [[int(ch) for ch in c.label[2:]] for c in combos]
    assert len(combos) == math.comb(r + d + 1, d + 2) == len({tuple(a) for a in alphas})
    for _ in range(20):
        U = rng.standard_normal((r, r))
        h = rng.uniform(0.0, 2.0, r)
        lhs = h.sum() ** d * (h @ U @ h)
        rhs = sum(sum(w * U[i, j] for i, j, w in c.weights) * np.prod(h ** np.array(a))
                  for c, a in zip(combos, alphas, strict=True))
        assert rhs == pytest.approx(lhs, rel=1e-10, abs=1e-12)


# ----------------------------------------------------------------------------- re-checks
def test_recheck_refuses_when_any_lmi_fails():
    cert = _any_certificate()
    prog = _scalar_prog([("strict", 0.0, {"x": -1.0}), ("strict", -1.0, {"x": 1.0})])
    vals = {"x": np.array([[0.5]])}
    ok = recheck(cert, prog, vals, RM, "ok")
    assert ok is not None and ok.margin > 0 and len(ok.original_lmis) == 2
    assert recheck(cert, prog, {"x": np.array([[3.0]])}, RM, "bad") is None
    assert recheck(cert, prog, {"x": np.array([[3.0]])}, RM, "bad", original=False) is None


def test_recheck_also_judges_the_original_coordinates():
    """``solved`` (the problem as solved) passing is not enough: the original one must too."""
    cert = _any_certificate()
    good = _scalar_prog([("strict", 0.0, {"x": -1.0})])
    bad = _scalar_prog([("strict", 0.0, {"x": -1.0}), ("strict", -1.0, {"x": 1.0})])
    v = {"x": np.array([[3.0]])}
    assert recheck(cert, bad, v, RM, "d", solved=(good, v)) is None
    out = recheck(cert, good, v, RM, "d", solved=(good, v))
    assert out is not None and out.description == "d"


# ----------------------------------------------------------------------------- final check
def _badly_scaled(seed: int, r: int = 2, n: int = 3) -> TSModel:
    rng = np.random.default_rng(seed)
    A0 = 0.1 * (rng.normal(size=(n, n)) + 0.05 * rng.normal(size=(r, n, n))) + 0.5 * np.eye(n)
    B0 = 0.1 * (rng.normal(size=(n, 1)) + 0.05 * rng.normal(size=(r, n, 1)))
    S = np.diag(np.logspace(-2, 2, n))
    return TSModel.from_vertices(S @ A0 @ np.linalg.inv(S), S @ B0, dt=0.1)


def test_final_check_catches_a_wrong_back_transform(monkeypatch):
    from tstoolbox.lmi.engine.scaling import StateScaling

    right = StateScaling.invert

    def wrong(self, values, prog):
        out = right(self, values, prog)
        out["X"] = 2.0 * np.asarray(values["X"])  # some LMIs still pass, others must fail
        return out

    m = _badly_scaled(3)
    region = Disk(0.0, 1.0)
    base = quadratic_stability(m, region)
    assert base.status == "feasible" and "scaled states" in base.description
    monkeypatch.setattr(StateScaling, "invert", wrong)
    c = quadratic_stability(m, region)
    assert "scaled states" in c.description
    assert c.status != "feasible" and c.P is None
    assert not all(x.satisfied for x in c.original_lmis)


def test_not_feasible_certificate_carries_no_lyapunov_matrix():
    m = TSModel.from_vertices([[[1.1]], [[1.2]]], [[[0.0]], [[0.0]]], dt=0.1)
    c = quadratic_stability(m)
    assert c.status != "feasible" and c.P is None and c.X is not None


# ----------------------------------------------------------------------------- regions
def _disk_points(rng, n=3000, span=3.0):
    return rng.uniform(-span, span, n) + 1j * rng.uniform(-span, span, n)


def _regions(rng, k=40):
    out = []
    for _ in range(k):
        c, rho = rng.uniform(-1.5, 1.5), rng.uniform(0.05, 1.5)
        a, b = np.sort(rng.uniform(-2, 2, 2))
        out += [Disk(c, rho), HalfPlane(rng.uniform(-1, 1)), VerticalStrip(a, b + 1e-3),
                ConicSector(rng.uniform(0.05, 1.5))]
    return out


def _member(reg, z):
    """The set definitions, independent of the (L, M) matrices."""
    if isinstance(reg, Disk):
        return np.abs(z - reg.center) < reg.radius
    if isinstance(reg, HalfPlane):
        return z.real < -reg.alpha
    if isinstance(reg, VerticalStrip):
        return (reg.lo < z.real) & (z.real < reg.hi)
    if isinstance(reg, ConicSector):
        return np.abs(z.imag) < math.tan(reg.theta) * (-z.real)
    raise TypeError(reg)


def _inside_points(reg, rng, n=400):
    z = _disk_points(rng, 20000, 4.0)
    z = z[_member(reg, z)]
    return z[:n]


def test_region_membership_matches_the_set_definition():
    rng = np.random.default_rng(21)
    for reg in _regions(rng):
        z = _disk_points(rng, 600)
        inside = _member(reg, z)
        got = reg.distance(z) < 0  # what `contains` decides, vectorized …
        assert [reg.contains([p]) for p in z[:25]] == list(got[:25])  # … checked on a few
        # away from the boundary (rounding), the LMI region is exactly the set
        far = np.abs(reg.distance(z)) > 1e-9
        np.testing.assert_array_equal(got[far], inside[far])
    assert not Disk(0.0, 1.0).contains([1.0])  # open: the boundary is outside
    assert not HalfPlane(0.0).contains([0.0])
    assert not VerticalStrip(-1.0, 1.0).contains([1.0 + 2j])


def test_region_includes_is_sound_on_sampled_points():
    rng = np.random.default_rng(22)
    regs = _regions(rng, 25)
    n_true = 0
    for a in regs:
        for b in regs:
            if a.includes(b):
                n_true += 1
                pts = _inside_points(b, rng, 200)
                assert np.all(_member(a, pts)), (a, b)
    assert n_true > 50
    assert Disk(0, 1).includes(Disk(0.2, 0.5)) and Disk(0, 1).includes(Disk(-0.2, 0.5))
    assert VerticalStrip(-3, -1).includes(VerticalStrip(-2, -1.5))
    assert not VerticalStrip(-3, -1).includes(VerticalStrip(-4, -1.5))
    assert not VerticalStrip(-3, -1).includes(VerticalStrip(-2, 0.0))
    assert VerticalStrip(-3, -1).includes(Disk(-2, 0.5))
    assert not VerticalStrip(-3, -1).includes(Disk(-2, 1.5))
    assert not VerticalStrip(-3, -1).includes(Disk(-1.2, 0.5))
    assert HalfPlane(1.0).includes(HalfPlane(2.0)) and not HalfPlane(2.0).includes(HalfPlane(1.0))
    assert HalfPlane(1.0).includes(VerticalStrip(-3, -1.5))
    assert not HalfPlane(1.0).includes(VerticalStrip(-3, -0.5))
    assert HalfPlane(1.0).includes(Disk(-2, 0.5)) and not HalfPlane(1.0).includes(Disk(-2, 1.5))
    assert ConicSector(1.0).includes(ConicSector(0.5))
    assert not ConicSector(0.5).includes(ConicSector(1.0))


def test_within_stability_region_is_sound_on_sampled_points():
    rng = np.random.default_rng(23)
    n_true = {True: 0, False: 0}
    small = [Disk(rng.uniform(-0.9, 0.9), rng.uniform(0.02, 0.9)) for _ in range(60)]
    for reg in _regions(rng, 40) + small:
        for discrete in (True, False):
            if reg.within_stability_region(discrete):
                n_true[discrete] += 1
                pts = _inside_points(reg, rng, 300)
                stable = np.abs(pts) < 1 if discrete else pts.real < 0
                assert np.all(stable), (reg, discrete)
    assert n_true[True] > 3 and n_true[False] > 20
    assert Disk(0.0, 0.5).within_stability_region(True)
    assert Disk(-0.4, 0.5).within_stability_region(True)
    assert not Disk(-0.5, 0.8).within_stability_region(True)  # reaches −1.3
    assert Disk(-3.0, 2.0).within_stability_region(False)
    assert not Disk(-0.3, 0.5).within_stability_region(False)
    assert HalfPlane(0.0).within_stability_region(False)
    assert not HalfPlane(-0.1).within_stability_region(False)
    assert VerticalStrip(-3.0, -1.0).within_stability_region(False)
    assert not VerticalStrip(-3.0, 1.0).within_stability_region(False)
    assert ConicSector(0.5).within_stability_region(False)


def test_intersection_is_the_intersection_on_sampled_points():
    rng = np.random.default_rng(24)
    regs = _regions(rng, 12)
    for _ in range(60):
        a, b = (regs[k] for k in rng.choice(len(regs), 2, replace=False))
        inter = a & b
        z = _disk_points(rng, 300)
        want = _member(a, z) & _member(b, z)
        far = (np.abs(a.distance(z)) > 1e-9) & (np.abs(b.distance(z)) > 1e-9)
        got = inter.distance(z[far]) < 0
        assert [inter.contains([p]) for p in z[far][:10]] == list(got[:10])
        np.testing.assert_array_equal(got, want[far])
    nested = HalfPlane(0.0) & HalfPlane(0.5)
    assert nested == HalfPlane(0.5) and not nested.contains([-0.2])


def test_stabilizing_and_decay_regions_stay_in_the_stability_region():
    rng = np.random.default_rng(25)
    for reg, discrete in ((VerticalStrip(-3.0, 1.0), False), (Disk(0.0, 1.2), True),
                          (Disk(-0.5, 0.8), True), (HalfPlane(-0.5), False)):
        out, note = stabilizing_region(reg, discrete)
        assert note
        pts = _disk_points(rng, 4000)
        ins = out.distance(pts) < 0
        stable = np.abs(pts) < 1 if discrete else pts.real < 0
        assert np.all(stable[ins])
    assert (VerticalStrip(-3.0, 1.0) & HalfPlane(0.0)).within_stability_region(False)
    assert (Disk(0.0, 1.2) & Disk(0.0, 0.9)).within_stability_region(True)
    inside = Disk(0.0, 0.5)
    assert stabilizing_region(inside, True) == (inside, "")
    d = decay_region(0.5, 0.1)
    assert isinstance(d, Disk) and d.radius == pytest.approx(math.exp(-0.05)) and d.center == 0
    assert decay_region(0.5, None) == HalfPlane(0.5)


def test_liu_zhang_lmis_are_the_slack_conditions():
    """``Υ_ii − X_ii``, ``Υ_ij + Υ_ji − X_ij − X_ijᵀ`` and ``𝕏 = [X_ij]`` at random values."""
    from tstoolbox.lmi.blocks.relaxations import LiuZhang

    rng = np.random.default_rng(2)
    r, s_ = 3, 2
    U = {(i, j): rng.standard_normal((s_, s_)) for i in range(r) for j in range(r)}
    lz = LiuZhang()
    combos = lz.combinations(r)
    prog = LMIProgram()
    terms = [(c, Aff(sum(w * U[(i, j)] for i, j, w in c.weights))) for c in combos]
    lz.add_lmis(prog, terms, tag="t")
    y = np.concatenate([rng.standard_normal(prog.n_vars), [0.0]])
    vals = prog.values(y)
    Xs = {}
    for i in range(r):
        Xs[i, i] = vals[f"LZ[t] X{i},{i}"]
    for i in range(r):
        for j in range(i + 1, r):
            Xs[i, j] = vals[f"LZ[t] X{i},{j}"]
            Xs[j, i] = Xs[i, j].T
    got = {lmi.name: lmi.expr.value(y) for lmi in prog.lmis}
    sym = lambda M: 0.5 * (M + M.T)  # noqa: E731
    for i in range(r):
        np.testing.assert_allclose(got[f"t LZ ({i},{i})"], sym(U[i, i] - Xs[i, i]), atol=1e-12)
        for j in range(i + 1, r):
            want = sym(U[i, j] + U[j, i] - Xs[i, j] - Xs[j, i])
            np.testing.assert_allclose(got[f"t LZ ({i},{j})+({j},{i})"], want, atol=1e-12)
    big = np.block([[Xs[i, j] for j in range(r)] for i in range(r)])
    np.testing.assert_allclose(got["t LZ 𝕏"], sym(big), atol=1e-12)


def test_hinf_bisection_does_not_trust_a_bare_infeasible(monkeypatch):
    """Steps whose certificate says "infeasible" without a passed Farkas check must leave
    the lower end of the γ bracket unproved (every step goes through the one solve of
    ``tstoolbox.lmi.engine.optimize``; mutant ``optimize-bare-status``)."""
    import tstoolbox.lmi.engine.optimize as opt_mod

    real = opt_mod.solve_problem

    def fake(problem, opts, t_start=None):
        sol = real(problem, opts, t_start=t_start)
        if problem.gamma < 1.2:  # a bare "infeasible" claim (no duals), here even false
            cert = dataclasses.replace(sol.certificate, status="infeasible", dual=None)
            sol = dataclasses.replace(sol, certificate=cert)
        return sol

    monkeypatch.setattr(opt_mod, "solve_problem", fake)
    m = TSModel.from_vertices([[[-1.0]]], [[[1.0]]])
    res = hinf_analysis(m, [[[0.0]]], Bw=[[1.0]], Cz=[[1.0]],
                        gamma_rtol=1e-2)
    assert res.status == "feasible" and res.gamma >= 1.0
    assert any(s.value < 1.2 for s in res.bracket.steps)
    assert res.gamma_lower > 1.0  # the lower end moved on the claims …
    assert not res.lower_proved and res.bracket.inaccurate_steps > 0  # … but is not proved
    # the proof stays at the frozen norm ‖1/(s + 1)‖∞ = 1: no less (the frozen norms bound γ
    # from below, mutant ``hinf-frozen-bound-dropped``), no more (the claims prove nothing)
    assert 1.0 - 1e-4 <= res.bracket.proved_bound <= 1.0 + 1e-9
    assert not res.bracket.converged


def test_solved_program_maps_the_values_into_the_solve_coordinates():
    """The problem rebuilt in the coordinates of a scaled solve, at the mapped values, gives
    the certificate's own checks (the plain check of a re-check is the solve's)."""
    from tstoolbox import SolveOptions
    from tstoolbox.lmi.engine.pipeline import solve_problem
    from tstoolbox.lmi.engine.results import solved_program
    from tstoolbox.lmi.problems.stability import QuadraticStabilityProblem

    m = _badly_scaled(3)
    prob = QuadraticStabilityProblem(m, Disk(0.0, 1.0))
    sol = solve_problem(prob, SolveOptions())
    assert sol.status == "feasible" and sol.scaling is not None
    ps, pv = solved_program(prob, sol.scaling, dict(sol.values))
    checks, margin = check_program(ps, ps.vector(pv), RM)
    assert margin == pytest.approx(sol.certificate.margin, rel=1e-5)
    for a, b in zip(checks, sol.certificate.lmis, strict=True):
        assert a.max_eig == pytest.approx(b.max_eig, rel=1e-5, abs=1e-12 * b.scale)


def test_final_check_refuses_non_finite_values(monkeypatch):
    from tstoolbox.lmi.engine.scaling import StateScaling

    right = StateScaling.invert

    def nan_x(self, values, prog):
        out = right(self, values, prog)
        out["X"] = np.full_like(np.asarray(values["X"]), np.nan)
        return out

    m = _badly_scaled(3)
    monkeypatch.setattr(StateScaling, "invert", nan_x)
    c = quadratic_stability(m, Disk(0.0, 1.0))
    assert c.status != "feasible" and c.P is None


def test_strict_duals_alone_make_a_certificate():
    """x > 1 and x < 0.9 are infeasible whatever the non-strict x ⪯ 5 adds: with junk on
    the non-strict dual, the strict LMIs' duals alone are tried and prove it."""
    prog = _scalar_prog([("strict", 1.0, {"x": -1.0}), ("strict", -0.9, {"x": 1.0}),
                         ("nonstrict", -5.0, {"x": 1.0})])
    d = dual_check(prog, [np.eye(1), np.eye(1), 1e3 * np.eye(1)])
    assert d is not None and d.passed


def test_decay_bisection_does_not_trust_a_bare_infeasible(monkeypatch):
    """max_decay_rate with given gains: a bare "infeasible" (no passed Farkas check) may move
    the upper end of the bracket, never prove it (mutant ``optimize-bare-status``)."""
    import tstoolbox.lmi.engine.optimize as opt_mod
    from tstoolbox import max_decay_rate

    real = opt_mod.solve_problem

    def fake(problem, opts, t_start=None):
        sol = real(problem, opts, t_start=t_start)
        if problem.region.alpha > 0.5:  # HalfPlane(α): a bare claim, here even false (α* = 1)
            cert = dataclasses.replace(sol.certificate, status="infeasible", dual=None)
            sol = dataclasses.replace(sol, certificate=cert)
        return sol

    m = TSModel.from_vertices([[[-1.0]], [[-2.0]]], [[[1.0]], [[1.0]]])
    K = np.zeros((2, 1, 1))
    honest = max_decay_rate(m, K=K, rtol=1e-2)
    assert honest.other_proved and honest.decay_rate == pytest.approx(1.0, rel=2e-2)
    monkeypatch.setattr(opt_mod, "solve_problem", fake)
    # no tightening (it would jump to the exact rate of the first matrices): plain bisection
    monkeypatch.setattr(opt_mod, "_tightened", lambda *a, **k: None)
    res = max_decay_rate(m, K=K, rtol=1e-2)
    assert any(s.status == "inaccurate" for s in res.bracket.steps)
    assert res.decay_rate <= 0.5 + 1e-9
    assert not res.other_proved
    assert res.bracket.proved_bound >= 1.0 - 1e-9  # nothing below the frozen bound is proved
    assert not res.bracket.converged
