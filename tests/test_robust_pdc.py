"""Robust PDC on scheduled premises (issue 22 item 1): checks by sampling and simulation.

The plant ``x1' = x2, x2' = a sin(x1) − c x2 + b u`` with uncertain ``a``, ``b``: the premise
``z = sinc(x1)`` is measured (scheduled), ``a`` and ``b`` are not. The certificate is checked by
means that do not use its LMIs: the plant's matrices at sampled parameter values straight from the
factory, ``P``'s Lyapunov inequality at sampled memberships, and simulations of the nonlinear
plant with randomly switching parameters.
"""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import InvalidInputError, PDCController, Premise, TSModel

X1MAX = 1.2
ZLO = float(np.sin(X1MAX) / X1MAX)
C_DAMP = 0.2
BOX = {"a": (0.5, 2.0), "b": (0.4, 1.5)}


def plant(a: float, b: float) -> TSModel:
    """TS model at (a, b): premise z = sinc(x1) ∈ [sinc(1.2), 1], exact for |x1| ≤ 1.2."""
    A = [[[0.0, 1.0], [a * z, -C_DAMP]] for z in (ZLO, 1.0)]
    z = Premise("z", (ZLO, 1.0), func=lambda x, e: np.sinc(x[..., 0] / np.pi))
    return TSModel.from_vertices(A, [[0.0], [b]], premises=[z],
                                 validity=[(-X1MAX, X1MAX), (-4.0, 4.0)])


def p2(a: float) -> TSModel:
    """Like `plant` with b = 0.5 + 0.5 z: B depends on the scheduled premise."""
    A = [[[0.0, 1.0], [a * z, -C_DAMP]] for z in (ZLO, 1.0)]
    B = [[[0.0], [0.5 + 0.5 * z]] for z in (ZLO, 1.0)]
    return TSModel.from_vertices(A, B, premises=[Premise("z", (ZLO, 1.0))])


@pytest.fixture(scope="module")
def family() -> TSModel:
    return ts.with_parameters(plant, BOX)


@pytest.fixture(scope="module")
def design(family: TSModel) -> ts.RobustPDCDesign:
    d = ts.robust_pdc_synthesis(family, schedule=["z"], decay_rate=0.1, max_gain=40.0)
    assert d.status == "feasible", d.certificate.message
    return d


def _worst_derivative(P: np.ndarray, Ks: np.ndarray, n: int, seed: int,
                      zb: tuple[float, float] = (ZLO, 1.0)) -> float:
    """max over sampled (a, b, z) of λ_max(Aclᵀ P + P Acl) / (‖P‖ ‖Acl‖), the plant's matrices
    at z ∈ zb (by default `plant`'s) and the controller's memberships those of the same z."""
    rng = np.random.default_rng(seed)
    worst = -np.inf
    for _ in range(n):
        a = rng.uniform(*BOX["a"])
        b = rng.uniform(*BOX["b"])
        w1 = rng.random()  # membership of the upper bound of z
        g = np.array([1.0 - w1, w1])
        z = zb[0] + w1 * (zb[1] - zb[0])
        Acl = np.array([[0.0, 1.0], [a * z, -C_DAMP]]) + np.array([[0.0], [b]]) @ np.tensordot(
            g, Ks, 1)
        L = Acl.T @ P + P @ Acl
        worst = max(worst, np.linalg.eigvalsh(L)[-1] / (np.linalg.norm(P, 2)
                                                        * np.linalg.norm(Acl, 2)))
    return float(worst)


def test_family_vertices_are_the_corner_plants(family: TSModel) -> None:
    assert [p.name for p in family.premises] == ["z", "a", "b"]
    bits = ts.vertex_bits(3)
    for i, (kz, ka, kb) in enumerate(bits):
        m = plant(BOX["a"][ka], BOX["b"][kb])
        np.testing.assert_array_equal(family.A[i], m.A[kz])
        np.testing.assert_array_equal(family.B[i], m.B[kz])


def test_gain_layout(design: ts.RobustPDCDesign, family: TSModel) -> None:
    assert design.K_scheduled.shape == (2, 1, 2)
    assert design.K.shape == (8, 1, 2)
    assert design.schedule == ("z",) and design.unscheduled == ("a", "b")
    a_idx, _ = ts.lmi.problems.robust_pdc.schedule_indices(family, ["z"])
    np.testing.assert_array_equal(design.K, design.K_scheduled[a_idx])
    # 4 unscheduled vertices × Tanaka–Wang on 2 scheduled vertices (B_a equal per b: diagonal)
    assert design.certificate.conditions == "diagonal"


