"""H∞ / L2 gain: analysis against the frequency-domain norm, synthesis against frozen-vertex
norms and switching simulations (independent of the certificate code)."""

from __future__ import annotations

import control
import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError


def sweep_norm(A, B, C, D, dt=None, n=4000):
    """Largest singular value of the frequency response on a dense grid, refined (own code)."""
    nA = A.shape[0]

    def sv(w):
        s = np.exp(1j * w * dt) if dt else 1j * w
        G = C @ np.linalg.solve(s * np.eye(nA) - A, B) + D
        return np.linalg.svd(G, compute_uv=False)[0]

    if dt:
        grid = np.linspace(0.0, np.pi / dt, n)
    else:
        ev = np.abs(np.linalg.eigvals(A))
        grid = np.concatenate([[0.0], np.logspace(np.log10(ev.min() / 100 + 1e-9),
                                                  np.log10(ev.max() * 100 + 1e-9), n)])
    vals = np.array([sv(w) for w in grid])
    k = int(vals.argmax())
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    for _ in range(60):  # golden-section refinement around the grid maximum
        a = lo + 0.382 * (hi - lo)
        b = lo + 0.618 * (hi - lo)
        if sv(a) > sv(b):
            hi = b
        else:
            lo = a
    return max(vals.max(), sv(0.5 * (lo + hi)))


@pytest.mark.parametrize("discrete", [False, True])
def test_one_vertex_analysis_equals_hinf_norm(discrete: bool) -> None:
    rng = np.random.default_rng(3)
    n, m, nw, nz = 3, 1, 2, 2
    A = rng.normal(size=(n, n))
    dt = 0.1 if discrete else None
    if discrete:
        A = 0.9 * A / np.abs(np.linalg.eigvals(A)).max()
    else:
        A = A - (np.linalg.eigvals(A).real.max() + 0.5) * np.eye(n)
    B, Bw = rng.normal(size=(n, m)), rng.normal(size=(n, nw))
    Cz, Dzw, Dzu = rng.normal(size=(nz, n)), 0.1 * rng.normal(size=(nz, nw)), rng.normal(size=(nz, m))
    K = np.zeros((1, m, n))
    model = ts.TSModel.from_vertices(A[None], B, dt=dt)
    res = ts.hinf_analysis(model, K, Bw=Bw, Cz=Cz, Dzu=Dzu, Dzw=Dzw, gamma_rtol=1e-3)
    assert res.status == "feasible" and res.certificate.feasible
    ref = float(control.norm(control.ss(A, Bw, Cz, Dzw, dt if dt else 0), p="inf"))
    swp = sweep_norm(A, Bw, Cz, Dzw, dt)
    assert swp <= ref * (1 + 1e-6)
    assert abs(swp - ref) <= 1e-4 * ref
    # certified γ is an upper bound, tight to 0.2 % (closer than ~1e-4 the required relative
    # margin 1e-7 of the strict LMIs cannot be met: the margin vanishes as γ → ‖G‖∞)
    assert ref * (1 - 1e-9) <= res.gamma <= ref * (1 + 2e-3)
    assert res.gamma_lower <= ref * (1 + 1e-9) or not res.lower_proved


def test_one_vertex_with_feedback_and_checked_gamma() -> None:
    A = np.array([[0.0, 1.0], [2.0, -0.5]])
    B = np.array([[0.0], [1.0]])
    K = np.array([[[-6.0, -3.0]]])
    model = ts.TSModel.from_vertices(A[None], B)
    Bw, Cz, Dzu = np.array([[0.0], [1.0]]), np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0], [0.2]])
    res = ts.hinf_analysis(model, K, Bw=Bw, Cz=Cz, Dzu=Dzu, gamma_rtol=1e-3)
    Acl, Ccl = A + B @ K[0], Cz + Dzu @ K[0]
    ref = sweep_norm(Acl, Bw, Ccl, np.zeros((2, 1)))
    assert ref <= res.gamma <= ref * (1 + 2e-3)
    # the certificate's LMIs are checked at the reported γ (not at the last bisection value)
    assert res.certificate.extra["gamma"] >= res.gamma
    assert f"γ = {res.gamma:.6g}" in res.certificate.description
    assert all(c.satisfied for c in res.certificate.lmis)
    # independent re-check in numpy of the continuous BRL at the reported γ, P = X⁻¹
    P = np.asarray(res.P)
    g = res.gamma
    M = np.block([[Acl.T @ P + P @ Acl, P @ Bw, Ccl.T],
                  [Bw.T @ P, -g * np.eye(1), np.zeros((1, 2))],
                  [Ccl, np.zeros((2, 1)), -g * np.eye(2)]])
    assert np.linalg.eigvalsh(M)[-1] < 0
    # a γ below the frozen norm is refused with a checked Farkas certificate
    low = ts.hinf_analysis(model, K, Bw=Bw, Cz=Cz, Dzu=Dzu, gamma=0.9 * ref)
    assert low.status == "infeasible" and np.isnan(low.gamma)


