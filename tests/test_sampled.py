"""The sampled PDC loop (issue 29 item 2): ``verify_sampled``, ``max_sample_time``,
``pdc_synthesis(sample_time=)``, checked by other means than the certificate's own LMIs:

* the inter-sample bound ε against ordered exponentials of membership paths (piecewise
  constant, random and bang-bang, with and without a computation delay), integrated exactly;
* on one-vertex (linear) models the verdict against the spectral radius of the exact discrete
  closed loop, built here from matrix exponentials (not with ``discretize``);
* certified loops against ZOH simulations of the TS plant (``ts.simulate`` with a hold);
* ``sample_time=`` designs converge in ZOH simulations from points of the validity region.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_are, solve_discrete_lyapunov

import tstoolbox as ts
from tstoolbox.lmi.problems.sampled import intersample_bound


def _transition(A, B, T, tau_f, path):
    """Top rows of the transition of ``z = (x, u_old, u_new)`` over ``[0, T]`` along the
    membership path ``[(t0, t1, h), ...]``; ``u_old`` acts before ``tau_f``, ``u_new`` after."""
    n, m = A.shape[-1], B.shape[-1]
    N = n + 2 * m
    Psi = np.eye(N)
    cuts = sorted({0.0, T, tau_f, *(p[0] for p in path), *(p[1] for p in path)})
    for a, b in itertools.pairwise(cuts):
        if b <= a:
            continue
        mid = 0.5 * (a + b)
        h = next(p[2] for p in path if p[0] <= mid < p[1])
        M = np.zeros((N, N))
        M[:n, :n] = np.tensordot(h, A, 1)
        col = slice(n, n + m) if mid < tau_f else slice(n + m, N)
        M[:n, col] = np.tensordot(h, B, 1)
        Psi = expm(M * (b - a)) @ Psi
    return Psi[:n]


def _path(rng, r, T, tau):
    kind = int(rng.integers(3))
    if kind == 2:  # bang-bang between two vertices at the delay's cut (or mid-sample)
        i, j = rng.choice(r, 2, replace=False)
        c = tau if tau > 0 else T / 2
        return [(0.0, c, np.eye(r)[i]), (c, T, np.eye(r)[j])]
    P = int(rng.integers(1, 12))
    edges = np.sort(np.concatenate([[0.0, T], rng.uniform(0, T, P - 1)]))
    return [(a, b, rng.dirichlet(np.ones(r)) if kind == 0 else np.eye(r)[rng.integers(r)])
            for a, b in itertools.pairwise(edges)]


def test_intersample_bound_holds_on_membership_paths():
    """‖Dx⁻¹ (Ψ − Σ h̄_i Ψ_i) W⁻¹‖ ≤ ε for random models, sample times, delays and paths; the
    bound is nearly attained (the delay's first-order term is tight for bang-bang paths), so
    a bound half as large fails."""
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(100):
        n, m, r = int(rng.integers(1, 4)), int(rng.integers(1, 3)), int(rng.integers(2, 5))
        A = rng.normal(size=(r, n, n)) * rng.uniform(0.2, 3.0)
        B = rng.normal(size=(r, n, m))
        if rng.random() < 0.3:
            B[:] = B[0]
        T = float(10 ** rng.uniform(-2.5, -0.3))
        tau = 0.0 if rng.random() < 0.4 else float(rng.uniform(0, T))
        bd = intersample_bound(ts.TSModel.from_vertices(A, B), T, tau)
        path = _path(rng, r, T, tau)
        hbar = sum((b - a) * h for a, b, h in path) / T
        E = _transition(A, B, T, tau, path) - sum(
            hbar[i] * _transition(A, B, T, tau, [(0.0, T, np.eye(r)[i])]) for i in range(r))
        W = np.concatenate([bd.dx, bd.du, bd.du])
        err = float(np.linalg.norm(E / bd.dx[:, None] * W[None, :], 2))
        assert err <= bd.eps, (n, m, r, T, tau, err, bd.eps)
        worst = max(worst, err / bd.eps)
    assert worst > 0.5


def test_intersample_bound_one_vertex_and_scaling():
    """One vertex (or all equal): ε = 0; time units (A, B × c, Ts / c) leave ε unchanged."""
    A = np.array([[0.0, 1.0], [-2.0, -0.3]])
    B = np.array([[0.0], [1.0]])
    assert intersample_bound(ts.TSModel.from_vertices([A], [B]), 0.3, 0.1).eps == 0.0
    assert intersample_bound(ts.TSModel.from_vertices([A, A], [B, B]), 0.3, 0.1).eps == 0.0
    two = ts.TSModel.from_vertices([A, A + 0.5], [B, 2 * B])
    for c in (1e-8, 1e8):
        fast = ts.TSModel.from_vertices(c * np.array([A, A + 0.5]), c * np.array([B, 2 * B]))
        e0, e1 = intersample_bound(two, 0.1, 0.03).eps, intersample_bound(fast, 0.1 / c,
                                                                          0.03 / c).eps
        assert abs(e1 / e0 - 1) < 1e-6


def test_verdict_and_bound_do_not_depend_on_units():
    """States × (1e6, 1e-3), inputs × 1e±10, time × 1e±8 (A, B × c, Ts / c): the same ε
    (1e-9 relative) and the same verdicts, feasible and infeasible."""
    A = np.array([[[0.0, 1.0], [1.0, -0.3]], [[0.0, 1.0], [4.0, 0.2]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])
    K = np.array([[[-10.2, -6.1]], [[-11.7, -6.3]]])
    base = {Ts: ts.verify_sampled(ts.TSModel.from_vertices(A, B), K, Ts) for Ts in (0.03, 0.1)}
    assert [v.status for v in base.values()] == ["feasible", "infeasible"]
    for D, S, c in (([1e6, 1e-3], 1e10, 1.0), ([3.7, 0.02], 1e-10, 1e8), ([1.0, 1.0], 1.0, 1e-8)):
        D = np.asarray(D)
        m2 = ts.TSModel.from_vertices(c * A / D[None, :, None] * D[None, None, :],
                                      c * B / D[None, :, None] * S)
        for Ts, v in base.items():
            w = ts.verify_sampled(m2, K / S * D[None, None, :], Ts / c)
            assert w.status == v.status and abs(w.eps / v.eps - 1) < 1e-9, (D, S, c, Ts)
    # a reducible pattern (double integrator, one input on x2) in units 1e4, 1e-2
    A2 = np.array([[[0.0, 1.0], [0.0, 0.0]]] * 2)
    B2 = np.array([[[0.0], [1.0]], [[0.0], [0.8]]])
    K2 = np.array([[[-2.0, -2.5]], [[-2.6, -2.4]]])
    D = np.array([1e4, 1e-2])
    for Ts in (0.05, 0.4):
        v = ts.verify_sampled(ts.TSModel.from_vertices(A2, B2), K2, Ts)
        w = ts.verify_sampled(ts.TSModel.from_vertices(A2 / D[None, :, None] * D[None, None, :],
                                                       B2 / D[None, :, None]),
                              K2 * D[None, None, :], Ts)
        assert w.status == v.status and abs(w.eps / v.eps - 1) < 1e-9, Ts


def _exact_loop(A, B, K, Ts, tau):
    """The exact ZOH loop with delay τ < Ts: ξ = (x, u_{k−1})."""
    n, m = B.shape
    h = np.ones(1)
    P_new = _transition(A[None], B[None], Ts, tau, [(0.0, Ts, h)])
    Phi, G1, G0 = P_new[:, :n], P_new[:, n:n + m], P_new[:, n + m:]
    if tau == 0:
        return Phi + G0 @ K
    return np.block([[Phi + G0 @ K, G1], [K, np.zeros((m, m))]])


def _exact_radius(A, B, K, Ts, tau):
    return float(np.abs(np.linalg.eigvals(_exact_loop(A, B, K, Ts, tau))).max())


def test_linear_models_agree_with_exact_discretization():
    """One vertex: certified iff the exact discrete closed loop is Schur (boundary cases
    within 1e-3 of ρ = 1 skipped); with and without delay; both verdicts occur. The gap is
    the margin rule only: a Schur loop whose Lyapunov matrix is ill-conditioned (cond > 1e5)
    may be "inaccurate", never "infeasible"."""
    rng = np.random.default_rng(3)
    seen = {"feasible": 0, "infeasible": 0}
    for _ in range(40):
        n, m = int(rng.integers(1, 4)), int(rng.integers(1, 3))
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, m))
        P = solve_continuous_are(A, B, np.eye(n), np.eye(m))
        K = -B.T @ P * rng.uniform(0.5, 2.0)
        Ts = float(10 ** rng.uniform(-1.5, 0.3))
        tau = 0.0 if rng.random() < 0.5 else float(rng.uniform(0, Ts))
        rho = _exact_radius(A, B, K, Ts, tau)
        if abs(rho - 1) < 1e-3:
            continue
        v = ts.verify_sampled(ts.TSModel.from_vertices([A], [B]), [K], Ts, delay=tau)
        assert v.eps == 0.0
        if rho < 1 and np.linalg.cond(solve_discrete_lyapunov(
                _exact_loop(A, B, K, Ts, tau), np.eye(n + (m if tau else 0)))) > 1e5:
            assert v.status != "infeasible"
            continue
        assert v.status == ("feasible" if rho < 1 else "infeasible"), (n, m, Ts, tau, rho)
        if v.status == "infeasible":
            assert v.certificate.dual is not None and v.certificate.dual.passed
        seen[v.status] += 1
    assert min(seen.values()) >= 5, seen


def _premise_model(rng, L=4.0):
    n = 2
    A = rng.normal(size=(2, n, n))
    A[:, 0] = [0.0, 1.0]  # x1' = x2: the premise x1 moves with the state
    B = np.array([[[0.0], [1.0]], [[0.0], [rng.uniform(0.5, 1.5)]]])
    z = ts.Premise("x1", (-L, L), func=lambda x, e: x[..., 0])
    return ts.TSModel(A, B, premises=[z], validity=[(-L, L), (-10 * L, 10 * L)])


def test_never_certifies_a_loop_a_zoh_simulation_shows_unstable():
    """Random two-vertex models with a moving premise, LQR-type vertex gains and random sample
    times: every certified loop decays in a ZOH simulation of the TS plant, and the set of
    cases has simulated-unstable loops too (the test can fail)."""
    rng = np.random.default_rng(11)
    certified = unstable = 0
    x0 = np.array([[0.5, 0.0], [-0.3, 0.4], [0.0, -0.6], [0.4, 0.4]])
    for _ in range(12):
        model = _premise_model(rng)
        K = np.stack([-model.B[i].T @ solve_continuous_are(model.A[i], model.B[i], np.eye(2),
                                                            np.eye(1)) * 3.0 for i in range(2)])
        Ts = float(10 ** rng.uniform(-2.0, 0.0))
        v = ts.verify_sampled(model, K, Ts)
        sim = ts.simulate(model, ts.PDCController(model, K), x0, T=150 * Ts, dt=Ts, n_sub=2)
        end = np.linalg.norm(sim.x[:, -1], axis=1)
        grew = bool(np.any(sim.left_box) or np.any(~np.isfinite(end))
                    or np.any(end > np.linalg.norm(x0, axis=1)))
        unstable += grew
        if v.status == "feasible":
            certified += 1
            assert not grew, (Ts, end)
            assert np.all(end < 0.5 * np.linalg.norm(x0, axis=1))
    assert certified >= 3 and unstable >= 2, (certified, unstable)


def test_sample_time_design_converges_in_zoh_simulations():
    """pdc_synthesis(sample_time=Ts) is certified at Ts (verify_sampled agrees) and converges
    from points of the validity region, run with the input held over Ts."""
    rng = np.random.default_rng(5)
    model = _premise_model(rng, L=2.0)
    Ts = 0.1
    des = ts.pdc_synthesis(model, sample_time=Ts)
    assert isinstance(des, ts.SampledDesign) and des.certifies(Ts)
    assert ts.verify_sampled(model, des, Ts).status == "feasible"
    x0 = np.array([[1.0, 0.0], [-1.0, 0.5], [0.5, -1.0], [-0.8, -0.8]])
    sim = ts.simulate(model, ts.PDCController(model, des.K), x0, T=20.0, dt=Ts)
    assert not np.any(sim.left_box)
    end = np.linalg.norm(sim.x[:, -1], axis=1)
    assert np.all(end < 1e-3 * np.linalg.norm(x0, axis=1)), end


@pytest.mark.parametrize(("Ts", "tau"), [(0.1, 0.1), (0.05, 0.02)])
def test_delayed_design_converges_with_its_delay(Ts, tau):
    """With a computation delay (one sample; a fraction of one) the design's gains act on
    (x_k, u_{k−1}); a law that keeps its last input, simulated with that delay, converges."""
    rng = np.random.default_rng(5)
    model = _premise_model(rng, L=2.0)
    des = ts.pdc_synthesis(model, sample_time=Ts, delay=tau)
    assert des.status == "feasible" and des.K.shape == (2, 1, 3)
    assert ts.verify_sampled(model, des, Ts, delay=tau).status == "feasible"
    x0 = np.array([[1.0, 0.0], [-1.0, 0.5]])
    last = np.zeros((2, 1))

    def law(t, x):
        h = model.memberships(x[:, :1])
        u = np.einsum("ni,imk,nk->nm", h, des.K, np.hstack([x, last]))
        last[:] = u
        return u

    sim = ts.simulate(model, law, x0, T=20.0, dt=Ts, delay=tau / Ts, n_sub=10)
    end = np.linalg.norm(sim.x[:, -1], axis=1)
    assert not np.any(sim.left_box) and np.all(end < 1e-3 * np.linalg.norm(x0, axis=1)), end


def test_max_sample_time_brackets_the_exact_value_on_a_linear_model():
    """Double integrator, K = [−1, −1.5]: the exact discrete loop is Schur for Ts < 4/3
    (ρ = 1 at Ts = 4/3, checked here); the bracket contains it, both ends proved."""
    A, B, K = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.array(
        [[-1.0, -1.5]])
    assert _exact_radius(A, B, K, 4 / 3 * (1 - 1e-4), 0.0) < 1 < _exact_radius(
        A, B, K, 4 / 3 * (1 + 1e-4), 0.0)
    res = ts.max_sample_time(ts.TSModel.from_vertices([A], [B]), [K], rtol=1e-3)
    assert res.status == "feasible" and res.upper_proved
    assert res.Ts <= 4 / 3 <= res.Ts_upper and res.Ts_upper / res.Ts < 1 + 2e-3
    assert res.design is not None and res.design.certifies(res.Ts)


def test_bad_inputs_are_refused_by_name():
    m = ts.TSModel.from_vertices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    with pytest.raises(ts.InvalidInputError, match="Ts"):
        ts.verify_sampled(m, [[[-1.0, -1.0]]], -0.1)
    with pytest.raises(ts.InvalidInputError, match="delay"):
        ts.verify_sampled(m, [[[-1.0, -1.0]]], 0.1, delay=-1.0)
    with pytest.raises(ts.InvalidInputError, match="K must"):
        ts.verify_sampled(m, [[[-1.0, -1.0, 0.0]]], 0.1)
    with pytest.raises(ts.InvalidInputError, match="continuous"):
        ts.verify_sampled(m.replace(dt=0.1), [[[-1.0, -1.0]]], 0.1)
    with pytest.raises(ts.InvalidInputError, match="sample_time"):
        ts.pdc_synthesis(m, ts.HalfPlane(1.0), sample_time=0.1)


def test_a_design_alone_is_verified_at_a_sample_time() -> None:
    """verify_sampled(design, Ts) / max_sample_time(design): the design brings its model and
    gains (issue 27: results know their model) — the same verdicts as the explicit form."""
    m = ts.TSModel.from_vertices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    d = ts.pdc_synthesis(m, ts.HalfPlane(0.5), max_gain=5.0)
    for Ts in (0.05, 5.0):
        assert ts.verify_sampled(d, Ts).status == ts.verify_sampled(m, d.K, Ts).status
    a, b = ts.max_sample_time(d), ts.max_sample_time(m, d.K)
    assert a.Ts == b.Ts and a.status == b.status == "feasible"
    import dataclasses
    with pytest.raises(ts.InvalidInputError, match="does not carry its model"):
        ts.verify_sampled(dataclasses.replace(d, model=None), 0.05)
