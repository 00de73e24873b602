"""Ball and beam: from the equations to a sampled PDC loop on the nonlinear plant.

A ball (solid sphere, rolling without slipping) on a beam whose angle θ is driven by a fast
inner loop, so that the beam's angular acceleration u = θ'' is the input (Hauser, Sastry &
Kokotović 1992). With r the ball's position along the beam,

    r'' = B (r θ'² − g sin θ),      θ'' = u,      B = m / (m + J/R²) = 5/7.

This script, using only the public API (docs/modelling.md, docs/design.md, docs/closed-loop.md):

1. writes the plant as a quasi-LPV model x' = A(z) x + B u, x = [r, r', θ, θ'], with two
   premises z0 = r θ' and z1 = sin(θ)/θ, bounded on |r| <= 0.5 m, |θ'| <= 2 rad/s,
   |θ| <= 0.6 rad, and gets the exact four-vertex TS model (sector nonlinearity);
2. designs a discrete PDC at 20 ms (ZOH) with a decay rate, an ellipsoid of initial states, an
   input bound |u| <= 20 rad/s² and a bound on the invariant ellipsoid, and checks that the
   certified ellipsoid lies in the validity box;
3. simulates the sampled loop (zero-order hold) on the *nonlinear* plant for 200 initial states
   on the boundary of the initial ellipsoid with ``tstoolbox.simulate``, and the discrete TS
   model itself, where the certificate's Lyapunov decrease is checked sample by sample;
4. starts outside the certified set and shows which runs leave the premise box, and when;
5. hands the vertex systems and the controller to python-control (``to_control``,
   ``to_iosys`` + ``interconnect`` + ``input_output_response``);
6. saves the membership and trajectory plots.

Run: ``python examples/ball_and_beam_closed_loop.py`` (a few seconds).
"""

from __future__ import annotations

# --8<-- [start:model]
import numpy as np

import tstoolbox as ts

g, B_BALL = 9.81, 5.0 / 7.0  # gravity (m/s²); m / (m + J/R²) for a solid sphere
R_MAX, W_MAX, TH_MAX = 0.5, 2.0, 0.6  # validity box: |r| <= 0.5 m, |θ'| <= 2 rad/s, |θ| <= 0.6


def plant(x, u):
    """Nonlinear ball and beam, x = [r, r', θ, θ'], u = θ''; vectorized over the first axis."""
    r, rd, th, thd = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
    return np.stack([rd, B_BALL * (r * thd**2 - g * np.sin(th)), thd, u[:, 0]], axis=1)


def sinc(th):
    """sin(θ)/θ (numpy's sinc is sin(πx)/(πx))."""
    return np.sinc(th / np.pi)


# r'' = B (r θ') θ' − B g (sin θ / θ) θ: each entry of A(z) is affine in one premise.
z0 = ts.Premise("r_thetadot", (-R_MAX * W_MAX, R_MAX * W_MAX), func=lambda x, e: x[..., 0] * x[..., 3])
z1 = ts.Premise("sinc_theta", (sinc(TH_MAX), 1.0), func=lambda x, e: sinc(x[..., 2]))


def A_of(z):
    return [[0, 1, 0, 0], [0, 0, -B_BALL * g * z[1], B_BALL * z[0]], [0, 0, 0, 1], [0, 0, 0, 0]]


lpv = ts.QuasiLPV(
    A_of, [[0], [0], [0], [1]], [z0, z1],
    state_names=["r", "r_dot", "theta", "theta_dot"], input_names=["u"],
)
# exact on the validity box (where the premises stay in their bounds); 4 vertices
model = ts.sector_nonlinearity(lpv).replace(
    validity=[(-R_MAX, R_MAX), (-np.inf, np.inf), (-TH_MAX, TH_MAX), (-W_MAX, W_MAX)])
dmodel = ts.discretize(model, 0.02)  # ZOH, 20 ms
print(model, dmodel.discretization, sep="\n")
# --8<-- [end:model]


