"""Liu–Zhang relaxation (Liu & Zhang, IEEE TFS 11(6), 2003): at least as strong as Tuan on a map.

The map is the classic three-rule family (A_3 = [[−a, −4.33], [0, 0.05]], B_3 = [6 − b, −1]ᵀ) of
benchmarks/sweep_relaxations.py, run through the feasibility-map front end. Independent checks of
the designed gains: sampled closed-loop eigenvalues and the common Lyapunov decrease at sampled
memberships (numpy only).
"""

from __future__ import annotations

import numpy as np
import pytest

from tstoolbox import TSModel, feasibility_map, pdc_synthesis, verify_pdc
from tstoolbox.lmi import LiuZhang, Relaxation, Tuan
from tstoolbox.lmi.engine.program import LMIProgram


def three_rule(a: float, b: float) -> TSModel:
    A = [[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]], [[-a, -4.33], [0.0, 0.05]]]
    B = [[[1.0], [0.0]], [[8.0], [0.0]], [[-b + 6.0], [-1.0]]]
    return TSModel.from_vertices(A, B)


def test_liu_zhang_at_least_as_strong_as_tuan_on_a_map():
    grid = {"a": np.array([-2.0, 0.0, 1.5, 2.5, 3.5]), "b": np.array([-150.0, -50.0, 0.0, 50.0])}
    fm = feasibility_map(three_rule, grid, {"Tuan": "tuan", "Liu-Zhang": "liu-zhang"},
                         max_workers=1, progress=False)
    # "wherever both run": boundary points the engine calls inaccurate (no margin, no checked
    # Farkas certificate) are excluded from the comparison, but Tuan-feasible points never are
    tuan, lz = fm.feasible_mask("Tuan"), fm.feasible_mask("Liu-Zhang")
    assert tuan.sum() >= 5
    assert not np.any(tuan & ~lz), np.argwhere(tuan & ~lz)
    assert np.any(lz & ~tuan)  # strictly less conservative somewhere (a ≥ 2.5, b = 0)


def test_liu_zhang_gains_are_stabilizing_by_sampling():
    model = three_rule(3.5, 0.0)
    assert pdc_synthesis(model, relaxation="tuan").status == "infeasible"
    d = pdc_synthesis(model, relaxation="liu-zhang")
    assert d.status == "feasible", d.certificate.summary()
    assert d.certificate.conditions == "liu-zhang"
    h = np.vstack([np.eye(3), np.random.default_rng(0).dirichlet(np.ones(3), size=400)])
    G = model.A[:, None] + model.B[:, None] @ d.K[None]  # A_i + B_i K_j
    Acl = np.einsum("ki,kj,ijab->kab", h, h, G)
    assert np.all(np.linalg.eigvals(Acl).real < 0)
    # V = xᵀ P x decreases: Acl(h)ᵀ P + P Acl(h) ≺ 0 at every sample
    P = np.linalg.inv(d.X)
    L = np.swapaxes(Acl, 1, 2) @ P + P @ Acl
    assert np.linalg.eigvalsh(L)[:, -1].max() < 0
    # the designed gains verify with Liu–Zhang in verify_pdc (and the slack variables are its own)
    v = verify_pdc(model, d.K, relaxation="liu-zhang")
    assert v.status == "feasible", v.summary()
    assert any(name.startswith("LZ[") for name in v.variables)


def test_discrete_and_region_use_liu_zhang():
    from tstoolbox import Disk

    rng = np.random.default_rng(3)
    A = np.eye(3) + 0.1 * (rng.normal(size=(3, 3)) + 0.1 * rng.normal(size=(4, 3, 3)))
    B = 0.1 * (rng.normal(size=(3, 1)) + 0.3 * rng.normal(size=(4, 3, 1)))
    model = TSModel.from_vertices(A, B, dt=0.1)
    region = Disk(0.0, 0.98)
    t, z = (pdc_synthesis(model, region, relaxation=r) for r in ("tuan", "liu-zhang"))
    assert t.status == "feasible" and z.status == "feasible"
    h = np.random.default_rng(1).dirichlet(np.ones(4), size=300)
    G = model.A[:, None] + model.B[:, None] @ z.K[None]
    assert region.contains(np.linalg.eigvals(np.einsum("ki,kj,ijab->kab", h, h, G)))


def test_liu_zhang_lmis_structure():
    lz = LiuZhang()
    assert isinstance(lz, Relaxation) and not lz.dedup
    combos = lz.combinations(3, lambda i, j: True)  # pairs are never dropped as implied
    assert len(combos) == 6
    prog = LMIProgram()
    X = prog.symmetric("X", 2)
    terms = [(c, -1.0 * X) for c in combos]
    lz.add_lmis(prog, terms, tag="t")
    names = [v.name for v in prog.variables]
    assert names.count("LZ[t] X0,0") == 1 and "LZ[t] X0,2" in names
    assert len(prog.lmis) == 7 and prog.lmis[-1].size == 6  # 6 pair/diag LMIs + 𝕏 (3 × 2)
    with pytest.raises(ValueError, match="every"):
        lz.add_lmis(LMIProgram(), terms[:4], tag="u")
    # Tuan keeps the weighted-combination default
    assert Tuan().dedup and type(Tuan()).add_lmis is Relaxation.add_lmis


