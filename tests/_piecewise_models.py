"""The piecewise models of the issue-28 tests (tests/test_symbolic_piecewise.py and
tests/codegen/test_premises_piecewise.py): equations, states, box, branch boundaries of x1/x2."""

from __future__ import annotations

import numpy as np
import sympy as sp

__all__ = ["CHUA_G", "DEAD", "M0", "M1", "MODELS", "points", "ts_and_true", "u", "x1", "x2",
           "x3"]

x1, x2, x3, u = sp.symbols("x1 x2 x3 u")
M0, M1 = sp.Rational(-5, 7), sp.Rational(-8, 7)
CHUA_G = M0 * x1 + sp.Rational(1, 2) * (M1 - M0) * (sp.Abs(x1 + 1) - sp.Abs(x1 - 1))
D = sp.Rational(3, 10)
DEAD = sp.Piecewise((x1 - D, x1 > D), (x1 + D, x1 < -D), (0, True))

MODELS = {
    # Chua's circuit with the piecewise-linear diode g(x) = m0 x + (m1 - m0)(|x+1| - |x-1|)/2
    "chua": ([15.6 * (x2 - x1 - CHUA_G) + u, x1 - x2 + x3, -28 * x2], [x1, x2, x3],
             {x1: (-3.0, 3.0), x2: (-1.0, 1.0), x3: (-5.0, 5.0)}, [-1.0, 1.0]),
    "dead zone": ([x2, -2 * DEAD - x2 + u], [x1, x2], {x1: (-2.0, 2.0), x2: (-3.0, 3.0)},
                  [-0.3, 0.3]),
    "coulomb tanh": ([x2, -x1 - 0.3 * x2 - 2 * sp.tanh(5 * x2) + u], [x1, x2],
                     {x1: (-2.0, 2.0), x2: (-3.0, 3.0)}, []),
    # friction that switches with the sign of the velocity, times the position (a premise)
    # (switching at 0.1, not a float32: the C test must choose its float32 threshold right)
    "sign premise": ([x2, -x1 - 0.5 * sp.sign(x2 - 0.1) * x1 - x2 + u], [x1, x2],
                     {x1: (-2.0, 2.0), x2: (-3.0, 3.0)}, [0.1]),
    # saturating spring: k * sat(x), sat = Max(-1, Min(1, x)), and a Heaviside stiffening
    "saturating spring": ([x2, -3 * sp.Max(-1, sp.Min(1, x1)) - x1 * sp.Heaviside(x1 - 0.7)
                           - x2 + u], [x1, x2], {x1: (-2.5, 2.5), x2: (-3.0, 3.0)},
                          [-1.0, 0.7, 1.0]),
}


def ts_and_true(model, rhs, states, X, U):
    f = sp.lambdify([*states, u], rhs, "numpy")
    F = np.stack([np.broadcast_to(np.asarray(v, float), (len(X),)) for v in f(*X.T, *U.T)], 1)
    A, B = model.blend(model.premise_values(X))  # raises if a premise leaves its bounds
    G = np.einsum("nij,nj->ni", A, X) + np.einsum("nik,nk->ni", B, U)
    scale = np.einsum("nij,nj->ni", np.abs(A), np.abs(X)) + np.abs(B[..., 0] * U) + 1.0
    return G, F, scale


def points(box, states, boundaries, seed):
    """Random states, plus states with x1 at, and one float64 step either side of, every
    branch boundary (and x2 = 0 for the sign premise)."""
    rng = np.random.default_rng(seed)
    lo = np.array([box[s][0] for s in states])
    hi = np.array([box[s][1] for s in states])
    X = rng.uniform(lo, hi, (3000, len(states)))
    near = []
    for c in boundaries:
        for v in (c, np.nextafter(c, -np.inf), np.nextafter(c, np.inf), c - 1e-9, c + 1e-9):
            P = rng.uniform(lo, hi, (20, len(states)))
            P[:, 0] = v
            near.append(P)
            Q = rng.uniform(lo, hi, (20, len(states)))
            Q[:, 1] = v if len(states) > 1 and lo[1] <= v <= hi[1] else Q[:, 1]
            near.append(Q)
    return np.vstack([X, *near]) if near else X


