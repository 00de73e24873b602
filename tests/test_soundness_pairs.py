"""Soundness of the combination rules (issue 30, items 1 and 7): which pairs ``(i, j)`` are
dropped as implied by the diagonal conditions.

The rule (``tstoolbox.lmi.blocks.combine.implied_pairs``) is exact: a pair is implied only when every
cross-data product ``(S_i − S_j)(K_i − K_j)`` is exactly zero (analysis) or every cross-data
stack is identical (synthesis). The tests here

* pin the rule at its edges (one ulp, 1e-13 relative, scales 1e±13, cancellations that
  rounding hides) against an independent exact computation with ``fractions.Fraction``;
* check every front end that decides pairs against that independent rule (verify_pdc,
  hinf_analysis — which must agree — and the synthesis front ends);
* run random models at the edge of the rule through verify_pdc: each "feasible" is checked by
  sampled memberships (the Lyapunov derivative of the blended closed loop, in numpy, from
  exactly computed closed-loop matrices), each "infeasible" by a feasible-point search over
  candidate ``X`` that must fail;
* are regression tests for the false H∞ certificate of issue 30 (item 1) and kill the
  mutants "implied pairs decided by agreement to 1e-3" and "only the first cross-data stack
  compared (H∞'s Dzu ignored)".
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from tstoolbox import TSModel, hinf_analysis, hinf_synthesis, pdc_synthesis, verify_pdc
from tstoolbox.lmi.blocks.combine import combos_for, implied_pairs
from tstoolbox.lmi.blocks.relaxations import get_relaxation


# ---------------------------------------------------------------- independent exact reference
def exact_implied(stacks: list[np.ndarray], K: np.ndarray | None) -> np.ndarray:
    """The rule recomputed with Fractions (no numpy arithmetic on the data at all)."""
    r = stacks[0].shape[0]
    out = np.ones((r, r), dtype=bool)
    for i, j in itertools.product(range(r), repeat=2):
        for S in stacks:
            p, m = S.shape[1], S.shape[2]
            if K is None:
                if any(Fraction(S[i, a, b]) != Fraction(S[j, a, b])
                       for a in range(p) for b in range(m)):
                    out[i, j] = False
                continue
            n = K.shape[2]
            for a, c in itertools.product(range(p), range(n)):
                v = sum((Fraction(S[i, a, b]) - Fraction(S[j, a, b]))
                        * (Fraction(K[i, b, c]) - Fraction(K[j, b, c])) for b in range(m))
                if v != 0:
                    out[i, j] = False
    return out


def exact_closed_loops(A: np.ndarray, B: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``G_ij = A_i + B_i K_j`` computed exactly (Fractions), then rounded once to float: the
    closed loops of the float data without the cancellation error of ``1e13``-sized terms."""
    r, n, m = B.shape
    G = np.empty((r, r, n, n))
    for i, j in itertools.product(range(r), repeat=2):
        for a, c in itertools.product(range(n), repeat=2):
            v = Fraction(A[i, a, c]) + sum(Fraction(B[i, a, b]) * Fraction(K[j, b, c])
                                           for b in range(m))
            G[i, j, a, c] = float(v)
    return G


def pair_labels(cert) -> set[tuple[int, int]]:
    """The off-diagonal pairs ``(i, j)``, ``i < j``, present in a certificate's LMIs."""
    out = set()
    for lmi in cert.lmis:
        label = lmi.name.rsplit(" ", 1)[-1]
        if "+" in label and label.count("(") == 2:
            a, b = label.split("+")
            i, j = (int(x) for x in a.strip("()").split(","))
            if (j, i) == tuple(int(x) for x in b.strip("()").split(",")):
                out.add((min(i, j), max(i, j)))
    return out


def expected_pairs(mask: np.ndarray) -> set[tuple[int, int]]:
    r = mask.shape[0]
    return {(i, j) for i, j in itertools.combinations(range(r), 2) if not mask[i, j]}


# ---------------------------------------------------------------------- the rule at its edges
def test_rule_one_ulp_apart_is_not_implied() -> None:
    # agreement to any tolerance (1e-3, 1e-12 relative or absolute) would drop these pairs
    for scale in (1e-13, 1.0, 1e13):
        B = np.array([[[scale]], [[scale * (1 + 2**-52)]], [[scale * (1 + 1e-13)]]])
        assert B[0, 0, 0] != B[1, 0, 0] != B[2, 0, 0]
        mask = implied_pairs([B])
        assert mask.tolist() == exact_implied([B], None).tolist()
        assert not mask[0, 1] and not mask[0, 2] and not mask[1, 2]
        K = np.array([[[1.0 / scale]], [[-1.0 / scale]], [[1.0 / scale]]])
        mask = implied_pairs([B], K)
        assert mask.tolist() == exact_implied([B], K).tolist()
        # K_0 = K_2: (B_0 − B_2)·0 = 0 is implied, the others are not
        assert mask[0, 2] and not mask[0, 1] and not mask[1, 2]