def test_liu_zhang_in_the_catalog_front_ends():
    """max_decay_rate (region LMIs) and hinf_synthesis (bounded-real-lemma blocks, slack law
    diag(T, I, I); more in tests/test_liu_zhang_catalog.py) run Liu–Zhang."""
    from tstoolbox import hinf_synthesis, max_decay_rate

    model = three_rule(1.0, -50.0)
    d = max_decay_rate(model, relaxation="liu-zhang", rtol=0.05)
    assert d.status == "feasible" and d.decay_rate > 0
    h = hinf_synthesis(model, Bw=np.eye(2), Cz=np.eye(2), relaxation="liu-zhang", gamma=200.0)
    assert h.status == "feasible" and h.conditions == "liu-zhang", h.summary()


@pytest.mark.parametrize("relaxation", ["liu-zhang", "kim-lee", "fang"])
@pytest.mark.parametrize("dt", [None, 0.1])
def test_factored_slack_lmis_are_the_dense_ones(relaxation: str, dt, monkeypatch) -> None:
    """Liu–Zhang, Kim–Lee and Fang kept in factored form (`KronAff`: blocks of at least
    `FACTORED_MIN_BLOCK` rows, at least `FACTORED_MIN_RULES` rules) are the dense-built LMIs: the same names, kinds and formulas,
    the same dense coefficients of every variable entry for entry, the same values at a random
    point; and the built-in IPM takes them by their factors (its Kronecker path)."""
    from tstoolbox.lmi.backends import ipm as ipm_mod
    from tstoolbox.lmi.blocks import relaxations as rx
    from tstoolbox.lmi.engine.program import KronAff
    from tstoolbox.lmi.problems.pdc import PDCProblem

    rng = np.random.default_rng(11)
    n, r = 3, 4
    A = rng.standard_normal((r, n, n))
    B = rng.standard_normal((r, n, 1))
    model = (TSModel.from_vertices(np.eye(n) + dt * A, dt * B, dt=dt) if dt
             else TSModel.from_vertices(A, B))

    def program(min_rows: int) -> LMIProgram:
        monkeypatch.setattr(rx, "FACTORED_MIN_BLOCK", min_rows)
        monkeypatch.setattr(rx, "FACTORED_MIN_RULES", 0)
        prog = LMIProgram(t_cap=1.0)
        problem = PDCProblem(model, None, relaxation)
        problem.build(prog, problem.data())
        return prog

    dense, factored = program(10**9), program(0)
    short, count = {"liu-zhang": (" LZ ", r * (r + 1) // 2 + 1),  # (i, i), (i, j) and 𝕏
                    "kim-lee": (" KL ", r * (r + 1) // 2 + 1),
                    "fang": (" FANG ", len(rx._triples(r)) + r)}[relaxation]  # and 𝕏_k
    slack = [k for k, lmi in enumerate(factored.lmis) if short in lmi.name]
    assert len(slack) == count
    assert all(isinstance(factored.lmis[k].expr, KronAff) and factored.lmis[k].structured
               for k in slack)
    assert not any(isinstance(dense.lmis[k].expr, KronAff) for k in slack)
    assert [(L.name, L.kind, L.formula) for L in dense.lmis] == [
        (L.name, L.kind, L.formula) for L in factored.lmis]
    assert [v.name for v in dense.variables] == [v.name for v in factored.variables]
    y = rng.standard_normal(dense.n_vars)
    for Ld, Lf in zip(dense.lmis, factored.lmis, strict=True):
        td, tf = Ld.expr.terms, Lf.expr.terms
        assert {v.name for v in td} == {v.name for v in tf}
        by_name = {v.name: c for v, c in tf.items()}
        for v, c in td.items():
            np.testing.assert_array_equal(by_name[v.name], c)
        np.testing.assert_allclose(Lf.expr.value(y), Ld.expr.value(y), rtol=1e-13, atol=1e-13)
    _, _, n_struct = ipm_mod._build(factored, "auto")
    assert n_struct >= len(slack)


def test_which_slack_programs_are_factored_by_default() -> None:
    """The default rule: factored from blocks of 8 rows with 4 rules on (a discrete 4-state
    model: Υ blocks of 8), dense below (the three-rule map model: blocks of 2)."""
    from tstoolbox.lmi.engine.program import KronAff
    from tstoolbox.lmi.problems.pdc import PDCProblem

    rng = np.random.default_rng(5)
    A, B = 0.3 * rng.standard_normal((4, 4, 4)), rng.standard_normal((4, 4, 1))
    for model, want in ((TSModel.from_vertices(np.eye(4) + A, B, dt=0.1), True),
                        (three_rule(3.5, 0.0), False)):
        prog = LMIProgram(t_cap=1.0)
        problem = PDCProblem(model, None, "liu-zhang")
        problem.build(prog, problem.data())
        big = [lmi for lmi in prog.lmis if lmi.name.endswith("LZ 𝕏")]
        assert len(big) == 1 and isinstance(big[0].expr, KronAff) == want
