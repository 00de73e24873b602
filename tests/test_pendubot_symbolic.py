"""The pendubot's pitch dynamics (6)–(12) derived from the Lagrangian with sympy.physics.mechanics,
compared with cases/pendubot (mass_matrix.py, sigmas()) and turned into a TS model by from_sympy.

The derivation here is independent of the case package: positions of the two bodies, kinetic and
potential energy, Lagrange's equations with the axle motion s(t) prescribed (the wheels' speed
loops impose s'' = (r/2)(alpha_R + alpha_L)).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

pendubot = pytest.importorskip("pendubot")
from pendubot.mass_matrix import mass_matrix, sigmas  # noqa: E402

import tstoolbox as ts  # noqa: E402


@pytest.fixture(scope="module")
def lagrange():
    th1, th2, s = dynamicsymbols("theta1 theta2 s")
    t = sp.Symbol("t")
    m1, m2, l1, l2, L1, I1, I2, g = sp.symbols("m1 m2 l1 l2 L1 I1 I2 g", positive=True)
    # body 1 (cart) pivots about the axle at (s, 0); the pendulum pivots at the top of the cart
    p1 = sp.Matrix([s + l1 * sp.sin(th1), l1 * sp.cos(th1)])
    pivot = sp.Matrix([s + L1 * sp.sin(th1), L1 * sp.cos(th1)])
    p2 = pivot + sp.Matrix([l2 * sp.sin(th2), l2 * sp.cos(th2)])
    v1, v2 = p1.diff(t), p2.diff(t)
    T = (m1 * v1.dot(v1) + m2 * v2.dot(v2) + I1 * th1.diff(t) ** 2 + I2 * th2.diff(t) ** 2) / 2
    V = g * (m1 * p1[1] + m2 * p2[1])
    lm = LagrangesMethod(T - V, [th1, th2])
    lm.form_lagranges_equations()
    M = sp.simplify(lm.mass_matrix)
    F = sp.simplify(lm.forcing)  # M q'' = F, with s'' inside F
    return dict(th=(th1, th2, s), params=(m1, m2, l1, l2, L1, I1, I2, g), M=M, F=F, t=t)


def _values(lag):
    p = pendubot.Parameters()
    m1, m2, l1, l2, L1, I1, I2, g = lag["params"]
    return p, {m1: p.m1, m2: p.m2, l1: p.l1, l2: p.l2, L1: p.L1, I1: p.I1, I2: p.I2, g: p.g}


def test_mass_matrix_equals_the_case_package(lagrange) -> None:
    p, vals = _values(lagrange)
    th1, th2, _ = lagrange["th"]
    Mf = sp.lambdify([th1, th2], lagrange["M"].subs(vals), "numpy")
    rng = np.random.default_rng(0)
    for a, b in rng.uniform(-np.pi, np.pi, (20, 2)):
        np.testing.assert_allclose(np.array(Mf(a, b), dtype=float), mass_matrix(a, b, p),
                                   rtol=1e-13, atol=1e-16)


def test_forcing_and_sigmas_equal_the_case_package(lagrange) -> None:
    p, vals = _values(lagrange)
    th1, th2, s = lagrange["th"]
    t = lagrange["t"]
    w1, w2, acc = sp.symbols("w1 w2 acc")
    F = lagrange["F"].subs(vals)
    F = F.subs({s.diff(t, 2): acc, th1.diff(t): w1, th2.diff(t): w2})
    q1, q2 = sp.symbols("q1 q2")
    F = F.subs({th1: q1, th2: q2})
    # the docstring form of mass_matrix.py: g c_i sin - s'' c_i cos + m2 L1 l2 sin(q1-q2)[-w2², w1²]
    c1, c2 = p.m1 * p.l1 + p.m2 * p.L1, p.m2 * p.l2
    k = p.m2 * p.L1 * p.l2
    expect = sp.Matrix([
        p.g * c1 * sp.sin(q1) - acc * c1 * sp.cos(q1) - k * sp.sin(q1 - q2) * w2**2,
        p.g * c2 * sp.sin(q2) - acc * c2 * sp.cos(q2) + k * sp.sin(q1 - q2) * w1**2,
    ])
    diff = sp.lambdify([q1, q2, w1, w2, acc], F - expect, "numpy")
    rng = np.random.default_rng(1)
    for pt in rng.uniform(-3, 3, (20, 5)):
        assert np.abs(np.array(diff(*pt), dtype=float)).max() < 1e-12
    # (11): linearization at the upright, with s'' = (r/2)(alpha_R + alpha_L)
    M0 = sp.Matrix(lagrange["M"].subs(vals).subs({th1: 0, th2: 0}))
    qdd = M0.inv() * F
    aR = sp.Symbol("aR")
    qdd = qdd.subs(acc, p.r / 2 * 2 * aR)  # alpha_R = alpha_L = aR: s'' = r aR; per wheel /2
    at0 = {q1: 0, q2: 0, w1: 0, w2: 0, aR: 0}
    got = {
        "sigma1": qdd[0].diff(q1), "sigma2": qdd[0].diff(q2), "sigma3": qdd[0].diff(aR) / 2,
        "sigma4": qdd[1].diff(q1), "sigma5": qdd[1].diff(q2), "sigma6": qdd[1].diff(aR) / 2,
    }
    ref = sigmas(p)
    for key, expr in got.items():
        assert float(expr.subs(at0)) == pytest.approx(ref[key], rel=1e-12), key


def test_pitch_dynamics_through_from_sympy_is_exact(lagrange) -> None:
    """The nonlinear pitch dynamics (6)–(7) as an exact TS model: q'' = M(q)⁻¹ F(q, w, a)."""
    p, vals = _values(lagrange)
    th1, th2, s = lagrange["th"]
    t = lagrange["t"]
    q1, q2, w1, w2, a = sp.symbols("q1 q2 w1 w2 a")  # a = s'' (the input)
    F = lagrange["F"].subs(vals).subs({s.diff(t, 2): a, th1.diff(t): w1, th2.diff(t): w2})
    F = F.subs({th1: q1, th2: q2})
    M = lagrange["M"].subs(vals).subs({th1: q1, th2: q2})
    qdd = M.LUsolve(F)
    rhs = [w1, w2, qdd[0], qdd[1]]
    box = {q1: (-0.3, 0.3), q2: (-0.3, 0.3), w1: (-2.0, 2.0), w2: (-2.0, 2.0)}
    model = ts.from_sympy(rhs, [q1, q2, w1, w2], [a], box)
    assert model.symbolic.reconstruction_error < 1e-9
    # near the upright the TS model contains the linearization (11): at z(0) the blended A, B
    z0 = model.premise_values(np.zeros((1, 4)))
    A0, B0 = model.blend(z0)
    sg = sigmas(p)
    np.testing.assert_allclose(A0[0, 2, :2], [sg["sigma1"], sg["sigma2"]], rtol=1e-9)
    np.testing.assert_allclose(A0[0, 3, :2], [sg["sigma4"], sg["sigma5"]], rtol=1e-9)
    np.testing.assert_allclose(B0[0, 2:, 0] * p.r, [2 * sg["sigma3"], 2 * sg["sigma6"]],
                               rtol=1e-9)
