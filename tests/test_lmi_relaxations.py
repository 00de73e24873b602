"""Relaxations as pure algebra: each one's conditions imply Σ_i Σ_j h_i h_j Υ_ij ≺ 0."""

import numpy as np
import pytest

from tstoolbox import InvalidInputError
from tstoolbox.lmi import NoRelaxation, Polya, TanakaWang, Tuan
from tstoolbox.lmi.blocks.relaxations import get_relaxation


def _blend(U, h):
    return np.einsum("ki,kj,ijab->kab", h, h, U)


def _combo_value(U, combo):
    return sum(w * U[i, j] for i, j, w in combo.weights)


@pytest.mark.parametrize("relax", [NoRelaxation(), TanakaWang(), Tuan(), Polya(1), Polya(2)])
def test_conditions_imply_negativity_on_the_simplex(relax):
    # random symmetric Υ_ij, shifted until the relaxation's conditions just hold
    rng = np.random.default_rng(0)
    r, s = 3, 3
    for _ in range(5):
        U = rng.normal(size=(r, r, s, s))
        U = U + np.swapaxes(U, 2, 3)
        combos = relax.combinations(r)
        # smallest shift c with Σ w (Υ_ij − c I) ≺ 0 for every combination
        c = max(np.linalg.eigvalsh(_combo_value(U, cb)).max() / cb.total for cb in combos)
        U = U - (c + 1e-9) * np.eye(s)
        for cb in combos:
            assert np.linalg.eigvalsh(_combo_value(U, cb)).max() < 0
        h = rng.dirichlet(np.ones(r), size=2000)
        assert np.linalg.eigvalsh(_blend(U, h)).max() < 0


def test_counts_and_reductions():
    r = 4
    assert len(NoRelaxation().combinations(r)) == r * r
    assert len(TanakaWang().combinations(r)) == r + r * (r - 1) // 2
    assert len(Tuan().combinations(r)) == r * r
    implied = lambda i, j: (i, j) == (0, 1)  # noqa: E731
    assert len(TanakaWang().combinations(r, implied)) == r + r * (r - 1) // 2 - 1
    assert len(Tuan().combinations(r, implied)) == r * r - 2
    # Pólya of degree 0 is Tanaka–Wang: same weighted sums
    tw = sorted(tuple(sorted(c.weights)) for c in TanakaWang().combinations(r))
    p0 = sorted(tuple(sorted(c.weights)) for c in Polya(0).combinations(r))
    assert tw == p0
    assert "Υ_0,1" in TanakaWang().combinations(2)[2].formula  # 0-based, like the arrays
    assert get_relaxation("TUAN").name == "tuan"
    with pytest.raises(InvalidInputError, match="degree"):
        Polya(-1)
    with pytest.raises(InvalidInputError, match="relaxation"):
        get_relaxation(3)


# ------------------------------------------------ Tanaka–Ikeda–Wang (issue 30, item 6)
def _structured_memberships(rng, r, pairs, count):
    """Memberships with at most two nonzero entries, on the given pairs (and the vertices)."""
    out = [np.eye(r)[i] for i in range(r)]
    for _ in range(count):
        i, j = pairs[rng.integers(len(pairs))]
        t = rng.random()
        h = np.zeros(r)
        h[i], h[j] = 1 - t, t
        out.append(h)
    return np.array(out)


