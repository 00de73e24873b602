"""Inverted pendulum on a cart: PDC design on the exact TS model, checked on the nonlinear plant.

Uses the exact four-vertex model of examples/cart_pendulum_model.py (valid on |x1| <= 88°,
|x2| <= 3 rad/s; the input matrix differs between vertices, so the pairwise conditions are
needed). Three designs:

1. Continuous time, decay rate 0.5 and gains limited to ‖K_i‖ <= 5000 (``max_gain``): without the
   limit, the margin-maximizing solve returns gains of ~1e5 N/rad. Checks: the frozen closed loop
   at random premise points has all poles left of −0.5 and satisfies the Lyapunov decrease
   V' <= −2·0.5·V; a simulation of the *nonlinear* plant started on the largest Lyapunov level
   set inside the validity box stays in the box and decays at least as fast as the certificate
   says.
2. Discrete time (ZOH, 20 ms), stability disk: feasible by synthesis ...
3. ... while the per-vertex LQR gains (Q = diag(1, 0.1), R = 1e-3) cannot be certified: the
   smallest radius with a common Lyapunov matrix is about 1.72 > 1 (``lqr_then_verify``).
4. The classic design on Tanaka & Wang's *two-rule* model, blended with the membership that
   reproduces a21(x1) exactly: it balances the nonlinear plant from up to 88° in simulation, but
   its certificate is a statement about the two-rule approximation, not about the plant.

Run: ``python examples/cart_pendulum_pdc.py``; docs/design.md walks through it.
"""

from __future__ import annotations

# --8<-- [start:design]
import numpy as np
from cart_pendulum_model import (  # the model page's script
    X1_MAX,
    X2_MAX,
    den,
    dmodel,
    g,
    model,
    plant,
    sinc,
    two_rule,
)

import tstoolbox as ts

alpha = 0.5
design = ts.pdc_synthesis(model, region=ts.HalfPlane(alpha), max_gain=5000.0)
print(design)
print(design.summary())
K, P = np.asarray(design.K), np.asarray(design.P)
print("gains K_i = [k_angle, k_rate] (N/rad, N·s/rad):")
print(K[:, 0, :].round(1))


pdc = ts.PDCController(model, design)  # u = Σ_j h_j(z(x)) K_j x, premises from the state


