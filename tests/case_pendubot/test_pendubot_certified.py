"""The certified design (issue 14): the model derivation, the certificate by independent
checks, and its performance on the nonlinear plant."""

from __future__ import annotations

import numpy as np
import pendubot
import pytest
from pendubot.certified import _lookahead_matrix
from pendubot.plant import plant_rhs

import tstoolbox


def _pose_error(c: pendubot.CertifiedController, s: np.ndarray, ref: dict) -> np.ndarray:
    x = s[..., :8].copy()
    x[..., 0] -= ref["x"]
    x[..., 1] -= ref["y"]
    x[..., 4:6] -= ref["wheel"]
    return c.coordinates(x, s[..., 8], ref["theta"], ref["wheel"])


def test_error_coordinates_obey_the_ts_model_exactly(certified: pendubot.CertifiedDesign) -> None:
    """z' from finite differences of the *plant* (not the model code) equals
    J_d ε − ζ S e in the position rows, for a moving reference robot and random states."""
    c, p = certified.controller, certified.params
    rng = np.random.default_rng(3)
    s = rng.normal(size=(20, 9)) * [0.1, 0.1, 0.05, 0.05, 3, 3, 0.2, 0.2, 2]
    wref = rng.normal(size=(20, 2)) * 3
    aref = rng.normal(size=(20, 2))
    th_ref = rng.uniform(-3, 3, 20)
    x_ref = rng.normal(size=(20, 2)) * 0.1

    def ref_at(h: float) -> dict:
        # The reference robot moves with the same kinematics: one RK4 step of the plant.
        rs = np.zeros((20, 9))
        rs[:, 0:2], rs[:, 4:6], rs[:, 8] = x_ref, wref, th_ref
        k1 = plant_rhs(rs, aref, p)
        k2 = plant_rhs(rs + 0.5 * h * k1, aref, p)
        k3 = plant_rhs(rs + 0.5 * h * k2, aref, p)
        k4 = plant_rhs(rs + h * k3, aref, p)
        r1 = rs + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return {"x": r1[:, 0], "y": r1[:, 1], "theta": r1[:, 8], "wheel": r1[:, 4:6]}

    h = 1e-6
    alpha = rng.normal(size=(20, 2)) * 5
    ds = plant_rhs(s, alpha, p)
    zp = _pose_error(c, s + h * ds, ref_at(h))
    zm = _pose_error(c, s - h * ds, ref_at(-h))
    zdot = (zp - zm) / (2 * h)
    z = _pose_error(c, s, ref_at(0.0))
    zeta = p.r / p.w * (s[:, 4] - s[:, 5])
    Jd = _lookahead_matrix(p, certified.lookahead)
    expect = z[:, 4:6] @ Jd.T + zeta[:, None] * np.stack([z[:, 1], -z[:, 0]], axis=-1)
    np.testing.assert_allclose(zdot[:, 0:2], expect, rtol=1e-5, atol=1e-7)
    # ε' = α − α_ff (the feed-forward is the derivative of ω*)
    zeta_ref = p.r / p.w * (wref[:, 0] - wref[:, 1])
    ff = c.feedforward(s[:, 8], zeta, th_ref, zeta_ref, wref, aref)
    np.testing.assert_allclose(zdot[:, 4:6], alpha - ff, rtol=1e-5, atol=1e-6)


def test_certificate_holds_by_independent_checks(certified: pendubot.CertifiedDesign) -> None:
    d = certified
    assert d.status == "feasible" and d.lmi_check.holds
    assert d.radius <= 0.998 and d.time_constant <= 5.0
    P, rho, m, K = d.P, d.radius, d.model, d.K
    # Sampled memberships: the blended closed loop at frozen premises contracts V by rho².
    for zeta in np.linspace(-d.heading_rate_max, d.heading_rate_max, 41):
        h = m.memberships(np.array([zeta]))
        A, B = m.blend_weights(h)
        G = A + B @ np.tensordot(h, K, axes=(0, 0))
        D = G.T @ P @ G - rho**2 * P
        assert np.linalg.eigvalsh(0.5 * (D + D.T)).max() < 0
    # Switching simulation: premises jumping at random between the bounds every sample.
    rng = np.random.default_rng(0)
    z = rng.normal(size=(200, 8))
    for _ in range(300):
        h = rng.dirichlet([0.3, 0.3], size=200)
        A = np.einsum("nr,rij->nij", h, m.A)
        B = np.einsum("nr,rij->nij", h, m.B)
        Kb = np.einsum("nr,rij->nij", h, K)
        z_next = np.einsum("nij,nj->ni", A + B @ Kb, z)
        v0 = np.einsum("ni,ij,nj->n", z, P, z)
        v1 = np.einsum("ni,ij,nj->n", z_next, P, z_next)
        assert np.all(v1 <= rho**2 * v0 * (1 + 1e-9))
        z = z_next / np.sqrt(v1)[:, None]


def test_input_bound_and_domain(certified: pendubot.CertifiedDesign) -> None:
    d = certified
    assert d.input_bound <= pendubot.ACTUATOR_LIMITS.alpha_max
    # max ‖K_j z‖ over the x0 ellipsoid's invariant level set, recomputed: ‖K_j X^{1/2}‖ ≤ μ
    ev, V = np.linalg.eigh(d.X)
    Xh = (V * np.sqrt(ev)) @ V.T
    for Kj in d.K:
        assert np.linalg.norm(Kj @ Xh, 2) <= d.input_bound * (1 + 1e-6)
    # the Figure 3 state lies in the x0 ellipsoid and so in {V <= 1}
    z3 = np.array([0, 0, 0.15, 0.15, 0, 0, 0, 0.0])
    assert z3 @ d.P @ z3 <= 1.0
    # the domain's level set keeps |heading rate| <= Omega
    k = d.params.r / d.params.w
    c = np.array([0, 0, 0, 0, k, -k, 0, 0.0])
    assert np.sqrt(d.domain.level * c @ d.X @ c) <= d.heading_rate_max * (1 + 1e-9)


