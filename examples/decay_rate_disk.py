"""Decay-rate and pole-region PDC designs on a 2-state system, each checked without the solver.

Plant: x1' = x2, x2' = sin(x1) − 0.2 x2 + cos(x1) u on |x1| <= 60° (a damped pendulum balanced
upright, with an input gain that fades with the angle). Premises z1 = sin(x1)/x1 and
z2 = cos(x1) give an exact 4-vertex TS model with distinct B_i.

1. Decay rate α = 1 (``HalfPlane(1)``): V(x) = xᵀPx must satisfy V' <= −2αV. Checked on 2000
   random frozen premise points, and along a simulation of the *nonlinear* plant started on the
   boundary of the largest Lyapunov level set that fits in |x1| <= 60° (inside it the TS model is
   exact, so the certificate applies): V(x(t)) <= V(x0) e^{−2αt}.
2. A pole region: decay rate 1, damping ratio > cos(π/4) ≈ 0.71 and |s| < 8 (``HalfPlane(1) &
   ConicSector(π/4) & Disk(0, 8)``). Frozen closed-loop eigenvalues at random premise points must
   lie in it.
3. Discrete time (ZOH, 50 ms), ``Disk(0, 0.9)``: |eig| < 0.9 at random premise points, and
   V(x_{k+1}) <= 0.81 V(x_k) along a run whose memberships jump at random every step.

Run: ``python examples/decay_rate_disk.py``; docs/design.md walks through it.
"""

from __future__ import annotations

# --8<-- [start:model]
import numpy as np

import tstoolbox as ts

X1 = np.deg2rad(60.0)
z1 = ts.Premise("sinc_x1", (np.sin(X1) / X1, 1.0), func=lambda x, e: np.sinc(x[..., 0] / np.pi))
z2 = ts.Premise("cos_x1", (np.cos(X1), 1.0), func=lambda x, e: np.cos(x[..., 0]))
lpv = ts.QuasiLPV(
    A=lambda z: [[0.0, 1.0], [z[0], -0.2]], B=lambda z: [[0.0], [z[1]]], premises=[z1, z2]
)
model = ts.sector_nonlinearity(lpv).replace(validity=[(-X1, X1), (-np.inf, np.inf)])  # |x1| <= 60°


def plant(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The nonlinear plant x' = f(x, u) on a batch (x (N, 2), u (N, 1))."""
    return np.stack([x[:, 1], np.sin(x[:, 0]) - 0.2 * x[:, 1] + np.cos(x[:, 0]) * u[:, 0]], axis=1)


def frozen_closed_loops(m: ts.TSModel, K: np.ndarray, n: int = 2000, seed: int = 0) -> np.ndarray:
    """Σ_ij h_i h_j (A_i + B_i K_j) = A(h) + B(h) K(h) at n random premise points."""
    rng = np.random.default_rng(seed)
    h = m.memberships(rng.uniform([z1.lo, z2.lo], [z1.hi, z2.hi], size=(n, 2)))
    Ah, Bh = m.blend_weights(h)
    return Ah + Bh @ np.einsum("nr,rij->nij", h, K)


# --8<-- [end:model]


# --8<-- [start:decay]
alpha = 1.0
design = ts.pdc_synthesis(model, region=ts.HalfPlane(alpha))
print(design)
cert = design.certificate
print(cert.summary())
K, P = np.asarray(design.K), np.asarray(cert.P)
# --8<-- [end:decay]


def check_decay() -> None:
    assert design.status == "feasible" and cert.feasible
    assert cert.conditions != "diagonal"  # the B_i differ: pairwise conditions were needed
    Acl = frozen_closed_loops(model, K)
    assert np.linalg.eigvals(Acl).real.max() < -alpha
    lyap = np.linalg.eigvalsh(Acl.transpose(0, 2, 1) @ P + P @ Acl + 2 * alpha * P)[:, -1]
    assert lyap.max() < 0, f"V' <= -2 alpha V fails at a random premise point: {lyap.max()}"


# --8<-- [start:simulate]
# Largest level set {xᵀPx <= c} inside |x1| <= 60°: c = X1² / (P⁻¹)_11.
c_max = X1**2 / np.linalg.inv(P)[0, 0]
x0 = np.array([1.0, -1.0])
x0 *= 0.999 * np.sqrt(c_max / (x0 @ P @ x0))  # on the boundary of that level set
sim = ts.simulate(plant, ts.PDCController(model, design), x0, T=6.0, output_dt=0.01,
                  method="solve_ivp", rtol=1e-9, atol=1e-12)  # the PDC law u = Σ h_j(z(x)) K_j x
t, x = sim.t, sim.x[0]
V = np.einsum("ti,ij,tj->t", x, P, x)
print(
    f"x0 = {np.rad2deg(x0[0]):.1f}°, {x0[1]:.2f} rad/s; max |x1| = {np.rad2deg(np.abs(x[:, 0]).max()):.1f}°"
)
print(f"V(6 s)/V(0) = {V[-1] / V[0]:.2e}  (bound e^(-2·α·6) = {np.exp(-12 * alpha):.2e})")
# --8<-- [end:simulate]


def check_simulation() -> None:
    assert not sim.diverged.any() and not sim.left_box.any()
    assert np.abs(x[:, 0]).max() <= X1, "the trajectory left the region where the model is exact"
    assert np.all(V <= V[0] * np.exp(-2 * alpha * t) * (1 + 1e-6) + 1e-12)


# --8<-- [start:region]
region = ts.HalfPlane(1.0) & ts.ConicSector(np.pi / 4) & ts.Disk(0.0, 8.0)
design2 = ts.pdc_synthesis(model, region=region)
print(design2)
eigs = np.linalg.eigvals(frozen_closed_loops(model, np.asarray(design2.K)))
print("all frozen closed-loop poles in the region:", region.contains(eigs))
print(f"largest |K_j|: {np.abs(design2.K).max():.1f} (decay rate only: {np.abs(K).max():.1f})")
# --8<-- [end:region]


def check_region() -> None:
    assert design2.status == "feasible"
    assert region.contains(eigs)
    damping = -eigs.real / np.abs(eigs)
    assert damping.min() > np.cos(np.pi / 4) and np.abs(eigs).max() < 8.0 and eigs.real.max() < -1.0


# --8<-- [start:discrete]
dmodel = ts.discretize(model, Ts=0.05)
design3 = ts.pdc_synthesis(dmodel, region=ts.Disk(0.0, 0.9))
print(design3)
# --8<-- [end:discrete]


def check_discrete() -> None:
    assert design3.status == "feasible"
    K3, P3 = np.asarray(design3.K), np.asarray(design3.certificate.P)
    Acl = frozen_closed_loops(dmodel, K3)
    assert np.abs(np.linalg.eigvals(Acl)).max() < 0.9
    rng = np.random.default_rng(1)
    h = dmodel.memberships(rng.uniform([z1.lo, z2.lo], [z1.hi, z2.hi], size=(300, 2)))
    xk = np.array([0.9, 0.5])
    for hk in h:  # memberships jump at random every step
        Ak, Bk, Kk = (np.tensordot(hk, M, axes=1) for M in (dmodel.A, dmodel.B, K3))
        x_next = (Ak + Bk @ Kk) @ xk
        assert x_next @ P3 @ x_next <= 0.81 * (xk @ P3 @ xk) * (1 + 1e-9)
        xk = x_next


if __name__ == "__main__":
    check_decay()
    check_simulation()
    check_region()
    check_discrete()
    print("decay_rate_disk: all checks passed")