def test_rule_every_cross_stack_is_compared() -> None:
    # B identical, Dzu differs: not implied, whichever position Dzu takes in the list
    B = np.ones((2, 1, 1))
    D = np.array([[[1.0]], [[1.0 + 2**-52]]])
    K = np.array([[[1.0]], [[2.0]]])
    for cross in ([B, D], [D, B]):
        assert not implied_pairs(cross)[0, 1]
        assert not implied_pairs(cross, K)[0, 1]
        combos, cond = combos_for(get_relaxation("tanaka-wang"), 2, cross)
        assert cond == "tanaka-wang" and len(combos) == 3
    combos, cond = combos_for(get_relaxation("tanaka-wang"), 2, [B, B.copy()])
    assert cond == "diagonal" and len(combos) == 2


def test_rule_is_exact_where_float_rounding_cancels() -> None:
    # (S_0 − S_1)(K_0 − K_1) = 3·fl(1/3) − 1 = −2⁻⁵⁴ ≠ 0, but in floats 3·fl(1/3) = 1 exactly,
    # so a float test "== 0" (the pre-issue-30 verify_pdc) calls the pair implied
    third = 1.0 / 3.0
    assert 3.0 * third - 1.0 == 0.0 and Fraction(3) * Fraction(third) != 1
    S = np.array([[[3.0, 1.0]], [[0.0, 0.0]]])
    K = np.array([[[third], [-1.0]], [[0.0], [0.0]]])
    assert float(np.einsum("ijpm,ijmn->ijpn", S[:, None] - S[None, :],
                           K[:, None] - K[None, :])[0, 1, 0, 0]) == 0.0
    assert not implied_pairs([S], K)[0, 1]
    assert exact_implied([S], K)[0, 1] == bool(implied_pairs([S], K)[0, 1])
    # an exact cancellation is implied: (1, 1)·(1, −1)ᵀ = 0
    K2 = np.array([[[1.0], [-1.0]], [[0.0], [0.0]]])
    S2 = np.array([[[1.0, 1.0]], [[0.0, 0.0]]])
    assert implied_pairs([S2], K2)[0, 1]
    # a near cancellation is not: (1, 1)·(1, −(1 − 1e-6))ᵀ = 1e-6, the terms are 1 (a rule that
    # calls a product "zero" when it is small against its terms, to any tolerance, fails here)
    for eps in (1e-6, 1e-13, 2**-52):
        K3 = np.array([[[1.0], [-(1.0 - eps)]], [[0.0], [0.0]]])
        assert not implied_pairs([S2], K3)[0, 1]
        assert not exact_implied([S2], K3)[0, 1]


@pytest.mark.parametrize("seed", range(6))
def test_rule_random_edges_against_exact_reference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    r, p, m, n = int(rng.integers(2, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3)), 2
    scale = 10.0 ** rng.choice([-13, 0, 13])
    base = rng.standard_normal((p, m)) * scale
    S = np.stack([base * (1 + rng.choice([0.0, 1e-13, 2**-52, -1e-13]))
                  for _ in range(r)])
    S[rng.integers(r)] = S[0]  # at least one identical pair, often
    Kb = rng.standard_normal((m, n)) / scale
    K = np.stack([Kb if rng.random() < 0.4 else Kb * (1 + 1e-13 * rng.standard_normal())
                  for _ in range(r)])
    D = np.stack([S[0][:1] if rng.random() < 0.5 else S[0][:1] * (1 + 1e-13)
                  for _ in range(r)])
    for cross in ([S], [S, D], [D, S]):
        assert implied_pairs(cross).tolist() == exact_implied(cross, None).tolist()
        assert implied_pairs(cross, K).tolist() == exact_implied(cross, K).tolist()


# ------------------------------------------------------------ item 1: the false H∞ certificate
def _repro() -> tuple[TSModel, np.ndarray]:
    m = TSModel.from_vertices([[[1.0]], [[1.0]]], [[[1e-13]], [[-1e-13]]])
    return m, np.array([[[-2e13]], [[2e13]]])


