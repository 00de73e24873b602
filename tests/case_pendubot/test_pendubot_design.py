"""The paper's design: gains, vertex order, certificate and what it does (not) prove."""

from __future__ import annotations

import control
import numpy as np
import pendubot
import pytest
import scipy.linalg
from pendubot import PAPER_Q, PAPER_R, compare_gains, linear_model

import tstoolbox


def test_gains_are_negated_vertex_dlqr_in_paper_order(design: pendubot.PaperDesign) -> None:
    assert design.K.shape == (4, 2, 8)
    lpv = linear_model()
    corners = [(-1, -1), (-1, 1), (1, -1), (1, 1)]  # h1…h4: premise 1 (cos) is the major bit
    for i, z in enumerate(corners):
        Ad, Bd = tstoolbox.zoh(*lpv.evaluate(np.array(z, float)), 0.01)
        # LQR optimality, checked without a Riccati solver: evaluate the policy (Lyapunov
        # equation), then the greedy gain for that cost must be the gain itself.
        Kd = design.K[i]
        G = Ad + Bd @ Kd
        P = scipy.linalg.solve_discrete_lyapunov(G.T, PAPER_Q + Kd.T @ PAPER_R @ Kd)
        K_greedy = -np.linalg.solve(PAPER_R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
        np.testing.assert_allclose(K_greedy, Kd, rtol=1e-6, atol=1e-6 * np.abs(Kd).max())
        # control.dlqr in the unscaled coordinates with scipy's balanced Riccati solver agrees
        # to 1e-6 (slycot's, which python-control picks when installed, is 0.3 % off on the x, y
        # gains; tstoolbox pins method="scipy")
        K, _, _ = control.dlqr(Ad, Bd, PAPER_Q, PAPER_R, method="scipy")
        np.testing.assert_allclose(Kd, -K, rtol=1e-6, atol=1e-6)


def test_certificate_and_independent_recheck(design: pendubot.PaperDesign) -> None:
    assert design.status == "feasible"
    assert design.radius == pytest.approx(1.0005)
    assert design.certificate.conditions == "tanaka-wang"  # H_i differ after ZOH
    assert design.lmi_check.holds and design.lmi_check.n_conditions == 4 + 6
    # Our own Lyapunov test with P = X⁻¹: Gᵀ P G ≼ ρ² P for every diagonal and pair term.
    P = np.linalg.inv(design.X)
    m, K, rho = design.model, design.K, design.radius
    G = m.A[:, None] + m.B[:, None] @ K[None, :]
    terms = [G[i, i] for i in range(4)] + [0.5 * (G[i, j] + G[j, i]) for i in range(4) for j in range(i + 1, 4)]
    for Gm in terms:
        D = Gm.T @ P @ Gm - rho**2 * P
        assert np.linalg.eigvalsh(0.5 * (D + D.T)).max() < 0
    # …and it can certify nothing below 1: the box contains ρ = (0, 0), where z = 1 is a pole.
    assert not design.asymptotically_stable
    assert 1.0 <= design.min_radius <= design.radius
    assert design.box_spectral_radius == pytest.approx(1.0, abs=1e-12)
    assert design.circle_spectral_radius < 1.0
    assert (design.ctrb_rank_origin, design.ctrb_rank_circle) == (6, 8)


def test_same_gains_on_the_whole_circle_are_schur_but_slow(design: pendubot.PaperDesign) -> None:
    th = np.linspace(-np.pi, np.pi, 73)
    mod = np.sort(np.abs(np.linalg.eigvals(design.closed_loop(theta3=th))), axis=-1)
    assert np.all(mod[:, -1] < 1.0)
    # Longitudinal mode: time constant tens of seconds; lateral: thousands (P = 1 mm lever).
    tc = -design.Ts / np.log(mod[:, -2:])
    assert np.all((tc[:, 0] > 10) & (tc[:, 0] < 200))
    assert np.all(tc[:, 1] > 1000)


def test_comparison_with_paper_sign_free(design: pendubot.PaperDesign) -> None:
    cmp = compare_gains(design.K)
    assert cmp.pattern_match  # which of x/y and ω_R/ω_L is the large gain, vertex by vertex
    # |K1| = |K4| and |K2| = |K3| as in the paper; the pitch columns are vertex-independent.
    np.testing.assert_allclose(np.abs(design.K[0]), np.abs(design.K[3]), rtol=1e-6)
    np.testing.assert_allclose(np.abs(design.K[1]), np.abs(design.K[2]), rtol=1e-6)
    np.testing.assert_allclose(design.K[:, :, 2:4], design.K[:1, :1, 2:4].repeat(4, 0).repeat(2, 1), rtol=1e-6)
    assert "| K1 | alpha_R |" in cmp.markdown()


def test_pdc_rejects_bad_gains(design: pendubot.PaperDesign) -> None:
    with pytest.raises(tstoolbox.TSToolboxError, match=r"\(4, 2, 8\)"):
        pendubot.PDC(np.zeros((4, 8, 2)), design.model)


def test_body_frame_design_is_heading_invariant_and_schur() -> None:
    bf = pendubot.body_frame_design()
    th = np.linspace(-np.pi, np.pi, 37)
    pdc = pendubot.PDC(bf.K, bf.model)
    Kb = pdc.gain_at(th)
    c, s = np.cos(th), np.sin(th)
    Rt = np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)  # R(θ3)ᵀ
    np.testing.assert_allclose(Kb[:, :, :2], bf.K0[None, :, :2] @ Rt, atol=1e-9)
    np.testing.assert_allclose(Kb[:, :, 2:], np.broadcast_to(bf.K0[:, 2:], Kb[:, :, 2:].shape), atol=1e-9)
    # The frozen loops on the circle are similar to one LTI loop: same spectrum, radius < 1.
    ev = np.sort(np.abs(np.linalg.eigvals(pendubot.design.closed_loop_matrix(bf.model, bf.K, theta3=th))), axis=-1)
    np.testing.assert_allclose(ev, np.broadcast_to(ev[0], ev.shape), atol=1e-9)
    assert ev.max() == pytest.approx(bf.spectral_radius) and bf.spectral_radius < 1.0
    # Lyapunov decrease of the LTI loop in body coordinates (θ3 = 0).
    G0 = pendubot.design.closed_loop_matrix(bf.model, bf.K, theta3=np.array(0.0))
    D = G0.T @ bf.P @ G0 - bf.P
    assert np.linalg.eigvalsh(0.5 * (D + D.T)).max() < 0
