"""What the checks of one certification share (`CheckPlan`, issue 25) and the batched sums of
the region LMIs: the same numbers as without sharing, bit for bit, and never numbers of other
data (another program of the same structure, another point, a replaced expression)."""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.blocks import conditions
from tstoolbox.lmi.blocks.relaxations import Combination, Polya, TanakaWang, Tuan
from tstoolbox.lmi.engine import certificate as cert
from tstoolbox.lmi.engine.certificate import CheckPlan, check_program
from tstoolbox.lmi.engine.program import KronAff, LMIProgram


def _program(seed: int, n: int = 3, m: int = 2, r: int = 3) -> LMIProgram:
    rng = np.random.default_rng(seed)
    A, B = rng.standard_normal((r, n, n)), rng.standard_normal((r, n, m))
    prog = LMIProgram()
    X = prog.symmetric("X", n)
    Ms = [prog.full(f"M{j}", m, n) for j in range(r)]
    conditions.add_combination_lmis(prog, ts.Disk(0.1, 0.9) & ts.HalfPlane(0.3), X,
                                    TanakaWang().combinations(r), A, B, Ms=Ms)
    prog.add("X > 0", -X, "strict")
    return prog


def _numbers(checks: tuple, margin: float) -> tuple[np.ndarray, np.ndarray, float]:
    return (np.array([c.max_eig for c in checks]), np.array([c.scale for c in checks]), margin)


def _same(a: tuple, b: tuple) -> bool:
    return bool(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2])


@pytest.fixture(scope="module")
def programs() -> tuple[LMIProgram, LMIProgram]:
    """Two programs of one structure (shapes, selectors) with different model data."""
    return _program(0), _program(1)


def _point(prog: LMIProgram, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).standard_normal(prog.n_vars + 1)


def test_a_plan_never_lends_numbers_to_other_data(programs, monkeypatch) -> None:
    pa, pb = programs
    y = _point(pa, 3)
    y_x = y.copy()
    y_x[0] += 0.25  # another X
    y_m = y.copy()
    y_m[pa.variable("M0").offset] += 0.25  # the same X, another M0
    fresh = {key: _numbers(*check_program(p, yy, 1e-7, equilibrate=eq))
             for key, p, yy, eq in (("a", pa, y, False), ("b", pb, y, False),
                                    ("a x", pa, y_x, True), ("a m", pa, y_m, True))}
    assert not _same(fresh["a"], fresh["b"])  # the data matter
    calls = []
    real = cert._unit_term_sizes
    monkeypatch.setattr(cert, "_unit_term_sizes", lambda *a: calls.append(a[2].name) or real(*a))
    plan = CheckPlan()
    assert _same(_numbers(*check_program(pa, y, 1e-7, plan=plan)), fresh["a"])
    # the same structure, other data: nothing of program a is used
    assert _same(_numbers(*check_program(pb, y, 1e-7, plan=plan)), fresh["b"])
    assert _same(_numbers(*check_program(pa, y, 1e-7, plan=plan)), fresh["a"])
    calls.clear()
    # the same program at another point with the same X: X's parts are reused, exactly
    assert _same(_numbers(*check_program(pa, y_m, 1e-7, equilibrate=True, plan=plan)),
                 fresh["a m"])
    assert calls and "X" not in calls
    calls.clear()
    assert _same(_numbers(*check_program(pa, y_x, 1e-7, equilibrate=True, plan=plan)),
                 fresh["a x"])
    assert "X" in calls  # another X: computed again


def test_a_replaced_expression_or_factor_makes_a_new_plan(programs) -> None:
    pa, _ = programs
    prog = LMIProgram()  # a copy of program a whose LMIs can be replaced
    prog.variables, prog.n_vars = pa.variables, pa.n_vars
    prog.lmis = list(pa.lmis)
    y = _point(pa, 4)
    plan = CheckPlan()
    before = _numbers(*check_program(prog, y, 1e-7, plan=plan))
    k = next(i for i, lmi in enumerate(prog.lmis) if isinstance(lmi.expr, KronAff))
    e = prog.lmis[k].expr
    X = prog.variable("X")
    U, V = e.factors[X]
    prog.lmis[k] = type(prog.lmis[k])(prog.lmis[k].name, KronAff(
        e.const, {**e.factors, X: (2.0 * U, V)}), "strict")
    after = _numbers(*check_program(prog, y, 1e-7, plan=plan))
    assert _same(after, _numbers(*check_program(prog, y, 1e-7)))
    assert not np.array_equal(after[0][k], before[0][k])
    # the factors dict of an expression changed in place: also seen
    e2 = prog.lmis[k].expr
    e2.factors[X] = (3.0 * U, V)
    assert _same(_numbers(*check_program(prog, y, 1e-7, plan=plan)),
                 _numbers(*check_program(prog, y, 1e-7)))


