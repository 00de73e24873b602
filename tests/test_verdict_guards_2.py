"""Guards of the verdict logic added by issue 30 (second part of ``test_verdict_guards.py``).

Each test is a behaviour test aimed at one mutant class of ``tools/mutation.py`` that the rest
of the suite does not notice; the mutants are named in each docstring.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np
import pytest

from tstoolbox import (
    Disk,
    Premise,
    TSModel,
    domain_of_attraction,
    domain_synthesis,
    from_sympy,
    hinf_synthesis,
    quadratic_stability,
)
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.blocks.bounds import default_bound
from tstoolbox.lmi.blocks.combine import identical_B, implied_pairs
from tstoolbox.model.regions import decay_rate_of

A_OBS = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]


def test_domain_bisection_does_not_trust_a_bare_infeasible(monkeypatch):
    """domain_synthesis maximises the scale s: a bare "infeasible" (no passed Farkas check)
    may move the upper end of the s bracket, never prove it (mutant
    ``optimize-bare-status``)."""
    import tstoolbox.lmi.engine.optimize as opt_mod

    m = TSModel.from_vertices(A_OBS, [[[0.0], [1.0]], [[0.0], [1.5]]],
                              validity=[(-1.0, 1.0), (-2.0, 2.0)])
    honest = domain_synthesis(m, rtol=1e-2, max_solves=12)
    assert honest.status == "feasible"
    cut = 0.5 * honest.scale
    real = opt_mod.solve_problem

    def fake(problem, opts, t_start=None):
        sol = real(problem, opts, t_start=t_start)
        if problem.s > cut:  # a bare claim, here even false (s = honest.scale is certified)
            cert = dataclasses.replace(sol.certificate, status="infeasible", dual=None)
            sol = dataclasses.replace(sol, certificate=cert)
        return sol

    monkeypatch.setattr(opt_mod, "solve_problem", fake)
    monkeypatch.setattr(opt_mod, "_tightened", lambda *a, **k: None)  # no tightening jump
    res = domain_synthesis(m, rtol=1e-2, max_solves=12)
    assert any(s.status == "inaccurate" for s in res.bracket.steps)
    assert res.scale <= cut * (1 + 1e-9)
    assert not res.bracket.other_proved
    assert res.bracket.proved_bound >= honest.scale * (1 - 1e-9)  # nothing proved below it
    assert not res.bracket.converged


# ----------------------------------------------------------------------------- user bounds
def test_hinf_user_m_bound_is_checked_and_named():
    """A given ``m_bound`` is part of the H∞ problem as stated: a non-strict LMI that the
    verdict judges with the margin rule and an "infeasible" would name; the default bound is
    a normalization (mutant ``hinf-user-bound-as-normalization``: the user's bound would no
    longer be judged). The BRL is homogeneous in (X, M, τ), so |M_j| ≤ 1e-6 costs nothing."""
    m = TSModel.from_vertices([[[1.0]], [[1.5]]], [[[1.0]], [[1.2]]])
    res = hinf_synthesis(m, Bw=[[1.0]], Cz=[[1.0]], gamma=10.0, m_bound=1e-6)
    c = res.certificate
    bounds = {x.name: x for x in c.lmis if x.name.startswith("M bound")}
    assert set(bounds) == {"M bound M0", "M bound M1"}
    assert all(x.kind == "nonstrict" and x.satisfied for x in bounds.values())
    assert c.status == "feasible", c.summary()
    d = hinf_synthesis(m, Bw=[[1.0]], Cz=[[1.0]], gamma=10.0)
    assert d.status == "feasible"
    assert {x.kind for x in d.certificate.lmis if x.name.startswith("M bound")} == {
        "normalization"}


def test_default_bound_is_the_same_constraint_in_every_input_unit():
    """``default_bound`` states ``‖diag(w) M‖ ≤ b̄`` in canonical input units: with the input
    in units 10⁻ᵏ (B × 10ᵏ, so M × 10⁻ᵏ) the bound on the original M is 10⁻ᵏ times the bound
    at k = 0 (mutant ``bounds-canonical-weight-inverted``)."""
    A = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
    B0 = np.array([[[0.0], [1.0]], [[0.0], [1.5]]])
    ref = None
    for k in (0, 6, 12, -9):
        b, w = default_bound(TSModel.from_vertices(A, B0 * 10.0**k), None, "m_bound")
        on_m = b / float(w[0])  # ‖w M‖ ≤ b  ⇔  ‖M‖ ≤ b / w (one input)
        if ref is None:
            ref = on_m
        assert on_m == pytest.approx(ref * 10.0**-k, rel=1e-12), k


# ----------------------------------------------------------------------------- premise bounds
def test_premise_bounds_are_checked_exactly_and_to_a_relative_1e9():
    """``check_premise_bounds``: an affine sympy premise is decided by LP on both ends
    (mutant ``val-lp-range-or``), a premise whose enclosure does not prove its bounds is
    refused even when no sampled point is out of bounds (``val-unproven-accepted``), and the
    tolerance is 1e-9 of the premise's width (``val-premise-tol-x1e6``)."""
    sp = pytest.importorskip("sympy")
    x1, x2, u = sp.symbols("x1 x2 u")
    lin = from_sympy([x2, x1 * x2 + u], [x1, x2], [u], box={x1: (-1.0, 1.0), x2: (-2.0, 2.0)})
    assert [p.name for p in lin.premises] == ["x2"]
    lin.replace(validity=[(-1.0, 1.0), (-2.0, 1.5)])
    with pytest.raises(InvalidInputError, match="premise 'x2'"):
        lin.replace(validity=[(-1.0, 1.0), (-1.0, 2.5)])  # the lower end inside, not the upper
    sc = from_sympy([x2, x1 * sp.sin(x2) * sp.cos(x2) + u], [x1, x2], [u],
                    box={x1: (-1.0, 1.0), x2: (-1.0, 1.0)})
    (p,) = sc.premises
    assert p.hi > 0.5  # sin·cos ≤ 1/2: no point is out of bounds on x2 ∈ [−1, 1.05] ...
    with pytest.raises(InvalidInputError, match="not proven"):  # ... but it is not proven
        sc.replace(validity=[(-1.0, 1.0), (-1.0, 1.05)])
    z = Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    A = np.array([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [1.0, -1.0]]])
    Bv = np.array([[[0.0], [1.0]], [[0.0], [1.0]]])
    TSModel(A, Bv, premises=[z], validity=[(-1.0 - 1e-12, 1.0 + 1e-12), (-1.0, 1.0)])
    with pytest.raises(InvalidInputError, match="leaves the bounds of premise 'x1'"):
        TSModel(A, Bv, premises=[z], validity=[(-1.0 - 1e-6, 1.0), (-1.0, 1.0)])


