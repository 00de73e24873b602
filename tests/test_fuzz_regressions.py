"""Regression tests of defects found by fuzzing (issue 27, item 6; tests/fuzz/)."""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import InvalidInputError, SolveOptions


@pytest.mark.parametrize("margin", [1.0, 2.0, 1e3])
def test_a_relative_margin_of_one_or_more_is_refused(margin: float) -> None:
    # λ_max(F) ≤ −μ s with s ≥ ‖F‖ cannot hold for μ > 1 (and only trivially at μ = 1)
    with pytest.raises(InvalidInputError, match=r"margin must be a relative margin.*0 < margin < 1"
                       r".*received"):
        SolveOptions(margin=margin)
    A = np.array([[[-1.0, 0.0], [0.0, -2.0]]])
    with pytest.raises(InvalidInputError, match="0 < margin < 1"):
        ts.quadratic_stability(ts.TSModel.from_vertices(A, np.zeros((1, 2, 1))), margin=margin)
    assert SolveOptions(margin=0.5).margin == 0.5


def _diag_model(A: np.ndarray, B: np.ndarray, bounds: tuple[float, float]) -> ts.TSModel:
    return ts.TSModel(A, B, premises=[ts.Premise("z", bounds)])


_A_SADDLE = np.array([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]])


@pytest.mark.parametrize("scale", [1e-9, 1.0, 1e9])
def test_diagnose_stabilizability_does_not_depend_on_the_input_units(scale: float) -> None:
    from tstoolbox.symbolic import diagnose

    B = np.array([[[0.0], [1.0]], [[0.0], [2.0]]]) * scale
    d = diagnose(_diag_model(_A_SADDLE, B, (0.0, 1.0)))
    assert d.status == "feasible"
    assert all(v.stabilizable for v in d.vertices), d.message
    assert "unstabilizable" not in d.message
    # a really uncontrollable mode stays detected in any input units
    B_bad = np.array([[[0.0], [1.0]], [[0.0], [0.0]]]) * scale
    d = diagnose(_diag_model(_A_SADDLE, B_bad, (0.0, 1.0)))
    assert [v.stabilizable for v in d.vertices] == [True, False], d.message


def test_diagnose_blames_an_input_gain_that_crosses_zero() -> None:
    from tstoolbox.symbolic import diagnose

    B = np.array([[[0.0], [1.0]], [[0.0], [-1.0]]])  # b(z) = [0; -z] on z in [-1, 1]
    d = diagnose(_diag_model(_A_SADDLE, B, (-1.0, 1.0)))
    assert d.status != "feasible"
    assert d.culprits == ("z",)
    assert "crosses zero" in d.message and "no common sign" in d.message
    assert "z ≈ 0 " in d.message, d.message
    # the same sign over the range: nothing to blame on the input gain
    B_pos = np.array([[[0.0], [1.0]], [[0.0], [3.0]]])
    d = diagnose(_diag_model(_A_SADDLE, B_pos, (-1.0, 1.0)))
    assert "crosses zero" not in d.message