@pytest.mark.parametrize("structure", [
    dict(r=3, fire_together=[(0, 1), (1, 2)], s=None),  # three triangular rules: s = 2
    dict(r=4, fire_together=None, s=2),                 # any two rules at a time
    dict(r=3, fire_together=None, s=None),              # any memberships: s = r
])
def test_tanaka_ikeda_wang_conditions_imply_negativity(structure):
    # random symmetric Υ_ij and a random slack Y ≻ 0, shifted until the theorem's conditions
    # just hold; then Σ h_i h_j Υ_ij ≺ 0 at memberships with the firing structure
    from itertools import combinations as pairs_of

    from tstoolbox.lmi import TanakaIkedaWang

    rng = np.random.default_rng(7)
    r, size = structure["r"], 3
    tiw = TanakaIkedaWang(structure["fire_together"], structure["s"])
    s = tiw.s_for(r)
    pairs = (list(pairs_of(range(r), 2)) if structure["fire_together"] is None
             else structure["fire_together"])
    for _ in range(5):
        U = rng.normal(size=(r, r, size, size))
        U = U + np.swapaxes(U, 2, 3)
        Z = rng.normal(size=(size, size))
        Y = Z @ Z.T + 0.1 * np.eye(size)
        combos = tiw.combinations(r)
        assert {c.label for c in combos if "+" in c.label} == {
            f"({i},{j})+({j},{i})" for i, j in pairs}
        # Υ_ij → Υ_ij − c I: diagonal conditions shift by c, pair conditions by 2c
        c = 1e-9 + max(
            np.linalg.eigvalsh(U[i, i] + (s - 1) * Y).max() for i in range(r))
        c = max(c, 1e-9 + max(np.linalg.eigvalsh(U[i, j] + U[j, i] - 2 * Y).max() / 2
                              for i, j in pairs))
        U = U - c * np.eye(size)
        for i in range(r):
            assert np.linalg.eigvalsh(U[i, i] + (s - 1) * Y).max() < 0
        for i, j in pairs:
            assert np.linalg.eigvalsh(U[i, j] + U[j, i] - 2 * Y).max() < 0
        if s == 2:
            h = _structured_memberships(rng, r, pairs, 3000)
        else:
            h = rng.dirichlet(np.ones(r), size=3000)
        assert np.linalg.eigvalsh(_blend(U, h)).max() < 0


def test_tanaka_ikeda_wang_structure_and_validation():
    from tstoolbox.lmi import TanakaIkedaWang

    tri = TanakaIkedaWang(fire_together=[(0, 1), (2, 1)])
    assert tri.s_for(3) == 2 and tri.label == "tanaka-ikeda-wang(s=2)"
    assert [c.label for c in tri.combinations(3)] == [
        "(0,0)", "(1,1)", "(2,2)", "(0,1)+(1,0)", "(1,2)+(2,1)"]
    # implied pairs are dropped (they follow from the diagonal ones: Υ_ii + Υ_jj ≺ −2(s−1)Y)
    assert len(tri.combinations(3, lambda i, j: (i, j) == (0, 1))) == 4
    # the default s is the largest clique: a triangle with a pendant rule gives s = 3
    assert TanakaIkedaWang(fire_together=[(0, 1), (1, 2), (0, 2), (2, 3)]).s_for(4) == 3
    assert get_relaxation("tanaka-ikeda-wang").s_for(5) == 5   # any memberships: s = r
    assert get_relaxation("Tanaka-Ikeda-Wang").name == "tanaka-ikeda-wang"
    assert TanakaIkedaWang(fire_together=[]).s_for(3) == 1
    with pytest.raises(InvalidInputError, match="fire_together"):
        TanakaIkedaWang(fire_together=[(0, 0)])
    with pytest.raises(InvalidInputError, match="fire_together"):
        TanakaIkedaWang(fire_together=[(0, 1.0)])
    with pytest.raises(InvalidInputError, match="fire_together"):
        TanakaIkedaWang(fire_together=5)
    with pytest.raises(InvalidInputError, match="s "):
        TanakaIkedaWang(s=0)
    with pytest.raises(InvalidInputError, match="r = 3"):
        TanakaIkedaWang(fire_together=[(0, 3)]).combinations(3)
    with pytest.raises(InvalidInputError, match="at most 2 rules"):
        TanakaIkedaWang(fire_together=[(0, 1), (1, 2)], s=3).combinations(3)
    with pytest.raises(InvalidInputError, match="exceeds"):
        TanakaIkedaWang(s=4).combinations(3)
    with pytest.raises(InvalidInputError, match="s >= 2"):
        TanakaIkedaWang(fire_together=[(0, 1)], s=1).combinations(2)


