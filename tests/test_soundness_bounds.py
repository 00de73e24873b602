"""Decision-variable bounds never make a problem "infeasible" (issue 30, item 2).

The default ``‖M_j‖ ≤ m̄`` (and ``X ⪯ x̄ I``) only keeps a solve bounded. For homogeneous
conditions it is without loss of generality; with an x0 set (``X ⪰ φ² I``), input or output
bounds it is not, and while it sat in the Farkas system a bound's dual could pay for the
constant of ``X ⪰ φ² I``: ``pdc_synthesis(m, x0=100)`` was "infeasible, Farkas passed" although
``K = −10, X = 10⁴`` satisfies every condition. Now the default bounds are normalizations
(never in a proof) stated in the units of ``X ~ |x0|²``; a bound the user gives is checked and an
"infeasible" that uses it says "infeasible within …". The property tests build problems with a
known feasible point (checked in numpy) at x0 scales 1e±6 and data scales 1e±10, and check every
"infeasible" of random inhomogeneous problems against an exact feasibility LP.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import linprog

import tstoolbox as ts
from tstoolbox import HalfPlane, SolveOptions, TSModel, max_decay_rate, pdc_synthesis, verify_pdc
from tstoolbox.lmi.backends import BACKENDS
from tstoolbox.lmi.backends.base import Backend, SolveResult
from tstoolbox.lmi.engine.certificate import verdict
from tstoolbox.lmi.problems.pdc import PDCProblem

#: xdot = a x + b u, vertices (a, b) = (1, 1), (1.5, 1.2) (the issue's repro)
REPRO = TSModel.from_vertices([[[1.0]], [[1.5]]], [[[1.0]], [[1.2]]])


def _scalar_point_ok(model: TSModel, K: np.ndarray, X: float, alpha: float = 0.0) -> bool:
    """The Tanaka–Wang conditions of a scalar model at (X, K): ``Υ_ij = (a_i + b_i K_j + α) X``
    with ``Υ_ii < 0`` and ``Υ_ij + Υ_ji < 0``, recomputed here."""
    a, b = model.A[:, 0, 0], model.B[:, 0, 0]
    k = np.asarray(K, dtype=float).reshape(-1)
    U = (a[:, None] + b[:, None] * k[None, :] + alpha) * X
    return bool(X > 0 and np.all(np.diag(U) < 0) and np.all((U + U.T)[np.triu_indices(a.size, 1)] < 0))


# ------------------------------------------------------------------ the repros
def test_x0_ball_design_is_not_refused_by_the_default_bound() -> None:
    """On main: "infeasible", DualCheck passed — only the default m_bound excluded
    K = −10, X = 10⁴ (feasible with m_bound=1e6)."""
    assert _scalar_point_ok(REPRO, np.array([-10.0, -10.0]), 1e4)  # and X ⪰ 100² holds
    d = pdc_synthesis(REPRO, x0=100, objective="margin")  # the default bounds: phase one's
    assert d.status == "feasible", d.certificate.summary()
    X = float(d.X[0, 0])
    assert X >= 100.0**2 * (1 - 1e-9)
    assert _scalar_point_ok(REPRO, d.K, X)
    kinds = {c.name: c.kind for c in d.certificate.lmis}
    assert kinds["M bound M0"] == kinds["M bound M1"] == "normalization"


def test_a_normalization_dual_is_no_part_of_a_proof() -> None:
    """The repro as a bare program: ẋ = x + u with X ⪰ 10⁴ (x0 = 100) and the normalization
    |M| ≤ 10³. The solver's duals "prove" infeasibility only through the normalization (its
    constant −10³ pays for the 10⁴ of the x0 LMI); the conditions without it are feasible
    (X = 10⁴, M = −2·10⁴), so the verdict must not be "infeasible"."""
    from tstoolbox.lmi.engine.program import LMIProgram, bmat

    prog = LMIProgram()
    X = prog.symmetric("X", 1)
    M = prog.full("M", 1, 1)
    prog.add("X > 0", -X, "strict")
    prog.add("region", 2.0 * (X + M), "strict")
    prog.add("x0 ball", 1e4 * np.eye(1) - X, "nonstrict")
    prog.add("M bound", -bmat([[1e3 * np.eye(1), M], [M.T, 1e3 * np.eye(1)]]), "normalization")
    prog.add("X bound", X - 1e8 * np.eye(1), "normalization")
    res = BACKENDS["native"].solve(prog, "clarabel")
    v = verdict(prog, res, 1e-7)
    assert v.status == "inaccurate", v.message
    from tstoolbox.lmi.engine.certificate import check_program

    checks, _ = check_program(prog, prog.vector({"X": [[1e4]], "M": [[-2e4]]}), 1e-7)
    assert all(c.satisfied for c in checks)  # the point (normalizations are not judged)
    assert [c.kind for c in checks if c.max_eig > 0] == ["normalization"]  # |M| > 10³


def test_decay_rate_with_x0_proves_no_false_upper_end() -> None:
    """On main: α ≤ 11.57 "proved" by Farkas certificates while K = −51.5 certifies 50
    (X = 100 = 10² meets ‖x0‖ ≤ 10; the LMIs are homogeneous in X otherwise)."""
    K = np.full((2, 1, 1), -51.5)
    c = verify_pdc(REPRO, K, HalfPlane(50.0))
    assert c.status == "feasible", c.summary()
    assert _scalar_point_ok(REPRO, K, 100.0, alpha=50.0)
    res = max_decay_rate(REPRO, synthesis={"x0": 10})
    assert not (res.other_proved and res.upper < 50.0), res.summary()
    assert res.decay_rate >= 50.0, res.summary()
    assert _scalar_point_ok(REPRO, res.K, float(res.X[0, 0]), alpha=res.decay_rate)


def test_unbounded_decay_rate_ends_without_a_crash() -> None:
    """Every α tried is certified (high gain): the bracket has no upper end. On main the
    bisection then bisected towards α = inf (HalfPlane(inf): InvalidInputError)."""
    res = max_decay_rate(REPRO, max_solves=20)
    assert res.status == "feasible" and np.isinf(res.upper) and not res.other_proved
    assert "not found" in res.bracket.describe()
    assert _scalar_point_ok(REPRO, res.K, float(res.X[0, 0]), alpha=res.decay_rate)


def test_a_user_bound_is_named_by_the_verdict() -> None:
    """A given m_bound is part of the problem: the proof may use it, and the verdict says so."""
    d = pdc_synthesis(REPRO, x0=100, m_bound=1e3)
    c = d.certificate
    assert c.status == "infeasible", c.summary()
    assert c.extra["within"] == ("‖M_j‖₂ ≤ 1000 (m_bound)",)
    assert c.summary().startswith("pdc_synthesis: INFEASIBLE within ‖M_j‖₂ ≤ 1000 (m_bound)")
    assert "Infeasible within ‖M_j‖₂ ≤ 1000 (m_bound)" in c.message
    # the proof is real: no K with |K_j| X ≤ 1000 and X ≥ 10⁴ stabilizes (needs K < −1.25)
    kinds = {x.name: x.kind for x in c.lmis}
    assert kinds["M bound M0"] == "nonstrict"
    g = pdc_synthesis(REPRO, x0=100, max_gain=1e-3).certificate
    assert g.status == "infeasible" and "max_gain" in g.extra["within"][0], g.summary()


def test_default_bounds_are_normalizations_everywhere() -> None:
    """Every front end with a default gain-side bound states it as a normalization."""
    A = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
    m = TSModel.from_vertices(A, [[[0.0], [1.0]], [[0.0], [1.5]]],
                              validity=[(-1.0, 1.0), (-2.0, 2.0)])
    certs = {
        "hinf": ts.hinf_synthesis(m, Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0]], gamma=10.0
                                  ).certificate,
        "observer": ts.observer_synthesis(m, [[1.0, 0.0]]).certificate,
        "domain": ts.domain_synthesis(m, max_solves=1).certificate,
        "synthesis": pdc_synthesis(m, x0=np.array([0.1, 0.1])).certificate,
    }
    for name, c in certs.items():
        bounds = [x for x in c.lmis if x.name.startswith(("M bound", "N bound"))]
        assert bounds and all(x.kind == "normalization" for x in bounds), (name, c.lmis)


def test_default_bound_is_stated_in_the_units_of_x0() -> None:
    """x0 → c x0 scales X and M by c²: the default bounds do the same (for |x0| ≥ 1; below,
    X ⪯ x_bound I stays, wider than 10⁴|x0|²), and m̄ is always stated in units of x̄."""
    ref = PDCProblem(REPRO, x0=1.0)
    for c in (1e-6, 1e-2, 1.0, 1e3, 1e6):
        p = PDCProblem(REPRO, x0=c)
        assert p.x_scale == pytest.approx(ref.x_scale * max(1.0, c) ** 2, rel=1e-12)
        assert p.m_bound / p.x_scale == pytest.approx(ref.m_bound / ref.x_scale, rel=1e-12)
        assert p.state_size == pytest.approx(c, rel=1e-12)  # solved in states of size |x0|
    h = PDCProblem(REPRO)  # homogeneous: X ⪯ I, m̄ = 10³ max(1, ‖A‖/‖B‖)
    assert h.x_scale == 1.0 and h.m_bound == pytest.approx(1e3 * 1.5 / 1.2)


def test_a_bound_truncated_solve_is_widened_never_infeasible(monkeypatch) -> None:
    """An uncontrollable non-normal block needs an X of condition number ≳ 25; with x0 = 1 and
    x_bound = 1.01 the normalization I ⪯ X ⪯ 1.01 I excludes every solution. That is never
    "infeasible" (normalizations are no part of a proof): without the widened re-solve it is
    "inaccurate", with it (default) "feasible"."""
    import tstoolbox.lmi.engine.pipeline as pipeline

    A1 = np.array([[-1.0, 10.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]])
    A2 = A1.copy()
    A2[0, 1] = 12.0
    B = np.array([[0.0], [0.0], [1.0]])
    m = TSModel.from_vertices([A1, A2], [B, 1.5 * B])
    # the margin design (objective="margin"): the widened re-solve is the pipeline's; the
    # default gain phase re-solves with max_gain, where X ⪰ I and ‖M‖ ≤ k̄ set the scale
    d = pdc_synthesis(m, x0=1.0, x_bound=1.01, objective="margin")
    assert d.status == "feasible" and "widened 1000-fold" in d.certificate.message
    X = np.asarray(d.X)
    assert np.linalg.eigvalsh(X)[0] >= 1.0 - 1e-9 and np.linalg.cond(X) > 25.0
    G = m.A[:, None] + m.B[:, None] @ d.K[None]
    L = G @ X + X @ np.swapaxes(G, -1, -2)
    assert np.all(np.linalg.eigvalsh(L + np.swapaxes(L, 0, 1))[..., -1] < 0)
    monkeypatch.setattr(pipeline, "WIDEN", 1.0)
    # without widening, the units retry rescues it: its equivariant coordinates state the
    # normalization there (X̃ ⪯ x̄ I in balanced states, which this X fits)
    retried = pdc_synthesis(m, x0=1.0, x_bound=1.01, objective="margin")
    assert retried.status == "feasible" and "equivariant" in retried.certificate.message
    monkeypatch.setattr(pipeline, "_retry_equivariant",
                        lambda run, problem, sol, scaling, t0: (sol, scaling))
    narrow = pdc_synthesis(m, x0=1.0, x_bound=1.01, objective="margin")
    assert narrow.status == "inaccurate", narrow.certificate.summary()


# ------------------------------------------------------------------ a bare solver "infeasible"
class _BareInfeasible(Backend):
    """Clarabel, except that every answer that is not clearly feasible becomes a bare
    "infeasible" claim with no (or unusable) dual matrices."""

    name = "bare-infeasible"
    solvers = ("clarabel",)

    def __init__(self, duals: str) -> None:
        self.duals = duals

    def solve(self, program, solver, *, verbose=False, settings=None):  # type: ignore[override]
        res = BACKENDS["native"].solve(program, "clarabel", verbose=verbose, settings=settings)
        if res.y is not None and res.t > 0:
            return res
        duals = None if self.duals == "none" else tuple(
            np.full((lmi.size, lmi.size), np.nan) for lmi in program.lmis)
        return SolveResult("infeasible", None, "bare/clarabel", res.solver_time,
                           res.build_time, "infeasible", duals)


@pytest.mark.parametrize("duals", ["none", "nan"])
def test_a_bare_infeasible_claim_proves_nothing(duals: str) -> None:
    """The verdict is "inaccurate", and a bisection does not count such a step as a proof
    (its end stays unproved) — the mutant "bisection trusting a bare infeasible" of item 7."""
    be = _BareInfeasible(duals)
    opts = SolveOptions(backend=be, solver="clarabel")
    c = verify_pdc(REPRO, np.full((2, 1, 1), -5.0), HalfPlane(100.0), options=opts)
    assert c.status == "inaccurate" and (c.dual is None or not c.dual.passed), c.summary()
    from tstoolbox.lmi.engine.program import LMIProgram

    prog = LMIProgram()
    X = prog.symmetric("X", 1)
    prog.add("X > 0", -X)
    bare = SolveResult("infeasible", None, "bare/clarabel", 0.0, 0.0, "infeasible", None)
    assert verdict(prog, bare, 1e-7).status == "inaccurate"
    # a bisection whose upper end needs Farkas proofs: the pair conditions bind below the
    # frozen loops' bound (with the real duals the end is proved, see below)
    m2 = TSModel.from_vertices([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]],
                               [[[0.0], [1.0]], [[0.0], [2.0]]])
    K2 = np.array([[[-3.0, -2.0]], [[-6.0, -1.0]]])
    real = max_decay_rate(m2, K2, rtol=1e-2)
    assert real.other_proved and "Farkas" in real.bracket.other_reason, real.summary()
    assert any(s.status == "infeasible" for s in real.bracket.steps)
    res = max_decay_rate(m2, K2, options=opts, rtol=1e-2)
    assert res.status == "feasible" and res.bracket.inaccurate_steps > 0, res.summary()
    assert not res.other_proved, res.summary()
    assert "NOT proved" in res.bracket.describe()
    assert all(s.status != "infeasible" for s in res.bracket.steps)
    hb = ts.hinf_analysis(m2, K2, Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0]], options=opts,
                          gamma_rtol=1e-2)
    assert all(s.status != "infeasible" for s in hb.bracket.steps), hb.summary()
    assert not hb.bracket.inaccurate_steps or not hb.lower_proved, hb.summary()


def test_bracket_status_needs_a_passed_dual_check() -> None:
    """A certificate that says "infeasible" without a passed DualCheck (a bare claim, however
    it got there) is "inaccurate" to a bisection; with the passed check it stays a proof."""
    import dataclasses

    from tstoolbox.lmi.engine.results import bracket_status

    c = verify_pdc(REPRO, np.full((2, 1, 1), -5.0), HalfPlane(100.0))
    assert c.status == "infeasible" and c.dual is not None and c.dual.passed, c.summary()
    assert bracket_status(c) == "infeasible"
    assert bracket_status(dataclasses.replace(c, dual=None)) == "inaccurate"
    failed = dataclasses.replace(c.dual, passed=False)
    assert bracket_status(dataclasses.replace(c, dual=failed)) == "inaccurate"


# ------------------------------------------------------------------ property tests
def _two_state_case(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                      np.ndarray]:
    """(A, B, K, X): a 2-vertex, 2-state model with a common gain K and X ≻ 0 such that
    (A_i + B_i K) X + X (·)ᵀ ≺ 0 for every i (hence every PDC pair), checked in numpy."""
    while True:
        A0 = rng.normal(size=(2, 2))
        A = np.stack([A0 + 0.3 * rng.normal(size=(2, 2)) for _ in range(2)])
        B0 = rng.normal(size=(2, 1))
        B = np.stack([B0 * rng.uniform(0.7, 1.3), B0 * rng.uniform(0.7, 1.3)])
        try:
            P = sla.solve_continuous_are(A.mean(0), B.mean(0), np.eye(2), np.eye(1))
        except (np.linalg.LinAlgError, ValueError):
            continue
        K = -2.0 * B.mean(0).T @ P
        G = A + B @ K
        X = sla.solve_continuous_lyapunov(G.mean(0), -np.eye(2))
        if np.linalg.eigvalsh(X)[0] <= 0:
            continue
        L = G @ X + X @ np.swapaxes(G, 1, 2)
        if np.all(np.linalg.eigvalsh(L)[:, -1] < -1e-3 * np.abs(L).max()):
            return A, B, K, X


def _x0_point_ok(A: np.ndarray, B: np.ndarray, K: np.ndarray, X: np.ndarray,
                 phi: float) -> bool:
    """The design meets what pdc_synthesis(x0=φ) claims: X ⪰ φ² I and every PDC pair of the
    continuous stability condition, at the returned (X, K)."""
    X = 0.5 * (X + X.T)
    ok = np.linalg.eigvalsh(X - phi**2 * np.eye(X.shape[0]))[0] >= -1e-6 * phi**2
    G = A[:, None] + B[:, None] @ K[None]  # A_i + B_i K_j
    L = G @ X + X @ np.swapaxes(G, -1, -2)
    S = L + np.swapaxes(L, 0, 1)  # Υ_ij + Υ_ji
    return bool(ok and np.all(np.linalg.eigvalsh(S)[..., -1] < 0))


@pytest.mark.parametrize("seed", range(4))
def test_known_feasible_x0_problems_are_never_infeasible(seed: int) -> None:
    """A feasible point (K, X scaled to X ⪰ φ² I) exists at every x0 scale and data scale:
    the verdict must never be "infeasible", and a "feasible" design must meet the claim."""
    rng = np.random.default_rng(100 + seed)
    A, B, K, X = _two_state_case(rng)
    feasible = 0
    for phi, ct, cu in ((1e-6, 1.0, 1.0), (1e6, 1.0, 1.0), (1e3, 1e10, 1.0),
                        (1e-3, 1.0, 1e-10), (1e6, 1e-10, 1e10)):
        # time units ct (A, B → ct A, ct B), input units cu (B → B/cu, K → cu K)
        As, Bs, Ks = ct * A, ct * B / cu, cu * K
        Xs = X * (2.0 * phi**2 / np.linalg.eigvalsh(X)[0])
        assert _x0_point_ok(As, Bs, np.stack([Ks, Ks]), Xs, phi)  # the known point
        model = TSModel.from_vertices(As, Bs)
        d = pdc_synthesis(model, x0=phi)
        assert d.status != "infeasible", (seed, phi, ct, cu, d.certificate.summary())
        if d.status == "feasible":
            feasible += 1
            assert _x0_point_ok(As, Bs, d.K, d.X, phi), (seed, phi, ct, cu)
    assert feasible >= 4, (seed, feasible)


def _lp_margin(a: np.ndarray, b: np.ndarray, kbar: float) -> float:
    """Exact feasibility of the scalar conditions (relaxation "none", x0 ball φ, input bound μ):
    ``max t`` s.t. ``(a_i + b_i K_j) / (|a_i| + |b_i| k̄) + t ≤ 0`` for all i, j and
    ``|K_j| ≤ k̄ = μ/φ`` (``X = φ²`` is best: ``M_j² ≤ μ² X`` is ``|K_j| ≤ μ/√X``, and the
    other conditions are homogeneous in (X, M)). t* > 0 iff the LMIs are feasible; t* bounds
    from below the relative margin of the point it finds."""
    r = a.size
    rows, rhs = [], []
    for i in range(r):
        s = abs(a[i]) + abs(b[i]) * kbar
        for j in range(r):
            row = np.zeros(r + 1)
            row[j] = b[i] * kbar / s  # K_j = k̄ κ_j, |κ_j| ≤ 1
            row[r] = 1.0
            rows.append(row)
            rhs.append(-a[i] / s)
    res = linprog(np.r_[np.zeros(r), -1.0], A_ub=np.array(rows), b_ub=np.array(rhs),
                  bounds=[(-1.0, 1.0)] * r + [(None, 1.0)], method="highs")
    assert res.status == 0, res
    return float(-res.fun)


def test_every_infeasible_inhomogeneous_verdict_survives_a_feasibility_search() -> None:
    """Random scalar problems with x0 (scales 1e±6), an input bound and data scales 1e±10:
    each "infeasible" is checked against the exact LP (it must find no point with a margin
    the margin rule would accept) and each "feasible" design against the conditions."""
    rng = np.random.default_rng(7)
    seen = {"feasible": 0, "infeasible": 0, "inaccurate": 0}
    for _ in range(24):
        r = int(rng.integers(2, 4))
        a = rng.uniform(-1.0, 2.0, r)
        b = rng.uniform(0.3, 1.5, r) * np.where(rng.random(r) < 0.2, -1.0, 1.0)
        phi = 10.0 ** rng.uniform(-6, 6)
        ct, cu = 10.0 ** rng.choice([-10, 0, 10]), 10.0 ** rng.choice([-10, 0, 10])
        need = max(float(np.max(np.maximum(a, 0.0) / np.abs(b))), 0.1)  # gain scale
        mu = phi * need * 10.0 ** rng.uniform(-0.7, 0.7)
        As, Bs = ct * a, ct * b / cu
        model = TSModel.from_vertices(As[:, None, None], Bs[:, None, None])
        with pytest.warns(UserWarning, match="validity region"):
            d = pdc_synthesis(model, relaxation="none", x0=phi, input_bound=mu)
        seen[d.status] += 1
        t_star = _lp_margin(As, Bs, mu / phi)
        if d.status == "infeasible":
            assert t_star <= 1e-6, (a, b, phi, mu, ct, cu, t_star, d.certificate.summary())
        elif d.status == "feasible":
            X = float(d.X[0, 0])
            k = d.K.reshape(-1)
            assert X >= phi**2 * (1 - 1e-6) and np.all(k**2 * X <= mu**2 * (1 + 1e-6))
            assert np.all(As[:, None] + Bs[:, None] * k[None, :] < 0), (a, b, k)
    assert seen["feasible"] >= 5 and seen["infeasible"] >= 3, seen