def _two_rule(discrete: bool):
    A = np.array([[[0.0, 1.0], [1.0, -0.2]], [[0.0, 1.0], [3.0, 0.1]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [0.6]]])  # distinct B: the double sum matters
    if discrete:
        dt = 0.05
        Ad = np.stack([np.eye(2) + dt * a for a in A])
        return ts.TSModel.from_vertices(Ad, dt * B, dt=dt), dt
    return ts.TSModel.from_vertices(A, B), None


def _simulate_l2(model, K, Bw, Cz, Dzu, rng, T=20.0, seed_w=0):
    """||z||/||w|| of the PDC loop under random switching memberships, x(0) = 0 (own code)."""
    r = model.n_vertices
    dt = model.dt
    steps = int(T / dt) if dt else int(T / 1e-3)
    h_dt = dt if dt else 1e-3
    # memberships switch every 5 steps to a fresh random point of the simplex (or a vertex)
    hs = rng.dirichlet(np.ones(r) * 0.3, size=steps // 5 + 1).repeat(5, axis=0)[:steps]
    t = np.arange(steps) * h_dt
    # disturbance: a chirp through the band where the loops resonate, then silence
    w = np.where(t < 0.6 * T, np.sin(2 * np.pi * (0.05 + 0.3 * t / T) * t), 0.0)[:, None]
    x = np.zeros(model.n_states)
    zz = ww = 0.0

    def f(x, h, wk):
        Ah = np.tensordot(h, model.A, 1)
        Bh = np.tensordot(h, model.B, 1)
        Kh = np.tensordot(h, K, 1)
        return Ah @ x + Bh @ (Kh @ x) + Bw @ wk

    def z_of(x, h, wk):
        return Cz @ x + Dzu @ (np.tensordot(h, K, 1) @ x)

    for k in range(steps):
        h, wk = hs[k], w[k]
        z = z_of(x, h, wk)
        zz += float(z @ z) * h_dt
        ww += float(wk @ wk) * h_dt
        if dt:
            x = f(x, h, wk)
        else:  # RK4 with h and w held over the step
            k1 = f(x, h, wk)
            k2 = f(x + 0.5 * h_dt * k1, h, wk)
            k3 = f(x + 0.5 * h_dt * k2, h, wk)
            k4 = f(x + h_dt * k3, h, wk)
            x = x + h_dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.sqrt(zz / ww)


@pytest.mark.parametrize("discrete", [False, True])
def test_synthesis_frozen_norms_and_switching_gain_below_gamma(discrete: bool) -> None:
    model, dt = _two_rule(discrete)
    Bw = np.array([[0.0], [1.0]]) * (dt or 1.0)
    Cz = np.array([[1.0, 0.0], [0.0, 0.0]])
    Dzu = np.array([[0.0], [0.5]])
    des = ts.hinf_synthesis(model, Bw=Bw, Cz=Cz, Dzu=Dzu, gamma_rtol=1e-2)
    assert des.status == "feasible" and des.conditions == "tanaka-wang"
    g = des.gamma
    K = np.asarray(des.K)
    # frozen closed loops at random memberships (own frequency sweep): all below γ
    rng = np.random.default_rng(0)
    worst = 0.0
    for h in rng.dirichlet(np.ones(2), size=12):
        Ah = np.tensordot(h, model.A, 1)
        Bh = np.tensordot(h, model.B, 1)
        Kh = np.tensordot(h, K, 1)
        worst = max(worst, sweep_norm(Ah + Bh @ Kh, Bw, Cz + Dzu @ Kh, np.zeros((2, 1)), dt, 800))
    assert worst <= g
    assert des.frozen_norms.max() <= g
    # simulated switching L2 gain: below γ (and not trivially small, so the check can fail)
    ratio = _simulate_l2(model, K, Bw, Cz, Dzu, rng, T=10.0 if discrete else 8.0)
    assert ratio <= g
    assert ratio >= 0.05 * g
    # the analysis of the designed gains certifies a γ no larger (to tolerance)
    ana = ts.hinf_analysis(model, K, Bw=Bw, Cz=Cz, Dzu=Dzu, gamma_rtol=1e-2)
    assert ana.status == "feasible" and ana.gamma <= g * (1 + 1.1e-2)  # both to rtol 1e-2


def test_relaxations_and_region() -> None:
    model, _ = _two_rule(False)
    kw = dict(Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0], [0.0, 0.0]], Dzu=[[0.0], [0.5]], gamma_rtol=1e-2)
    g_none = ts.hinf_synthesis(model, relaxation="none", **kw)
    g_tw = ts.hinf_synthesis(model, **kw)
    assert g_none.conditions == "none" and len(g_none.certificate.lmis) > len(
        g_tw.certificate.lmis)
    assert g_tw.gamma <= g_none.gamma * (1 + 2e-2)  # the relaxation is no more conservative
    d = ts.hinf_synthesis(model, region=ts.HalfPlane(1.0), **kw)
    assert d.status == "feasible" and d.gamma >= g_tw.gamma * (1 - 2e-2)
    K = np.asarray(d.K)
    for h in np.random.default_rng(1).dirichlet(np.ones(2), size=20):
        Acl = np.tensordot(h, model.A, 1) + np.tensordot(h, model.B, 1) @ np.tensordot(h, K, 1)
        assert np.linalg.eigvals(Acl).real.max() < -1.0
    assert "validity region" in d.summary() or "every membership" in d.summary()


