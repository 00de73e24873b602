"""'inaccurate' only for want of relative margin: one re-solve maximizing the relative margin."""

import numpy as np
import pytest

from tstoolbox import TSModel, pdc_synthesis
from tstoolbox.lmi.engine.certificate import DEFAULT_MARGIN
from tstoolbox.lmi.engine.program import LMIProgram


def three_rule(a: float, b: float) -> TSModel:
    # the model family of tests/test_sweep.py
    A = [[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]], [[-a, -4.33], [0.0, 0.05]]]
    B = [[[1.0], [0.0]], [[8.0], [0.0]], [[-b + 6.0], [-1.0]]]
    return TSModel.from_vertices(A, B)


@pytest.mark.parametrize("solver", ["ipm", "clarabel"])
def test_relaxations_feasible_where_no_relaxation_is(solver):
    # unscaled, the absolute-margin optimum of Tanaka–Wang / Tuan had relative margins ≈ 6e-8
    # (< 1e-7 required) although the "none" solution (margin 4e-7) solves both
    m = three_rule(2.0, -50.0)
    none = pdc_synthesis(m, relaxation="none", solver=solver, scaling=None)
    assert none.status == "feasible"
    for rel in ("tanaka-wang", "tuan"):
        # the margin phase (the gain phase requires a share of its margin instead)
        d = pdc_synthesis(m, relaxation=rel, solver=solver, scaling=None, objective="margin")
        c = d.certificate
        assert c.required_margin == DEFAULT_MARGIN
        assert d.status == "feasible", c.summary()
        assert c.margin >= c.required_margin and c.original_margin >= c.required_margin
        assert np.linalg.eigvals(m.A + m.B @ d.K).real.max() < 0


def test_margin_weights_enter_the_standard_form_and_validate():
    prog = LMIProgram()
    X = prog.symmetric("X", 2)
    prog.add("a", -X, "strict")
    prog.add("b", X - np.eye(2), "normalization")
    sf = prog.standard_form()
    np.testing.assert_array_equal(sf.A[:, sf.t_index].toarray().ravel(), [1, 0, 1, 0, 0, 0])
    prog.set_margin_weights([0.25, 3.0])
    sf = prog.standard_form()
    np.testing.assert_array_equal(sf.A[:, sf.t_index].toarray().ravel(), [0.25, 0, 0.25, 0, 0, 0])
    with pytest.raises(ValueError):
        prog.set_margin_weights([1.0, 0.0])


def test_relative_weights_can_reach_the_rule_when_a_normalization_is_much_larger():
    """The re-solve's weights make ``F_k + w_k t I ⪯ 0`` with ``t ≤ t_cap``: LMI k can reach at
    most the relative margin ``w_k t_cap / scale_k``, which must be able to meet the rule.
    Scales of the pendubot saturating domain (stop 34): strict LMIs 2.7e3 … 4.5e4, the default
    ‖M_j‖ bound (a normalization) 2.6e10. Normalized by the largest of *all* LMIs every strict
    weight sat on the floor 1e-6: at most 1e-6 / 2.7e3 = 3.7e-10 < 1e-7."""
    from types import SimpleNamespace

    from tstoolbox.lmi.engine.certificate import LMICheck
    from tstoolbox.lmi.engine.pipeline import _relative_weights

    rows = [("X > 0", "strict", 2.676e3), ("decrease 00", "strict", 2.272e4),
            ("decrease 01", "strict", 4.545e4), ("face", "nonstrict", 0.5),
            ("M bound", "normalization", 2.604e10)]
    lmis = [LMICheck(n, k, 2, -1e-3 if k == "strict" else -1.0, sc, DEFAULT_MARGIN * sc)
            for n, k, sc in rows]
    w = _relative_weights(SimpleNamespace(status="inaccurate", lmis=lmis))
    strict = np.array([k == "strict" for _, k, _ in rows])
    sc = np.array([r[2] for r in rows])
    assert w is not None and w[strict].max() == 1.0
    np.testing.assert_allclose(w[strict], sc[strict] / sc[strict].max())
    assert np.all(w[strict] * 1.0 >= DEFAULT_MARGIN * sc[strict])  # t_cap = 1


def _lyapunov_program(n: int, seed: int) -> LMIProgram:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= 0.9 / np.abs(np.linalg.eigvals(A)).max()
    prog = LMIProgram()
    X = prog.symmetric("X", n)
    prog.add("Lyapunov", A @ X @ A.T - X, "strict")
    prog.add("X > 0", -X, "strict")
    prog.add("X >= I", np.eye(n) - X, "nonstrict")
    prog.add("X <= 1e3 I", X - 1e3 * np.eye(n), "normalization")
    return prog


@pytest.mark.parametrize("c", [1e-2, 1e-6])
def test_ipm_answer_does_not_depend_on_the_unit_of_the_margin(c):
    """Weights ``c w`` with the cap ``t_cap / c`` are the same problem in ``t/c`` (a change of
    variable). Before, the IPM measured its start and target in weight-1 units whatever the
    weights: with every weight 1e-6 it took 40 iterations here instead of 15 (and on the
    pendubot's saturating domain diverged to t = −3e7)."""
    from tstoolbox.lmi.backends.ipm import ipm_solve
    from tstoolbox.lmi.engine.certificate import check_program

    ref_prog, prog = _lyapunov_program(4, 1), _lyapunov_program(4, 1)
    ref_prog.set_margin_weights([1.0, 0.5, 1.0, 1.0])
    prog.set_margin_weights([c, 0.5 * c, 1.0, 1.0])
    prog.t_cap = ref_prog.t_cap / c
    ref, out = ipm_solve(ref_prog), ipm_solve(prog)
    assert ref.status == out.status == "optimal"
    assert out.iterations == ref.iterations
    np.testing.assert_allclose(out.y[:-1], ref.y[:-1], rtol=1e-6, atol=1e-9)
    assert out.t * c == pytest.approx(ref.t, rel=1e-6)
    checks, margin = check_program(prog, out.y, DEFAULT_MARGIN)  # a point of the program
    assert all(ch.satisfied for ch in checks) and margin > 0
    # the duals map back to the program's own (Σ_k w_k tr X_k ≤ 1 with the cap's share)
    tr = sum(lmi.t_weight * np.trace(X) for lmi, X in zip(prog.lmis, out.duals, strict=True)
             if lmi.kind == "strict")
    assert 0.0 < tr <= 1.0 + 1e-6
