"""from_sympy on nonlinearities of linear forms of the states (sin, tanh, atan, exp - 1), user
premises honoured or refused with a reason, and every fix-suggesting message of from_sympy
followed: the suggested call runs."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp

import tstoolbox as ts
from tstoolbox import InvalidInputError, from_sympy
from tstoolbox.model.functions import atanc, exprel, tanhc
from tstoolbox.model.interval import enclose

x1, x2, u, k = sp.symbols("x1 x2 u k")
BOX = {x1: (-1.0, 1.0), x2: (-2.0, 2.0)}


def _max_error(model, rhs, box, n=2000, seed=5) -> float:
    """Independent check: the TS model blended at random states vs the equations (numpy)."""
    rng = np.random.default_rng(seed)
    states = [x1, x2]
    lo = np.array([box[s][0] for s in states])
    hi = np.array([box[s][1] for s in states])
    X = rng.uniform(lo, hi, (n, 2))
    U = rng.normal(size=(n, 1)) * 3
    f = sp.lambdify([x1, x2, u], rhs, "numpy")
    F = np.stack([np.broadcast_to(v, (n,)) for v in f(*X.T, *U.T)], axis=1)
    A, B = model.blend(model.premise_values(X))  # raises if a premise leaves its bounds
    G = np.einsum("nij,nj->ni", A, X) + np.einsum("nik,nk->ni", B, U)
    return float(np.abs(G - F).max())


V = x2 + x1 / 2


@pytest.mark.parametrize("rhs", [
    [x2, sp.sin(V) - x2 + u],                       # pendulum on a cart, truck-trailer angle
    [x2, -sp.tanh(x1) - x2 + u],
    [x2, -sp.atan(x1) - x2 + u],
    [x2, -sp.atan(2 * x1 - x2) + sp.tanh(V) + u],
    [x2, 1 - sp.exp(x1 + x2) - x2 + u],
], ids=["sin(x2+x1/2)", "tanh", "atan", "atan+tanh of forms", "exp-1"])
def test_linear_forms_give_exact_models_with_proven_bounds(rhs) -> None:
    model = from_sympy(rhs, [x1, x2], [u], BOX)
    assert _max_error(model, rhs, BOX) <= 1e-9
    # the proven bounds contain every value at a dense grid of the box
    g = np.linspace(-1, 1, 201)
    X = np.stack(np.meshgrid(g, 2 * g), -1).reshape(-1, 2)
    Z = model.premise_values(X)
    for j, q in enumerate(model.premises):
        assert q.lo <= Z[:, j].min() and Z[:, j].max() <= q.hi
        assert Z[:, j].max() - Z[:, j].min() > 0.9 * (q.hi - q.lo)  # and are tight


def test_sin_of_a_linear_form_needs_one_premise_and_the_user_choice_is_honoured() -> None:
    rhs = [x2, sp.sin(V) - x2 + u]
    auto = from_sympy(rhs, [x1, x2], [u], BOX)
    assert auto.n_premises == 1 and auto.premises[0].expr == sp.sinc(V)
    # sympy keeps sin(v)/v as a quotient; it is read as sinc(v) (no 0/0 in the bounds)
    given = from_sympy(rhs, [x1, x2], [u], BOX, premises=[sp.sin(V) / V])
    assert given.symbolic.premises_given and given.premises[0].bounds == auto.premises[0].bounds
    assert _max_error(given, rhs, BOX) <= 1e-9
    for g, phi in ((sp.tanh, tanhc), (sp.atan, atanc)):
        m = from_sympy([x2, -g(x1) + u], [x1, x2], [u], BOX, premises=[g(x1) / x1])
        assert m.premises[0].expr == phi(x1)
    m = from_sympy([x2, sp.exp(x1) - 1 + u], [x1, x2], [u], BOX, premises=[(sp.exp(x1) - 1) / x1])
    assert m.premises[0].expr == exprel(x1)


def test_refused_user_premises_name_the_entry_and_the_advice_works() -> None:
    rhs = [x2, sp.sin(V) - x2 + sp.cos(x1) * u]
    with pytest.raises(InvalidInputError, match=r"entry A\[1, 0\] = sinc\(x1/2 \+ x2\)/2 .*"
                       r"add sinc\(x1/2 \+ x2\)") as exc:
        from_sympy(rhs, [x1, x2], [u], BOX, premises=[sp.cos(x1)])
    advice = sp.sympify(str(exc.value).split("add ")[1].split(" (or")[0],
                        locals={"sinc": sp.sinc})
    model = from_sympy(rhs, [x1, x2], [u], BOX, premises=[sp.cos(x1), advice])
    assert model.n_premises == 2 and _max_error(model, rhs, BOX) <= 1e-9


def test_a_premise_spanning_too_many_orders_is_named_and_shrinking_the_box_works() -> None:
    rhs = [x2, sp.exp(20 * x1) * x1 - x2 + u]
    with pytest.raises(InvalidInputError, match=r"premise z0 exp_x1 = exp\(20\*x1\) ranges over .*"
                       r"17 orders of magnitude.*Shrink the box in x1 until its range spans at "
                       r"most about 6 orders"):
        from_sympy(rhs, [x1, x2], [u], BOX)
    small = {x1: (-0.3, 0.3), x2: (-2.0, 2.0)}  # e^±6: 5.2 orders
    model = from_sympy(rhs, [x1, x2], [u], small)
    assert _max_error(model, rhs, small) <= 1e-9 * 403


def test_quotient_enclosures_contain_the_true_range() -> None:
    """tanhc, atanc, exprel over random intervals (tiny ones around 0 included) against
    50-digit mpmath values at many points: the proven bounds contain every value."""
    rng = np.random.default_rng(11)
    mpmath.mp.dps = 50
    ref = {tanhc: lambda t: mpmath.tanh(t) / t, atanc: lambda t: mpmath.atan(t) / t,
           exprel: lambda t: mpmath.expm1(t) / t}
    t = sp.Symbol("t")
    for phi, f in ref.items():
        for scale in (1e-7, 1e-4, 1e-3, 0.3, 3.0, 30.0):
            a, b = np.sort(rng.uniform(-scale, scale, 2))
            r = enclose(phi(t), {t: (float(a), float(b))})
            for p in np.linspace(a, b, 41):
                v = mpmath.mpf(1) if p == 0 else f(mpmath.mpf(float(p)))
                assert r.lo <= v <= r.hi, (phi, a, b, p)
    mpmath.mp.dps = 15


def test_every_fix_suggested_by_from_sympy_runs() -> None:
    """Each refusal's advice, applied, gives a model (one case per message family)."""
    box = {x1: (-1.0, 1.0), x2: (-1.0, 1.0)}
    # not affine in u: "introduce ... v = u**2 as the new input"
    with pytest.raises(InvalidInputError, match=r"v = u\*\*2"):
        from_sympy([x2, -sp.sin(x1) + u**2], [x1, x2], [u], box)
    vv = sp.Symbol("v")
    from_sympy([x2, -sp.sin(x1) + vv], [x1, x2], [vv], box)
    # no equilibrium at 0: the constant is the model's offset (issue 28; cos(x1) - 1 written
    # -2 sin(x1/2)**2), and a synthesis on it is refused (tests/test_operating_point.py)
    off = from_sympy([x2, sp.cos(x1) - x2 + u], [x1, x2], [u], box)
    assert off.offset.tolist() == [0.0, 1.0] and off.symbolic.reconstruction_error <= 1e-9
    d1 = sp.Symbol("d1")  # equilibrium x1 = pi/2, u = 0: cos(pi/2 + d1) = -sin(d1)
    from_sympy([x2, sp.cos(sp.pi / 2 + d1) - x2 + u], [d1, x2], [u],
               {d1: (-1.0, 1.0), x2: (-1.0, 1.0)})
    # no factor: "Rewrite ... (e.g. 1 - cos(x) = 2*sin(x/2)**2)"
    with pytest.raises(InvalidInputError, match=r"1 - cos\(x\) = 2\*sin\(x/2\)\*\*2"):
        from_sympy([x2, 1 - sp.cos(x1) + u], [x1, x2], [u], box)
    m = from_sympy([x2, 2 * sp.sin(x1 / 2) ** 2 + u], [x1, x2], [u], box)
    assert m.n_premises == 1
    # unknown symbol: "substitute their values first (e.g. rhs = [e.subs({k: 9.81}) ...])"
    rhs = [x2, -k * sp.sin(x1) + u]
    with pytest.raises(InvalidInputError, match=r"e\.subs\(\{k: 9\.81\}\)"):
        from_sympy(rhs, [x1, x2], [u], box)
    from_sympy([e.subs({k: 9.81}) for e in rhs], [x1, x2], [u], box)
    # ... "or declare them as exogenous" (with bounds in the box)
    from_sympy(rhs, [x1, x2], [u], {**box, k: (1.0, 2.0)}, exogenous=[k])
    # the input in the box: "remove it"
    with pytest.raises(InvalidInputError, match="remove it"):
        from_sympy([x2, -sp.sin(x1) + u], [x1, x2], [u], {**box, u: (-1, 1)})
    from_sympy([x2, -sp.sin(x1) + u], [x1, x2], [u], box)
    # a state missing from the box: "(use (-oo, oo) for a state that no premise depends on)"
    with pytest.raises(InvalidInputError, match=r"use \(-oo, oo\)"):
        from_sympy([x2, -sp.sin(x1) - x2 + u], [x1, x2], [u], {x1: (-1, 1)})
    from_sympy([x2, -sp.sin(x1) - x2 + u], [x1, x2], [u], {x1: (-1, 1), x2: (-sp.oo, sp.oo)})
    # a premise on an unbounded state: "give finite bounds for it"
    with pytest.raises(InvalidInputError, match="give finite bounds"):
        from_sympy([x2, -x1 * x2**2 + u], [x1, x2], [u], {x1: (-1, 1), x2: (-np.inf, np.inf)})
    from_sympy([x2, -x1 * x2**2 + u], [x1, x2], [u], {x1: (-1, 1), x2: (-3, 3)})
    # undefined on the box: "Shrink the box so that it excludes that point"
    with pytest.raises(InvalidInputError, match="Shrink the box so that it excludes"):
        from_sympy([x2, -x1 / (x1 - 0.5) + u], [x1, x2], [u], box)
    from_sympy([x2, -x1 / (x1 - 0.5) + u], [x1, x2], [u], {x1: (-1, 0.4), x2: (-1, 1)})
    # linear: "use TSModel.from_vertices([A], [B]) with A = [...]"
    with pytest.raises(InvalidInputError, match=r"from_vertices\(\[A\], \[B\]\) with A = ") as exc:
        from_sympy([x2, -x1 + u], [x1, x2], [u], box)
    A = eval(str(exc.value).split("A = ")[1].rstrip("."))  # the matrix as printed
    lin = ts.TSModel.from_vertices([A], [[[0.0], [1.0]]])
    np.testing.assert_array_equal(lin.A[0], [[0.0, 1.0], [-1.0, 0.0]])
    # exogenous premise evaluated without e: "pass e (shape (..., 1))"
    me = from_sympy([x2, -k * sp.sin(x1) + u], [x1, x2], [u], {**box, k: (1.0, 2.0)},
                    exogenous=[k])
    q = next(q for q in me.premises if k in q.expr.free_symbols)
    with pytest.raises(InvalidInputError, match=r"pass e \(shape \(\.\.\., 1\)\)"):
        q.evaluate(np.zeros((1, 2)))
    q.evaluate(np.zeros((1, 2)), np.ones((1, 1)))