def test_scaling_the_disturbance_scales_gamma() -> None:
    model, _ = _two_rule(False)
    K = np.array([[[-10.0, -5.0]], [[-15.0, -8.0]]])
    base = ts.hinf_analysis(model, K, Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0]], gamma_rtol=1e-3)
    for s in (1e-6, 1e6):
        big = ts.hinf_analysis(model, K, Bw=[[0.0], [s]], Cz=[[1.0, 0.0]], gamma_rtol=1e-3)
        assert big.status == "feasible"
        assert abs(big.gamma / s - base.gamma) <= 3e-3 * base.gamma


def test_bad_input_is_refused_early() -> None:
    model, _ = _two_rule(False)
    K = np.zeros((2, 1, 2))
    with pytest.raises(InvalidInputError, match="Bw"):
        ts.hinf_analysis(model, K, Bw=np.ones((3, 1)), Cz=[[1.0, 0.0]])
    with pytest.raises(InvalidInputError, match="Dzw"):
        ts.hinf_analysis(model, K, Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0]], Dzw=np.ones((2, 2)))
    with pytest.raises(InvalidInputError, match="finite"):
        ts.hinf_synthesis(model, Bw=[[0.0], [np.nan]], Cz=[[1.0, 0.0]])
    with pytest.raises(InvalidInputError, match="gama"):
        ts.hinf_synthesis(model, Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0]], gama=1.0)
    with pytest.raises(InvalidInputError, match="K must have shape"):
        ts.hinf_analysis(model, np.zeros((1, 1, 2)), Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0]])


def test_max_gain_keeps_the_design_analysable() -> None:
    model, _ = _two_rule(False)
    kw = dict(Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0], [0.0, 0.0]], Dzu=[[0.0], [0.05]],
              gamma_rtol=1e-2)
    free = ts.hinf_synthesis(model, **kw)
    capped = ts.hinf_synthesis(model, max_gain=20.0, **kw)
    assert capped.status == "feasible"
    assert np.linalg.norm(capped.K, 2, axis=(1, 2)).max() <= 20.0 * (1 + 1e-6)
    assert np.linalg.norm(free.K, 2, axis=(1, 2)).max() > 20.0
    assert capped.gamma >= free.gamma * (1 - 1e-2)  # a bound on the gains costs attenuation
    ana = ts.hinf_analysis(model, capped.K, **kw)
    assert ana.status == "feasible" and ana.gamma <= capped.gamma * (1 + 1.1e-2)