# ----------------------------------------------------------------------------- implied pairs
def _float_val(S: np.ndarray, K: np.ndarray) -> float:
    """``(S_0 − S_1)(K_0 − K_1)`` in floats, computed as ``implied_pairs`` computes it."""
    DS, DK = S[:, None] - S[None, :], K[:, None] - K[None, :]
    return float(np.einsum("ijpm,ijmn->ijpn", DS, DK)[0, 1, 0, 0])


def test_implied_pairs_decide_float_cancellation_exactly():
    """Where float rounding misleads, the rule is exact. ``Σ (K_0 − K_1)`` of
    ``(−2⁵³, 1, −1, −½, 2⁵³, ½)`` (and its orderings) is exactly 0, while the float sum may be
    1: the pair is implied (mutant ``comb-product-sure-bound-zero`` calls any nonzero float
    "surely nonzero"); ``1 + 2⁻⁶⁰ − 1`` is ``2⁻⁶⁰ ≠ 0`` although the float sum is 0: the pair
    is not implied (``comb-product-float-only``)."""
    big, t = 2.0**53, 2.0**-60
    base = [-big, 1.0, -1.0, -0.5, big, 0.5]
    rng = np.random.default_rng(7)
    cases = [(base, True), ([1.0, t, -1.0, 0.0], False)]
    cases += [(list(rng.permutation(base)), True) for _ in range(30)]
    misleading = 0
    for k, want in cases:
        S = np.zeros((2, 1, len(k)))
        S[0] = 1.0
        K = np.zeros((2, len(k), 1))
        K[0, :, 0] = k
        exact = sum(Fraction(float(a)) for a in k)
        assert (exact == 0) is want
        misleading += (_float_val(S, K) == 0) is not want
        assert bool(implied_pairs([S], K)[0, 1]) is want, k
    # the cases exercise the exact fallback: for some of them the float sum is wrong (both
    # ways); if numpy ever sums these exactly, add orderings until one is not
    assert misleading >= 2


