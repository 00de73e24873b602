"""Pendubot case study in a dozen lines: the paper's design, verified, then simulated.

Run: ``python examples/pendubot_quickstart.py`` (about 5 s). The full study, with figures and
the comparison with the paper, is ``pendubot all --out pendubot-results``.
"""

from __future__ import annotations

import numpy as np
import pendubot

design = pendubot.paper_design()  # Table 2, ZOH 10 ms, LQR per vertex, verify on |z| < 1.0005
print(design.summary())
assert design.status == "feasible" and design.lmi_check.holds
assert not design.asymptotically_stable  # rho = (0, 0) is in the box: x, y uncontrollable there

pdc = pendubot.PDC(design.K, design.model)  # u = sum_j h_j(cos th3, sin th3) K_j x

# Figure 3 scenario on the full nonlinear plant, plus 200 random initial conditions (vectorized).
rng = np.random.default_rng(0)
x0 = np.vstack([
    pendubot.initial_state(),  # theta1 = theta2 = 0.15 rad, theta3 = pi/4
    pendubot.initial_state(rng.uniform(-0.1, 0.1, 200), rng.uniform(-0.1, 0.1, 200), rng.uniform(-np.pi, np.pi, 200)),
])
sim = pendubot.simulate_plant(pdc, x0, T=5.0, noise_std=10.0, seed=0)
peak1, peak2 = np.rad2deg(sim.peak("theta1")), np.rad2deg(sim.peak("theta2"))
print(f"Figure 3 scenario: peak |theta1| = {peak1[0]:.1f} deg, peak |theta2| = {peak2[0]:.1f} deg")
print(f"200 random starts within +-5.7 deg: {sim.within(10.0)[1:].mean():.0%} stay within +-10 deg")
assert peak2[0] < 10.0  # the pendulum is caught ...
assert np.all(np.abs(np.rad2deg(sim.states[:, -1, 2:4])) < 0.5)  # ... and every run settles

# Five seconds of the lemniscate (the full run is 60 s: pendubot track).
res = pendubot.track_lemniscate(pdc, T=5.0)
print(res.stats)
assert res.stats.peak_theta1 < np.deg2rad(10.0)
