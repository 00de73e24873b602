"""robust_pdlf_synthesis: the extended LMIs of de Oliveira, Bernussou & Geromel (1999).

The certificate is checked by other means than its own LMIs: spectral radii of sampled
convex combinations, the decrease of V_q along switching simulations in plain numpy, and a
pair of plants that no common quadratic Lyapunov function certifies (a checked Farkas bound of
robust_pdc_synthesis) but this theorem does.
"""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError

#: two discrete plants x⁺ = A_b x + B_b u (one gain, the uncertain premise p blends them): no
#: common quadratic certificate at radius 0.9 (checked Farkas), a parameter-dependent one here
A_HARD = np.array([[[0.63, 0.68], [0.06, -1.14]], [[-0.11, -0.62], [-1.14, 0.21]]])
B_HARD = np.array([[[-0.57], [-1.03]], [[-1.04], [0.27]]])
RHO = 0.9


def _hard(T: np.ndarray | None = None, s: float = 1.0) -> ts.TSModel:
    T = np.eye(2) if T is None else T
    Ti = np.linalg.inv(T)
    return ts.TSModel(Ti @ A_HARD @ T, Ti @ B_HARD * s, dt=1.0,
                      premises=[ts.Premise("p", (0.0, 1.0))],
                      validity=[(-1.0, 1.0), (-T[1, 1], T[1, 1])])  # linear: any box


def _random_family(seed: int) -> ts.TSModel:
    """Scheduled premise z (2 vertices) × uncertain p (2 vertices), 3 states, 1 input."""
    rng = np.random.default_rng(seed)
    A = 0.45 * rng.normal(size=(4, 3, 3))
    B = rng.normal(size=(4, 3, 1))
    return ts.TSModel(A, B, dt=0.1, premises=[ts.Premise("z", (-1.0, 1.0)),
                                              ts.Premise("p", (0.0, 1.0))],
                      validity=[(-1.0, 1.0)] * 3)  # (z, p: parameters, not states)


@pytest.fixture(scope="module")
def hard() -> tuple[ts.RobustPDCDesign, ts.RobustPDLFDesign]:
    m = _hard()
    return (ts.robust_pdc_synthesis(m, [], ts.Disk(0, RHO)),
            ts.robust_pdlf_synthesis(m, [], ts.Disk(0, RHO)))


def test_it_proves_what_no_common_quadratic_function_can(hard) -> None:
    common, pdlf = hard
    assert common.status == "infeasible"
    assert common.certificate.dual is not None and common.certificate.dual.passed
    assert pdlf.status == "feasible"
    K = pdlf.K_scheduled[0]
    # sampled convex combinations of the two plants: every frozen loop in the disk
    for lam in np.linspace(0.0, 1.0, 101):
        Acl = (1 - lam) * (A_HARD[0] + B_HARD[0] @ K) + lam * (A_HARD[1] + B_HARD[1] @ K)
        assert np.max(np.abs(np.linalg.eigvals(Acl))) < RHO
        # and V_q = xᵀ X(q)⁻¹ x contracts by ρ² (the LMI of the lemma, in numpy)
        P = pdlf.lyapunov_matrix([1 - lam, lam])
        assert np.linalg.eigvalsh(Acl.T @ P @ Acl - RHO**2 * P)[-1] < 0


def test_it_contains_the_common_quadratic_condition() -> None:
    """Wherever robust PDC certifies a disk, so does this theorem (X_b = G = X, L = M)."""
    seen = 0
    for seed in range(6):
        m = _random_family(seed)
        for rho in (0.95, 0.8):
            if ts.robust_pdc_synthesis(m, ["z"], ts.Disk(0, rho)).status == "feasible":
                seen += 1
                assert ts.robust_pdlf_synthesis(m, ["z"], ts.Disk(0, rho)).status == "feasible"
    assert seen >= 3