def _triangular_example(c=4.0):
    """Three rules on a line (rule 1 overlaps 0 and 2; 0 and 2 never fire together): every
    vertex loop is G0, the pair sums are 2 G0 + c_ij v wᵀ with c_01 = c_12 = c (not Hurwitz for
    c = 4: the pair conditions of Tanaka–Wang fail) and c_02 = 4c (the loop at h = (½, 0, ½)
    is unstable: no relaxation valid for every membership can succeed)."""
    from tstoolbox import TSModel

    G0 = np.array([[-2.0, 1.0], [0.0, -2.0]])
    v, w = np.array([[1.0], [0.5]]), np.array([[1.0, 0.3]])
    B = np.stack([b * v for b in (0.0, 1.0, 2.0)])
    K = np.stack([k * w for k in (0.0, -c, -2 * c)])
    A = np.stack([G0 - B[i] @ K[i] for i in range(3)])
    return TSModel.from_vertices(A, B), K


def test_tanaka_ikeda_wang_triangular_rules_feasible_where_others_fail():
    from scipy.linalg import expm

    from tstoolbox import verify_pdc
    from tstoolbox.lmi import TanakaIkedaWang

    model, K = _triangular_example()
    A, B = model.A, model.B
    G = A[:, None] + B[:, None] @ K[None]  # G_ij = A_i + B_i K_j
    assert np.linalg.eigvals(G[0, 1] + G[1, 0]).real.max() > 0
    mid02 = 0.25 * (G[0, 0] + G[2, 2] + G[0, 2] + G[2, 0])
    assert np.linalg.eigvals(mid02).real.max() > 2.5
    for rel in ("tanaka-wang", "tuan", Polya(2), "liu-zhang", "tanaka-ikeda-wang"):
        assert verify_pdc(model, K, relaxation=rel).status == "infeasible", rel
    tiw = TanakaIkedaWang(fire_together=[(0, 1), (1, 2)])
    cert = verify_pdc(model, K, relaxation=tiw)
    assert cert.status == "feasible" and cert.conditions == "tanaka-ikeda-wang"
    # the certificate says what it assumes: it holds only for memberships with that structure
    assert "at most s = 2" in cert.extra["where"] and "(0, 1), (1, 2)" in cert.extra["where"]
    assert "at most" not in verify_pdc(model, K, relaxation="tanaka-ikeda-wang").extra["where"]
    X = np.asarray(cert.X)
    P = np.linalg.inv(X)
    Y = np.asarray(next(v for k, v in cert.variables.items() if k.endswith("] Y")))
    # the paper's conditions in its own form: Q = P Y P ⪰ 0, G_ii^T P + P G_ii + (s−1) Q ≺ 0,
    # ((G_ij + G_ji)/2)^T P + P (·) ⪯ Q for the pairs that fire together (s = 2)
    Q = P @ Y @ P
    assert np.linalg.eigvalsh(Q).min() > 0
    for i in range(3):
        assert np.linalg.eigvalsh(G[i, i].T @ P + P @ G[i, i] + Q).max() < 0
    for i, j in ((0, 1), (1, 2)):
        Gm = 0.5 * (G[i, j] + G[j, i])
        assert np.linalg.eigvalsh(Gm.T @ P + P @ Gm - Q).max() <= 1e-9 * np.linalg.norm(Q)
    # independent check 1: V = xᵀ P x decreases along every frozen loop with the structure
    rng = np.random.default_rng(3)
    hs = _structured_memberships(rng, 3, [(0, 1), (1, 2)], 2000)
    for h in hs:
        Ah = np.einsum("i,j,ijab->ab", h, h, G)
        assert np.linalg.eigvalsh(Ah.T @ P + P @ Ah).max() < 0
    # independent check 2: fast switching between structured memberships (piecewise constant,
    # exact matrix exponentials): V decreases on every piece and the state converges
    x = np.array([1.0, -1.0])
    V0 = V = x @ P @ x
    for _ in range(600):
        Ah = np.einsum("i,j,ijab->ab", *(2 * [hs[rng.integers(len(hs))]]), G)
        x = expm(0.01 * Ah) @ x
        Vn = x @ P @ x
        assert Vn < V
        V = Vn
    assert V < 1e-3 * V0