def test_diagnose_is_exported() -> None:
    assert ts.diagnose is ts.symbolic.diagnose and "diagnose" in ts.__all__
    model = from_sympy([x2, sp.sin(V) - x2 + u], [x1, x2], [u], BOX)
    d = ts.diagnose(model, alternatives=False)
    assert isinstance(d, ts.Diagnosis) and d.status == "feasible"


def test_premise_names_are_short_stable_identifiers_with_the_expression_beside() -> None:
    import keyword
    import pickle

    g = sp.Rational(49, 5)
    den = sp.Rational(2, 3) - sp.cos(x1) ** 2 / 10
    rhs = [x2, (g * sp.sin(x1) - x2**2 * sp.sin(x1) * sp.cos(x1) / 10 - sp.cos(x1) * u / 10) / den]
    box = {x1: (-1.5, 1.5), x2: (-3.0, 3.0)}
    model = from_sympy(rhs, [x1, x2], [u], box)
    names = [q.name for q in model.premises]
    assert all(n.isidentifier() and not keyword.iskeyword(n) and len(n) <= 32 for n in names)
    assert len(set(names)) == len(names) and "(" not in "".join(names)
    assert names == [q.name for q in from_sympy(rhs, [x1, x2], [u], box).premises]  # stable
    assert [q.name for q in pickle.loads(pickle.dumps(model)).premises] == names
    report = model.report()
    for q in model.premises:
        assert f"{q.name} = " in report and q.expr is not None
    # the same names in the C header: index macros and "name = expression" comments
    text = ts.render_c_header(model, -np.ones((model.n_vertices, 1, 2)), "cp")
    for j, q in enumerate(model.premises):
        assert f"#define CP_Z_{q.name.upper()} {j}" in text
        assert f"z[{j}] {q.name} = " in text
    assert names[0] == "cos_x1_d", names  # cos(x1)/(2/3 - cos(x1)**2/10)


def test_user_premise_names_are_honoured_and_bad_ones_refused_with_working_advice() -> None:
    rhs = [x2, sp.sin(V) - x2 + u]
    with pytest.raises(InvalidInputError, match=r"key 0 \('s\(v\)'\) must be a name that is a "
                       r"valid identifier.*e\.g\. \{'s': sp\.sin\(x1\)/x1\}"):
        from_sympy(rhs, [x1, x2], [u], BOX, premises={"s(v)": sp.sin(V) / V})
    model = from_sympy(rhs, [x1, x2], [u], BOX, premises={"s": sp.sin(V) / V})
    assert [q.name for q in model.premises] == ["s"] and model.premises[0].expr == sp.sinc(V)
