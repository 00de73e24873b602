"""Appendix A lemniscate: formulas checked by differentiation and by driving the kinematics."""

from __future__ import annotations

import numpy as np
import pytest
from pendubot import Parameters, lemniscate, point_velocity
from pendubot.paper import paper_omega_path
from scipy.integrate import solve_ivp

import tstoolbox

T = np.linspace(0.0, 60.0, 6001)


def test_path_and_derivatives() -> None:
    fine = np.linspace(0.0, 60.0, 600_001)  # dt = 1e-4 s: central differences to ~1e-8
    ref = lemniscate(fine)
    np.testing.assert_allclose(ref.x, np.sin(2 * np.pi / 60 * fine))
    np.testing.assert_allclose(ref.y, 0.5 * np.sin(4 * np.pi / 60 * fine))
    dt = fine[1] - fine[0]
    for val, der in ((ref.x, ref.vx), (ref.y, ref.vy), (ref.vx, ref.ax), (ref.vy, ref.ay),
                     (ref.heading, ref.omega), (ref.wheel_R, ref.alpha_R), (ref.wheel_L, ref.alpha_L)):
        fd = np.gradient(val, dt, edge_order=2)
        np.testing.assert_allclose(fd[1:-1], der[1:-1], atol=1e-6 * max(1.0, np.abs(der).max()))
    np.testing.assert_allclose(ref.v, np.hypot(ref.vx, ref.vy))
    # The heading is the direction of the velocity, without 2π jumps.
    np.testing.assert_allclose(np.cos(ref.heading) * ref.v, ref.vx, atol=1e-12)
    np.testing.assert_allclose(np.sin(ref.heading) * ref.v, ref.vy, atol=1e-12)
    assert np.abs(np.diff(ref.heading)).max() < 1e-4
    assert ref.heading[0] == pytest.approx(np.pi / 4)
    assert ref.heading[300_000] == pytest.approx(-5 * np.pi / 4)  # t = 30 s, crossing the origin


def test_omega_closed_form_and_paper_formula() -> None:
    ref = lemniscate(T)
    W = 2 * np.pi / 60
    s, c2 = np.sin(W * T), np.cos(2 * W * T)
    closed = -4 * 1.0 * 0.5 * W * (3 * s - 2 * s**3) / (c2 + 1 + 8 * 0.25 * c2**2)
    np.testing.assert_allclose(ref.omega, closed, atol=1e-15)
    # The extracted formula with one power of Ω is −dθ/dt; with Ω³ it is off by Ω².
    np.testing.assert_allclose(paper_omega_path(T, omega_power=1), -ref.omega, atol=1e-15)
    np.testing.assert_allclose(paper_omega_path(T, omega_power=3), -ref.omega * W**2, atol=1e-15)
    # The right lobe (first half period) is driven clockwise.
    assert np.all(ref.omega[1:3000] < 0) and np.all(ref.omega[3001:-1] > 0)


@pytest.mark.parametrize("p", [Parameters(), Parameters(P=0.05, w=0.3)])
def test_wheel_speeds_reproduce_the_path(p: Parameters) -> None:
    """Drive (4) with the reference wheel speeds: the displaced point runs at path + P(cos, sin)."""
    ref0 = lemniscate(np.array([0.0]), p)
    y0 = [ref0.x[0] + p.P * np.cos(ref0.heading[0]), ref0.y[0] + p.P * np.sin(ref0.heading[0]), ref0.heading[0]]

    def f(t: float, z: np.ndarray) -> list[float]:
        r = lemniscate(np.array([t]), p)
        xd, yd, td = point_velocity(z[2], r.wheel_R[0], r.wheel_L[0], p)
        return [float(xd), float(yd), float(td)]

    t_eval = np.linspace(0, 60, 121)
    sol = solve_ivp(f, (0, 60), y0, t_eval=t_eval, rtol=1e-10, atol=1e-12)
    ref = lemniscate(t_eval, p)
    np.testing.assert_allclose(sol.y[2], ref.heading, atol=1e-7)
    np.testing.assert_allclose(sol.y[0], ref.x + p.P * np.cos(ref.heading), atol=1e-7)
    np.testing.assert_allclose(sol.y[1], ref.y + p.P * np.sin(ref.heading), atol=1e-7)


def test_paper_wheel_formulas_turn_the_wrong_way() -> None:
    """Appendix A's ω_rL = (2v + wω)/2r, ω_rR = (2v − wω)/2r with ω = dθ/dt gives θ3' = −ω."""
    p = Parameters()
    ref = lemniscate(T, p)
    wL_paper = (2 * ref.v + p.w * ref.omega) / (2 * p.r)
    wR_paper = (2 * ref.v - p.w * ref.omega) / (2 * p.r)
    np.testing.assert_allclose(p.r / p.w * (wR_paper - wL_paper), -ref.omega, atol=1e-12)
    np.testing.assert_allclose(p.r / p.w * (ref.wheel_R - ref.wheel_L), ref.omega, atol=1e-12)


def test_lemniscate_rejects_bad_input() -> None:
    with pytest.raises(tstoolbox.TSToolboxError, match="amplitude_x"):
        lemniscate(T, amplitude_x=0.0)
    with pytest.raises(tstoolbox.TSToolboxError, match="t must contain only finite"):
        lemniscate([0.0, np.nan])


def test_start_from_rest_time_law_and_its_derivatives() -> None:
    """The ramped reference (issue 24 item 3): at rest with zero acceleration at t = 0, the
    chain-rule velocities/accelerations are the finite differences of the positions/speeds, and
    after the ramp it is the paper's reference ramp/2 seconds late."""
    from pendubot.trajectory import time_law

    ramp = 4.0
    fine = np.linspace(0.0, 12.0, 120_001)  # dt = 1e-4 s
    dt = fine[1] - fine[0]
    s, sd, sdd = time_law(fine, ramp)
    np.testing.assert_allclose(np.gradient(s, dt, edge_order=2), sd, atol=1e-7)
    np.testing.assert_allclose(np.gradient(sd, dt, edge_order=2)[1:-1], sdd[1:-1], atol=1e-6)
    assert sd[0] == sdd[0] == 0.0 and sd[-1] == 1.0 and s[-1] == pytest.approx(12.0 - ramp / 2)
    assert np.all(np.diff(sd) >= 0) and sdd.max() == pytest.approx(1.875 / ramp)
    ref = lemniscate(fine, ramp=ramp)
    for val, der in ((ref.x, ref.vx), (ref.y, ref.vy), (ref.vx, ref.ax), (ref.vy, ref.ay),
                     (ref.heading, ref.omega), (ref.wheel_R, ref.alpha_R), (ref.wheel_L, ref.alpha_L)):
        fd = np.gradient(val, dt, edge_order=2)
        np.testing.assert_allclose(fd[1:-1], der[1:-1], atol=1e-6 * max(1.0, np.abs(der).max()))
    for name in ("v", "vx", "vy", "ax", "ay", "omega", "wheel_R", "wheel_L", "alpha_R", "alpha_L"):
        assert getattr(ref, name)[0] == 0.0, name
    late = lemniscate(fine[fine >= ramp] - ramp / 2)
    np.testing.assert_allclose(ref.x[fine >= ramp], late.x, atol=1e-12)
    np.testing.assert_allclose(ref.wheel_R[fine >= ramp], late.wheel_R, atol=1e-12)
    np.testing.assert_allclose(lemniscate(fine, ramp=0.0).x, lemniscate(fine).x)
    with pytest.raises(tstoolbox.TSToolboxError, match="ramp"):
        time_law(fine, -1.0)