def test_hinf_analysis_repro_is_not_feasible() -> None:
    m, K = _repro()
    # independent: at h = (½, ½) the loop is ẋ = x (unstable), so no finite γ exists
    G = exact_closed_loops(m.A, m.B, K)
    assert float(0.25 * G.sum(axis=(0, 1))[0, 0]) == pytest.approx(1.0, abs=1e-12)
    res = hinf_analysis(m, K, Bw=[[1.0]], Cz=[[1.0]])
    assert res.status != "feasible", res.summary()
    assert not np.isfinite(res.gamma)
    fixed = hinf_analysis(m, K, Bw=[[1.0]], Cz=[[1.0]], gamma=10.0)
    assert fixed.status != "feasible"
    assert pair_labels(fixed.certificate) == {(0, 1)}
    cert = verify_pdc(m, K)
    assert cert.status != "feasible"
    assert pair_labels(cert) == {(0, 1)}


def test_hinf_and_verify_drop_the_same_pairs() -> None:
    # random edge models, Dzu = 0 (common): both front ends must keep exactly the pairs of the
    # independent exact rule on B alone
    for seed in range(4):
        rng = np.random.default_rng(100 + seed)
        r, n = 3, 2
        s = 10.0 ** rng.choice([-13, 13])
        b = np.array([[0.0], [s]])
        B = np.stack([b * (1 + d) for d in rng.choice([0.0, 1e-13, -1e-13], size=r)])
        k = rng.standard_normal((1, n)) / s
        K = np.stack([k * (1 + rng.choice([0.0, 1e-13])) for _ in range(r)])
        # distinct vertex loops, so that no pair LMI is an exact duplicate of another one
        A = np.stack([np.array([[0.0, 1.0], [-1.0 - i, -1.0]]) - B[i] @ K[i] for i in range(r)])
        m = TSModel.from_vertices(A, B)
        want = expected_pairs(exact_implied([B], K))
        cert = verify_pdc(m, K)
        h = hinf_analysis(m, K, Bw=np.eye(n), Cz=np.eye(n), gamma=1e6)
        assert pair_labels(cert) == want, (seed, cert.description)
        assert pair_labels(h.certificate) == want, seed


def test_hinf_analysis_compares_dzu_pairs() -> None:
    # common B (its products vanish), Dzu = ±1 with K = ∓k: the vertex outputs Cz + Dzu_i K_i
    # are 0, but at h = (½, ½) z = Cz x = k x. ẋ = −x + w at every h, so the true L2 gain is k
    # (frozen at the mid-point) and γ = k/2 is not achievable; with Dzu ignored in the pair rule
    # only the diagonal (z ≡ 0) conditions remain and γ = k/2 would be "certified".
    k = 3.0
    A = np.array([[[-1.0 + k]], [[-1.0 - k]]])
    B = np.array([[[1.0]], [[1.0]]])
    K = np.array([[[-k]], [[k]]])
    Dzu = np.array([[[1.0]], [[-1.0]]])
    m = TSModel.from_vertices(A, B)
    G = exact_closed_loops(A, B, K)
    assert np.all(G == -1.0 + np.array([[0, 2 * k], [-2 * k, 0]])[:, :, None, None])
    # independent: frozen gain at h = (½, ½) is |Cz + Dzu(h) K(h)| / |s + 1| at s = 0 = k
    z_mid = k + 0.5 * (Dzu[0] + Dzu[1]) * 0.5 * (K[0] + K[1])
    assert float(z_mid[0, 0]) == k
    res = hinf_analysis(m, K, Bw=[[1.0]], Cz=[[k]], Dzu=Dzu, gamma=k / 2)
    assert res.status != "feasible", res.summary()
    assert pair_labels(res.certificate) == {(0, 1)}
    good = hinf_analysis(m, K, Bw=[[1.0]], Cz=[[k]], Dzu=Dzu, gamma=3 * k)
    assert good.status == "feasible"


def test_hinf_synthesis_keeps_the_dzu_pairs() -> None:
    A = np.array([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]])
    m = TSModel.from_vertices(A, [[0.0], [1.0]])
    Dzu = np.array([[[0.0], [0.1]], [[0.0], [0.1 * (1 + 1e-13)]]])
    res = hinf_synthesis(m, Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0], [0.0, 0.0]], Dzu=Dzu,
                         gamma=100.0)
    assert res.certificate.conditions == "tanaka-wang"
    assert pair_labels(res.certificate) == {(0, 1)}
    same = hinf_synthesis(m, Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0], [0.0, 0.0]],
                          Dzu=[[0.0], [0.1]], gamma=100.0)
    assert same.certificate.conditions == "diagonal"