def _switching_check(d: ts.RobustPDLFDesign, m: ts.TSModel, rho: float, rng: np.random.Generator,
                     varying: bool) -> None:
    """Simulate x⁺ = A(q, g) x + B(q, g) K(g) x with random scheduled memberships at every step
    (and a random constant — or, ``varying``, time-varying — q) and check V_q decreases by ρ²."""
    A = m.A.reshape(2, 2, *m.A.shape[1:])  # [a, b]
    B = m.B.reshape(2, 2, *m.B.shape[1:])
    Ks = d.K_scheduled
    for _ in range(20):
        q = rng.dirichlet([0.5, 0.5])
        x = rng.normal(size=m.n_states)
        V = x @ d.lyapunov_matrix(q) @ x
        for _ in range(40):
            g = rng.dirichlet([0.3, 0.3])
            K = g[0] * Ks[0] + g[1] * Ks[1]
            Acl = sum(g[a] * q[b] * (A[a, b] + B[a, b] @ K) for a in range(2) for b in range(2))
            x = Acl @ x
            if varying:
                q = rng.dirichlet([0.5, 0.5]) if rng.random() < 0.5 else np.eye(2)[rng.integers(2)]
            Vn = x @ d.lyapunov_matrix(q) @ x
            assert Vn <= rho**2 * V * (1 + 1e-9)
            V = Vn


def test_random_families_checked_by_frozen_radii_and_switching_simulations() -> None:
    rng = np.random.default_rng(1)
    done = 0
    for seed in range(8):
        m = _random_family(seed)
        d = ts.robust_pdlf_synthesis(m, ["z"], ts.Disk(0, 0.95))
        if d.status != "feasible":
            continue
        done += 1
        assert d.K.shape == (4, 1, 3) and d.X.shape == (2, 3, 3)
        np.testing.assert_array_equal(d.K[[0, 1, 2, 3]], d.K_scheduled[[0, 0, 1, 1]])
        for _ in range(50):  # frozen loops: sampled memberships
            g, q = rng.dirichlet([1, 1]), rng.dirichlet([1, 1])
            K = g @ d.K_scheduled.reshape(2, -1)
            h = np.outer(g, q).reshape(-1)
            Acl = np.tensordot(h, m.A, axes=1) + np.tensordot(h, m.B, axes=1) @ K.reshape(1, 3)
            assert np.max(np.abs(np.linalg.eigvals(Acl))) < 0.95
        _switching_check(d, m, 0.95, rng, varying=False)
    assert done >= 3


def test_time_varying_parameters_need_and_get_the_poly_quadratic_conditions() -> None:
    rng = np.random.default_rng(2)
    for seed in range(8):
        m = _random_family(seed)
        d = ts.robust_pdlf_synthesis(m, ["z"], ts.Disk(0, 0.95), varying=True)
        if d.status == "feasible":
            assert d.varying and len(d.certificate.lmis) > len(
                ts.robust_pdlf_synthesis(m, ["z"], ts.Disk(0, 0.95)).certificate.lmis)
            _switching_check(d, m, 0.95, rng, varying=True)
            return
    pytest.fail("no random family was feasible with varying=True")


@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_the_verdicts_do_not_depend_on_state_and_input_units(scale: float) -> None:
    T = np.diag([1.0, scale])
    m = _hard(T, s=1.0 / scale)
    assert ts.robust_pdlf_synthesis(m, [], ts.Disk(0, RHO)).status == "feasible"
    assert ts.robust_pdlf_synthesis(m, [], ts.Disk(0, 0.5)).status == "infeasible"


def _units_family(k: float) -> ts.TSModel:
    """The docstring family (scheduled z × uncertain input gain b) with its second state in
    units 10^−k (x₂' = 10^k x₂)."""
    D = np.diag([1.0, 10.0**k])
    A = np.array([[[1.0, 0.1], [a, 1.0]] for a in (-0.1, -0.1, 0.3, 0.3)])
    B = np.array([[[0.0], [b]] for b in (0.05, 0.15, 0.05, 0.15)])
    return ts.TSModel(D @ A @ np.linalg.inv(D), D @ B, dt=0.1,
                      premises=[ts.Premise("z", (-1.0, 1.0)), ts.Premise("b", (0.05, 0.15))])


