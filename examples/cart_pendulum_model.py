"""Inverted pendulum on a cart: an exact TS model, checked against the nonlinear plant.

The classic benchmark of Wang, Tanaka & Griffin (1996) and Tanaka & Wang's book: a pendulum of
mass m and half-length l on a cart of mass M, force u on the cart, states x1 = angle from the
upright (rad), x2 = angular velocity (rad/s). With a = 1/(m + M),

    x1' = x2
    x2' = (g sin x1 − a m l x2² sin x1 cos x1 − a cos(x1) u) / (4l/3 − a m l cos² x1).

This script

1. derives that equation from the Lagrange equations (mass matrix, solved numerically) and
   checks it;
2. writes the plant as a quasi-LPV model x' = A(z) x + B(z) u with two premises whose bounds are
   derived analytically on |x1| <= 88°, |x2| <= 3 rad/s, gets the exact four-vertex TS model with
   ``sector_nonlinearity`` and checks it against the nonlinear right-hand side at random states;
3. builds Tanaka & Wang's classic *two-rule* model and measures how far it is from the plant
   (it is an approximation; the exact model needs four rules because A and B depend on x1
   through two different functions);
4. discretizes the exact model (ZOH, 20 ms, premises frozen over each sample) and measures its
   one-step error against the sampled plant.

Run it: ``python examples/cart_pendulum_model.py``. The doc page docs/modelling.md shows it
section by section.
"""

from __future__ import annotations

# --8<-- [start:plant]
import numpy as np

import tstoolbox as ts

g, m, M, l = 9.8, 2.0, 8.0, 0.5  # gravity (m/s²), pendulum and cart mass (kg), half-length (m)
a = 1.0 / (m + M)
X1_MAX = np.deg2rad(88.0)  # the model is valid for |x1| <= 88°
X2_MAX = 3.0  # ... and |x2| <= 3 rad/s


def den(x1):
    """Denominator 4l/3 − a m l cos²(x1) (> 0 everywhere)."""
    return 4 * l / 3 - a * m * l * np.cos(x1) ** 2


def plant(x, u):
    """Nonlinear right-hand side x' = f(x, u); vectorized over leading axes of x and u."""
    x1, x2 = x[..., 0], x[..., 1]
    x2dot = (
        g * np.sin(x1) - a * m * l * x2**2 * np.sin(x1) * np.cos(x1) - a * np.cos(x1) * u
    ) / den(x1)
    return np.stack([x2, x2dot], axis=-1)


def sinc(x1):
    """sin(x1)/x1 with the removable singularity at 0 handled (numpy's sinc is sin(πx)/(πx))."""
    return np.sinc(x1 / np.pi)


# --8<-- [end:plant]


def plant_from_lagrange(x, u):
    """The same dynamics from the Lagrange equations, by solving the 2×2 mass-matrix system.

    Generalized coordinates (cart position p, angle x1); the rod's inertia about its centre is
    m (2l)²/12 = m l²/3, so about the pivot it is 4 m l²/3:
        (M + m) p'' + m l cos(x1) x1'' − m l sin(x1) x1'² = u
        m l cos(x1) p'' + (4/3) m l² x1''              = m g l sin(x1)
    """
    x1, x2 = x[..., 0], x[..., 1]
    c, s = np.cos(x1), np.sin(x1)
    mass = np.stack(
        [
            np.stack([np.full_like(c, M + m), m * l * c], -1),
            np.stack([m * l * c, np.full_like(c, 4 * m * l**2 / 3)], -1),
        ],
        -2,
    )
    rhs = np.stack([u + m * l * s * x2**2, m * g * l * s], -1)
    acc = np.linalg.solve(mass, rhs[..., None])[..., 0]
    return np.stack([x2, acc[..., 1]], axis=-1)


