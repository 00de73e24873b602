"""Rules by name, partitions with more than two levels and the co-firing structure (issue 29,
item 3): ``TSModel.from_rules``, ``Premise.partition``, ``TSModel.co_firing`` and the
relaxations / ``verify_pdc`` imposing only the pairs of rules that can fire together."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError

A_LEVELS = ("neg", "zero", "pos")
B_LEVELS = ("A", "B", "C", "D")


def _premises():
    a = ts.Premise.partition("a", [-1.0, 0.0, 1.0], A_LEVELS)
    b = ts.Premise.partition("b", [0.0, 1.0, (1.5, 2.0), 3.0], B_LEVELS)  # one trapezoid
    return a, b


def _grid(B_of_a=(1.0, 0.0, -1.0)):
    """A 3 × 4 grid rule base: x' = A x + B u with state 1 unstable except at a = "zero"."""
    rules = {}
    for (i, x), (j, y) in itertools.product(enumerate(A_LEVELS), enumerate(B_LEVELS)):
        a11 = -2.0 - 0.1 * j if x == "zero" else 0.5 + 0.1 * j
        a12 = 0.5 + 0.01 * (4 * i + j) ** 2  # no two rule pairs with the same sum (no duplicates)
        rules[(x, y)] = (np.array([[a11, a12], [0.0, -1.0]]), np.array([[B_of_a[i]], [0.0]]))
    return rules


def _peer_gains(k: float = 3.0) -> np.ndarray:
    """Gains that hold every co-firing pair but fail the (neg, pos) pairs, which never fire
    together: K_neg = [−k, 0], K_zero = 0, K_pos = [k, 0] (B_neg = 1, B_pos = −1)."""
    K = []
    for x, _ in itertools.product(A_LEVELS, B_LEVELS):
        K.append([[{"neg": -k, "zero": 0.0, "pos": k}[x], 0.0]])
    return np.array(K)


def _grid_cofire() -> np.ndarray:
    """Co-firing of the grid from first principles: neighbouring levels of a triangular /
    trapezoidal partition overlap, others never do."""
    idx = list(itertools.product(range(3), range(4)))
    return np.array([[abs(p[0] - q[0]) <= 1 and abs(p[1] - q[1]) <= 1 for q in idx] for p in idx])


def test_partition_memberships_sum_to_one_and_match_the_supports():
    _, b = _premises()
    z = np.random.default_rng(0).uniform(0.0, 3.0, 2001)
    w = b.weights(z)
    assert w.shape == (2001, 4)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, rtol=0, atol=1e-15)
    assert np.all(w >= 0)
    np.testing.assert_allclose(b.weights(1.75), [0.0, 0.0, 1.0, 0.0])  # the trapezoid's core
    np.testing.assert_allclose(b.weights(1.25), [0.0, 0.5, 0.5, 0.0])
    # at most two levels positive anywhere, only neighbours
    pos = w > 0
    assert pos.sum(axis=1).max() == 2 == b.max_active()
    for k in range(4):
        for m in range(k + 2, 4):
            assert not np.any(pos[:, k] & pos[:, m])
    np.testing.assert_array_equal(b.co_firing(), np.abs(np.subtract.outer(range(4), range(4))) <= 1)


def test_sector_premise_levels_are_low_and_high():
    z = ts.Premise("z", (-1.0, 2.0))
    assert z.levels == ("low", "high") and z.is_sector
    m = ts.TSModel.from_rules({"high": ([[2.0]], [[1.0]]), "low": ([[-1.0]], [[1.0]])}, [z])
    assert m.A[:, 0, 0].tolist() == [-1.0, 2.0]  # "low" is vertex 0 whatever the dict order
    np.testing.assert_allclose(m.memberships(-1.0), [1.0, 0.0])
    assert m.rule_names == ("low", "high")


def test_from_rules_grid_orders_rules_and_names_them():
    a, b = _premises()
    m = ts.TSModel.from_rules(_grid(), premises=[a, b])
    assert m.n_vertices == 12
    assert m.rule_names[0] == "neg/A" and m.rule_names[7] == "zero/D" and m.rule_names[11] == "pos/D"
    np.testing.assert_array_equal(m.co_firing, _grid_cofire())
    assert int(np.triu(m.co_firing, 1).sum()) == 29 and m.max_active == 4
    h = m.memberships(np.array([[0.5, 1.25]]))[0]
    assert h[m.rule_names.index("zero/B")] == pytest.approx(0.25)
    assert h.sum() == pytest.approx(1.0)
    text = m.summary()
    assert "rules: 0 neg/A, 1 neg/B" in text and "29 of the 66 pairs" in text