def test_tanaka_ikeda_wang_in_other_front_ends():
    from tstoolbox import hinf_analysis, pdc_synthesis
    from tstoolbox.lmi import TanakaIkedaWang

    model, K = _triangular_example()
    tiw = TanakaIkedaWang(fire_together=[(0, 1), (1, 2)])
    # the bounded real lemma (add_relaxed): its slack has the BRL block's size
    assert hinf_analysis(model, K, Bw=np.eye(2), Cz=np.eye(2), gamma=1e3,
                         relaxation="tanaka-wang").status == "infeasible"
    res = hinf_analysis(model, K, Bw=np.eye(2), Cz=np.eye(2), gamma=1e3, relaxation=tiw)
    assert res.status == "feasible" and "at most s = 2" in res.where
    # synthesis: the designed gains verified at structured memberships
    des = pdc_synthesis(model, relaxation=tiw)
    assert des.status == "feasible"
    Kd, P = np.asarray(des.K), np.linalg.inv(np.asarray(des.certificate.X))
    G = model.A[:, None] + model.B[:, None] @ Kd[None]
    for h in _structured_memberships(np.random.default_rng(5), 3, [(0, 1), (1, 2)], 500):
        Ah = np.einsum("i,j,ijab->ab", h, h, G)
        assert np.linalg.eigvalsh(Ah.T @ P + P @ Ah).max() < 0


@pytest.mark.parametrize("fire_together, s", [([(0, 1), (1, 2)], None), (None, None),
                                              (None, 2)])
def test_tanaka_ikeda_wang_lmis_are_the_theorem(fire_together, s):
    # the LMIs add_lmis builds, evaluated at a known slack Y, are exactly the theorem's:
    # −Y, Υ_ii + (s−1) Y and Υ_ij + Υ_ji − 2Y (a wrong weight of Y changes these values)
    from tstoolbox.lmi import TanakaIkedaWang
    from tstoolbox.lmi.engine.program import Aff, LMIProgram

    rng = np.random.default_rng(11)
    r, size = 3, 2
    tiw = TanakaIkedaWang(fire_together, s)
    s_used = tiw.s_for(r)
    U = rng.normal(size=(r, r, size, size))
    U = U + np.swapaxes(U, 2, 3)
    combos = tiw.combinations(r)
    terms = [(c, Aff(sum(w * U[i, j] for i, j, w in c.weights))) for c in combos]
    prog = LMIProgram()
    tiw.add_lmis(prog, terms, tag="t")
    (yname,) = [v.name for v in prog.variables]
    Z = rng.normal(size=(size, size))
    Yv = Z @ Z.T + np.eye(size)
    y = prog.vector({yname: Yv})
    got = {lmi.name: lmi.expr.value(y) for lmi in prog.lmis}
    assert np.allclose(got["t TIW Y > 0"], -Yv, rtol=0, atol=1e-14)
    for c in combos:
        F = sum(w * U[i, j] for i, j, w in c.weights)
        if len(c.weights) == 1:
            want = F + (s_used - 1) * Yv
        else:
            want = F - 2.0 * Yv
        assert np.allclose(got[f"t TIW {c.label}"], want, rtol=0, atol=1e-13), c.label
    assert len(prog.lmis) == 1 + len(combos)
