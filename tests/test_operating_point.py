"""Issue 28 item 2: constant terms (``model.offset``) and operating points.

Independent checks: the affine TS model against the equations at random points; a design at an
operating point simulated on the nonlinear plant in the original units (it must settle at
``x*``, which the design alone does not know); the C header's law against the Python one.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError

x1, x2, u = sp.symbols("x1 x2 u")
#: a damped pendulum with a constant torque 1.0 (the origin is not an equilibrium)
RHS = [x2, -9.81 * sp.sin(x1) - 0.1 * x2 + u + 1.0]
BOX = {x1: (-1.0, 2.0), x2: (-2.0, 2.0)}


def _plant(x: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.stack([x[:, 1], -9.81 * np.sin(x[:, 0]) - 0.1 * x[:, 1] + v[:, 0] + 1.0], axis=1)


def test_the_constant_part_is_the_offset_and_the_affine_model_is_the_plant() -> None:
    m = ts.from_sympy(RHS, [x1, x2], [u], BOX)
    np.testing.assert_array_equal(m.offset, [0.0, 1.0])
    assert "offset" in repr(m) and "a = [0, 1]" in m.report()
    rng = np.random.default_rng(0)
    X = rng.uniform([-1.0, -2.0], [2.0, 2.0], (200, 2))
    U = rng.normal(size=(200, 1))
    # the TS plant of simulate, x' = Σ h_i (A_i x + B_i u) + a, against the equations
    from tstoolbox.closed_loop.simulate import _ts_step

    np.testing.assert_allclose(_ts_step(m)(X, U), _plant(X, U), rtol=0, atol=1e-12)


def test_an_offset_model_is_refused_by_a_synthesis_with_the_fix_and_the_fix_works() -> None:
    m = ts.from_sympy(RHS, [x1, x2], [u], BOX)
    for call in (lambda: ts.pdc_synthesis(m, decay_rate=0.5),
                 lambda: ts.quadratic_stability(m)):
        with pytest.raises(InvalidInputError, match="operating_point="):
            call()
    eq = ts.find_equilibrium(RHS, [x1, x2], [u], BOX, fixed={x1: 0.5})
    assert eq[x1] == 0.5 and abs(eq[u] - (9.81 * np.sin(0.5) - 1.0)) <= 1e-12
    mo = ts.from_sympy(RHS, [x1, x2], [u], BOX, operating_point=eq)
    assert mo.offset is None and mo.operating_point is not None
    d = ts.pdc_synthesis(mo, decay_rate=0.5, max_gain=20.0)
    assert d.status == "feasible"
    c = ts.PDCController(mo, d)
    np.testing.assert_allclose(c([0.5, 0.0]), [eq[u]], rtol=1e-12)  # u* at x*
    res = ts.simulate(_plant, c, [[0.2, 0.3], [1.0, -1.0]], 12.0, output_dt=0.05)
    np.testing.assert_allclose(res.x[:, -1], [[0.5, 0.0]] * 2, atol=1e-3)  # settles at x*
    alone = ts.simulate(d, [[0.2, 0.3]], 12.0, output_dt=0.05)  # TS plant, original units
    np.testing.assert_allclose(alone.x[:, -1], [[0.5, 0.0]], atol=1e-3)


def test_the_header_applies_the_operating_point() -> None:
    eq = ts.find_equilibrium(RHS, [x1, x2], [u], BOX, fixed={x1: 0.5})
    mo = ts.from_sympy(RHS, [x1, x2], [u], BOX, operating_point=eq)
    d = ts.pdc_synthesis(mo, decay_rate=0.5)
    text = ts.render_c_header(mo, d)
    assert "pdc_control_op(const float *x, float *u)" in text
    assert "static const float pdc_u_op[PDC_NU] = {" in text
    plain = ts.render_c_header(ts.from_sympy([x2, -9.81 * sp.sin(x1) + u], [x1, x2], [u], BOX),
                               np.asarray(d.K))
    assert "pdc_control_op" not in plain


def test_an_operating_point_that_is_not_an_equilibrium_is_refused() -> None:
    with pytest.raises(InvalidInputError, match=r"not an equilibrium.*find_equilibrium"):
        ts.from_sympy(RHS, [x1, x2], [u], BOX, operating_point={x1: 0.5, x2: 0.0, u: 3.0})
    with pytest.raises(InvalidInputError, match="does not give u"):
        ts.from_sympy(RHS, [x1, x2], [u], BOX, operating_point={x1: 0.5, x2: 0.0})
    with pytest.raises(InvalidInputError, match="outside the box"):
        ts.from_sympy(RHS, [x1, x2], [u], BOX, operating_point={x1: 3.0, x2: 0.0, u: 0.0})


def test_find_equilibrium_is_unit_free_and_refuses_when_there_is_none() -> None:
    v, w = sp.symbols("v w")
    fhn = [v - v**3 / 3 - w + 0.5, 0.08 * (v + 0.7 - 0.8 * w)]
    eq = ts.find_equilibrium(fhn, [v, w], [], {v: (-2.5, 2.5), w: (-1.5, 2.5)})
    # v³/3 + v/4 + 3/8 = 0 (w eliminated), solved independently
    roots = np.roots([1 / 3, 0.0, 0.25, 0.375])
    vr = float(roots[np.abs(roots.imag) < 1e-12].real[0])
    assert abs(eq[v] - vr) <= 1e-9 and abs(eq[w] - (vr + 0.7) / 0.8) <= 1e-9
    s = 1e6  # the same plant in other units: same verdict, scaled point
    fs = [e.subs({v: v / s, w: w / s}, simultaneous=True) * s for e in fhn]
    eqs = ts.find_equilibrium(fs, [v, w], [], {v: (-2.5 * s, 2.5 * s), w: (-1.5 * s, 2.5 * s)})
    assert abs(eqs[v] / s - vr) <= 1e-9
    with pytest.raises(InvalidInputError, match="no equilibrium found"):
        ts.find_equilibrium([x2, x1**2 + 1], [x1, x2], [], {x1: (-1, 1), x2: (-1, 1)})


def test_observers_take_the_offset() -> None:
    v, w = sp.symbols("v w")
    fhn = [v - v**3 / 3 - w + 0.5, 0.08 * (v + 0.7 - 0.8 * w)]
    m = ts.from_sympy(fhn, [v, w], [], {v: (-2.5, 2.5), w: (-1.5, 2.5)}, outputs=[v])
    np.testing.assert_allclose(m.offset, [0.5, 0.056])
    d = ts.observer_synthesis(m, [[1.0, 0.0]], decay_rate=0.05, max_gain=50.0)
    assert d.status == "feasible"
    assert ts.verify_observer(m, [[1.0, 0.0]], d.L, decay_rate=0.05).status == "feasible"


def _chua_biased() -> tuple[list, list, dict]:
    """Chua's circuit as in its paper (Abs), with a constant bias current 0.3 on the first
    equation: piecewise and constant terms together."""
    x, y, z, v = sp.symbols("x y z v")
    alpha, beta, m0, m1 = 15.6, 28.0, -8.0 / 7.0, -5.0 / 7.0
    f = m1 * x + (m0 - m1) / 2 * (sp.Abs(x + 1) - sp.Abs(x - 1))
    rhs = [alpha * (y - x - f) + v + 0.3, x - y + z, -beta * y]
    return rhs, [x, y, z, v], {x: (-3.0, 3.0), y: (-1.0, 1.0), z: (-5.0, 5.0)}


def _chua_np(s: np.ndarray) -> np.ndarray:
    alpha, beta, m0, m1 = 15.6, 28.0, -8.0 / 7.0, -5.0 / 7.0
    X, Y, Z = s[:, 0], s[:, 1], s[:, 2]
    fx = m1 * X + (m0 - m1) / 2 * (np.abs(X + 1) - np.abs(X - 1))
    return np.stack([alpha * (Y - X - fx) + 0.3, X - Y + Z, -beta * Y], axis=1)


def test_piecewise_and_constant_terms_go_through_from_sympy_and_jacobian_model() -> None:
    rhs, (x, y, z, v), box = _chua_biased()
    m = ts.from_sympy(rhs, [x, y, z], [v], box)
    np.testing.assert_allclose(m.offset, [0.3, 0.0, 0.0], rtol=1e-15)
    assert m.symbolic.reconstruction_error <= 1e-9
    for q in m.premises:
        assert q.range.gap <= 1e-3  # proven bounds within rtol of the sampled range
    jm = ts.jacobian_model(rhs, [x, y, z], [v], box, outputs=[x])
    assert jm.n_premises == 1 and jm.jacobian.reconstruction_error <= 1e-9
    (q,) = jm.premises
    assert q.range.gap <= 1e-3
    # the polytope holds the Jacobian of the circuit itself (central differences, off the
    # kinks x = ±1): 2 slopes, m0 inside |x| < 1 and m1 outside
    rng = np.random.default_rng(5)
    X = rng.uniform([-3.0, -1.0, -5.0], [3.0, 1.0, 5.0], (300, 3))
    X = X[np.abs(np.abs(X[:, 0]) - 1.0) > 1e-3]
    h = 1e-6
    Jfd = np.stack([(_chua_np(X + h * e) - _chua_np(X - h * e)) / (2 * h) for e in np.eye(3)],
                   axis=-1)
    blend = np.tensordot(jm.memberships(jm.premise_values(X)), jm.A, axes=(1, 0))
    np.testing.assert_allclose(blend, Jfd, rtol=0, atol=1e-6)
    # a common gain for the mean-value observer from x, checked at every vertex independently
    d = ts.observer_synthesis(jm, common_gain=True, decay_rate=0.5)
    assert d.status == "feasible"
    for Ai in jm.A:
        assert np.linalg.eigvals(Ai - d.gain @ jm.C[0]).real.max() < 0


def test_python_control_exports_carry_the_offset_or_refuse() -> None:
    pytest.importorskip("control")
    m = ts.from_sympy(RHS, [x1, x2], [u], BOX)
    sys = m.to_iosys(check=False)
    xs, us = np.array([0.1, 0.2]), np.array([0.5])
    np.testing.assert_allclose(sys.updfcn(0.0, xs, us, {}), _plant(xs[None], us[None])[0],
                               rtol=0, atol=1e-12)
    with pytest.raises(InvalidInputError, match="constant term"):
        m.to_control()