def test_from_rules_refuses_unknown_labels_and_missing_rules_by_name():
    a, b = _premises()
    rules = _grid()
    bad = dict(rules)
    bad[("zero", "E")] = bad.pop(("zero", "D"))
    with pytest.raises(InvalidInputError, match=r"'E' is no level of premise 'b'.*'A', 'B', 'C', 'D'"):
        ts.TSModel.from_rules(bad, premises=[a, b])
    swapped = {(y, x): v for (x, y), v in rules.items()}  # keys in the wrong premise order
    with pytest.raises(InvalidInputError, match=r"'A' is no level of premise 'a'"):
        ts.TSModel.from_rules(swapped, premises=[a, b])
    missing = dict(rules)
    del missing[("pos", "C")], missing[("neg", "A")]
    with pytest.raises(InvalidInputError, match=r"2 of the 12 rules are missing: \[\('neg', 'A'\), "
                                                 r"\('pos', 'C'\)\]"):
        ts.TSModel.from_rules(missing, premises=[a, b])
    with pytest.raises(InvalidInputError, match="one level per premise"):
        ts.TSModel.from_rules({("neg",): rules[("neg", "A")]}, premises=[a, b])


def test_partition_input_errors_name_the_argument():
    with pytest.raises(InvalidInputError, match="cores must be ordered"):
        ts.Premise.partition("v", [0.0, 2.0, 1.0], ["a", "b", "c"])
    with pytest.raises(InvalidInputError, match=r"3 levels .* but 2 cores"):
        ts.Premise("v", (0.0, 1.0), levels=("a", "b", "c"), cores=((0.0, 0.0), (1.0, 1.0)))
    with pytest.raises(InvalidInputError, match="need their memberships"):
        ts.Premise("v", (0.0, 1.0), levels=("a", "b", "c"))
    with pytest.raises(InvalidInputError, match="level names must be unique"):
        ts.Premise.partition("v", [0.0, 1.0], ["a", "a"])


def _pair_lmis(cert) -> set[tuple[int, int]]:
    """The rule pairs (i < j) of the pair conditions among the certificate's LMIs."""
    out = set()
    for c in cert.lmis:
        for i, j, _, _ in __import__("re").findall(r"\((\d+),(\d+)\)\+\((\d+),(\d+)\)", c.name):
            out.add((int(i), int(j)))
    return out