def test_certificate_by_sampled_parameters_and_memberships(design: ts.RobustPDCDesign) -> None:
    worst = _worst_derivative(design.P, design.K_scheduled, 400, seed=1)
    assert worst < 0, worst


def test_sampling_check_catches_a_nominal_design() -> None:
    # the check has teeth: PDC gains ‖K_i‖ ≤ 3 certified for the plant at (a, b) = (0.5, 1.5)
    # only fail in the box (at a = 2, b = 0.4 the loop needs b k1 > a: k1 > 5)
    nominal = ts.pdc_synthesis(plant(0.5, 1.5), max_gain=3.0)
    assert nominal.status == "feasible"
    assert _worst_derivative(nominal.P, nominal.K, 400, seed=1) > 0


def test_switching_simulations_of_sampled_plants(design: ts.RobustPDCDesign) -> None:
    """Nonlinear plant, (a, b) switching at random every 0.2 s, 20 runs at once (RK4); the
    law from the scheduled gains and z = sinc(x1); V = xᵀPx decreases, x stays valid, → 0."""
    P, Ks = design.P, design.K_scheduled
    rng = np.random.default_rng(3)
    dt, N = 0.005, 20
    x = rng.uniform(-1, 1, (N, 2)) * np.array([0.6, 1.0])
    V0 = np.einsum("ki,ij,kj->k", x, P, x)
    Vprev = V0

    def f(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        z = np.sinc(x[:, 0] / np.pi)
        w1 = (z - ZLO) / (1.0 - ZLO)
        K = (1.0 - w1)[:, None] * Ks[0, 0] + w1[:, None] * Ks[1, 0]
        u = np.sum(K * x, axis=1)
        return np.stack([x[:, 1], a * np.sin(x[:, 0]) - C_DAMP * x[:, 1] + b * u], axis=1)

    for k in range(2000):
        if k % 40 == 0:
            a, b = rng.uniform(*BOX["a"], N), rng.uniform(*BOX["b"], N)
        k1 = f(x, a, b)
        k2 = f(x + dt / 2 * k1, a, b)
        k3 = f(x + dt / 2 * k2, a, b)
        k4 = f(x + dt * k3, a, b)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        V = np.einsum("ki,ij,kj->k", x, P, x)
        assert np.all(V <= Vprev * (1 + 1e-9)), (k, V, Vprev)
        assert np.all(np.abs(x[:, 0]) <= X1MAX)
        Vprev = V
    assert np.all(Vprev < 1e-3 * V0), Vprev / V0


def test_controller_ignores_the_unscheduled_premises(design: ts.RobustPDCDesign,
                                                     family: TSModel) -> None:
    ctrl = PDCController(family, design.K)
    x = np.array([0.7, -0.3])
    z = np.sinc(x[0] / np.pi)
    u = [ctrl(x, z=np.array([z, a, b]))[0] for a in BOX["a"] for b in BOX["b"]]
    np.testing.assert_allclose(u, u[0], rtol=1e-12)
    g = np.array([(1 - z) / (1 - ZLO), (z - ZLO) / (1 - ZLO)])
    np.testing.assert_allclose(u[0], np.tensordot(g, design.K_scheduled, 1) @ x, rtol=1e-12)


def test_sign_uncertain_input_is_infeasible() -> None:
    # b ∈ [−1, 1] contains b = 0, where the plant (a > 0) is uncontrollable and unstable: no
    # gain can work, and the unscheduled vertices must say so (a design on the b = +1 vertices
    # alone would be feasible)
    fam = ts.with_parameters(plant, {"a": (0.5, 2.0), "b": (-1.0, 1.0)})
    assert ts.robust_pdc_synthesis(fam, schedule=["z"]).status == "infeasible"
    half = ts.with_parameters(plant, {"a": (0.5, 2.0), "b": (0.5, 1.0)})
    assert ts.robust_pdc_synthesis(half, schedule=["z"]).status == "feasible"


def test_schedule_all_is_pdc_and_schedule_none_one_gain(family: TSModel) -> None:
    full = ts.robust_pdc_synthesis(family, schedule=["z", "a", "b"])
    assert full.status == "feasible" and full.K_scheduled.shape == (8, 1, 2)
    np.testing.assert_array_equal(full.K, full.K_scheduled)
    one = ts.robust_pdc_synthesis(family, schedule=[])
    assert one.status == "feasible" and one.K_scheduled.shape == (1, 1, 2)
    assert _worst_derivative(one.P, np.repeat(one.K_scheduled, 2, 0), 200, seed=2) < 0


def test_cross_terms_when_b_depends_on_the_scheduled_premise() -> None:
    # B depends on z: the scheduled pairs (a, c) with a ≠ c enter (Tanaka–Wang pairs per b)
    fam = ts.with_parameters(p2, {"a": (0.5, 2.0)})
    d = ts.robust_pdc_synthesis(fam, schedule=["z"])
    assert d.status == "feasible" and d.certificate.conditions == "tanaka-wang"
    assert sum("(0,1)+(1,0)" in lmi.name for lmi in d.certificate.lmis) == 2  # one per b
    rng = np.random.default_rng(5)
    for _ in range(200):
        a, w1 = rng.uniform(0.5, 2.0), rng.random()
        g = np.array([1 - w1, w1])
        m = p2(a)
        Acl = np.tensordot(g, m.A, 1) + np.tensordot(g, m.B, 1) @ np.tensordot(
            g, d.K_scheduled, 1)
        assert np.linalg.eigvalsh(Acl.T @ d.P + d.P @ Acl)[-1] < 0


def test_discrete_time() -> None:
    def pd(k: float) -> TSModel:
        A = [[[1.0, 0.1], [0.1 * k * z, 0.98]] for z in (ZLO, 1.0)]
        return TSModel.from_vertices(A, [[0.0], [0.1]], dt=0.1,
                                     premises=[Premise("z", (ZLO, 1.0))])

    fam = ts.with_parameters(pd, {"k": (0.5, 3.0)})
    d = ts.robust_pdc_synthesis(fam, schedule=["z"], region=ts.Disk(0, 0.99))
    assert d.status == "feasible"
    rng = np.random.default_rng(7)
    for _ in range(200):
        k, w1 = rng.uniform(0.5, 3.0), rng.random()
        g = np.array([1 - w1, w1])
        m = pd(k)
        Acl = np.tensordot(g, m.A, 1) + np.tensordot(g, m.B, 1) @ np.tensordot(
            g, d.K_scheduled, 1)
        assert np.linalg.eigvalsh(Acl.T @ d.P @ Acl - d.P)[-1] < 0


def test_input_units_do_not_change_the_verdict(family: TSModel) -> None:
    ref = ts.robust_pdc_synthesis(family, schedule=["z"], decay_rate=0.1)
    for s in (1e-8, 1e8):
        scaled = family.replace(B=family.B * s)
        d = ts.robust_pdc_synthesis(scaled, schedule=["z"], decay_rate=0.1)
        assert d.status == ref.status == "feasible"
        assert _worst_derivative(d.P, d.K_scheduled * s, 200, seed=4) < 0


def test_bad_inputs(family: TSModel) -> None:
    with pytest.raises(InvalidInputError, match="premises"):
        ts.robust_pdc_synthesis(family, schedule=["x1"])
    with pytest.raises(InvalidInputError, match="sequence of premise names"):
        ts.robust_pdc_synthesis(family, schedule="z")
    with pytest.raises(InvalidInputError, match="twice"):
        ts.robust_pdc_synthesis(family, schedule=["z", "z"])
    with pytest.raises(InvalidInputError, match="slack"):
        ts.robust_pdc_synthesis(ts.with_parameters(p2, {"a": (0.5, 2.0)}), schedule=["z"],
                                relaxation="liu-zhang")
    bare = TSModel.from_vertices(family.A, family.B)
    with pytest.raises(InvalidInputError, match="premises"):
        ts.robust_pdc_synthesis(bare, schedule=[])


def test_with_parameters_refuses_a_nonaffine_factory() -> None:
    def inv_mass(m: float, k: float) -> TSModel:
        return TSModel.from_vertices([[[0.0, 1.0], [-k / m, 0.0]]], [[0.0], [1.0 / m]])

    with pytest.raises(InvalidInputError, match=r"multi-affine in the parameters \['m'\]"):
        ts.with_parameters(inv_mass, {"m": (1.0, 2.0), "k": (1.0, 3.0)})
    # σ = 1/m: affine (k σ is multi-affine)
    fam = ts.with_parameters(lambda s, k: inv_mass(1.0 / s, k), {"s": (0.5, 1.0),
                                                                 "k": (1.0, 3.0)})
    assert fam.n_vertices == 4


def test_with_parameters_bad_inputs() -> None:
    with pytest.raises(InvalidInputError, match="callable"):
        ts.with_parameters(plant(1.0, 1.0), BOX)
    with pytest.raises(InvalidInputError, match=r"lo < hi"):
        ts.with_parameters(plant, {"a": (2.0, 1.0), "b": (0.4, 1.5)})
    with pytest.raises(InvalidInputError, match="outside its box"):
        ts.with_parameters(plant, BOX, nominal={"a": 3.0})
    with pytest.raises(InvalidInputError, match="premise names"):
        ts.with_parameters(lambda z, b: plant(z, b), {"z": (0.5, 1.0), "b": (0.4, 1.5)})
    with pytest.raises(InvalidInputError, match="raised TypeError"):
        ts.with_parameters(plant, {"a": (0.5, 1.0), "c": (0.4, 1.5)})


def test_time_units_do_not_change_the_verdict(family: TSModel) -> None:
    # A, B → c A, c B with the decay rate c α is the same loop in other time units: the same
    # verdict, and gains that certify the unscaled plants
    for c in (1e-6, 1e6):
        scaled = family.replace(A=family.A * c, B=family.B * c)
        d = ts.robust_pdc_synthesis(scaled, schedule=["z"], decay_rate=0.1 * c)
        assert d.status == "feasible", (c, d.certificate.message)
        assert _worst_derivative(d.P, d.K_scheduled, 200, seed=6) < 0
    fam = ts.with_parameters(plant, {"a": (0.5, 2.0), "b": (-1.0, 1.0)})
    for c in (1e-6, 1e6):
        scaled = fam.replace(A=fam.A * c, B=fam.B * c)
        assert ts.robust_pdc_synthesis(scaled, schedule=["z"]).status == "infeasible"


def test_state_units_do_not_change_the_verdict(family: TSModel) -> None:
    # x̃ = T x: Ã = T A T⁻¹, B̃ = T B; the design's P̃, K̃ map back to P = Tᵀ P̃ T, K = K̃ T
    T = np.diag([1e-5, 1e5])
    Ti = np.linalg.inv(T)
    scaled = TSModel(T @ family.A @ Ti, T @ family.B, premises=family.premises)
    d = ts.robust_pdc_synthesis(scaled, schedule=["z"], decay_rate=0.1)
    assert d.status == "feasible", d.certificate.message
    assert _worst_derivative(T.T @ d.P @ T, d.K_scheduled @ T, 200, seed=8) < 0


def test_from_sympy_factory() -> None:
    # the same plant from its equations: from_sympy's premise (bounds proven by interval
    # arithmetic) and the parameters substituted; the same vertices as the hand-built family
    sp = pytest.importorskip("sympy")
    x1, x2, u, a, b = sp.symbols("x1 x2 u a b")
    rhs = [x2, a * sp.sin(x1) - sp.Rational(1, 5) * x2 + b * u]

    def factory(**th: float) -> TSModel:
        sub = {a: th["a"], b: th["b"]}
        return ts.from_sympy([e.subs(sub) for e in rhs], [x1, x2], [u],
                             {x1: (-X1MAX, X1MAX), x2: (-4.0, 4.0)})

    fam = ts.with_parameters(factory, BOX)
    assert [p.name for p in fam.premises] == ["sinc_x1", "a", "b"]
    lo, hi = fam.premises[0].bounds
    assert lo <= ZLO <= lo + 1e-3 * (hi - lo) and hi >= 1.0
    d = ts.robust_pdc_synthesis(fam, schedule=["sinc_x1"], decay_rate=0.1, max_gain=40.0)
    assert d.status == "feasible"
    assert _worst_derivative(d.P, d.K_scheduled, 200, seed=9, zb=(lo, hi)) < 0
