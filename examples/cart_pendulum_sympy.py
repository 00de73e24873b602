"""Inverted pendulum on a cart, the symbolic way: Lagrange equations in sympy -> exact TS model ->
PDC design -> C header with the premise functions.

The same plant as ``examples/cart_pendulum_model.py`` (Wang, Tanaka & Griffin 1996), where the
premises and their bounds are written by hand. Here sympy writes the equations of motion from
the Lagrangian, ``tstoolbox.from_sympy`` finds the factorization, the premises and their proven
bounds, and the generated header computes the premises from the state on the microcontroller.

Run it: ``python examples/cart_pendulum_sympy.py``. docs/modelling.md shows it section by section.
"""

from __future__ import annotations

# --8<-- [start:equations]
from pathlib import Path

import numpy as np
import sympy as sp

import tstoolbox as ts

g, m, M, l = 9.8, 2.0, 8.0, 0.5  # gravity, pendulum and cart mass, half-length of the rod
x1, x2, u = sp.symbols("x1 x2 u")  # angle from the upright, angular velocity, force on the cart
p, v = sp.symbols("p v")  # cart position and velocity (they drop out of the pendulum equation)

# Lagrange equations in (p, x1): M(q) q'' = F(q, q', u), rod inertia 4 m l²/3 about the pivot
mass = sp.Matrix([[M + m, m * l * sp.cos(x1)], [m * l * sp.cos(x1), sp.Rational(4, 3) * m * l**2]])
force = sp.Matrix([u + m * l * sp.sin(x1) * x2**2, m * g * l * sp.sin(x1)])
x1_ddot = sp.simplify(mass.LUsolve(force)[1])
rhs = [x2, x1_ddot]
box = {x1: (-np.deg2rad(88.0), np.deg2rad(88.0)), x2: (-3.0, 3.0)}
# --8<-- [end:equations]

# --8<-- [start:model]
model = ts.from_sympy(rhs, [x1, x2], [u], box)
print(model)
print(model.report())
# --8<-- [end:model]

# --8<-- [start:design]
dmodel = ts.discretize(model, Ts=0.02)  # keeps the premises and their expressions
design = ts.pdc_synthesis(dmodel, decay_rate=0.5)  # |z| <= exp(-0.5 Ts)
print(design)
header = ts.export_c_header(dmodel, design.K, Path("out") / "cart_pendulum.h", "cart",
                            design_info=design)
text = header.read_text()
print(text[text.index("/* Premise values"):text.index("#endif")])
# --8<-- [end:design]

if __name__ == "__main__":
    # the closed form of the classic example, against sympy's Lagrange solution
    a = 1.0 / (m + M)

    def closed_form(x, uu):
        c, s = np.cos(x[:, 0]), np.sin(x[:, 0])
        return (g * s - a * m * l * x[:, 1] ** 2 * s * c - a * c * uu) / (4 * l / 3 - a * m * l * c**2)

    rng = np.random.default_rng(0)
    X = rng.uniform([box[x1][0], box[x2][0]], [box[x1][1], box[x2][1]], (4000, 2))
    U = rng.uniform(-50.0, 50.0, 4000)
    f = sp.lambdify([x1, x2, u], x1_ddot, "numpy")
    assert np.abs(f(X[:, 0], X[:, 1], U) - closed_form(X, U)).max() < 1e-9
    # exact: the blended TS model reproduces the equations (independently of from_sympy's check)
    A, B = model.blend(model.premise_values(X))
    ts_f = np.einsum("nij,nj->ni", A, X)[:, 1] + B[:, 1, 0] * U
    assert np.abs(ts_f - closed_form(X, U)).max() < 1e-9
    # 4 rules, like the hand-made model, with proven bounds tighter than the hand-derived ones
    assert model.n_vertices == 4 and len(model.symbolic.alternatives) == 2
    assert all(q.lo <= q.range.sampled_lo and q.range.sampled_hi <= q.hi for q in model.premises)
    a21_lo = min(q.lo for q in model.premises if "sinc" in q.name)
    assert a21_lo > 9.5  # the hand-derived product of interval bounds gives 8.688
    assert design.status == "feasible"
    assert "static inline void cart_premises(const float *x, float *z)" in text
    assert "static inline void cart_control_state(const float *x, float *u)" in text
    print(f"lower bound of the x1 column premise: {a21_lo:.4f} (hand-derived: 8.688)")