@pytest.mark.parametrize("relaxation", ["tanaka-wang", "tanaka-ikeda-wang", "kim-lee"])
def test_synthesis_imposes_only_the_cofiring_pairs(relaxation):
    a, b = _premises()
    m = ts.TSModel.from_rules(_grid(B_of_a=(1.0, 0.7, 1.3)), premises=[a, b])
    d = ts.pdc_synthesis(m, relaxation=relaxation)
    assert d.status == "feasible"
    cof = _grid_cofire()
    want = {(i, j) for i, j in itertools.combinations(range(12), 2) if cof[i, j]}
    # pairs of rules with the same B are implied (dropped) by tanaka-wang and TIW
    same_b = {(i, j) for i, j in want if i // 4 == j // 4}
    got = _pair_lmis(d.certificate)
    assert got == (want if relaxation == "kim-lee" else want - same_b)
    assert len(want) == 29
    if relaxation == "tanaka-ikeda-wang":
        assert "s = 4" in d.summary() and "computed from the model's memberships" in d.summary()
    assert "the conditions impose only those" in d.summary()
    assert "Rules (premises a/b): 0 neg/A" in d.summary()


def test_verify_pdc_certifies_gains_that_fail_only_non_cofiring_pairs():
    a, b = _premises()
    rules = _grid()
    m = ts.TSModel.from_rules(rules, premises=[a, b])
    K = _peer_gains()
    # the same vertices with every pair imposed (no memberships known): refused with a proof
    flat = ts.TSModel.from_vertices(m.A, m.B)
    refused = ts.verify_pdc(flat, K)
    assert refused.status == "infeasible" and refused.dual is not None and refused.dual.passed
    cert = ts.verify_pdc(m, K)
    assert cert.status == "feasible", cert.summary()
    cof = _grid_cofire()
    pairs = _pair_lmis(cert)
    assert pairs and all(cof[i, j] for i, j in pairs)
    # (B_i − B_j)(K_i − K_j) = 0 within an a-level: implied; every other co-firing pair is imposed
    want = {(i, j) for i, j in itertools.combinations(range(12), 2) if cof[i, j] and i // 4 != j // 4}
    assert pairs == want
    # the four worst non-co-firing pairs (neg/·, pos/·) really fail: G_ij + G_ji is unstable
    for i, j in [(0, 8), (1, 9), (2, 10), (3, 11)]:
        G = m.A[i] + m.B[i] @ K[j] + m.A[j] + m.B[j] @ K[i]
        assert np.linalg.eigvals(G).real.max() > 0
    # independent check: sampled memberships over the premise box, the blended closed loop
    # Σ_ij h_i h_j (A_i + B_i K_j) satisfies the Lyapunov inequality with the certificate's P
    rng = np.random.default_rng(7)
    z = np.column_stack([rng.uniform(-1, 1, 4000), rng.uniform(0, 3, 4000)])
    z = np.vstack([z, list(itertools.product([-1, -0.5, 0, 0.5, 1], [0, 0.5, 1, 1.5, 2, 2.5, 3]))])
    h = m.memberships(z)
    G = np.einsum("ni,nj,iab->nab", h, h, m.A) + np.einsum("ni,nj,iak,jkb->nab", h, h, m.B, K)
    P = cert.P
    L = np.swapaxes(G, 1, 2) @ P + P @ G
    assert np.linalg.eigvalsh(L).max() < 0


def test_codegen_refuses_partition_premises(tmp_path):
    a, b = _premises()
    m = ts.TSModel.from_rules(_grid(), premises=[a, b])
    with pytest.raises(InvalidInputError, match=r"sector premises .* partitions"):
        m.require_sector("C code generation")
    from tstoolbox.codegen import export_c_header

    with pytest.raises(InvalidInputError, match="C code generation supports sector premises"):
        export_c_header(m, _peer_gains(), tmp_path / "k.h")


def test_a_grid_design_runs_in_the_simulation_fast_path():
    """The simulation's unchecked membership kernel evaluates a partition's memberships (not
    the two-level sector formula): the PDC loop of a grid rule base converges on its plant."""
    a = ts.Premise.partition("a", [-1.0, 0.0, 1.0], A_LEVELS, func=lambda x, e: x[..., 0])
    b = ts.Premise.partition("b", [-1.5, -0.5, (0.0, 0.5), 1.5], B_LEVELS,
                             func=lambda x, e: x[..., 1])
    m = ts.TSModel.from_rules(_grid(B_of_a=(1.0, 0.7, 1.3)), premises=[a, b],
                              validity=[(-1, 1), (-1.5, 1.5)])
    d = ts.pdc_synthesis(m, max_gain=20.0)  # bounded gains: a non-stiff loop, a fast test
    assert d.status == "feasible"
    pdc = ts.PDCController(m, d.K)

    def plant(x, u):
        x = np.asarray(x, dtype=float)
        u = np.broadcast_to(np.atleast_1d(np.asarray(u, dtype=float)), (*x.shape[:-1], 1))
        h = m.memberships(m.premise_values(x))
        return (np.einsum("...r,rij,...j->...i", h, m.A, x)
                + np.einsum("...r,rij,...j->...i", h, m.B, u))

    run = ts.simulate(plant, pdc, np.array([0.5, 0.4]), T=4.0, output_dt=0.05)
    x = run.x[0]  # (K + 1, n): the one run
    assert np.all(np.isfinite(x)) and not run.left_box[0]
    assert np.linalg.norm(x[-1]) < 0.05 * np.linalg.norm(x[0])


def test_integral_augmentation_keeps_the_partitions():
    a, b = _premises()
    m = ts.TSModel.from_rules(_grid(), premises=[a, b])
    aug = ts.augment_integral(m, [[1.0, 0.0]])
    assert aug.n_vertices == 12 and aug.rule_names == m.rule_names
    np.testing.assert_array_equal(aug.co_firing, m.co_firing)