def test_relative_1e13_difference_with_huge_gains_is_not_dropped() -> None:
    # B = 1 ± 1e-13 (agree to 1e-13 relative), K = ∓2e13: (B_0 − B_1)(K_0 − K_1) = −8, the
    # vertex loops are −1 but G_01 + G_10 = 6 and the loop at h = (½, ½) is ẋ = x
    d, kk = 1e-13, 2e13
    B = np.array([[[1.0 + d]], [[1.0 - d]]])
    K = np.array([[[-kk]], [[kk]]])
    A = np.array([[[(1.0 + d) * kk - 1.0]], [[-(1.0 - d) * kk - 1.0]]])
    G = exact_closed_loops(A, B, K)
    mid = 0.25 * G.sum(axis=(0, 1))
    assert mid[0, 0] > 0.9 and G[0, 0, 0, 0] < 0 and G[1, 1, 0, 0] < 0
    m = TSModel.from_vertices(A, B)
    assert not implied_pairs([B], K)[0, 1]
    cert = verify_pdc(m, K)
    assert pair_labels(cert) == {(0, 1)}
    assert cert.status != "feasible"
    assert hinf_analysis(m, K, Bw=[[1.0]], Cz=[[1.0]], gamma=1e3).status != "feasible"


def test_synthesis_front_ends_keep_tiny_differences() -> None:
    A = np.array([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.0 + 1e-13]]])
    des = pdc_synthesis(TSModel.from_vertices(A, B))
    assert des.certificate.conditions == "tanaka-wang"
    assert pair_labels(des.certificate) == {(0, 1)}


# ------------------------------------------------- random models at the edge: verdicts checked
def _edge_model(seed: int) -> tuple[TSModel, np.ndarray, np.ndarray]:
    """B_i = b (1 + δ_i), δ ∈ {0, ±1e-13}, b of size 1e±13; gains K_i differing by O(1/(b δ))
    so that the cross terms (B_i − B_j)(K_i − K_j) are O(1) — of either sign; stable vertices.
    Returns the model, the gains and the exactly computed closed loops G_ij."""
    rng = np.random.default_rng(seed)
    r, n = int(rng.integers(2, 4)), int(rng.integers(1, 3))
    s = 10.0 ** rng.choice([-13, 13])
    bdir = rng.standard_normal((n, 1))
    B = np.stack([bdir * s * (1 + dl) for dl in rng.choice([0.0, 1e-13, -1e-13], size=r)])
    kdir = rng.standard_normal((1, n))
    c = rng.uniform(-4.0, 4.0, size=r)
    K = np.stack([kdir * (c[i] / (s * 1e-13)) for i in range(r)])
    Gd = [np.diag(-rng.uniform(0.5, 2.0, size=n)) + 0.3 * rng.standard_normal((n, n))
          for _ in range(r)]
    A = np.stack([Gd[i] - B[i] @ K[i] for i in range(r)])
    return TSModel.from_vertices(A, B), K, exact_closed_loops(A, B, K)


def _memberships(rng: np.random.Generator, r: int, count: int) -> np.ndarray:
    h = [np.eye(r)[i] for i in range(r)]
    h += [0.5 * (np.eye(r)[i] + np.eye(r)[j]) for i, j in itertools.combinations(range(r), 2)]
    h += list(rng.dirichlet(np.ones(r) * 0.5, size=count))
    return np.array(h)


def _blend(G: np.ndarray, h: np.ndarray) -> np.ndarray:
    return np.einsum("i,j,ijab->ab", h, h, G)


def _tw_conditions_hold(G: np.ndarray, X: np.ndarray) -> bool:
    """Every Tanaka–Wang condition (all pairs, none dropped) at ``X``, strictly, in numpy."""
    r = G.shape[0]
    mats = [G[i, i] for i in range(r)]
    mats += [G[i, j] + G[j, i] for i, j in itertools.combinations(range(r), 2)]
    for M in mats:
        L = M @ X + X @ M.T
        if np.linalg.eigvalsh(0.5 * (L + L.T)).max() >= -1e-9 * np.linalg.norm(M) * np.linalg.norm(X):
            return False
    return True


