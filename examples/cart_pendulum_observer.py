"""Inverted pendulum on a cart: only the angle is measured — a PDC observer and output feedback.

Measured-premise theorems need memberships computed from the *measurement*. In the exact model
of examples/cart_pendulum_model.py the premise z1 contains the angular velocity x2 (the
centrifugal term), which is not measured here, so we use Tanaka & Wang's classic two-rule model,
whose membership h1(x1) depends on the angle alone (the same two-rule model as in
examples/cart_pendulum_pdc.py; an approximation of the plant — the certificates below are
statements about this TS model).

1. [observer_synthesis][tstoolbox.observer_synthesis] with decay rate 3 and gains ‖L_i‖ ≤ 200
   (``max_gain``; without it the margin-maximizing solve returns gains of ~5000): the error of
   the TS model decays like ``√κ(P) e^{−3t}`` for every membership — checked by simulating the
   TS model with the memberships the nonlinear run produces, and under random switching.
2. [output_feedback_synthesis][tstoolbox.output_feedback_synthesis]: PDC on the estimate; the
   joint loop (state, error) is verified with one quadratic Lyapunov function; the nonlinear
   plant is balanced from 30° with the observer started at zero.

Run: ``python examples/cart_pendulum_observer.py``.
"""

from __future__ import annotations

# --8<-- [start:observer]
import numpy as np
import scipy.linalg as sla
from cart_pendulum_model import den, g, plant, sinc, two_rule

import tstoolbox as ts

C = np.array([[1.0, 0.0]])  # y = angle
a21 = two_rule.A[:, 1, 0]


def memberships(y: float) -> np.ndarray:
    """h(y): the blend reproducing a21(x1) = g sinc(x1)/den(x1) (in [0, 1] for |x1| <= 88°)."""
    h1 = (g * sinc(y) / den(y) - a21[1]) / (a21[0] - a21[1])
    return np.array([h1, 1.0 - h1])


obs = ts.observer_synthesis(two_rule, C, decay_rate=3.0, max_gain=200.0)
print(obs)
print(obs.summary().splitlines()[0])
L = np.asarray(obs.L)
print("observer gains L_i:", L[:, :, 0].round(2).tolist())
# --8<-- [end:observer]

# --8<-- [start:feedback]
of = ts.output_feedback_synthesis(two_rule, C, controller={"decay_rate": 0.5, "max_gain": 5000.0},
                                  observer={"decay_rate": 3.0, "max_gain": 200.0})
print(of)
# PDC on the estimate, memberships from the measured angle: the two-rule blend written as a premise
# z = −a21(y) on [−a21[0], −a21[1]] (its lower bound is rule 1, the linearization)
z_meas = ts.Premise("a21", (-a21[0], -a21[1]), func=lambda x, e: -g * sinc(x[..., 0]) / den(x[..., 0]))
two_rule_z = two_rule.replace(premises=[z_meas])
ctl = ts.ObserverController(of, two_rule_z, premise_fn=lambda y: -g * sinc(y) / den(y))
run = ts.simulate(lambda x, u: plant(x, u[:, 0]), ctl, [np.deg2rad(30.0), 0.0], T=10.0,
                  measurement=C, output_dt=0.01, n_sub=4)  # observer started at x̂ = 0
t, s = run.t, np.hstack([run.x[0], run.xhat[0]])
print(f"nonlinear plant from 30°, observer from 0: |x(10 s)| = {np.abs(s[-1, :2]).max():.1e}, "
      f"|x − x̂|(10 s) = {np.abs(s[-1, :2] - s[-1, 2:]).max():.1e}")
# --8<-- [end:feedback]


def check_error_decay() -> None:
    """The TS model's estimation error under the memberships of the nonlinear run (measured),
    and under random switching: ‖e(t)‖ <= √κ(P) e^{−3t} ‖e(0)‖ (exact propagation)."""
    P = np.asarray(obs.P)
    bound = np.sqrt(obs.condition_number)
    dt = t[1] - t[0]
    rng = np.random.default_rng(0)
    runs = {
        "nonlinear-run memberships": np.array([memberships(y) for y in s[:, 0]]),
        "random switching": rng.dirichlet([0.3, 0.3], size=len(t)),
    }
    for name, hs in runs.items():
        G = np.stack([np.tensordot(h, two_rule.A, 1) - np.tensordot(h, L, 1) @ C for h in hs])
        Phi = sla.expm(G * dt)
        e = np.array([0.4, -1.0])
        e0, V0 = np.linalg.norm(e), e @ P @ e
        for k in range(len(hs) - 1):
            e = Phi[k] @ e
            tk = (k + 1) * dt
            assert np.linalg.norm(e) <= bound * np.exp(-3.0 * tk) * e0 * (1 + 1e-9), name
            assert e @ P @ e <= V0 * np.exp(-6.0 * tk) * (1 + 1e-9), name
        print(f"{name}: ‖e(10 s)‖ = {np.linalg.norm(e):.1e} <= "
              f"{bound * np.exp(-30.0) * e0:.1e} (certified)")


if __name__ == "__main__":
    assert obs.status == "feasible" and obs.L.shape == (2, 2, 1)
    assert np.linalg.norm(obs.L, 2, axis=(1, 2)).max() <= 200.0 * (1 + 1e-6)
    assert obs.conditions == "diagonal"  # C is common: the double sum is a single sum
    check_error_decay()
    assert of.status == "feasible" and of.certificate.X.shape == (4, 4)
    assert not run.diverged.any() and not run.left_box.any() and np.abs(s[-1, :2]).max() < 1e-4
    assert np.abs(s[:, 0]).max() <= np.deg2rad(88.0)  # h1 stayed in [0, 1]
    print("cart_pendulum_observer: all checks passed")