@pytest.mark.parametrize("k", [6.0, 10.0])
def test_the_default_bounds_of_an_x0_problem_do_not_depend_on_state_units(k: float) -> None:
    # x0 = e₁ has size 1 in every units of x₂, while X₂₂ ~ 10^(2k): the default bounds
    # X_b ⪯ x_bound·max(1, s_x)·I, ‖G‖, ‖L_c‖ stated in the user's states cut off every
    # solution (and the 10³-fold widened re-solve does not reach 10^(2k)); stated in the
    # equivariant solved states, as pdc_synthesis's are (blocks/bounds.solved_x_bound), they
    # are the same for every unit (issue 24: a delayed pendubot robot, λ_max(X) ~ 10⁶)
    d = ts.robust_pdlf_synthesis(_units_family(k), ["z"], ts.Disk(0, 0.99),
                                 x0=np.array([1.0, 0.0]), input_bound=50.0)
    assert d.status == "feasible", d.certificate.message
    ref = ts.robust_pdlf_synthesis(_units_family(-k), ["z"], ts.Disk(0, 0.99),
                                   x0=np.array([1.0, 0.0]), input_bound=50.0)
    assert ref.status == "feasible"
    # the same gains in the user's units: K' = K D⁻¹
    D, Dr = np.diag([1.0, 10.0**k]), np.diag([1.0, 10.0**-k])
    np.testing.assert_allclose(d.K_scheduled @ D, ref.K_scheduled @ Dr, rtol=1e-4)


def test_input_bound_holds_on_the_invariant_level_sets(hard) -> None:
    S = 0.1 * np.eye(2)
    d = ts.robust_pdlf_synthesis(_hard(), [], ts.Disk(0, RHO), x0=S, input_bound=50.0)
    assert d.status == "feasible"
    assert "‖u‖ ≤ input_bound" in d.where and "not kept inside the validity region" in d.where
    rng = np.random.default_rng(3)
    K = d.K_scheduled[0]
    for _ in range(200):  # x0 on the ellipsoid's boundary, q constant: ‖u_k‖ ≤ μ on the run
        q = rng.dirichlet([1, 1])
        v = rng.normal(size=2)
        x = np.linalg.cholesky(S) @ (v / np.linalg.norm(v))
        Acl = q[0] * (A_HARD[0] + B_HARD[0] @ K) + q[1] * (A_HARD[1] + B_HARD[1] @ K)
        for _ in range(30):
            assert np.linalg.norm(K @ x) <= 50.0 * (1 + 1e-9)
            x = Acl @ x


def test_refusals_name_the_argument() -> None:
    cont = ts.TSModel(A_HARD, B_HARD, premises=[ts.Premise("p", (0.0, 1.0))])
    with pytest.raises(InvalidInputError, match="discrete-time"):
        ts.robust_pdlf_synthesis(cont, [])
    with pytest.raises(InvalidInputError, match=r"schedule names premises \['nope'\] that the "
                                                r"model does not have; its premises are \['p'\]"):
        ts.robust_pdlf_synthesis(_hard(), ["nope"])
    with pytest.raises(InvalidInputError, match="schedule lists a premise twice"):
        ts.robust_pdlf_synthesis(_hard(), ["p", "p"])
    with pytest.raises(InvalidInputError, match="no unscheduled premise"):
        ts.robust_pdlf_synthesis(_hard(), ["p"])
    with pytest.raises(InvalidInputError, match="input_bound needs x0"):
        ts.robust_pdlf_synthesis(_hard(), [], input_bound=1.0)
    with pytest.raises(InvalidInputError, match="Disk"):
        ts.robust_pdlf_synthesis(_hard(), [], ts.HalfPlane(1.0))
    with pytest.raises(InvalidInputError, match="slack variables"):
        ts.robust_pdlf_synthesis(_random_family(0), ["z"], relaxation="liu-zhang")
    with pytest.raises(InvalidInputError, match="varying"):
        ts.robust_pdlf_synthesis(_hard(), [], varying=1)
