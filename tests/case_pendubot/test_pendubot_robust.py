"""Monte Carlo over random robots (issue 14 item 4): vectorized runs equal single runs, the
success rule, and the two designs' rates."""

from __future__ import annotations

import numpy as np
import pendubot
import pytest
from pendubot.robust import VARIED_PARAMETERS, monte_carlo
from pendubot.simulate import run_plant

import tstoolbox


def test_vectorized_runs_equal_single_runs(pdc: pendubot.PDC) -> None:
    mc = monte_carlo(pdc, n=6, spread=0.15, seed=4, T=1.0)
    # Rebuild run 3 alone: its robot, its initial state and its noise (same draws, same order).
    rng = np.random.default_rng(4)
    factors = rng.uniform(0.85, 1.15, size=(6, len(VARIED_PARAMETERS)))
    np.testing.assert_array_equal(factors, mc.factors)
    th = np.stack([rng.uniform(-0.1, 0.1, 6), rng.uniform(-0.1, 0.1, 6), rng.uniform(-np.pi, np.pi, 6)], -1)
    noise = 10.0 * rng.standard_normal((6, 100, 2))
    i = 3
    p0 = pendubot.Parameters()
    robot = p0.replace(**{k: getattr(p0, k) * f for k, f in zip(VARIED_PARAMETERS, factors[i], strict=True)})
    sim = run_plant(lambda k, s: pdc(s[:, :8], s[:, 8]), pendubot.initial_state(*th[i]), T=1.0,
                    params=robot, scheme="velocity", noise=noise[i:i + 1])
    assert mc.final_position_error[i] == pytest.approx(np.hypot(*sim.states[0, -1, :2]), rel=1e-9)
    assert mc.peak_theta1[i] == pytest.approx(sim.peak("theta1")[0], rel=1e-9)


def test_both_designs_and_the_success_rule(pdc: pendubot.PDC, certified: pendubot.CertifiedDesign) -> None:
    paper = monte_carlo(pdc, n=40, seed=2, label="paper")
    cert = monte_carlo(certified.controller, n=40, seed=2, label="certified")
    for mc in (paper, cert):
        assert mc.success_rate >= 0.9
        np.testing.assert_array_equal(mc.success, mc.upright & mc.in_validity & mc.settled)
        assert "success" in repr(mc)
    # the certified design brings the robot back; the paper's leaves it centimetres away
    ok = paper.success & cert.success
    assert np.median(cert.final_position_error[ok]) < 0.005 < np.median(paper.final_position_error[ok])
    assert np.all(cert.peak_heading_rate[cert.success] <= certified.heading_rate_max)
    # a robot that falls is a failure, not a crash: no control at all
    zero = pendubot.PDC(np.zeros((4, 2, 8)), pdc.model)
    fell = monte_carlo(zero, n=5, seed=0, T=1.0)
    assert fell.success_rate == 0.0 and not fell.upright.any()


def test_bad_arguments(pdc: pendubot.PDC) -> None:
    with pytest.raises(tstoolbox.InvalidInputError, match="spread"):
        monte_carlo(pdc, n=2, spread=1.5)
    with pytest.raises(tstoolbox.InvalidInputError, match="n must"):
        monte_carlo(pdc, n=0)