def _scaled_max_gain_case(seed: int) -> tuple[ts.TSModel, float]:
    """A random model in random state, input and time units (fuzz draw), with a max_gain."""
    rng = np.random.default_rng(seed)
    n, p, m = int(rng.integers(2, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    A, B = rng.normal(size=(2**p, n, n)), rng.normal(size=(2**p, n, m))
    if rng.random() < 0.5:
        B[1] = -B[0]
    f = 10 ** rng.uniform(-3, 3, size=n)
    su, st = 10 ** rng.uniform(-4, 4, size=m), 10 ** rng.uniform(-3, 3)
    A = st * (A * f[None, None, :] / f[None, :, None])
    B = st * (B / f[None, :, None] * su)
    model = ts.TSModel(A, B, premises=[ts.Premise(f"z{j}", (-1.0, 1.0)) for j in range(p)])
    return model, float(10 ** rng.uniform(-2, 6))


def _checked_verdict(design: ts.PDCDesign) -> None:
    assert design.status in ("feasible", "infeasible"), design.certificate.message
    if design.status == "infeasible":
        assert design.certificate.dual is not None and design.certificate.dual.passed


@pytest.mark.parametrize("seed", [50, 52, 67, 73])
def test_max_gain_on_badly_scaled_models_keeps_a_checked_verdict(seed: int) -> None:
    # before: I ⪯ X ⪯ x_bound I in the user's states cut every X of κ(X) > x_bound, the dual
    # leaned on that normalization and no Farkas proof was left ("inaccurate")
    model, max_gain = _scaled_max_gain_case(seed)
    assert ts.pdc_synthesis(model).status == "infeasible"
    _checked_verdict(ts.pdc_synthesis(model, max_gain=max_gain))


def test_a_diagonal_state_rescaling_with_max_gain_keeps_a_checked_verdict() -> None:
    rng = np.random.default_rng(24)
    n, p, m = int(rng.integers(2, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    assert (n, p, m) == (3, 1, 2)
    A, B = rng.normal(size=(2, 3, 3)), rng.normal(size=(2, 3, 2))
    model = ts.TSModel(A, B, premises=[ts.Premise("z", (-1.0, 1.0))])
    d0 = ts.pdc_synthesis(model, max_gain=44.19)
    assert d0.status == "feasible"
    for logf in ([-2.7, 2.24, -2.37], [-1.8, -2.3, 2.1], [2.2, -1.5, -1.3]):
        f = 10.0 ** np.array(logf)
        scaled = ts.TSModel(A * f[None, None, :] / f[None, :, None], B / f[None, :, None],
                            premises=model.premises)
        # the mapped gains K T stabilize (a check independent of this design) ...
        assert ts.verify_pdc(scaled, d0.K * f[None, None, :]).status == "feasible"
        # ... but break the gain bound in these units: a checked verdict either way
        _checked_verdict(ts.pdc_synthesis(scaled, max_gain=44.19))


@pytest.mark.parametrize("rhs", ["linear", "sin"])
def test_from_sympy_with_an_empty_premise_list_is_refused_by_name(rhs: str) -> None:
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    f = [x2, x2 + u] if rhs == "linear" else [x2, sp.sin(x1) + u]
    # before: a raw ValueError('need at least one array to stack') from numpy
    with pytest.raises(InvalidInputError, match=r"premises is empty.*premises='auto'"):
        ts.from_sympy(f, [x1, x2], [u], {x1: (-1, 1), x2: (-1, 1)}, premises=[])


def test_a_second_opinion_gets_the_retry_in_its_own_answers_scaling() -> None:
    # a feasible discrete design, states rescaled by 10^(3.4, 3.4, -3.1): in the data's scaling
    # every solver is "inaccurate"; the built-in IPM's answer gives no scaling to retry in, and
    # the second opinion (cvxopt) was a single attempt — now it gets the retry in the scaling of
    # its own answer, where it is feasible
    rng = np.random.default_rng(129)
    n, p, m = int(rng.integers(2, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    A, B = rng.normal(size=(2**p, n, n)), rng.normal(size=(2**p, n, m))
    assert (n, p, m) == (3, 1, 1) and rng.random() < 0.3  # discrete
    A = A / (1.2 * max(abs(np.linalg.eigvals(a)).max() for a in A))
    f = 10.0 ** np.array([3.40999645, 3.36369643, -3.09074504])
    model = ts.TSModel(A * f[None, None, :] / f[None, :, None], B / f[None, :, None], dt=0.1,
                       premises=[ts.Premise("z0", (-1.0, 1.0))])
    d = ts.pdc_synthesis(model)
    assert d.status == "feasible", d.certificate.message
    # independent: the blended closed loop decreases V = xᵀ X⁻¹ x at the vertex pairs
    Xi = np.linalg.inv(d.X)
    for i in range(2):
        for j in range(2):
            G = 0.5 * (_a_cl(model, d.K, i, j) + _a_cl(model, d.K, j, i))
            D = np.diag(1 / np.sqrt(np.diag(Xi)))
            assert np.linalg.eigvalsh(D @ (G.T @ Xi @ G - Xi) @ D).max() < 0


def _a_cl(model: ts.TSModel, K: np.ndarray, i: int, j: int) -> np.ndarray:
    return model.A[i] + model.B[i] @ K[j]


@pytest.mark.parametrize("schedule", [None, 1j, object(), 3])
def test_robust_pdc_schedule_that_is_not_a_sequence_is_refused_by_name(schedule: object) -> None:
    A = np.array([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [-2.0, -0.5]]])
    model = ts.TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[ts.Premise("z", (-1, 1))])
    # before: TypeError("'NoneType' object is not iterable")
    with pytest.raises(InvalidInputError, match="schedule must be a sequence of premise names"):
        ts.robust_pdc_synthesis(model, schedule)


@pytest.mark.parametrize("center", [1e308, -1e200, 1e20])
def test_min_disk_radius_refuses_a_centre_beyond_the_models_resolution(center: float) -> None:
    A = np.array([[[0.9, 0.1], [0.0, 0.8]], [[0.9, 0.0], [0.1, 0.7]]])
    model = ts.TSModel(A, np.array([[[0.0], [0.1]]] * 2), dt=0.1,
                       premises=[ts.Premise("z", (-1, 1))])
    K = np.array([[[-1.0, -1.0]], [[-1.0, -1.0]]])
    # before: a raw numpy LinAlgError ('SVD did not converge') at 1e308, a meaningless
    # "feasible" radius of |center| below
    with pytest.raises(InvalidInputError, match=r"center must lie within 1e\+12 times the "
                       r"model's scale.*received"):
        ts.min_disk_radius(model, K, center=center, max_solves=2)
    assert ts.min_disk_radius(model, K, center=0.5, max_solves=4).status == "feasible"


def test_a_bound_beyond_double_precision_products_is_refused_by_name() -> None:
    A = np.array([[[0.9, 0.1], [0.0, 0.8]], [[0.9, 0.0], [0.1, 0.7]]])
    model = ts.TSModel(A, np.array([[[0.0], [0.1]]] * 2), dt=0.1,
                       premises=[ts.Premise("z", (-1, 1))])
    # before: raw numpy LinAlgError ('Eigenvalues did not converge') from the IPM / the check
    with pytest.raises(InvalidInputError, match=r"gamma must be at most 1e\+100.*received 1e\+308"):
        ts.hinf_synthesis(model, Bw=np.ones((2, 1)), Cz=np.eye(2), gamma=1e308, max_solves=2)
    with pytest.raises(InvalidInputError, match=r"g_bound must be at most 1e\+100"):
        ts.nonquadratic_synthesis(model, g_bound=1e308)
    assert ts.nonquadratic_synthesis(model, g_bound=1e6).status == "feasible"


@pytest.mark.parametrize("seed", [0, 36, 47, 56])
def test_a_given_m_bound_is_imposed_on_the_users_m_in_any_state_scaling(seed: int) -> None:
    # before: with m_bound given (a checked, non-strict LMI) the bound was stated in the solved
    # states (‖S M̃_j‖ ≤ m̄ instead of ‖S M̃_j T‖ ≤ m̄): the final check in the original states
    # failed it by up to κ(T) and the verdict was "inaccurate" (27 of 60 such draws)
    rng = np.random.default_rng(seed)
    A, B = rng.normal(size=(2, 2, 2)), rng.normal(size=(2, 2, 2))
    su, tx = 10 ** rng.uniform(-3, 3, size=2), 10 ** rng.uniform(-3, 3, size=2)
    model = ts.TSModel(A * tx[None, None, :] / tx[None, :, None],
                       B / tx[None, :, None] * su[None, None, :],
                       premises=[ts.Premise("z", (-1.0, 1.0))])
    m_bound = float(10 ** rng.uniform(-1, 5))
    d = ts.pdc_synthesis(model, m_bound=m_bound)
    assert d.status == "feasible", d.certificate.message
    M = np.einsum("imn,nk->imk", d.K, d.X)  # the user's M_j = K_j X
    assert max(float(np.linalg.norm(Mj, 2)) for Mj in M) <= m_bound * (1 + 1e-9)


@pytest.mark.parametrize("seed", [1, 17])
def test_hinf_given_m_bound_is_imposed_on_the_users_m_in_any_state_scaling(seed: int) -> None:
    # the same defect as pdc_synthesis: ‖M_j‖ ≤ m_bound stated in the solved states
    rng = np.random.default_rng(seed)
    A, B = rng.normal(size=(2, 2, 2)), rng.normal(size=(2, 2, 1))
    tx = 10 ** rng.uniform(-2, 2, size=2)
    model = ts.TSModel(A * tx[None, None, :] / tx[None, :, None], B / tx[None, :, None],
                       premises=[ts.Premise("z", (-1.0, 1.0))])
    m_bound = float(10 ** rng.uniform(0, 4))
    d = ts.hinf_synthesis(model, Bw=np.ones((2, 1)) / tx[:, None], Cz=np.eye(2) * tx[None, :],
                          gamma=10.0, m_bound=m_bound)
    assert d.status == "feasible", d.certificate.message
    M = np.einsum("imn,nk->imk", d.K, d.X)
    assert max(float(np.linalg.norm(Mj, 2)) for Mj in M) <= m_bound * (1 + 1e-9)


@pytest.mark.parametrize(("bounds", "what"), [((-3e38, 3e38), "width 6e\\+38"),
                                              ((1e-40, 1e-39), "width 9")])
def test_a_header_refuses_a_sector_whose_width_leaves_float32(bounds: tuple[float, float],
                                                              what: str) -> None:
    # before: (-3e38, 3e38) gave C memberships of inf (hi - z overflows float), (1e-40, 1e-39)
    # a table entry 'inff' (1 / width beyond float) that does not compile
    A = np.array([[[-1.0, 0.5], [0.0, -2.0]], [[-1.0, 0.0], [0.3, -2.0]]])
    model = ts.TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[ts.Premise("z", bounds)])
    K = np.array([[[-1.0, -1.0]], [[-2.0, -1.0]]])
    with pytest.raises(InvalidInputError, match=rf"premise 'z': its sector .* has {what}.*"
                       r"rescale the premise"):
        ts.render_c_header(model, K)
    ok = ts.TSModel(A, model.B, premises=[ts.Premise("z", (-1e38, 1e38))])
    assert "pdc_control" in ts.render_c_header(ok, K)


@pytest.mark.parametrize("decade", [30, -30])
def test_the_fast_law_is_not_used_where_its_monomials_leave_float32(decade: int) -> None:
    from tstoolbox.codegen import fast_law_error_bound, monomial_gains

    # two premises of magnitude 10^±30: t_S = (z1 - c1)(z2 - c2) ~ 10^±60 is inf / 0 in
    # float; before, the header used the monomial form (stated bound 5.5e-6, error 83 %)
    s = 10.0**decade
    K = np.array([[[-1.0]], [[-2.0]], [[-1.5]], [[-3.0]]])
    assert fast_law_error_bound(monomial_gains(K, [(0.0, s), (-s, s)])) == np.inf
    assert fast_law_error_bound(monomial_gains(K, [(0.0, 1.0), (-1.0, 1.0)])) < 1e-5
    A = -np.ones((4, 1, 1))
    model = ts.TSModel(A, np.ones((4, 1, 1)), premises=[ts.Premise("z1", (0.0, s)),
                                                          ts.Premise("z2", (-s, s))])
    text = " ".join(ln.strip().lstrip("*").strip() for ln in ts.render_c_header(model, K)
                    .splitlines())
    assert "so pdc_control is the vertex form" in text


def test_an_input_delay_of_more_than_1000_samples_is_refused_by_name() -> None:
    A = np.array([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [-2.0, -0.5]]])
    model = ts.TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[ts.Premise("z", (-1, 1))])
    # before: a raw ValueError('Maximum allowed dimension exceeded') building 1e40 states
    with pytest.raises(InvalidInputError, match=r"input_delay = 1e\+39 is 1e\+40 samples of "
                       r"Ts = 0.1.*at most 1000 delay samples"):
        ts.discretize(model, 0.1, input_delay=1e39)
    assert ts.discretize(model, 0.1, input_delay=0.25).n_states == 2 + 3