@pytest.mark.parametrize("seed", range(16))
def test_verify_pdc_edge_models_verdicts_checked(seed: int) -> None:
    model, K, G = _edge_model(seed)
    r, n = model.n_vertices, model.n_states
    cert = verify_pdc(model, K)
    rng = np.random.default_rng(1000 + seed)
    if cert.status == "feasible":
        X = np.asarray(cert.X)
        assert np.linalg.eigvalsh(X).min() > 0
        for h in _memberships(rng, r, 200):
            Ah = _blend(G, h)
            L = Ah @ X + X @ Ah.T  # the Lyapunov derivative of V = xᵀ X⁻¹ x, congruent form
            lam = np.linalg.eigvalsh(0.5 * (L + L.T)).max()
            assert lam < 0, (seed, h, lam)
            assert np.linalg.eigvals(Ah).real.max() < 0
    elif cert.status == "infeasible":
        # a feasible-point search must fail: the Lyapunov solutions of every vertex loop, of the
        # mean loop and of every pair sum, the identity and random SPD matrices
        cands = [np.eye(n)]
        for M in [G[i, i] for i in range(r)] + [G.mean(axis=(0, 1))] + [
                G[i, j] + G[j, i] for i, j in itertools.combinations(range(r), 2)]:
            if np.linalg.eigvals(M).real.max() < 0:
                cands.append(solve_continuous_lyapunov(M, -np.eye(n)))
        for _ in range(200):
            Z = rng.standard_normal((n, n))
            cands.append(Z @ Z.T + 1e-3 * np.eye(n))
        for X in cands:
            Xs = 0.5 * (X + X.T)
            if np.linalg.eigvalsh(Xs).min() > 0:
                assert not _tw_conditions_hold(G, Xs), (seed, Xs)


def test_verify_pdc_edge_models_reach_both_verdicts() -> None:
    # the property test above is not vacuous: its seeds give both verdicts
    seen = {verify_pdc(*_edge_model(seed)[:2]).status for seed in range(16)}
    assert {"feasible", "infeasible"} <= seen, seen


def test_duplicate_conditions_are_dropped_only_when_identical() -> None:
    # the duplicate key once rounded each array to 12 digits relative to its largest entry, so
    # diag(−1e13, −1, −1) and diag(−1e13, [[−1, 3], [3, −1]]) (eigenvalue +2) were "equal" and
    # the unstable vertex's condition was dropped: quadratic_stability and verify_pdc certified
    A0 = np.diag([-1e13, -1.0, -1.0])
    A1 = A0.copy()
    A1[1, 2] = A1[2, 1] = 3.0
    assert np.linalg.eigvals(A1).real.max() == pytest.approx(2.0)
    m = TSModel.from_vertices(np.array([A0, A1]), np.array([[[1.0], [0.0], [0.0]]] * 2))
    from tstoolbox import quadratic_stability

    assert quadratic_stability(m).status != "feasible"
    cert = verify_pdc(m, np.zeros((2, 1, 3)))
    assert cert.status != "feasible" and cert.extra["n_duplicates"] == 0
    # exact duplicates are still dropped (identical vertices)
    m2 = TSModel.from_vertices(np.array([A1, A1]), np.array([[[1.0], [0.0], [0.0]]] * 2))
    assert verify_pdc(m2, np.zeros((2, 1, 3))).extra["n_duplicates"] == 1


@pytest.mark.parametrize("seed", range(6))
def test_pdc_synthesis_edge_models_feasible_checked(seed: int) -> None:
    # B_i = b (1 + δ_i), δ ∈ {0, ±1e-13}, b of size 1e±13: the pairs with δ_i ≠ δ_j must be
    # kept, and the designed loop (with its own large gains) must hold at sampled memberships
    rng = np.random.default_rng(200 + seed)
    r = int(rng.integers(2, 4))
    s = 10.0 ** rng.choice([-13, 13])
    b = np.array([[0.0], [s]])
    deltas = rng.choice([0.0, 1e-13, -1e-13], size=r)
    B = np.stack([b * (1 + dl) for dl in deltas])
    A = np.stack([np.array([[0.0, 1.0], [1.0 + i, rng.uniform(-1, 1)]]) for i in range(r)])
    des = pdc_synthesis(TSModel.from_vertices(A, B))
    want = expected_pairs(exact_implied([B], None))
    if all(B[i].tobytes() == B[0].tobytes() for i in range(r)):
        assert des.certificate.conditions == "diagonal"
    else:
        assert pair_labels(des.certificate) == want
    assert des.status == "feasible", des.certificate.summary()
    K, X = np.asarray(des.K), np.asarray(des.certificate.X)
    G = exact_closed_loops(A, B, K)
    for h in _memberships(rng, r, 200):
        Ah = _blend(G, h)
        L = Ah @ X + X @ Ah.T
        assert np.linalg.eigvalsh(0.5 * (L + L.T)).max() < 0, (seed, h)
