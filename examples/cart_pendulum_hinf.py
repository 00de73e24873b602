"""Inverted pendulum on a cart: disturbance attenuation (H∞ / L2 gain) with a certificate.

A gust pushes on the pendulum: ``w`` (rad/s²) adds to the angular acceleration. We want the
angle ``x1`` small with little force: performance output ``z = [x1; ρ u]``. The design
[hinf_synthesis][tstoolbox.hinf_synthesis] minimizes γ with a certificate that
``‖z‖₂ ≤ γ ‖w‖₂`` from rest, for every membership — and so for the nonlinear plant as long as the
state stays where the TS model is exact (its validity region).

The exact model of examples/cart_pendulum_model.py holds on |x1| ≤ 88°, but near 88° the force
hardly moves the angle (cos x1 ≈ 0), so an H∞ design there needs gains of ~10⁴ N/rad. Here the
model is rebuilt for |x1| ≤ 45°, |x2| ≤ 2 rad/s (same premises, tighter proven bounds): a
smaller region where the guarantee holds, with implementable gains. Checks:

1. frozen-vertex H∞ norms of the design (python-control) and a frequency sweep at random
   memberships are all ≤ γ;
2. the nonlinear plant, simulated from rest under a gust, stays in the validity box and its
   measured ‖z‖₂/‖w‖₂ is ≤ γ;
3. the decay-rate PDC design of examples/cart_pendulum_pdc.py attenuates worse (larger γ from
   [hinf_analysis][tstoolbox.hinf_analysis] of its gains);
4. the certified domain of attraction of the H∞ design inside the validity box.

Run: ``python examples/cart_pendulum_hinf.py``.
"""

from __future__ import annotations

# --8<-- [start:model]
import numpy as np
from cart_pendulum_model import a, den, g, l, m, plant, sinc, z1, z2

import tstoolbox as ts

X1, X2 = np.deg2rad(45.0), 2.0  # the design region: |x1| <= 45°, |x2| <= 2 rad/s
# the same premises, bounds proven on the smaller box (interval arithmetic as in the model file)
p1 = ts.Premise("z1", bounds=(sinc(X1) * (g - a * m * l * X2**2) / den(X1), g / den(0.0)),
                func=z1.func)
p2 = ts.Premise("z2", bounds=(np.cos(X1) / den(X1), 1.0 / den(0.0)), func=z2.func)
lpv = ts.QuasiLPV(A=lambda z: [[0.0, 1.0], [z[0], 0.0]], B=lambda z: [[0.0], [-a * z[1]]],
                  premises=[p1, p2], state_names=["angle", "angular_velocity"])
model = ts.sector_nonlinearity(lpv).replace(validity=[(-X1, X1), (-X2, X2)])
print(model, model.validity)
# --8<-- [end:model]

# --8<-- [start:design]
rho = 0.01  # weight of the force in z (N⁻¹ per rad)
Bw = np.array([[0.0], [1.0]])  # the gust enters the angular acceleration
Cz = np.array([[1.0, 0.0], [0.0, 0.0]])
Dzu = np.array([[0.0], [rho]])
hinf = ts.hinf_synthesis(model, Bw=Bw, Cz=Cz, Dzu=Dzu, region=ts.Disk(-40.0, 40.0),
                         gamma_rtol=1e-2)
print(hinf)
print(hinf.summary().splitlines()[1])
K = np.asarray(hinf.K)
print("gains K_i = [k_angle, k_rate]:")
print(K[:, 0, :].round(1))
# --8<-- [end:design]


# --8<-- [start:simulate]
# a gust: 1.5 rad/s² for 0.4 s, from rest; the plant is the NONLINEAR cart-pendulum f(x, u, w)
def gust(t: float) -> float:
    return 1.5 if 0.2 <= t < 0.6 else 0.0


def plant_w(x: np.ndarray, u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """x' = f(x, u) + Bw w, vectorized over the runs (x (N, 2), u (N, 1), w (N, 1))."""
    return plant(x, u[:, 0]) + w @ Bw.T


run = ts.simulate(plant_w, ts.PDCController(model, hinf), [0.0, 0.0], T=6.0, disturbance=gust,
                  output_dt=0.002, n_sub=2)
x, u = run.x[0], run.u[0, :, 0]
ratio = float(run.l2_gain(Cz, Dzu)[0])  # ‖z‖₂/‖w‖₂, z = Cz x + Dzu u
print(f"nonlinear plant: ‖z‖₂/‖w‖₂ = {ratio:.4f} <= γ = {hinf.gamma:.4f}; "
      f"max |x1| = {np.rad2deg(np.abs(x[:, 0]).max()):.2f}°, peak force {np.abs(u).max():.1f} N; "
      f"{int(run.left_validity.sum())}/1 left the validity box")
# --8<-- [end:simulate]

# --8<-- [start:compare]
pdc = ts.pdc_synthesis(model, region=ts.HalfPlane(0.5), max_gain=5000.0)
pdc_gain = ts.hinf_analysis(model, pdc.K, Bw=Bw, Cz=Cz, Dzu=Dzu, gamma_rtol=1e-2)
print(f"decay-rate PDC design: certified γ = {pdc_gain.gamma:.4f} (H∞ design: {hinf.gamma:.4f})")
doa = ts.domain_of_attraction(hinf, model=model)
print(doa.summary())
# --8<-- [end:compare]


def sweep(Acl: np.ndarray, C: np.ndarray) -> float:
    """max σ(C (jω − A)⁻¹ Bw) on a dense grid (own code, a lower bound of the H∞ norm)."""
    ws = np.concatenate([[0.0], np.logspace(-2, 3, 3000)])
    G = C[None] @ np.linalg.solve(1j * ws[:, None, None] * np.eye(2) - Acl[None], Bw[None])
    return float(np.linalg.svd(G, compute_uv=False)[:, 0].max())


if __name__ == "__main__":
    assert hinf.status == "feasible" and hinf.certificate.feasible
    assert hinf.conditions == "tanaka-wang"  # the input matrix differs between vertices
    g_ = hinf.gamma
    assert hinf.frozen_norms.max() <= g_
    rng = np.random.default_rng(0)
    for h in rng.dirichlet(np.ones(4), size=30):  # frozen loops at random memberships
        Kh = np.tensordot(h, K, 1)
        Acl = np.tensordot(h, model.A, 1) + np.tensordot(h, model.B, 1) @ Kh
        assert sweep(Acl, Cz + Dzu @ Kh) <= g_
    assert not run.diverged.any() and not run.left_box.any()
    assert not run.left_validity.any(), "the gust drove the state out of the validity box"
    assert model.validity.contains(x).all()
    assert ratio <= g_, (ratio, g_)
    assert ratio >= 0.1 * g_  # the bound is not vacuous for this gust
    assert pdc_gain.status == "feasible" and pdc_gain.gamma > g_
    assert doa.level > 0 and np.all(doa.extent() <= [X1 * (1 + 1e-9), X2 * (1 + 1e-9)])
    print("cart_pendulum_hinf: all checks passed")
