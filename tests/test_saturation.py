"""Domains of attraction with saturating actuators (issue 22 item 4), checked by other means
than the certificate's LMIs: the dead-zone sector inequality and the decrease of V on sampled
states of the certified ellipsoid (numpy, from the returned K, G, T, P only), simulations of
the nonlinear plant with the saturated law from the ellipsoid's boundary (``ts.simulate`` with
its ``Saturation`` block), and an independent LMI (cvxpy) for the best ellipsoid the same gains
certify *without* saturation."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError

ZLO = float(np.sinc(1.2 / np.pi))          # sinc(x1) ∈ [sinc 1.2, 1] for |x1| ≤ 1.2
BOX = [(-1.2, 1.2), (-4.0, 4.0)]
UBAR = 4.0


def _sinc_x1(x: np.ndarray, e: object = None) -> np.ndarray:
    return np.sinc(x[..., 0] / np.pi)


def _premise() -> ts.Premise:
    return ts.Premise("z", (ZLO, 1.0), func=_sinc_x1)


def _pendulum(dt: float | None = None) -> ts.TSModel:
    """x1' = x2, x2' = 2 sin x1 − 0.2 x2 + u: exact on |x1| ≤ 1.2 (discrete: its Euler map)."""
    A = np.array([[[0.0, 1.0], [2.0 * z, -0.2]] for z in (ZLO, 1.0)])
    B = np.array([[0.0], [1.0]])
    if dt is None:
        return ts.TSModel.from_vertices(A, B, premises=[_premise()], validity=BOX)
    return ts.TSModel.from_vertices(np.eye(2) + dt * A, dt * B, dt=dt, premises=[_premise()],
                                    validity=BOX)


def _f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    return np.stack([x[..., 1], 2.0 * np.sin(x[..., 0]) - 0.2 * x[..., 1] + u[..., 0]], -1)


def _h(x: np.ndarray) -> np.ndarray:
    w1 = (np.sinc(x[..., 0] / np.pi) - ZLO) / (1.0 - ZLO)
    return np.stack([1.0 - w1, w1], -1)


def _in_ellipsoid(rng: np.random.Generator, P: np.ndarray, level: float, N: int,
                  boundary: bool = False) -> np.ndarray:
    L = np.linalg.cholesky(np.linalg.inv(P) * level)      # x = L y, ‖y‖ ≤ 1
    y = rng.normal(size=(N, P.shape[0]))
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    if not boundary:
        y *= rng.uniform(0.0, 1.0, (N, 1)) ** (1.0 / P.shape[0])
    return y @ L.T


def _check_sector_and_decrease(d: ts.SaturatingDomain, model: ts.TSModel, seed: int,
                               rho: float = 1.0) -> None:
    """On sampled x in the certified ellipsoid and random memberships: the set conditions, the
    sector inequality of the dead zone and the decrease of V — from K, G, T, P only."""
    rng = np.random.default_rng(seed)
    x = _in_ellipsoid(rng, d.P, d.level, 4000)
    assert model.validity.contains(x).all()
    h = rng.dirichlet(np.ones(model.n_vertices), size=len(x))
    h[:500] = _h(x[:500])                                 # and the plant's own memberships
    Kh, Gh = np.einsum("nj,jmk->nmk", h, d.K), np.einsum("nj,jmk->nmk", h, d.G)
    v = np.einsum("nmk,nk->nm", Kh, x)
    ubar = d.saturation
    assert np.all(np.abs(np.einsum("nmk,nk->nm", Kh - Gh, x)) <= ubar * (1 + 1e-7))
    psi = v - np.clip(v, -ubar, ubar)
    sector = np.einsum("nm,m,nm->n", psi, d.T, psi - np.einsum("nmk,nk->nm", Gh, x))
    scale = np.einsum("nm,m,nm->n", np.abs(psi), d.T, np.abs(psi) + np.abs(v))
    assert np.all(sector <= 1e-12 * scale + 1e-300)
    assert np.any(np.abs(v) > ubar), "no sample saturates: the check says nothing"
    u = np.clip(v, -ubar, ubar)
    Ah, Bh = np.einsum("nj,jab->nab", h, model.A), np.einsum("nj,jab->nab", h, model.B)
    nxt = np.einsum("nab,nb->na", Ah, x) + np.einsum("nab,nb->na", Bh, u)
    V = np.einsum("na,ab,nb->n", x, d.P, x)
    if model.is_discrete:
        assert np.all(np.einsum("na,ab,nb->n", nxt, d.P, nxt) < rho**2 * V)
    else:
        assert np.all(2 * np.einsum("na,ab,nb->n", x, d.P, nxt) < 0)


def test_synthesis_sector_condition_and_decrease_on_sampled_states() -> None:
    m = _pendulum()
    d = ts.domain_synthesis(m, saturation=UBAR, rtol=1e-2, m_bound=50.0)
    assert isinstance(d, ts.SaturatingDomain) and d.status == "feasible" and d.level >= 1 - 1e-6
    assert d.mode == "synthesis" and d.domain is d
    _check_sector_and_decrease(d, m, seed=1)


def test_analysis_of_given_gains_discrete_with_a_radius() -> None:
    m = _pendulum(dt=0.05)
    des = ts.pdc_synthesis(m, ts.Disk(0.0, 0.95), max_gain=20.0)
    d = ts.domain_of_attraction(des, model=m, saturation=UBAR, region=ts.Disk(0.0, 0.99),
                                rtol=1e-2)
    assert d.status == "feasible" and d.mode == "analysis"
    assert np.array_equal(d.K, des.K)
    _check_sector_and_decrease(d, m, seed=2, rho=0.99)


def test_simulations_from_the_boundary_converge_and_stay_in_the_validity_region() -> None:
    m = _pendulum()
    # the margin design's larger gains, which the actuator clips (what this test is about;
    # the default's gain phase saturates less: 5 of 16 runs)
    des = ts.pdc_synthesis(m, ts.HalfPlane(1.0), max_gain=20.0, objective="margin")
    d = ts.domain_of_attraction(des, model=m, saturation=UBAR, rtol=1e-2)
    x0 = _in_ellipsoid(np.random.default_rng(3), d.P, d.level * (1 - 1e-6), 16, boundary=True)
    run = ts.simulate(_f, ts.PDCController(m, d.K), x0, T=8.0, dt=0.01, saturation=UBAR,
                      validity=m.validity)
    assert run.saturated is not None and run.saturated.sum() >= 8    # the actuator saturates
    assert not run.left_validity.any() and not run.left_box.any()
    V = np.einsum("nka,ab,nkb->nk", run.x, d.P, run.x)
    assert np.all(V <= d.level * (1 + 1e-6))                        # invariant
    assert np.all(V[:, -1] < 1e-4 * V[:, 0])                        # and attracted to 0


def _best_unsaturated_scale(model: ts.TSModel, K: np.ndarray, R: np.ndarray) -> float:
    """Independent (cvxpy) optimum of s: X ⪰ s R, the ellipsoid in the box, |K_j x| ≤ ū on it
    (the actuator never saturates) and the PDC decrease of the unsaturated loop."""
    cp = pytest.importorskip("cvxpy")
    n = 2
    X, s = cp.Variable((n, n), symmetric=True), cp.Variable()
    cons = [X >> s * R]
    for k, (lo, hi) in enumerate(BOX):
        cons.append(X[k, k] <= min(-lo, hi) ** 2)
    for Kj in K:
        cons.append(cp.bmat([[X, X @ Kj.T], [Kj @ X, UBAR**2 * np.eye(1)]]) >> 0)
    G = [[model.A[i] + model.B[i] @ K[j] for j in range(2)] for i in range(2)]
    for i in range(2):
        for j in range(i, 2):
            F = G[i][j] @ X + (G[j][i] @ X if i != j else 0)
            cons.append(F + F.T << -1e-9 * np.eye(n))
    cp.Problem(cp.Maximize(s), cons).solve(solver="CLARABEL")
    return float(s.value)


def test_saturating_domain_is_larger_than_the_best_unsaturated_one_for_the_same_gains() -> None:
    m = _pendulum()
    # the margin design's larger gains, which the actuator clips (what this test is about;
    # the default's gain phase saturates less: 5 of 16 runs)
    des = ts.pdc_synthesis(m, ts.HalfPlane(1.0), max_gain=20.0, objective="margin")
    d = ts.domain_of_attraction(des, model=m, saturation=UBAR, rtol=1e-2)
    R = np.diag([1.2**2, 4.0**2])                     # the default shape of the box
    best = _best_unsaturated_scale(m, des.K, R)
    assert d.scale > 5.0 * best                       # measured: 0.299 vs 0.0096
    # and against the design's own V cut to the linear region |K_j x| ≤ ū (volume)
    doa = ts.domain_of_attraction(des, model=m)
    X = np.linalg.inv(doa.P)
    lin = min(doa.level, min(UBAR**2 / (Kj @ X @ Kj.T).item() for Kj in des.K))
    assert np.prod(d.semi_axes) > 5.0 * np.prod(np.sqrt(lin / np.linalg.eigvalsh(doa.P)))


def test_synthesis_domain_equals_the_input_bound_domain_for_one_input() -> None:
    """For a common quadratic V the largest ellipsoid is the same with and without saturation:
    a saturating certificate (K_j, G_j) gives the non-saturating gains K_j − G_j for the same
    ellipsoid (ψ = G(h)x in the decrease LMI) — module docstring of the saturation theorem."""
    m = _pendulum()
    sat = ts.domain_synthesis(m, saturation=UBAR, rtol=1e-2)
    ib = ts.domain_synthesis(m, input_bound=UBAR, rtol=1e-2)
    assert abs(sat.scale / ib.scale - 1) < 3e-2
    H = sat.K - sat.G                                 # |H_j x| ≤ ū on the saturating ellipsoid
    assert max((Hj @ sat.X @ Hj.T).item() for Hj in H) <= UBAR**2 * (1 + 1e-6)


def test_units_do_not_change_the_domain() -> None:
    m = _pendulum()
    base = ts.domain_synthesis(m, saturation=UBAR, rtol=1e-2).scale
    c, D, su = 1e4, np.diag([1e-3, 1e2]), 1e-6      # time, state and input units
    A2 = np.array([D @ (c * A) @ np.linalg.inv(D) for A in m.A])
    B2 = np.array([D @ (c * B) / su for B in m.B])
    box2 = [(D[k, k] * lo, D[k, k] * hi) for k, (lo, hi) in enumerate(BOX)]
    m2 = ts.TSModel.from_vertices(A2, B2, validity=box2)
    other = ts.domain_synthesis(m2, saturation=UBAR * su, rtol=1e-2)
    assert other.status == "feasible" and abs(other.scale / base - 1) < 3e-2


def test_refusals() -> None:
    m = _pendulum()
    des = ts.pdc_synthesis(m, ts.HalfPlane(1.0), max_gain=20.0)
    with pytest.raises(InvalidInputError, match=r"input_bound.*saturation.*not both"):
        ts.domain_synthesis(m, input_bound=4.0, saturation=4.0)
    # a design knows its model (issue 27); one without it (e.g. loaded from a file whose premise
    # functions could not be saved) is refused and told what to pass
    import dataclasses
    with pytest.raises(InvalidInputError, match="needs model="):
        ts.domain_of_attraction(dataclasses.replace(des, model=None), saturation=4.0, box=BOX)
    assert ts.domain_of_attraction(des, saturation=4.0, box=BOX).status == "feasible"
    with pytest.raises(InvalidInputError, match="saturation must be a positive"):
        ts.domain_synthesis(m, saturation=[4.0, 1.0])
    with pytest.raises(InvalidInputError, match="saturation must be a positive"):
        ts.domain_synthesis(m, saturation=-1.0)
    with pytest.raises(InvalidInputError, match="region must be HalfPlane"):
        ts.domain_synthesis(m, region=ts.ConicSector(0.5), saturation=4.0)
    with pytest.raises(InvalidInputError, match="apply only with saturation"):
        ts.domain_of_attraction(des, model=m, shape=np.eye(2))
    two_b = ts.TSModel.from_vertices(m.A, [[[0.0], [1.0]], [[0.0], [0.7]]], validity=BOX)
    with pytest.raises(InvalidInputError, match="liu-zhang"):
        ts.domain_synthesis(two_b, saturation=4.0, relaxation="liu-zhang")
    qs = ts.quadratic_stability(ts.TSModel.from_vertices([[[-1.0, 0.0], [0.0, -2.0]]],
                                                         [[0.0], [1.0]], validity=BOX))
    with pytest.raises(InvalidInputError, match="no gains K"):
        ts.domain_of_attraction(qs, model=ts.TSModel.from_vertices(
            [[[-1.0, 0.0], [0.0, -2.0]]], [[0.0], [1.0]], validity=BOX), saturation=1.0)


def test_the_unsaturated_domain_of_a_saturating_design() -> None:
    """Its P also certifies the unsaturated loop (the ψ = 0 block): domain_of_attraction takes
    it like a PDC design, and the level set reaches at least the certified ellipsoid."""
    m = _pendulum()
    d = ts.domain_synthesis(m, saturation=UBAR, rtol=1e-2, m_bound=50.0)
    doa = ts.domain_of_attraction(d, model=m)
    assert doa.level >= d.level * (1 - 1e-9)
    back = pickle.loads(pickle.dumps(d))
    assert repr(back) == repr(d) and np.array_equal(back.G, d.G)
