"""The torque-level plant (issue 14 item 3): the Lagrange model checked against independent
computations (energy, power, the acceleration-level plant, a direct linear solve), the
reaction torque's effect on the pitch, and the margins sweep."""

from __future__ import annotations

import numpy as np
import pendubot
import pytest
from pendubot.plant import plant_rhs
from pendubot.torque import (
    ASSUMED,
    TorquePlant,
    _accelerations,
    _bias,
    _kinematics,
    _mass,
    _rhs,
    _torque_map,
    energy,
    ideal_torque,
    simulate_torque_plant,
    torque_margins,
    torque_rhs,
)

import tstoolbox


def _states(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    s = rng.normal(size=(n, 9))
    s[:, 2:4] *= 0.5
    return s


@pytest.mark.parametrize("reaction", [True, False])
def test_closed_form_equals_a_direct_solve_of_the_lagrange_equations(reaction: bool) -> None:
    k = TorquePlant(reaction=reaction).constants()
    s, tau = _states(20, 1), np.random.default_rng(2).normal(size=(20, 2))
    M = _mass(s[:, 2], s[:, 3], k)
    ref = np.linalg.solve(M, (_bias(s, k) + tau @ _torque_map(k).T)[..., None])[..., 0]
    got = _accelerations(s, tau, k)
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_allclose(_rhs(s, tau, k), _kinematics(s, ref, k), rtol=1e-10,
                               atol=1e-12 * np.abs(ref).max())
    # M is the Hessian of the kinetic energy in the rates (energy() is written independently)
    qd = s[:, [4, 5, 6, 7]]
    T = energy(s, plant=TorquePlant(reaction=reaction)) - k["g"] * (
        k["c1"] * np.cos(s[:, 2]) + k["c2"] * np.cos(s[:, 3]))
    np.testing.assert_allclose(T, 0.5 * np.einsum("ni,nij,nj->n", qd, M, qd), rtol=1e-12)


def test_energy_is_conserved_without_torque_and_power_balances_with_it() -> None:
    s0 = np.array([0.0, 0.0, 0.3, -0.2, 1.0, -0.5, 0.5, -1.0, 0.3])
    for reaction in (True, False):
        pl = TorquePlant(reaction=reaction)
        k, z = pl.constants(), np.zeros(2)
        x, h = s0.copy(), 1e-3
        for _ in range(1000):  # 1 s of RK4, the robot falls through large angles
            k1 = _rhs(x, z, k)
            k2 = _rhs(x + h / 2 * k1, z, k)
            k3 = _rhs(x + h / 2 * k2, z, k)
            k4 = _rhs(x + h * k3, z, k)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        assert abs(x[2] - s0[2]) > 0.5  # it moved a lot
        E0 = float(energy(s0, plant=pl))
        assert abs(float(energy(x, plant=pl)) - E0) <= 1e-6 * abs(E0)
        # dE/dt = τ_R (φ_R' − κ θ1') + τ_L (φ_L' − κ θ1'), by a central difference along the flow
        tau = np.array([0.05, -0.03])
        d = torque_rhs(s0, tau, plant=pl)
        eps = 1e-6
        dE = (energy(s0 + eps * d, plant=pl) - energy(s0 - eps * d, plant=pl)) / (2 * eps)
        kap = 1.0 if reaction else 0.0
        power = tau[0] * (s0[4] - kap * s0[6]) + tau[1] * (s0[5] - kap * s0[6])
        assert float(dE) == pytest.approx(power, rel=1e-6)


def test_without_reaction_and_an_ideal_speed_loop_it_is_the_acceleration_plant(
        certified: pendubot.CertifiedDesign) -> None:
    # pointwise: the computed torque reproduces plant_rhs exactly
    k = TorquePlant(reaction=False).constants()
    s, a = _states(10, 3), np.random.default_rng(4).normal(scale=50.0, size=(10, 2))
    d = torque_rhs(s, ideal_torque(s, a, k), plant=TorquePlant(reaction=False))
    np.testing.assert_allclose(d, plant_rhs(s, a), rtol=1e-9, atol=1e-9)
    # closed loop: the same run as the acceleration-scheme simulation
    x0 = pendubot.initial_state(0.1, 0.05)
    ref = pendubot.simulate_plant(certified.controller, x0, T=0.5, scheme="acceleration")
    sim = simulate_torque_plant(certified.controller, x0, T=0.5,
                                plant=TorquePlant(reaction=False, loop="ideal"), n_sub=5)
    np.testing.assert_allclose(sim.states, ref.states, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(sim.u, ref.u, rtol=1e-9, atol=1e-8)


def test_reaction_torque_raises_the_pitch_input_gain() -> None:
    # the linearized body row with the wheels prescribed (module docstring), from the computed
    # torque at the upright: θ'' per unit s'' and per unit tilt
    p = pendubot.Parameters()
    for kap, reaction in ((0.0, False), (1.0, True)):
        k = TorquePlant(reaction=reaction).constants(p)
        s0 = np.zeros(9)
        a = np.array([1.0, 1.0]) / (p.r / 2) / 2  # s'' = 1 m/s²
        tq = ideal_torque(s0, a, k)
        acc = _accelerations(s0, tq, k)[2:]
        M0 = pendubot.upright_mass_matrix(p)
        c1, c2 = p.m1 * p.l1 + p.m2 * p.L1, p.m2 * p.l2
        I_a = ASSUMED["m_w"] * p.r**2 + ASSUMED["I_w"]
        Mr = M0 + kap * np.array([[p.r * c1, p.r * c2], [0.0, 0.0]])
        b = np.array([c1 + kap * (p.r * (p.m1 + p.m2) + 2 * I_a / p.r), c2])
        np.testing.assert_allclose(acc, -np.linalg.solve(Mr, b), rtol=1e-10)
        if not reaction:  # the paper's σ3, σ6 (per unit α_R + α_L = 2 s''/r)
            sg = pendubot.sigmas(p)
            np.testing.assert_allclose(acc, [sg["sigma3"] * 2 / p.r, sg["sigma6"] * 2 / p.r],
                                       rtol=1e-10)
    ratio = (c1 + p.r * (p.m1 + p.m2) + 2 * I_a / p.r) / c1
    assert ratio == pytest.approx(1.54, abs=0.01)


def test_margins_sweep_and_the_speed_loop(certified: pendubot.CertifiedDesign,
                                          pdc: pendubot.PDC) -> None:
    m = torque_margins(certified.controller, label="certified", reaction=False, T=2.0,
                       sweeps={"delay": (0.0, 1.0, 4.0), "stall_torque": (0.6, 0.02)})
    assert m.nominal_success
    assert m.success["delay"].tolist() == [True, True, False]
    assert m.success["stall_torque"].tolist() == [True, False]
    assert m.limits == {"delay": 1.0, "stall_torque": 0.6}
    assert "certified" in repr(m)
    # the PI speed loop (2 ms) behaves like the first-order 2 ms lag of simulate_plant's Figure 4
    # scheme (wheel speed and tilt within 6 %) when the reaction torque is left out — and not at
    # all when it is in
    x0 = pendubot.initial_state(0.05, 0.05)
    a = pendubot.simulate_plant(pdc, x0, T=0.5, scheme="velocity", tau=0.002)
    for reaction, close in ((False, True), (True, False)):
        b = simulate_torque_plant(pdc, x0, T=0.5, plant=TorquePlant(reaction=reaction,
                                                                   loop="absolute"))
        dw = np.abs(a.states[0, :, 4] - b.states[0, :, 4]).max() / np.abs(a.states[0, :, 4]).max()
        dt = np.abs(a.states[0, :, 2] - b.states[0, :, 2]).max() / 0.05
        assert (max(dw, dt) <= 0.06) == close, (reaction, dw, dt)
    assert b.peak_tau[0] > 0


def test_bad_arguments() -> None:
    with pytest.raises(tstoolbox.InvalidInputError, match="loop"):
        TorquePlant(loop="fast")
    with pytest.raises(tstoolbox.InvalidInputError, match="stall_torque"):
        TorquePlant(stall_torque=-1.0)
    with pytest.raises(tstoolbox.InvalidInputError, match="delay"):
        simulate_torque_plant(lambda x, t: np.zeros((1, 2)), np.zeros(9), T=0.1, delay=-1)
    with pytest.raises(tstoolbox.InvalidInputError, match="sweeps"):
        torque_margins(lambda x, t: np.zeros((x.shape[0], 2)), sweeps={"wind": (1.0,)})
    with pytest.raises(tstoolbox.InvalidInputError, match="state"):
        torque_rhs(np.zeros(8), [0.0, 0.0])
