"""Verdicts do not depend on units (issue 9): the 1e±10 family on A, B, K and the time scale.

The symmetries of the PDC problems, continuous (c) and discrete (d):

* input units ``u = c ũ`` (c, d): ``B → B/c``, given gains ``K → c K``;
* time units (c): ``A, B → c A, c B`` with the region ``Re s < −α → Re s < −c α``;
* ``A`` alone (c): ``A → c A`` is time units by ``c`` followed by input units by ``1/c``
  (given gains ``K → c K``, region ``α → c α``).

Each variant must get the verdict of the unscaled problem with the default solver — feasible
ones inside the boundary, infeasible ones outside — and every "feasible" answer must pass an
independent numpy check of the blended closed loop (not the certificate code).
"""

from __future__ import annotations

import numpy as np
import pytest

from tstoolbox import Disk, HalfPlane, TSModel, pdc_synthesis, quadratic_stability, verify_pdc
from tstoolbox.lmi.engine.problem import StateData
from tstoolbox.lmi.engine.scaling import choose_unit_scaling

A_C = np.array([[[0.0, 1.0], [2.0, -1.0]], [[0.0, 1.0], [-1.0, -1.0]]])
B_C = np.array([[[0.0], [1.0]], [[0.0], [0.5]]])
A_D, B_D, DT = np.eye(2) + 0.1 * A_C, 0.1 * B_C, 0.1
FACTORS = (1e-10, 1e10)


def loop_ok(model: TSModel, K: np.ndarray, P: np.ndarray, alpha: float = 0.0,
            radius: float = 1.0, n_samples: int = 100) -> bool:
    """``V = xᵀPx`` certifies the region for A(h) = Σ h_i h_j (A_i + B_i K_j), sampled h."""
    r = model.n_vertices
    H = np.vstack([np.eye(r), np.random.default_rng(0).dirichlet(np.ones(r), size=n_samples)])
    G = model.A[:, None] + np.einsum("inm,jmk->ijnk", model.B, K)
    Acl = np.einsum("si,sj,ijnk->snk", H, H, G)
    P = 0.5 * (P + P.T)
    if np.linalg.eigvalsh(P)[0] <= 0:
        return False
    At = np.swapaxes(Acl, 1, 2)
    L = (At @ P @ Acl - radius**2 * P if model.is_discrete
         else At @ P + P @ Acl + 2.0 * alpha * P)
    return bool(np.all(np.linalg.eigvalsh(0.5 * (L + np.swapaxes(L, 1, 2)))[:, -1] < 0))


def _variants(discrete: bool, alpha: float):
    """(label, A factor, B factor, K factor, region) of the family for one region parameter."""
    out = [(f"B/{c:g}", 1.0, 1.0 / c, c, alpha) for c in FACTORS]
    if not discrete:
        out += [(f"time×{c:g}", c, c, 1.0, c * alpha) for c in FACTORS]
        out += [(f"A×{c:g}", c, 1.0, c, c * alpha) for c in FACTORS]
    return out


def _region(discrete: bool, p: float):
    return Disk(0.0, p) if discrete else HalfPlane(p)


# B_C with the second vertex's sign flipped: the blend B(h) vanishes at h = 2/3, where
# A(h) = [[0, 1], [0, −1]] has the eigenvalue 0, so no decay rate α > 0 is reachable (the
# continuous model with B_C itself reaches every decay rate: high gain, see below)
B_C_FLIP = B_C * np.array([1.0, -1.0])[:, None, None]

# region parameter inside (feasible) and outside (infeasible) the feasibility boundary
SYNTH = [(False, 0.5, "feasible", B_C), (False, 0.5, "infeasible", B_C_FLIP),
         (True, 0.9, "feasible", B_D), (True, 0.1, "infeasible", B_D)]


@pytest.mark.parametrize(("discrete", "p", "expected", "B"), SYNTH)
def test_synthesis_verdict_does_not_depend_on_units(discrete: bool, p: float,
                                                    expected: str, B: np.ndarray) -> None:
    A, dt = (A_D, DT) if discrete else (A_C, None)
    ref = pdc_synthesis(TSModel.from_vertices(A, B, dt=dt), _region(discrete, p))
    assert ref.status == expected, ref.certificate.summary()
    for label, fa, fb, fk, pp in _variants(discrete, p):
        model = TSModel.from_vertices(A * fa, B * fb, dt=dt)
        d = pdc_synthesis(model, _region(discrete, p if discrete else pp))
        assert d.status == expected, (label, d.certificate.summary())
        if expected == "feasible":
            assert loop_ok(model, d.K, d.P, *((0.0, p) if discrete else (pp,))), label
            if not discrete:  # unit-size reference data: the solver saw the same numbers
                np.testing.assert_allclose(d.K, fk * ref.K, rtol=1e-8, err_msg=label)


def test_a_high_gain_design_is_never_called_infeasible() -> None:
    """Decay rate 10⁴ for the continuous model: feasible, but only with gains ~10⁹ and an X
    spanning nine decades. Before the coordinate-free Farkas bound (docs/verdicts.md) the
    default solver called it "infeasible" with a "checked" certificate — the bound was taken
    at a reference point in the coordinates of one solve. Feasibility is shown here without
    the synthesis: gains from pole placement on the mean plant, K_j = K₀/β_j, certified by
    verify_pdc (any X it returns gives M_j = K_j X, scaled down to meet ‖M_j‖ ≤ m_bound)."""
    import scipy.signal

    model = TSModel.from_vertices(A_C, B_C)
    alpha = 1e4
    K0 = -scipy.signal.place_poles(A_C.mean(axis=0), np.array([[0.0], [1.0]]),
                                   [-4 * alpha, -4.8 * alpha]).gain_matrix
    K = np.stack([K0 / 1.0, K0 / 0.5])  # β = (1, 0.5): B_i = β_i [0; 1]
    c = verify_pdc(model, K, HalfPlane(alpha))
    assert c.status == "feasible", c.summary()
    assert loop_ok(model, K, c.P, alpha)
    d = pdc_synthesis(model, HalfPlane(alpha))
    assert d.status != "infeasible", d.certificate.summary()
    if d.status == "feasible":
        assert loop_ok(model, d.K, d.P, alpha)


