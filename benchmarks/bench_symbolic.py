"""Symbolic front end: time of from_sympy and tightness of the proven premise bounds.

Baseline, in the same process: ``Premise.estimate`` (20 000 samples, widened by the default 5 %),
which is what a user without the symbolic path would do; it proves nothing. For each model:
from_sympy wall time, number of premises/rules, and per premise the proven width divided by the
sampled width (>= 1, the closer the better) and by the estimate's width.

Run: ``python benchmarks/bench_symbolic.py``  (numbers in docs/performance.md).
"""

from __future__ import annotations

import time

import numpy as np
import sympy as sp

import tstoolbox as ts


def cart_pendulum():
    x1, x2, u = sp.symbols("x1 x2 u")
    g, m, M, l = 9.8, 2.0, 8.0, 0.5
    a = 1 / (m + M)
    den = sp.Rational(4, 3) * l - a * m * l * sp.cos(x1) ** 2
    rhs = [x2, (g * sp.sin(x1) - a * m * l * x2**2 * sp.sin(x1) * sp.cos(x1)
                - a * sp.cos(x1) * u) / den]
    return rhs, [x1, x2], [u], {x1: (-np.deg2rad(88), np.deg2rad(88)), x2: (-3.0, 3.0)}


def tora():
    x1, x2, x3, x4, u = sp.symbols("x1:5 u")
    eps = sp.Rational(1, 5)
    D = 1 - eps**2 * sp.cos(x3) ** 2
    rhs = [x2, (-x1 + eps * x4**2 * sp.sin(x3) - eps * sp.cos(x3) * u) / D, x4,
           (eps * sp.cos(x3) * (x1 - eps * x4**2 * sp.sin(x3)) + u) / D]
    return rhs, [x1, x2, x3, x4], [u], {x1: (-1, 1), x2: (-1, 1), x3: (-1, 1), x4: (-2, 2)}


def pendubot_pitch():
    import pendubot

    p = pendubot.Parameters()
    q1, q2, w1, w2, a = sp.symbols("q1 q2 w1 w2 a")
    m11 = p.m1 * p.l1**2 + p.m2 * p.L1**2 + p.I1
    m22 = p.m2 * p.l2**2 + p.I2
    m12 = p.m2 * p.L1 * p.l2 * sp.cos(q1 - q2)
    c1, c2, k = p.m1 * p.l1 + p.m2 * p.L1, p.m2 * p.l2, p.m2 * p.L1 * p.l2
    M = sp.Matrix([[m11, m12], [m12, m22]])
    F = sp.Matrix([p.g * c1 * sp.sin(q1) - a * c1 * sp.cos(q1) - k * sp.sin(q1 - q2) * w2**2,
                   p.g * c2 * sp.sin(q2) - a * c2 * sp.cos(q2) + k * sp.sin(q1 - q2) * w1**2])
    qdd = M.LUsolve(F)
    return ([w1, w2, qdd[0], qdd[1]], [q1, q2, w1, w2], [a],
            {q1: (-0.3, 0.3), q2: (-0.3, 0.3), w1: (-2.0, 2.0), w2: (-2.0, 2.0)})


def main() -> None:
    for name, build in (("cart-pendulum", cart_pendulum), ("TORA", tora),
                        ("pendubot pitch (6)-(7)", pendubot_pitch)):
        rhs, states, inputs, box = build()
        t0 = time.perf_counter()
        model = ts.from_sympy(rhs, states, inputs, box)
        t_sym = time.perf_counter() - t0
        print(f"{name}: from_sympy {t_sym:.2f} s, {model.n_premises} premises, "
              f"{model.n_vertices} rules, reconstruction error "
              f"{model.symbolic.reconstruction_error:.1e}")
        lo = [float(box[s][0]) for s in states]
        hi = [float(box[s][1]) for s in states]
        t_est = 0.0
        for q in model.premises:
            t0 = time.perf_counter()
            est = ts.Premise.estimate("est", q.func, state_box=list(zip(lo, hi, strict=True)))
            t_est += time.perf_counter() - t0
            r = q.range
            sampled = r.sampled_hi - r.sampled_lo
            print(f"   {q.name[:60]:<60} proven/sampled width {(q.hi - q.lo) / sampled:.5f}  "
                  f"proven/estimate width {(q.hi - q.lo) / (est.hi - est.lo):.3f}  "
                  f"boxes {r.n_boxes}")
        print(f"   Premise.estimate for all premises: {t_est:.2f} s "
              f"(ratio from_sympy / estimate: {t_sym / max(t_est, 1e-9):.0f})")


if __name__ == "__main__":
    main()