# --8<-- [start:premises]
# x2' = z1 · x1 + (−a z2) · u   with
#   z1 = sin(x1)/x1 · (g − a m l cos(x1) x2²) / den(x1)      (the x2² term is kept: exact)
#   z2 = cos(x1) / den(x1)
# Bounds, derived on |x1| <= 88°, |x2| <= 3 (interval arithmetic on positive factors):
#   sin(x1)/x1 ∈ [sinc(88°), 1],  g − a m l cos(x1) x2² ∈ [g − a m l X2_MAX², g],
#   1/den(x1) ∈ [1/den(88°), 1/den(0)];   z2 = c/(4l/3 − a m l c²) increases with c = cos(x1).
z1 = ts.Premise(
    "z1",
    bounds=(sinc(X1_MAX) * (g - a * m * l * X2_MAX**2) / den(X1_MAX), g / den(0.0)),
    func=lambda x, e: (
        sinc(x[..., 0]) * (g - a * m * l * np.cos(x[..., 0]) * x[..., 1] ** 2) / den(x[..., 0])
    ),
)
z2 = ts.Premise(
    "z2",
    bounds=(np.cos(X1_MAX) / den(X1_MAX), 1.0 / den(0.0)),
    func=lambda x, e: np.cos(x[..., 0]) / den(x[..., 0]),
)
lpv = ts.QuasiLPV(
    A=lambda z: [[0.0, 1.0], [z[0], 0.0]],
    B=lambda z: [[0.0], [-a * z[1]]],
    premises=[z1, z2],
    state_names=["angle", "angular_velocity"],
    input_names=["force"],
)
# the validity box: where the premises stay in their bounds (the model, and every certificate on
# it, holds there)
model = ts.sector_nonlinearity(lpv).replace(validity=[(-X1_MAX, X1_MAX), (-X2_MAX, X2_MAX)])
print(model)
for i, (Ai, Bi) in enumerate(zip(model.A, model.B, strict=True), start=1):
    print(f"vertex {i}: a21 = {Ai[1, 0]:7.3f}, b2 = {Bi[1, 0]:8.4f}")
# --8<-- [end:premises]


def check_lagrange() -> float:
    rng = np.random.default_rng(1)
    x = rng.uniform([-X1_MAX, -X2_MAX], [X1_MAX, X2_MAX], size=(2000, 2))
    u = rng.uniform(-50, 50, size=2000)
    return float(np.abs(plant(x, u) - plant_from_lagrange(x, u)).max())


# --8<-- [start:exactness]
# Exactness: at random states in the box, the blended TS model must reproduce f(x, u).
rng = np.random.default_rng(0)
x = rng.uniform([-X1_MAX, -X2_MAX], [X1_MAX, X2_MAX], size=(5000, 2))
u = rng.uniform(-50.0, 50.0, size=5000)
zx = model.premise_values(x)  # (5000, 2): z1(x), z2(x); raises if a state leaves the bounds
Az, Bz = model.blend(zx)  # (5000, 2, 2), (5000, 2, 1)
f_ts = np.einsum("nij,nj->ni", Az, x) + Bz[..., 0] * u[:, None]
err = np.abs(f_ts - plant(x, u)).max()
print(f"largest |f_TS − f| over 5000 random states: {err:.1e}")
assert err < 1e-9
# --8<-- [end:exactness]

# --8<-- [start:outside]
# Outside the box the model is not valid, and the toolbox says so instead of extrapolating:
try:
    model.memberships(model.premise_values(np.array([np.deg2rad(89.5), 0.0])))
except ts.OutOfBoundsError as exc:
    print("OutOfBoundsError:", str(exc)[:72], "...")
# --8<-- [end:outside]

# --8<-- [start:tworule]
# Tanaka & Wang's two-rule model: rule 1 "x1 about 0" (the linearization), rule 2 "x1 about ±88°"
# (with sin(x1)/x1 taken at 90°, i.e. 2/π, and β = cos 88°). One membership blends A and B.
beta = np.cos(X1_MAX)
A_tw = [
    [[0.0, 1.0], [g / den(0.0), 0.0]],
    [[0.0, 1.0], [2 * g / (np.pi * (4 * l / 3 - a * m * l * beta**2)), 0.0]],
]
B_tw = [[[0.0], [-a / den(0.0)]], [[0.0], [-a * beta / (4 * l / 3 - a * m * l * beta**2)]]]
two_rule = ts.TSModel.from_vertices(A_tw, B_tw)
print(two_rule)
# --8<-- [end:tworule]