def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The nonlinear plant on a batch: x (N, 2), u (N, 1)."""
    return plant(x, u[:, 0])


# --8<-- [end:design]


def check_design() -> None:
    cert = design.certificate
    assert design.status == "feasible" and cert.feasible
    assert cert.conditions == "tanaka-wang"  # B_i differ between vertices
    assert design.gain_norms.max() <= 5000.0 * (1 + 1e-6)
    rng = np.random.default_rng(0)
    lo = np.array([p.lo for p in model.premises])
    hi = np.array([p.hi for p in model.premises])
    h = model.memberships(rng.uniform(lo, hi, size=(2000, 2)))
    Ah, Bh = model.blend_weights(h)
    Acl = Ah + Bh @ np.einsum("nr,rij->nij", h, K)
    assert np.linalg.eigvals(Acl).real.max() < -alpha
    lyap = np.linalg.eigvalsh(Acl.transpose(0, 2, 1) @ P + P @ Acl + 2 * alpha * P)[:, -1]
    assert lyap.max() < 0


# --8<-- [start:simulate]
# Largest level set {xᵀPx <= c} inside the validity box |x1| <= 88°, |x2| <= 3 rad/s:
# c = min_i b_i² / (P⁻¹)_ii. Started inside it, the state stays in the box (V decreases), so the
# exact TS model, and with it the certificate, holds along the whole trajectory.
Pinv = np.linalg.inv(P)
c_max = min(X1_MAX**2 / Pinv[0, 0], X2_MAX**2 / Pinv[1, 1])
x0 = np.array([1.0, 0.0]) * np.sqrt(c_max / P[0, 0]) * 0.999  # largest certified angle, x2 = 0
sim = ts.simulate(f, pdc, x0, T=10.0, output_dt=0.01, method="solve_ivp", rtol=1e-9, atol=1e-12)
t, x, u = sim.t, sim.x[0], sim.u[0, :, 0]
V = np.einsum("ti,ij,tj->t", x, P, x)
print(f"certified initial angle (x2 = 0): up to {np.rad2deg(x0[0]):.1f}°")
print(f"max |x2| = {np.abs(x[:, 1]).max():.2f} rad/s, peak force {np.abs(u).max():.0f} N")
print(f"V(10 s)/V(0) = {V[-1] / V[0]:.2e} <= e^(-2·α·10) = {np.exp(-20 * alpha):.2e}")
# --8<-- [end:simulate]


def check_simulation() -> None:
    assert not sim.diverged.any() and not sim.left_box.any() and not sim.left_validity.any()
    assert np.abs(x[:, 0]).max() <= X1_MAX and np.abs(x[:, 1]).max() <= X2_MAX
    assert np.all(V <= V[0] * np.exp(-2 * alpha * t) * (1 + 1e-6) + 1e-12)
    assert np.abs(x[-1]).max() < 1e-2 * np.abs(x0).max()


# --8<-- [start:beyond]
# Beyond the certified set (a simulation result, not a certificate):
far = ts.simulate(f, pdc, np.deg2rad([[45.0, 0.0], [80.0, 0.0]]), T=10.0, output_dt=0.01,
                  method="solve_ivp", rtol=1e-8, atol=1e-10, on_exit="continue",
                  validity=[(-X1_MAX, X1_MAX), (-X2_MAX, X2_MAX)])  # where the model was built
for i, deg in enumerate((45.0, 80.0)):
    print(
        f"exact-model PDC from {deg:.0f}°: |x(10 s)| = {np.abs(far.x[i, -1]).max():.1e}, "
        f"max |x2| = {np.abs(far.x[i, :, 1]).max():.2f} rad/s"
    )
print(far.summary())  # the run from 80° leaves the validity box (|x2| > 3): no certificate there
assert np.abs(far.x[:, -1]).max() < 1e-6 and not far.diverged.any()
assert far.left_validity.tolist() == [False, True] and far.validity_exit_state[1] == 1
# --8<-- [end:beyond]


# --8<-- [start:discrete]
ddesign = ts.pdc_synthesis(dmodel)  # ZOH model at 20 ms, unit disk
print(ddesign)
lqr = ts.lqr_then_verify(dmodel, Q=np.diag([1.0, 0.1]), R=np.array([[1e-3]]))
print(lqr)
# --8<-- [end:discrete]


def check_discrete() -> None:
    assert ddesign.status == "feasible"
    assert np.abs(ddesign.closed_loop_poles).max() < 1.0
    assert not lqr.asymptotically_stable and lqr.min_radius > 1.0
    assert np.abs(lqr.vertex_poles).max() < 1.0  # each vertex loop alone is stable


# --8<-- [start:tworule]
classic = ts.pdc_synthesis(two_rule, region=ts.HalfPlane(alpha), max_gain=5000.0)
print(classic)
a21_1, a21_2 = two_rule.A[0, 1, 0], two_rule.A[1, 1, 0]


# h1 = (a21(x1) − a21_2)/(a21_1 − a21_2), in [0, 1] for |x1| <= 88°: the premise z = −a21(x1)
# on [−a21_1, −a21_2] (its lower bound is rule 1) gives this blend to the toolbox's controller
z_tw = ts.Premise("a21", (-a21_1, -a21_2), func=lambda x, e: -g * sinc(x[..., 0]) / den(x[..., 0]))
classic_pdc = ts.PDCController(two_rule.replace(premises=[z_tw]), classic)
runs = ts.simulate(f, classic_pdc, np.deg2rad([[30.0, 0.0], [60.0, 0.0], [88.0, 0.0]]), T=10.0,
                   output_dt=0.01, method="solve_ivp", rtol=1e-8, atol=1e-10)
for i, deg in enumerate((30.0, 60.0, 88.0)):
    print(
        f"two-rule PDC from {deg:4.0f}°: |x(10 s)| = {np.abs(runs.x[i, -1]).max():.1e}, "
        f"peak force {np.abs(runs.u[i]).max():.0f} N"
    )
assert not runs.left_box.any() and np.abs(runs.x[:, -1]).max() < 1e-6
# --8<-- [end:tworule]


if __name__ == "__main__":
    check_design()
    check_simulation()
    check_discrete()
    assert classic.status == "feasible" and classic.certificate.conditions == "tanaka-wang"
    print("cart_pendulum_pdc: all checks passed")
