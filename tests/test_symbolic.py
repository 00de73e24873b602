"""tstoolbox.from_sympy: exact TS models from sympy equations, proven bounds, refusals, diagnostics."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import sympy as sp

import tstoolbox as ts
from tstoolbox import InvalidInputError, from_sympy

x1, x2, x3, x4, u, u2, e1 = sp.symbols("x1 x2 x3 x4 u u2 e1")


def _check_exact(model, rhs, states, inputs, box, n=3000, seed=1) -> float:
    """Independent check: blended TS model vs the equations at random points of the box."""
    rng = np.random.default_rng(seed)
    lo = np.array([box[s][0] for s in states], dtype=float)
    hi = np.array([box[s][1] for s in states], dtype=float)
    X = rng.uniform(lo, hi, (n, len(states)))
    U = rng.normal(size=(n, len(inputs))) * 3
    f = sp.lambdify([*states, *inputs], rhs, "numpy")
    F = np.stack([np.broadcast_to(v, (n,)) for v in f(*X.T, *U.T)], axis=1)
    Z = model.premise_values(X)
    A, B = model.blend(Z)  # raises if a premise leaves its proven bounds
    G = np.einsum("nij,nj->ni", A, X) + np.einsum("nik,nk->ni", B, U)
    return float(np.abs(G - F).max() / max(1.0, np.abs(F).max()))


def cart_pendulum():
    g, m, M, l = 9.8, 2.0, 8.0, 0.5
    a = 1 / (m + M)
    den = sp.Rational(4, 3) * l - a * m * l * sp.cos(x1) ** 2
    rhs = [x2, (g * sp.sin(x1) - a * m * l * x2**2 * sp.sin(x1) * sp.cos(x1)
                - a * sp.cos(x1) * u) / den]
    box = {x1: (-88 * np.pi / 180, 88 * np.pi / 180), x2: (-3.0, 3.0)}
    return rhs, [x1, x2], [u], box


def tora(x3max: float = 1.0):
    eps = sp.Rational(1, 5)
    D = 1 - eps**2 * sp.cos(x3) ** 2
    rhs = [x2, (-x1 + eps * x4**2 * sp.sin(x3) - eps * sp.cos(x3) * u) / D, x4,
           (eps * sp.cos(x3) * (x1 - eps * x4**2 * sp.sin(x3)) + u) / D]
    box = {x1: (-1.0, 1.0), x2: (-1.0, 1.0), x3: (-x3max, x3max), x4: (-2.0, 2.0)}
    return rhs, [x1, x2, x3, x4], [u], box


def test_cart_pendulum_exact_with_tight_proven_bounds() -> None:
    rhs, states, inputs, box = cart_pendulum()
    model = from_sympy(rhs, states, inputs, box)
    assert isinstance(model, ts.TSModel) and model.dt is None
    assert model.n_premises == 2 and model.n_vertices == 4  # as the manual model of the docs
    assert _check_exact(model, rhs, states, inputs, box) < 1e-12
    # proven bounds contain a dense grid of values and are within 0.3 % of its range
    g1, g2 = np.meshgrid(np.linspace(*box[x1], 401), np.linspace(*box[x2], 401))
    Z = model.premise_values(np.stack([g1.ravel(), g2.ravel()], axis=1))
    for j, q in enumerate(model.premises):
        ulp = 4 * np.finfo(float).eps * np.abs(Z[:, j]).max()  # float64 rounding of the grid
        assert q.lo <= Z[:, j].min() + ulp and Z[:, j].max() - ulp <= q.hi
        assert q.hi - q.lo <= 1.003 * np.ptp(Z[:, j]) + 1e-12
        assert not q.estimated and "proven" in q.note
    # tighter than the hand-derived product of interval bounds in docs/modelling.md (8.688)
    a21 = sorted(q.lo for q in model.premises if "sinc" in q.name)[0]
    assert a21 > 9.5
    text = model.report()
    assert "4 rules" in text and "8 rules" in text  # the alternative: x2**2 term in column x2


def test_shared_premises_constants_and_alternatives() -> None:
    # b2 = -a41 and a21 = -b4 share premises; 4 premises, not 6
    rhs, states, inputs, box = tora()
    model = from_sympy(rhs, states, inputs, box)
    assert model.n_premises == 4
    assert _check_exact(model, rhs, states, inputs, box) < 1e-12
    alts = model.symbolic.alternatives
    assert len(alts) == 4 and {a.n_rules for a in alts} == {16}
    assert not alts[0].sign_changing and all(a.sign_changing for a in alts[1:])
    # x1*x3 can go into either column: two factorizations with their rule counts
    m2 = from_sympy([x2, -x1 + x1 * x3 + u, -x3 + x1], [x1, x2, x3], [u],
                    {x1: (-1, 1), x2: (-1, 1), x3: (-0.5, 2)})
    assert m2.n_premises == 1 and len(m2.symbolic.alternatives) == 2
    assert {a.premises for a in m2.symbolic.alternatives} == {("x3",), ("x1",)}
    # repeated entries: the same premise twice, and a constant entry, give one premise
    m3 = from_sympy([x2 * sp.cos(x1) + 3 * x1, -2 * x2 * sp.cos(x1) + (1 + sp.cos(x1)) * u],
                    [x1, x2], [u], {x1: (-1, 1), x2: (-1, 1)})
    assert [q.name for q in m3.premises] == ["cos_x1"]  # readable identifier ...
    assert [q.expr for q in m3.premises] == [sp.cos(x1)]  # ... with the expression beside it


def test_premises_override_reproduces_the_tora_trap() -> None:
    rhs, states, inputs, box = tora()
    D = 1 - sp.Rational(1, 25) * sp.cos(x3) ** 2
    bad = [sp.cos(x3) / D, 1 / D, x4 * sp.sin(x3) / D, x4 * sp.sin(x3) * sp.cos(x3) / D]
    model = from_sympy(rhs, states, inputs, box, premises=bad)
    assert model.n_premises == 4
    assert _check_exact(model, rhs, states, inputs, box) < 1e-12
    assert model.premises[2].lo < 0 < model.premises[2].hi  # the sign-changing premise
    with pytest.raises(InvalidInputError, match=r"entry A\[1, \d\].*not a multi-affine"):
        from_sympy(rhs, states, inputs, box, premises=bad[:2])


def test_refusals_name_the_term() -> None:
    box = {x1: (-1, 1), x2: (-1, 1)}
    with pytest.raises(InvalidInputError, match=r"u\*\*2"):
        from_sympy([x2, -x1 + u**2], [x1, x2], [u], box)
    with pytest.raises(InvalidInputError, match=r"premise z0 = 1/x1: .*not finite.* x1 = 0"):
        from_sympy([x2 / x1, -x1 + u], [x1, x2], [u], box)
    with pytest.raises(InvalidInputError, match="does not bound x2"):
        from_sympy([x2, -x1 + u], [x1, x2], [u], {x1: (-1, 1)})
    with pytest.raises(InvalidInputError, match="contains k"):
        from_sympy([x2, -sp.Symbol("k") * x1 + u], [x1, x2], [u], box)
    with pytest.raises(InvalidInputError, match="leaves unbounded"):
        from_sympy([x2, -x1 * x2**2 + u], [x1, x2], [u], {x1: (-1, 1), x2: (-np.inf, np.inf)})
    # a constant term is the model's offset (issue 28); one that depends on an exogenous
    # signal is not a constant, and is refused
    with pytest.raises(InvalidInputError, match=r"offset=\[0.0, 1.0\]"):
        from_sympy([x2, 1 - x1 + u], [x1, x2], [u], box)
    e = sp.Symbol("e")
    with pytest.raises(InvalidInputError, match=r"does not vanish at x = 0.*not a constant"):
        from_sympy([x2, e - x1 + x1**2 + u], [x1, x2], [u], {**box, e: (-1, 1)}, exogenous=[e])
    with pytest.raises(InvalidInputError, match=r"cos\(x1\).*no factor"):
        from_sympy([x2, sp.cos(x1) - 1 + u], [x1, x2], [u], box)
    with pytest.raises(InvalidInputError, match="bounds the input"):
        from_sympy([x2, -x1 + u], [x1, x2], [u], {**box, u: (-1, 1)})
    with pytest.raises(InvalidInputError, match="lo < hi"):
        from_sympy([x2, -x1 + u], [x1, x2], [u], {x1: (1, -1), x2: (-1, 1)})
    with pytest.raises(InvalidInputError, match="one expression per state"):
        from_sympy([x2], [x1, x2], [u], box)
    with pytest.raises(InvalidInputError, match="linear"):
        from_sympy([x2, -x1 + u], [x1, x2], [u], box)


def test_unbounded_state_is_fine_where_no_premise_needs_it_and_exogenous_premises() -> None:
    box = {x1: (-1, 1), x2: (-np.inf, np.inf), e1: (0.5, 2.0)}
    model = from_sympy([x2, -sp.sin(x1) - e1 * x2 + u], [x1, x2], [u], box, exogenous=[e1])
    assert sorted(q.name for q in model.premises) == ["e1", "sinc_x1"]
    e = np.array([[1.5]])
    z = model.premise_values(np.array([[0.3, 7.0]]), e)
    np.testing.assert_allclose(z[0], sorted([np.sin(0.3) / 0.3, 1.5], key=lambda v: v != z[0][0]))


def test_model_survives_pickle_and_discretization() -> None:
    rhs, states, inputs, box = cart_pendulum()
    model = from_sympy(rhs, states, inputs, box)
    again = pickle.loads(pickle.dumps(model))
    x = np.array([[0.4, -1.0]])
    np.testing.assert_array_equal(again.premise_values(x), model.premise_values(x))
    d = ts.discretize(model, 0.02)
    assert d.symbolic is model.symbolic and d.premises == model.premises


def test_diagnose_names_unstabilizable_vertices_and_the_premise() -> None:
    # on |x3| <= pi/2 the translational oscillator loses its coupling at the vertex with
    # cos(x3)/D at 0 and x4**2 sinc(x3)/D at 0: unstabilizable, the design is infeasible
    rhs, states, inputs, box = tora(np.pi / 2)
    model = from_sympy(rhs, states, inputs, box)
    d = model.diagnose(alternatives=False)
    assert d.status != "feasible"
    bad = [v for v in d.vertices if not v.stabilizable]
    assert bad and all(abs(abs(mu.imag) - 1.0) < 0.05 for v in bad for mu in v.uncontrollable)
    blamed = {q.name: q.expr for q in model.premises if q.name in d.culprits}
    assert any(str(e).startswith("cos(x3)") for e in blamed.values()), blamed
    assert "unstabilizable" in str(d)
    # independent check of one flagged vertex: PBH rank at the uncontrollable mode
    v = bad[0]
    mu = v.uncontrollable[0]
    M = np.hstack([model.A[v.vertex] - mu * np.eye(4), model.B[v.vertex]])
    assert np.linalg.svd(M, compute_uv=False)[-1] < 1e-9 * np.linalg.norm(M, 2)


def test_outputs_and_premises_as_a_mapping() -> None:
    box = {x1: (-1, 1), x2: (-1, 1)}
    rhs = [x2, -sp.sin(x1) + sp.cos(x1) * u]
    model = from_sympy(rhs, [x1, x2], [u], box, outputs=[x1 * sp.cos(x1), x2])
    assert model.C is not None and model.C.shape == (model.n_vertices, 2, 2)
    X = np.random.default_rng(3).uniform(-1, 1, (500, 2))
    h = model.memberships(model.premise_values(X))
    Y = np.einsum("nv,vij,nj->ni", h, model.C, X)
    np.testing.assert_allclose(Y, np.stack([X[:, 0] * np.cos(X[:, 0]), X[:, 1]], 1), atol=1e-12)
    with pytest.raises(InvalidInputError, match="feedthrough"):
        from_sympy(rhs, [x1, x2], [u], box, outputs=[x1 + u])
    # premises given as {name: expr}: the factorization adapts (sinc vs cos are both needed),
    # the names are the user's and the expressions are kept
    m2 = from_sympy(rhs, [x1, x2], [u], box,
                    premises={"s": sp.sin(x1) / x1, "c": sp.cos(x1)})
    assert [q.name for q in m2.premises] == ["s", "c"]
    assert [q.expr for q in m2.premises] == [sp.sinc(x1), sp.cos(x1)]
    assert _check_exact(m2, rhs, [x1, x2], [u], box) < 1e-12


def test_the_state_box_is_the_validity_region() -> None:
    """from_sympy proves the premise bounds over the state box, so the box is where the TS model
    is exact: it becomes the model's validity region (certificates then say so, and invariant
    sets of bounded designs are kept inside it). Not with exogenous signals (the state box does
    not bound them) nor when the box does not contain x = 0 strictly inside."""
    x1, x2, u, e1 = sp.symbols("x1 x2 u e1")
    rhs = [x2, -x1 + 1.5 * (1 - x1**2) * x2 + u]
    model = from_sympy([x2, -5 * sp.sin(x1) + u], [x1, x2], [u], {x1: (-2, 2), x2: (-3, sp.oo)})
    v = model.validity
    assert v is not None and v.contains(np.array([[1.9, 50.0], [0.0, -2.9]])).all()
    assert not v.contains(np.array([[2.1, 0.0], [0.0, -3.1]])).any()
    assert "validity region" in ts.pdc_synthesis(model).certificate.extra["where"]
    assert ts.discretize(model, 0.01).validity is not None
    with_e = from_sympy([x2, -x1 + e1 * x1 * x2 + u], [x1, x2], [u], {x1: (-2, 2), x2: (-3, 3), e1: (0, 1)},
                        exogenous=[e1])
    assert with_e.validity is None
    off = from_sympy(rhs, [x1, x2], [u], {x1: (0.5, 2), x2: (-3, 3)})
    assert off.validity is None
