"""LQR then verify: per-vertex discrete LQR gains, then a common-Lyapunov check of the PDC loop.

Two cases, both checked independently of the certificate:

A. A damped pendulum-like plant, x1' = x2, x2' = sin(x1) − 0.2 x2 + cos(x1) u on |x1| <= 60°,
   sampled at 50 ms. The LQR gains pass: the smallest certified radius is below 1, so the PDC
   loop is asymptotically stable, with ‖x_k‖_P <= ρ^k ‖x_0‖_P for *every* membership sequence.
   We check that bound on 2000 random frozen premise points and along a random time-varying run.

B. A heading-dependent input, x' = R(θ) u with R(θ) = [[cos θ, −sin θ], [sin θ, cos θ]] and θ
   exogenous: premises cos θ, sin θ ∈ [−1, 1]. Every vertex is controllable and LQR works at each,
   but the premise *box* contains z = (0, 0), where B(z) = 0 and the closed loop is the identity
   (eigenvalue 1). No common Lyapunov matrix can then exist for any radius below 1: the result
   reports min_radius >= 1, i.e. NO certified asymptotic stability, although along the physical
   circle cos²θ + sin²θ = 1 the frozen closed loop is stable. This is the pendubot paper's
   situation in miniature (its "uncontrollable points" at ρ = [0, 0]).

Run: ``python examples/lqr_then_verify.py``; docs/lqr-then-verify.md explains the output.
"""

from __future__ import annotations

# --8<-- [start:caseA]
import numpy as np

import tstoolbox as ts

X1 = np.deg2rad(60.0)
z1 = ts.Premise("sinc_x1", (np.sin(X1) / X1, 1.0), func=lambda x, e: np.sinc(x[..., 0] / np.pi))
z2 = ts.Premise("cos_x1", (np.cos(X1), 1.0), func=lambda x, e: np.cos(x[..., 0]))
lpv = ts.QuasiLPV(
    A=lambda z: [[0.0, 1.0], [z[0], -0.2]], B=lambda z: [[0.0], [z[1]]], premises=[z1, z2]
)
model = ts.sector_nonlinearity(lpv).replace(validity=[(-X1, X1), (-np.inf, np.inf)])  # |x1| <= 60°
dmodel = ts.discretize(model, Ts=0.05)

res = ts.lqr_then_verify(dmodel, Q=np.diag([10.0, 1.0]), R=np.array([[1.0]]), delta_r=5e-4)
print(res)
print(res.summary())
# --8<-- [end:caseA]


def check_case_a() -> None:
    assert res.status == "feasible" and res.certificate.feasible
    assert res.asymptotically_stable and res.min_radius < 1.0
    assert res.min_radius_lower <= res.min_radius <= res.min_radius_lower + 2 * res.radius_tol
    # The gains are dlqr's, with our sign convention u = +K x.
    import control

    Kd, _, _ = control.dlqr(dmodel.A[0], dmodel.B[0], np.diag([10.0, 1.0]), np.eye(1))
    assert np.allclose(res.K[0], -Kd)
    rho = res.min_radius
    P = np.asarray(res.min_radius_certificate.P)
    # Frozen closed loops sum_ij h_i h_j (A_i + B_i K_j) at random premise points.
    rng = np.random.default_rng(0)
    h = dmodel.memberships(rng.uniform([z1.lo, z2.lo], [z1.hi, z2.hi], size=(2000, 2)))
    Ah, Bh = dmodel.blend_weights(h)
    Kh = np.einsum("nr,rij->nij", h, res.K)
    Acl = Ah + Bh @ Kh
    # Aclᵀ P Acl <= ρ² P  <=>  the P-induced norm of Acl is <= ρ
    w, V = np.linalg.eigh(P)
    Ph, Pih = (V * np.sqrt(w)) @ V.T, (V / np.sqrt(w)) @ V.T
    gain = np.linalg.norm(Ph @ Acl @ Pih, ord=2, axis=(1, 2)).max()
    print(f"largest P-norm of the frozen closed loop: {gain:.6f} <= rho = {rho:.6f}")
    assert gain <= rho * (1 + 1e-9)
    assert np.abs(np.linalg.eigvals(Acl)).max() < 1.0
    # A time-varying run: memberships jump at random every step; V must contract by ρ².
    x = np.array([0.8, -0.5])
    V0 = x @ P @ x
    for k in range(1, 201):
        hk = h[rng.integers(len(h))]
        x = (
            np.tensordot(hk, dmodel.A, 1)
            + np.tensordot(hk, dmodel.B, 1) @ np.tensordot(hk, res.K, 1)
        ) @ x
        assert x @ P @ x <= V0 * rho ** (2 * k) * (1 + 1e-9)


# --8<-- [start:caseB]
Ts = 0.1
c = ts.Premise("cos_theta", (-1.0, 1.0), func=lambda x, e: np.cos(e[..., 0]))
s = ts.Premise("sin_theta", (-1.0, 1.0), func=lambda x, e: np.sin(e[..., 0]))
heading = ts.QuasiLPV(
    A=np.zeros((2, 2)), B=lambda z: [[z[0], -z[1]], [z[1], z[0]]], premises=[c, s]
)
dheading = ts.discretize(ts.sector_nonlinearity(heading), Ts)
res_b = ts.lqr_then_verify(dheading, Q=np.eye(2), R=0.1 * np.eye(2))
print(res_b)
print(res_b.summary())
# At the centre of the premise box, B(z) = 0 and the closed loop is the identity:
h0 = dheading.memberships([0.0, 0.0])
A0 = sum(
    h0[i] * h0[j] * (dheading.A[i] + dheading.B[i] @ res_b.K[j]) for i in range(4) for j in range(4)
)
print("closed-loop eigenvalues at z = (0, 0):", np.linalg.eigvals(A0).real)
# ... but along the physical circle cos² + sin² = 1 the frozen closed loop is stable:
theta = np.linspace(0.0, 2 * np.pi, 721)
hc = dheading.memberships(np.stack([np.cos(theta), np.sin(theta)], axis=-1))
Ac, Bc = dheading.blend_weights(hc)
Acl_circle = Ac + Bc @ np.einsum("nr,rij->nij", hc, res_b.K)
print(f"largest |eigenvalue| on the circle: {np.abs(np.linalg.eigvals(Acl_circle)).max():.4f}")
# --8<-- [end:caseB]


def check_case_b() -> None:
    assert not res_b.asymptotically_stable
    assert not res_b.certificate.feasible  # no common X on Disk(0, 1.0005)
    assert res_b.min_radius >= 1.0
    assert np.allclose(np.linalg.eigvals(A0), 1.0)  # why no radius < 1 can exist
    assert np.abs(np.linalg.eigvals(Acl_circle)).max() < 1.0  # the physical loop is fine
    assert "NO asymptotic stability" in res_b.summary()


if __name__ == "__main__":
    check_case_a()
    check_case_b()
    print("lqr_then_verify: all checks passed")