VERIFY = [(False, 0.5, "feasible"), (False, 2.0, "infeasible"),
          (True, 0.95, "feasible"), (True, 0.5, "infeasible")]


@pytest.mark.parametrize(("discrete", "p", "expected"), VERIFY)
def test_verify_verdict_does_not_depend_on_units(discrete: bool, p: float, expected: str) -> None:
    A, B, dt = (A_D, B_D, DT) if discrete else (A_C, B_C, None)
    model = TSModel.from_vertices(A, B, dt=dt)
    K = pdc_synthesis(model, Disk(0.0, 0.9) if discrete else HalfPlane(0.5)).K
    assert verify_pdc(model, K, _region(discrete, p)).status == expected
    for label, fa, fb, fk, pp in _variants(discrete, p):
        scaled = TSModel.from_vertices(A * fa, B * fb, dt=dt)
        c = verify_pdc(scaled, K * fk, _region(discrete, p if discrete else pp))
        assert c.status == expected, (label, c.summary())
        if expected == "feasible":
            assert loop_ok(scaled, K * fk, c.P, *((0.0, p) if discrete else (pp,))), label


@pytest.mark.parametrize(("p", "expected"), [(0.5, "feasible"), (1.0, "infeasible")])
def test_open_loop_stability_verdict_does_not_depend_on_time_units(p: float,
                                                                   expected: str) -> None:
    K = pdc_synthesis(TSModel.from_vertices(A_C, B_C), HalfPlane(0.5)).K
    Acl = A_C + B_C @ K  # vertex closed loops A_i + B_i K_i
    assert quadratic_stability(TSModel.from_vertices(Acl, B_C), HalfPlane(p)).status == expected
    for c in FACTORS:
        cert = quadratic_stability(TSModel.from_vertices(Acl * c, B_C * c), HalfPlane(p * c))
        assert cert.status == expected, (c, cert.summary())
        if expected == "feasible":
            assert loop_ok(TSModel.from_vertices(Acl * c, B_C * c), np.zeros((2, 1, 2)),
                           cert.P, p * c)


def test_inputs_in_different_units() -> None:
    # two inputs, one in units 1e10 times too large, the other 1e10 times too small: the
    # input scaling is per input (S = diag(s)), and gains map back row by row
    rng = np.random.default_rng(7)
    A = rng.normal(size=(3, 3)) + 0.3 * rng.normal(size=(2, 3, 3))
    B = rng.normal(size=(3, 2)) + 0.3 * rng.normal(size=(2, 3, 2))
    u = np.array([1e10, 1e-10])
    ref = pdc_synthesis(TSModel.from_vertices(A, B), HalfPlane(0.2))
    model = TSModel.from_vertices(A, B * u)
    sc = choose_unit_scaling(StateData(model), inputs=True, time=True)
    assert sc is not None and sc.time == 1.0
    np.testing.assert_allclose(sc.inputs, 1.0 / u)
    d = pdc_synthesis(model, HalfPlane(0.2))
    assert ref.status == d.status == "feasible", d.certificate.summary()
    # the solve's input scaling is stated by the phase-one certificate (the default's gain
    # phase returns the certificate re-checked at its tightened k̄, described by that step)
    first = pdc_synthesis(model, HalfPlane(0.2), objective="margin")
    assert "inputs scaled" in first.certificate.description
    assert loop_ok(model, d.K, d.P, 0.2)
    np.testing.assert_allclose(d.K, ref.K / u[None, :, None], rtol=1e-8)
    c = verify_pdc(model, d.K, HalfPlane(0.2))
    assert c.status == "feasible" and loop_ok(model, d.K, c.P, 0.2)


def test_ordinary_data_are_solved_as_built() -> None:
    # data within DECADES of unit size get no input/time scaling (the solver sees what the
    # theorem module built), and scaling=None turns every reduction off
    assert choose_unit_scaling(StateData(TSModel.from_vertices(A_C, B_C)),
                               inputs=True, time=True) is None
    d = pdc_synthesis(TSModel.from_vertices(A_C * 1e-10, B_C * 1e-10))
    assert "time scaled by c = 1e+10" in d.certificate.description
    plain = pdc_synthesis(TSModel.from_vertices(A_C * 1e-10, B_C * 1e-10), scaling=None)
    assert "time scaled" not in plain.certificate.description
    assert plain.status != "infeasible"  # unscaled, the verdict may be "inaccurate", never wrong


def test_a_solver_crash_on_badly_scaled_data_is_an_inaccurate_verdict() -> None:
    # solved as stated (scaling=None), B × 1e10 made CVXOPT under picos raise a bare
    # ZeroDivisionError; that is a failed solve ("inaccurate", with advice), not a crash
    pytest.importorskip("picos")
    d = pdc_synthesis(TSModel.from_vertices(A_C, B_C * 1e10), HalfPlane(0.5), backend="picos",
                      solver="cvxopt", scaling=None)
    assert d.status == "inaccurate" and "Try solver=" in d.certificate.message
    # with the unit reductions the same problem is the unscaled one: feasible
    d = pdc_synthesis(TSModel.from_vertices(A_C, B_C * 1e10), HalfPlane(0.5), backend="picos",
                      solver="cvxopt")
    assert d.status == "feasible"