def check_model() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform([-R_MAX, -1, -TH_MAX, -W_MAX], [R_MAX, 1, TH_MAX, W_MAX], size=(500, 4))
    u = rng.normal(size=(500, 1))
    h = model.memberships(model.premise_values(x))
    Ah, Bh = model.blend_weights(h)
    ts_rhs = np.einsum("nij,nj->ni", Ah, x) + np.einsum("nij,nj->ni", Bh, u)
    np.testing.assert_allclose(ts_rhs, plant(x, u), atol=1e-12)  # exact, not approximate


# --8<-- [start:design]
S0 = np.diag([0.1, 0.05, 0.05, 0.05]) ** 2  # initial states: {x0 : x0ᵀ S0⁻¹ x0 <= 1}
U_MAX, ALPHA = 20.0, 0.2
# x_bound = 0.25: X ⪯ 0.25 I, so |x_i| <= 0.5 on the invariant ellipsoid E = {xᵀ X⁻¹ x <= 1},
# which keeps E inside the validity box (0.5 <= R_MAX, TH_MAX, W_MAX). Without it the solver
# returns the margin-maximizing X, whose E is far larger than the box.
design = ts.pdc_synthesis(dmodel, decay_rate=ALPHA, x0=S0, input_bound=U_MAX, x_bound=0.25)
print(design.summary())
P = np.asarray(design.P)
# The certificate: V(x) = xᵀ P x decreases on the TS model, so E = {xᵀ P x <= 1} ⊇ S0 is
# invariant — as long as the premises stay in their box. E lies inside the validity box when
# the largest |x_i| on E, sqrt(X_ii), is within the state bounds the premise bounds came from:
half_widths = np.sqrt(np.diag(np.linalg.inv(P)))
print("largest |r|, |r'|, |θ|, |θ'| on E:", half_widths.round(3))
in_box = half_widths[[0, 2, 3]] <= [R_MAX, TH_MAX, W_MAX]
print("E inside the validity box:", bool(in_box.all()))
# --8<-- [end:design]


def check_design() -> None:
    assert design.status == "feasible"
    assert in_box.all()
    assert np.abs(design.closed_loop_poles).max() < np.exp(-ALPHA * 0.02)
    # independent: S0 ⊆ E (P^½ S0 P^½ ⪯ I) and |K_i x| <= U_MAX on E (K_i P⁻¹ K_iᵀ <= U_MAX²)
    L = np.linalg.cholesky(P)
    assert np.linalg.eigvalsh(L.T @ S0 @ L).max() <= 1 + 1e-9
    K = np.asarray(design.K)
    assert max(float((Ki @ np.linalg.inv(P) @ Ki.T)[0, 0]) for Ki in K) <= U_MAX**2 * (1 + 1e-9)


# --8<-- [start:simulate]
pdc = ts.PDCController(dmodel, design)  # u = Σ h_j(z) K_j x, sampled every 20 ms
rng = np.random.default_rng(1)
v = rng.normal(size=(200, 4))
x0 = (v / np.linalg.norm(v, axis=1, keepdims=True)) @ np.sqrt(S0)  # on the boundary of S0
res = ts.simulate(plant, pdc, x0, T=8.0)  # ZOH at 20 ms, RK4 between samples
print(res)
V = np.einsum("nki,ij,nkj->nk", res.x, P, res.x)
print(f"nonlinear plant: max V = {V.max():.3f} (E is V <= 1), max |u| = {np.abs(res.u).max():.2f}, "
      f"max |x(8 s)| = {np.abs(res.x[:, -1]).max():.1e}")
# On the discrete TS model the certificate applies: V(k+1) <= ρ² V(k), ρ = e^(−α dt).
res_ts = ts.simulate(dmodel, pdc, x0, T=8.0)
V_ts = np.einsum("nki,ij,nkj->nk", res_ts.x, P, res_ts.x)
rho2 = np.exp(-ALPHA * 0.02) ** 2
print(f"TS model: largest V(k+1)/V(k) = {(V_ts[:, 1:] / V_ts[:, :-1]).max():.5f} <= ρ² = {rho2:.5f}")
# --8<-- [end:simulate]