def test_bad_options_are_refused() -> None:
    with pytest.raises(tstoolbox.InvalidInputError, match="radius"):
        pendubot.certified_design(radius=1.0)
    with pytest.raises(tstoolbox.InvalidInputError, match="lookahead"):
        pendubot.certified_design(lookahead=-0.1)


def test_figure3_position_returns_within_10mm(certified: pendubot.CertifiedDesign) -> None:
    sim = pendubot.simulate_plant(certified.controller, pendubot.initial_state(), T=5.0, noise_std=10.0,
                                  scheme="velocity")
    pos = np.hypot(sim.signal("x")[0], sim.signal("y")[0])
    assert pos[-1] < 0.010
    assert np.abs(sim.u).max() < pendubot.ACTUATOR_LIMITS.alpha_max


def test_tracking_first_quarter_meets_the_targets(certified: pendubot.CertifiedDesign) -> None:
    """15 s (through the tightest turn at 15 s) started on the trajectory with its velocity."""
    tr = pendubot.track_lemniscate(certified.controller, T=16.0, noise_std=10.0, start="moving")
    st = tr.stats
    assert st.rms_ex < 0.006 and st.rms_ey < 0.006
    assert max(st.max_ex, st.max_ey) < 0.015


def test_a_marginal_problem_is_never_called_infeasible(certified: pendubot.CertifiedDesign) -> None:
    """The certified problem is feasible at x_bound = 1e4 (λmax(X) ≈ 9997), so it is at 1e5
    too, and at 3e3 a solution with margin 4.7e-7 exists. Solved without state scaling, the
    first answers there are short of the margin; the old Farkas check, taken at a reference
    scale in the coordinates of the solve, called them "infeasible" (docs/verdicts.md). Now
    they are "inaccurate" without scaling and "feasible" with the default scaling (the
    retry in the answer's own scaling). Both answers are re-checked here."""
    import warnings

    # the problem certified_design solves: its model with the slab and
    # invariant_ellipsoid="unconstrained" has the LMIs of the model without it (keeping the
    # input bound's invariant ellipsoid inside |ζ| ≤ Ω is infeasible: solve_on_the_slab)
    model = certified.model.replace(validity=None)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="input_bound/output_bound hold")
        for xb in (3e3, 1e5):
            d = tstoolbox.pdc_synthesis(model, tstoolbox.Disk(0.0, certified.radius),
                                        x0=certified.x0, input_bound=certified.input_bound, x_bound=xb,
                                        objective="margin")  # the case's margin design
            assert d.status == "feasible", (xb, d.certificate.message)
            X = np.asarray(d.certificate.X)
            assert np.linalg.eigvalsh(X).max() <= xb * (1 + 1e-9)
            G = certified.model.A + certified.model.B @ d.K  # vertex loops (2 vertices, common premise)
            Xh = np.linalg.cholesky(X)
            gains = np.linalg.norm(np.linalg.solve(Xh, G @ Xh), 2, axis=(1, 2))
            assert gains.max() < certified.radius, gains
            raw = tstoolbox.pdc_synthesis(model, tstoolbox.Disk(0.0, certified.radius),
                                          x0=certified.x0, input_bound=certified.input_bound,
                                          x_bound=xb, scaling=None, objective="margin")
            assert raw.status != "infeasible", (xb, raw.certificate.message)


def test_tracking_from_rest_meets_the_targets(certified: pendubot.CertifiedDesign) -> None:
    """Issue 24 item 3: the default start is from rest with the 4 s speed ramp and the
    equilibrium-lean pitch references; 12 s (ramp, then through the first turn) with input noise
    σ = 10 rad/s² stays within the from-rest targets (≤ 4 mm RMS, ≤ 10 mm max; measured
    over 60 s: 1.0/0.8 mm RMS, 3.4 mm max)."""
    tr = pendubot.track_lemniscate(certified.controller, T=12.0, noise_std=10.0)
    st = tr.stats
    assert tr.start == "rest" and tr.sim.states[0, 0, 4:6].tolist() == [0.0, 0.0]
    assert st.rms_ex < 0.004 and st.rms_ey < 0.004
    assert max(st.max_ex, st.max_ey) < 0.010
    # the pitch reference is the equilibrium of the pitch rows (11) under the reference acceleration
    s = pendubot.sigmas()
    A_p = np.array([[s["sigma1"], s["sigma2"]], [s["sigma4"], s["sigma5"]]])
    b = np.array([s["sigma3"], s["sigma6"]])
    lean = -np.linalg.solve(A_p, np.outer(b, tr.ref.alpha_R + tr.ref.alpha_L)).T
    assert 0 < np.abs(lean).max() < np.deg2rad(1.0)
    # without the lean reference the feedback fights the feed-forward during the ramp
    off = pendubot.track_lemniscate(certified.controller, T=12.0, noise_std=10.0, lean=False)
    assert max(off.stats.max_ex, off.stats.max_ey) > 2 * max(st.max_ex, st.max_ey)