def test_the_pipeline_checks_equal_unshared_checks(monkeypatch) -> None:
    """An unscaled synthesis: both checks of the certification share one plan (one program);
    every number equals the checks made without it."""
    rng = np.random.default_rng(2)
    n, m, r = 4, 1, 3
    A0 = 0.9 * np.linalg.qr(rng.standard_normal((n, n)))[0]
    model = ts.TSModel.from_vertices(A0 + 0.02 * rng.standard_normal((r, n, n)),
                                     rng.standard_normal((r, n, m)), dt=0.1)
    seen = []
    real = cert.check_program

    def spy(prog, y, margin, equilibrate=False, plan=None):
        out = real(prog, y, margin, equilibrate, plan)
        seen.append((prog, np.array(y), margin, equilibrate, plan, out))
        return out

    monkeypatch.setattr(cert, "check_program", spy)
    from tstoolbox.lmi.engine import pipeline
    monkeypatch.setattr(pipeline, "check_program", spy)
    d = ts.pdc_synthesis(model, region=ts.Disk(0.0, 0.95), objective="margin")
    assert d.status == "feasible" and len(seen) == 2
    assert seen[0][0] is seen[1][0] and seen[0][4] is seen[1][4] is not None
    for prog, y, margin, eq, _, out in seen:
        assert _same(_numbers(*out), _numbers(*real(prog, y, margin, eq)))
    assert _same(_numbers(*seen[1][5]), _numbers(d.certificate.original_lmis,
                                                 d.certificate.original_margin))


def _one_at_a_time(combos, A, B):
    """The reference sums: one combination, one term at a time."""
    out = []
    for combo in combos:
        Aw = np.zeros_like(A[0])
        Bj: dict[int, np.ndarray] = {}
        for i, j, w in combo.weights:
            Aw = Aw + w * A[i]
            Bj[j] = Bj.get(j, 0.0) + w * B[i]
        out.append((combo.total, Aw, Bj))
    return out


@pytest.mark.parametrize("relaxation", [TanakaWang(), Tuan(), Polya(2), None], ids=repr)
def test_batched_weighted_sums_equal_one_combination_at_a_time(relaxation) -> None:
    rng = np.random.default_rng(8)
    r = 4
    A, B = rng.standard_normal((r, 3, 3)), rng.standard_normal((r, 3, 2))
    if relaxation is None:  # combinations of unequal lengths with repeated j (padding)
        combos = [Combination("a", ((0, 1, 0.3), (2, 1, 1.7), (3, 0, 0.1))),
                  Combination("b", ((1, 1, 1.0),)),
                  Combination("c", ((3, 2, 2.5), (0, 2, -0.4)))]
    else:
        combos = relaxation.combinations(r)
    got = conditions._weighted_sums(combos, A, B)
    ref = _one_at_a_time(combos, A, B)
    assert len(got) == len(ref)
    for (combo, W, Aw, Bj), (W0, Aw0, Bj0), c in zip(got, ref, combos, strict=True):
        assert combo is c and W == W0
        np.testing.assert_array_equal(Aw, Aw0)
        assert list(Bj) == sorted(Bj0)
        for j in Bj0:
            np.testing.assert_array_equal(Bj[j], Bj0[j])


def test_placement_by_selector_equals_the_product() -> None:
    rng = np.random.default_rng(9)
    K, T, s, q = 5, 2, 8, 3
    V = np.zeros((1, T, s, q))
    perm = rng.permutation(s)[: T * q].reshape(T, q)
    for t in range(T):
        V[0, t, perm[t], np.arange(q)] = 1.0
    sel = cert._unit_selectors(V)
    W = rng.standard_normal((K, s, T * q))
    W[0, 0, 0] = -0.0
    Vb = np.swapaxes(V, 1, 2).reshape(1, s, T * q).transpose(0, 2, 1)
    H = W @ Vb
    want = H + np.swapaxes(H, 1, 2)
    np.testing.assert_array_equal(cert._times_selectors(W, V, sel, True), want)
    W[1, 2, 3] = np.nan  # not finite: the product itself (its NaNs where they fall)
    H = W @ Vb
    want = H + np.swapaxes(H, 1, 2)
    np.testing.assert_array_equal(cert._times_selectors(W, V, sel, False), want)