def two_rule_error(n: int = 4001) -> tuple[float, float]:
    """Best-case error of the two-rule model along x2 = 0: for each x1, take the membership h1
    that reproduces a21 exactly; return the largest relative error of the resulting b2 and the
    angle (degrees) where it occurs."""
    x1 = np.linspace(-X1_MAX, X1_MAX, n)
    a21 = g * sinc(x1) / den(x1)
    b2 = -a * np.cos(x1) / den(x1)
    A1, A2 = two_rule.A[0, 1, 0], two_rule.A[1, 1, 0]
    h1 = (a21 - A2) / (A1 - A2)
    assert np.all((h1 >= 0) & (h1 <= 1)), "a21 must lie between the two rules' values"
    b2_tw = h1 * two_rule.B[0, 1, 0] + (1 - h1) * two_rule.B[1, 1, 0]
    rel = np.abs(b2_tw - b2) / np.abs(b2)
    return float(rel.max()), float(np.rad2deg(abs(x1[np.argmax(rel)])))


# --8<-- [start:discretize]
dmodel = ts.discretize(model, Ts=0.02)  # zero-order hold per vertex
print(dmodel)
print(dmodel.discretization)
box = [(-X1_MAX, X1_MAX), (-X2_MAX, X2_MAX)]  # where the model holds
step = ts.sampling_error(model.replace(validity=box), 0.02)  # against the sampled plant
print(f"one-step error against the sampled plant: {step.max_relative:.2%} "
      f"({step.n_points} states, u = 0)")
# --8<-- [end:discretize]


if __name__ == "__main__":
    lag = check_lagrange()
    print(f"plant() against the Lagrange equations: max deviation {lag:.1e}")
    assert lag < 1e-9, "the closed-form equation of motion does not match the Lagrange equations"
    # Premise bounds must enclose every value in the box (a sampled check of the derivation).
    zs = model.premise_values(rng.uniform([-X1_MAX, -X2_MAX], [X1_MAX, X2_MAX], size=(100_000, 2)))
    lo, hi = np.array([z1.lo, z2.lo]), np.array([z1.hi, z2.hi])
    assert np.all(zs >= lo) and np.all(zs <= hi), "a premise leaves its derived bounds"
    h = model.memberships(zs)
    assert np.all(h >= -1e-12) and np.allclose(h.sum(axis=1), 1.0)
    # Vertex ordering: vertex 1 = both premises at their lower bound, vertex 4 = both at the upper.
    assert np.isclose(model.A[0, 1, 0], z1.lo) and np.isclose(model.B[0, 1, 0], -a * z2.lo)
    assert np.isclose(model.A[3, 1, 0], z1.hi) and np.isclose(model.B[3, 1, 0], -a * z2.hi)
    rel, where = two_rule_error()
    print(
        f"two-rule model: even with the membership that matches a21 along x2 = 0, the input gain "
        f"b2 is off by up to {rel:.0%} (at |x1| = {where:.1f}°)"
    )
    assert rel > 0.5, "the two-rule model should be visibly approximate near ±88°"
    assert dmodel.is_discrete and dmodel.dt == 0.02
    assert dmodel.discretization.input_matrix_varies  # B_d depends on A_i after ZOH
    # Per-vertex ZOH against the exact ZOH of one vertex, by python-control.
    import control

    sysd = control.c2d(control.ss(model.A[2], model.B[2], np.eye(2), 0), 0.02, method="zoh")
    assert np.allclose(sysd.A, dmodel.A[2]) and np.allclose(sysd.B, dmodel.B[2])
    # The one-step error, re-measured at its worst state with plant() and scipy's integrator.
    from scipy.integrate import solve_ivp

    x0 = step.worst_state
    xp = solve_ivp(lambda t, x: plant(x, 0.0), (0.0, 0.02), x0, rtol=1e-12, atol=1e-14).y[:, -1]
    h0 = model.memberships(model.premise_values(x0))
    xhat = np.tensordot(h0, dmodel.A, 1) @ x0
    D = 1.0 / np.array([X1_MAX, X2_MAX])  # sampled states reach nearly the box: its scale
    ref = np.linalg.norm(D * (xhat - xp)) / np.linalg.norm(D * xp)
    assert abs(ref - step.max_relative) < 0.05 * ref, (ref, step.max_relative)
    print("cart_pendulum_model: all checks passed")