def check_simulation() -> None:
    assert res.stayed_in_box.all() and res_ts.stayed_in_box.all()
    assert V.max() <= 1.0 and np.abs(res.u).max() <= U_MAX
    assert np.abs(res.x[:, -1]).max() < 1e-2
    assert (V_ts[:, 1:] <= rho2 * V_ts[:, :-1] * (1 + 1e-9)).all()
    # the sampled nonlinear loop and the discrete TS model stay close (the premises vary
    # within a sample in the plant, not in the model)
    assert np.abs(res.x - res_ts.x).max() < 1e-2
    assert res.hdot_max is not None and res.hdot_max.shape == (4,)


# --8<-- [start:beyond]
# Outside the certified set: the ball rolling at 1.5, 2 and 4 m/s. The validity box is the
# *premise* box (|r θ'| <= 1, |θ| <= 0.6), not a state box: run 0 reaches r = 1.2 m (off a real
# beam, which the model does not know about) with its premises inside. With on_exit="continue"
# the runs that leave go on under the membership formula extended beyond the box.
x_far = np.array([[0.4, 1.5, 0.0, 0.0], [0.5, 2.0, 0.0, 0.0], [1.0, 4.0, 0.0, 0.0]])
far = ts.simulate(plant, pdc, x_far, T=10.0, on_exit="continue")
print(far)
for i in range(len(x_far)):
    fate = "diverged" if far.diverged[i] else f"|x(10 s)| = {np.abs(far.x[i, -1]).max():.1e}"
    where = f"left the premise box at t = {far.exit_time[i]:.3f} s" if far.left_box[i] else "stayed in the box"
    print(f"  run {i}: {where}; {fate}")
# --8<-- [end:beyond]


# --8<-- [start:control]
import control  # noqa: E402  (python-control)

vertex_systems = dmodel.to_control()  # one control.StateSpace per vertex, dt = 0.02
print([int(np.linalg.matrix_rank(control.ctrb(s.A, s.B))) for s in vertex_systems])


def ts_update(t, x, u, params):
    """The discrete TS plant written for python-control."""
    Ah, Bh = dmodel.blend(dmodel.premise_values(x))
    return Ah @ x + Bh @ u


ts_plant = control.nlsys(
    ts_update, None, inputs=["u"], outputs=list(dmodel.state_names), states=4, dt=0.02,
    name="ball_beam",
)
loop = control.interconnect([ts_plant, pdc.to_iosys()], inplist=[], outlist=list(dmodel.state_names))
resp = control.input_output_response(loop, res_ts.t, 0.0, x0[0])
print("python-control vs simulate:", np.abs(resp.states.T - res_ts.x[0]).max())
# --8<-- [end:control]


# --8<-- [start:plots]
ts.plot_memberships(model).savefig("ball_beam_memberships.png", dpi=90)
both = ts.simulate(plant, pdc, np.vstack([x0[:20], x_far]), T=4.0)  # on_exit="stop"
ts.plot_trajectories(both, state_names=lpv.state_names).savefig("ball_beam_trajectories.png", dpi=90)
# --8<-- [end:plots]


if __name__ == "__main__":
    check_model()
    check_design()
    check_simulation()
    assert far.left_box.tolist() == [False, True, True] and far.diverged.tolist() == [False, False, True]
    assert np.abs(far.x[:2, -1]).max() < 1e-2
    assert all(rank == 4 for rank in (int(np.linalg.matrix_rank(control.ctrb(s.A, s.B))) for s in vertex_systems))
    assert np.abs(resp.states.T - res_ts.x[0]).max() < 1e-12
    print("ball_and_beam_closed_loop: all checks passed")