def test_identical_b_is_exact_equality():
    """``identical_B`` (exported by ``tstoolbox.lmi.verify``) is the exact rule: ``B_i`` one
    ulp apart are not identical (mutant ``comb-identical-b-approx``: agreement to 1e-3)."""
    A = np.zeros((2, 1, 1))
    assert identical_B(TSModel.from_vertices(A, [[[1.0]], [[1.0]]]))
    assert not identical_B(TSModel.from_vertices(A, [[[1.0]], [[1.0 + 2.0**-52]]]))
    assert not identical_B(TSModel.from_vertices(A, [[[1.0]], [[1.0 + 1e-6]]]))


# ----------------------------------------------------------------------------- regions, domains
def test_decay_rate_of_a_disk_is_its_rightmost_point():
    """``decay_rate_of(Disk(c, ρ))`` in continuous time is ``−(c + ρ)``, the distance of the
    disk's rightmost point from the imaginary axis — never more: every sampled point of the
    disk has ``Re s ≤ −rate`` (mutant ``reg-decay-rate-cdisk-sign``: ``−(c − ρ)``, the leftmost
    point, a false rate); discrete: ``−ln(|c| + ρ)/dt``."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        c, rho = rng.uniform(-5.0, -0.5), rng.uniform(0.05, 0.45)
        rho = min(rho, -c)
        rate = decay_rate_of(Disk(c, rho), None)
        th = rng.uniform(0.0, 2 * np.pi, 200)
        pts = c + rho * np.sqrt(rng.uniform(0, 1, 200)) * np.exp(1j * th)
        assert np.all(pts.real <= -rate + 1e-12)
        assert rate == pytest.approx(-(c + rho), rel=1e-12)
        cz, rz, dt = rng.uniform(-0.5, 0.5), rng.uniform(0.05, 0.4), rng.uniform(0.01, 1.0)
        assert decay_rate_of(Disk(cz, rz), dt) == pytest.approx(-np.log(abs(cz) + rz) / dt)


def test_domain_refuses_a_certificate_of_an_unknown_problem():
    """Only problems known to certify the plant's loop give a domain: a certificate of any
    other problem (a user's own LMI problem, here a relabelled one) is refused even though it
    has a P (mutant ``domain-allowlist-skipped``)."""
    m = TSModel.from_vertices([[[-1.0, 0.0], [0.0, -2.0]]], np.zeros((2, 1)),
                              validity=[(-1.0, 1.0), (-1.0, 1.0)])
    cert = quadratic_stability(m)
    assert cert.status == "feasible" and cert.P is not None
    domain_of_attraction(cert, model=m)  # quadratic_stability: the open loop
    other = dataclasses.replace(cert, problem="my_lmi_problem")
    with pytest.raises(InvalidInputError, match="not known to be a Lyapunov matrix"):
        domain_of_attraction(other, model=m)


# ----------------------------------------------------------------------------- bisections
def test_lqr_radius_bisection_does_not_trust_a_bare_infeasible(monkeypatch):
    """lqr_then_verify's min_radius runs through the one solve of
    ``tstoolbox.lmi.engine.optimize``: a bare "infeasible" (no passed Farkas check) below the
    certified radius may move the lower end, and the result then says it is not proved
    (mutant ``optimize-bare-status``)."""
    import tstoolbox.lmi.engine.optimize as opt_mod
    from tstoolbox import lqr_then_verify

    m = TSModel.from_vertices([[[1.0, 0.1], [0.0, 0.9]], [[1.1, 0.1], [0.0, 0.8]]],
                              [[[0.0], [1.0]], [[0.0], [1.0]]], dt=0.1)
    honest = lqr_then_verify(m, np.eye(2), np.eye(1), radius_tol=1e-4)
    assert "not proved" not in honest.bracket_note
    cut = honest.min_radius + 0.01  # below it the claim is false (ρ* ≈ 0.905) and bare
    real = opt_mod.solve_problem
    calls = []

    def fake(problem, opts, t_start=None):
        sol = real(problem, opts, t_start=t_start)
        if problem.region.radius < cut:  # a bare claim (no duals)
            calls.append(problem.region.radius)
            cert = dataclasses.replace(sol.certificate, status="infeasible", dual=None)
            sol = dataclasses.replace(sol, certificate=cert)
        return sol

    monkeypatch.setattr(opt_mod, "solve_problem", fake)
    monkeypatch.setattr(opt_mod, "_tightened", lambda *a, **k: None)  # plain bisection
    res = lqr_then_verify(m, np.eye(2), np.eye(1), radius_tol=1e-4)
    assert calls
    assert res.min_radius_lower > honest.min_radius  # moved on the claims …
    assert "not proved" in res.bracket_note  # … and said so


def _steps(fn, **kw):
    from tstoolbox.lmi.engine.bisect import bisect_certified

    return bisect_certified(fn, **kw)


def test_inaccurate_step_never_moves_the_proved_end():
    """Minimizing with feasibility for v ≥ 2 and "inaccurate" below: the working end moves
    to ~2, the proved end stays at the necessary bound 0 (mutant
    ``bisect-inaccurate-moves-proved-end``); mirrored when maximizing."""
    r = _steps(lambda v: ("feasible" if v >= 2.0 else "inaccurate", None), lower=0.0,
               upper=10.0, sense="min", rtol=1e-3)
    assert r.value == pytest.approx(2.0, rel=2e-3) and r.lower > 1.9
    assert r.proved_bound == 0.0 and not r.other_proved and not r.converged
    r = _steps(lambda v: ("feasible" if v <= -2.0 else "inaccurate", None), lower=-10.0,
               upper=0.0, sense="max", rtol=1e-3)
    assert r.value == pytest.approx(-2.0, rel=2e-3)
    assert r.proved_bound == 0.0 and not r.other_proved and not r.converged


def test_converged_needs_the_proved_end():
    """A bracket closed on an end moved only by "inaccurate" steps is not converged; the same
    bracket with checked "infeasible" steps is (mutant ``bisect-converged-unproved``)."""
    for bad, conv in (("inaccurate", False), ("infeasible", True)):
        r = _steps(lambda v, b=bad: ("feasible" if v >= 2.0 else b, None), lower=0.0,
                   upper=10.0, sense="min", rtol=1e-3)
        assert r.upper - r.lower <= 1e-3 * r.upper
        assert r.converged is conv and r.other_proved is conv
        assert r.proved_bound == (r.lower if conv else 0.0)


def test_changed_problem_step_proves_only_its_about_value():
    """A step that solved the problem at ``about`` (harder than the value asked) proves its
    end at ``about`` only (mutant ``bisect-about-ignored``: it would prove it at ``v``)."""
    r = _steps(lambda v: ("feasible", None) if v >= 2.0 else ("infeasible", None, 0.5),
               lower=0.0, upper=10.0, sense="min", rtol=1e-3)
    assert r.proved_bound == 0.5 and r.changed_steps > 0
    assert not r.other_proved and not r.converged
    assert any(st.about == 0.5 for st in r.steps)
    r = _steps(lambda v: ("feasible", None) if v <= 2.0 else ("infeasible", None, None),
               lower=-math.inf, upper=10.0, sense="max", rtol=1e-3)
    assert r.proved_bound == 10.0 and not r.converged  # None: no member, proves nothing


def test_tightening_certifies_a_value_just_on_the_easy_side_of_the_exact_one():
    """After a feasible step the certified value is the exact γ of its matrices moved by a
    small relative step to the easy side, re-checked (mutants ``optimize-nudge-removed``:
    the exact value sits on the boundary and never passes the margin rule;
    ``optimize-nudge-hard-side``: beyond what the matrices certify). ẋ = −x + w, z = x:
    ‖G‖∞ = 1."""
    from tstoolbox import hinf_analysis

    m = TSModel.from_vertices([[[-1.0]]], [[[1.0]]])
    res = hinf_analysis(m, [[[0.0]]], Bw=[[1.0]], Cz=[[1.0]], gamma_rtol=1e-3)
    first = next(st for st in res.bracket.steps if st.status == "feasible")
    assert first.certified < first.value  # tightened at the first feasible step
    assert res.gamma == pytest.approx(1.0, rel=2e-3) and res.gamma >= 1.0
    assert res.bracket.converged
