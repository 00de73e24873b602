"""Where quadratic PDC fails and a fuzzy Lyapunov function with a non-PDC law succeeds.

Plant (discrete time, dt = 1): x⁺ = A(z) x + B(z) u with the premise z = sin(x1) ∈ [−1, 1], so the
two-vertex TS model below is exact for every state (so any box is a validity region; the one given
contains every state of the checks below):

    A(z) = w0 A0 + w1 A1,  B(z) = w0 B0 + w1 B1,  w0 = (1 − z)/2,  w1 = (1 + z)/2.

1. Every quadratic PDC design (common X, any relaxation: unrelaxed, Tanaka–Wang, Tuan, Pólya of
   degree 2, Liu–Zhang) is infeasible — each verdict is a checked Farkas certificate.
2. The non-quadratic design (Guerra & Vermeiren 2004): u = F(h) G(h)⁻¹ x, V = xᵀ X(h)⁻¹ x.
3. Checked without the solver: V(x⁺) − V(x) < 0 for sampled (h, h⁺) — the next memberships
   arbitrary — and along simulations of the nonlinear plant and of adversarial switching.

Run: ``python examples/nonquadratic_discrete.py``.
"""

from __future__ import annotations

import numpy as np

import tstoolbox as ts

# --8<-- [start:model]
A = np.array([[[0.42, 0.47], [1.24, -1.63]], [[1.57, 1.14], [0.52, 2.15]]])
B = np.array([[[0.0], [0.06]], [[0.0], [0.25]]])
z = ts.Premise("sin_x1", (-1.0, 1.0), func=lambda x, e: np.sin(x[..., 0]))
model = ts.TSModel.from_vertices(A, B, dt=1.0, premises=[z], validity=[(-100.0, 100.0)] * 2)
# --8<-- [end:model]

# --8<-- [start:quadratic]
for relax in ("none", "tanaka-wang", "tuan", ts.lmi.Polya(2), "liu-zhang"):
    q = ts.pdc_synthesis(model, relaxation=relax)
    print(f"quadratic PDC, {relax!s:>16}: {q.status}")
    assert q.status == "infeasible", q.certificate.summary()
# --8<-- [end:quadratic]

# --8<-- [start:design]
design = ts.nonquadratic_synthesis(model, decay_rate=0.02)
print(design.summary())
assert design.status == "feasible"
# --8<-- [end:design]

# --8<-- [start:check]
rng = np.random.default_rng(0)
hs = np.vstack([np.eye(2), rng.dirichlet(np.ones(2), size=200)])
worst = -np.inf
for h in hs:
    Ah, Bh = model.blend_weights(h)
    Acl = Ah + Bh @ design.gain(h)
    for hp in hs:
        Pn = np.tensordot(hp, design.X, axes=1)
        Ph = np.tensordot(h, design.X, axes=1)
        D = Acl.T @ np.linalg.solve(Pn, Acl) - design.radius**2 * np.linalg.inv(Ph)
        worst = max(worst, np.linalg.eigvalsh(D)[-1])
print(f"max over {len(hs)}² sampled (h, h⁺) of λmax(A_clᵀ P(h⁺)⁻¹ A_cl − ρ² P(h)⁻¹): {worst:.3e}")
assert worst < 0


def law(t: float, x: np.ndarray) -> np.ndarray:
    """The non-PDC law u = F(h) G(h)⁻¹ x, memberships from z = sin(x1) (a batch of states)."""
    return design.control(x, model.memberships(model.premise_values(x)))


starts = [[1.0, -0.5], [-2.0, 3.0], [10.0, 10.0]]
runs = ts.simulate(model, law, starts, T=120.0)  # the nonlinear plant: the TS model is exact
assert not runs.left_box.any() and not runs.left_validity.any()
for x0, xs in zip(starts, runs.x, strict=True):
    V = design.lyapunov(xs, model.memberships(model.premise_values(xs)))
    print(f"x0 = {x0}: ‖x_120‖ = {np.linalg.norm(xs[-1]):.2e}, V decreasing: {bool(np.all(np.diff(V) < 0))}")
    assert np.all(np.diff(V) < 0) and V[-1] < 1e-8 * V[0]

# adversarial switching: the memberships jump between the vertices at random every step
x = np.array([1.0, 1.0])
for _ in range(150):
    h = np.eye(2)[rng.integers(2)]
    Ah, Bh = model.blend_weights(h)
    x = Ah @ x + Bh @ design.control(x, h)
assert np.linalg.norm(x) < 1e-6
print(f"switching run: ‖x_150‖ = {np.linalg.norm(x):.2e}")
# --8<-- [end:check]
