"""The certified domain with saturating wheels contains the Figure 3 state (issue 24, item 4).

Every check here is independent of the certificate code: the vertices are rebuilt from the
quasi-LPV model by scipy's matrix exponential, the memberships are the sector formula, the
saturation is ``np.clip``, and V is evaluated on the discrete TS loop at seeded states of the
level set (interior and boundary), with the state's own memberships and with arbitrary ones.
"""

from __future__ import annotations

import numpy as np
import pendubot
import pytest
import scipy.linalg
from pendubot.certified import certified_lpv
from pendubot.domain import FIGURE3_STATE, simulate_figure3


@pytest.fixture(scope="module")
def dom() -> pendubot.Figure3Domain:
    return pendubot.figure3_domain()


@pytest.fixture(scope="module")
def vertices(dom: pendubot.Figure3Domain) -> tuple[np.ndarray, np.ndarray]:
    """ZOH of the LPV model at ζ = −Ω, +Ω, by the exponential of [[A, B], [0, 0]]."""
    lpv = certified_lpv(dom.params, lookahead=dom.lookahead, heading_rate_max=dom.heading_rate_max)
    As, Bs = [], []
    for z in (-dom.heading_rate_max, dom.heading_rate_max):
        A, B = lpv.evaluate(np.array([z]))
        n, m = B.shape
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:] = A, B
        E = scipy.linalg.expm(M * dom.Ts)
        As.append(E[:n, :n])
        Bs.append(E[:n, n:])
    return np.stack(As), np.stack(Bs)


def _level_set_samples(dom: pendubot.Figure3Domain, n: int, seed: int) -> np.ndarray:
    """Seeded states in {zᵀPz ≤ level}: n inside (uniform in volume), n on the boundary, the
    Figure 3 state's ray's boundary point and the Figure 3 state."""
    rng = np.random.default_rng(seed)
    lam, U = np.linalg.eigh(dom.P)
    g = rng.standard_normal((n, 8)) / np.sqrt(lam) @ U.T  # directions, P-whitened
    g = np.vstack([g, FIGURE3_STATE])
    edge = g * np.sqrt(dom.level / _V(dom.P, g))[:, None]  # on the boundary (P is ill-conditioned:
    # rescaled by its own V, not through P⁻¹)
    inside = edge[:n] * rng.uniform(0.0, 1.0, n)[:, None] ** (1 / 8)
    return np.vstack([inside, edge, FIGURE3_STATE])


def _step(dom: pendubot.Figure3Domain, vertices: tuple[np.ndarray, np.ndarray], Z: np.ndarray,
          h: np.ndarray) -> np.ndarray:
    """z⁺ = Σ h_i (A_i z + B_i sat(Σ h_j K_j z)) with memberships h (N, 2)."""
    Ad, Bd = vertices
    v = np.einsum("nj,jab,nb->na", h, dom.K, Z)
    u = np.clip(v, -dom.saturation, dom.saturation)
    return np.einsum("nj,jab,nb->na", h, Ad, Z) + np.einsum("nj,jab,nb->na", h, Bd, u)


def _memberships(dom: pendubot.Figure3Domain, Z: np.ndarray) -> np.ndarray:
    k = dom.params.r / dom.params.w
    zeta = k * (Z[:, 4] - Z[:, 5])
    w = (zeta + dom.heading_rate_max) / (2 * dom.heading_rate_max)  # vertex 2 is ζ = +Ω
    return np.stack([1.0 - w, w], axis=1)


def _V(P: np.ndarray, Z: np.ndarray) -> np.ndarray:
    return np.einsum("ni,ij,nj->n", Z, P, Z)


def test_the_certified_domain_contains_the_figure3_state(dom: pendubot.Figure3Domain) -> None:
    assert dom.status == "feasible" and dom.radius <= 0.998
    assert dom.result.certificate.status == "feasible"
    z3 = FIGURE3_STATE
    assert float(z3 @ dom.P @ z3) <= dom.level and dom.contains_figure3
    assert dom.figure3_ratio == pytest.approx(float(z3 @ dom.P @ z3) / dom.level)
    assert "inside the certified domain" in dom.summary()


def test_the_level_set_lies_in_the_slab_the_angle_box_and_the_sector_sets(
        dom: pendubot.Figure3Domain) -> None:
    # max of g·z on {zᵀPz ≤ c} is √(c gᵀP⁻¹g): recomputed from P, K and G alone
    X = np.linalg.inv(dom.P)
    k = dom.params.r / dom.params.w
    faces = [(np.array([0, 0, 0, 0, k, -k, 0, 0.0]), dom.heading_rate_max)]
    faces += [(np.eye(8)[i], dom.angle_limit) for i in (2, 3)]
    D = dom.K - np.asarray(dom.result.G)
    faces += [(D[j, i], dom.saturation) for j in range(2) for i in range(2)]
    for g, b in faces:
        assert np.sqrt(dom.level * float(g @ X @ g)) <= b * (1 + 1e-9)


def test_the_model_is_the_zoh_of_the_lpv_vertices(
        dom: pendubot.Figure3Domain, vertices: tuple[np.ndarray, np.ndarray]) -> None:
    Ad, Bd = vertices
    np.testing.assert_allclose(dom.model.A, Ad, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dom.model.B, Bd, rtol=0, atol=1e-12)


def test_V_decreases_at_the_rate_with_saturation_for_every_membership(
        dom: pendubot.Figure3Domain, vertices: tuple[np.ndarray, np.ndarray]) -> None:
    Z = _level_set_samples(dom, 4000, seed=0)
    assert np.all(_V(dom.P, Z) <= dom.level * (1 + 1e-12))
    rho2 = dom.radius**2
    rng = np.random.default_rng(1)
    w = rng.uniform(0.0, 1.0, len(Z))
    for h in (_memberships(dom, Z), np.stack([1 - w, w], 1), np.tile([1.0, 0.0], (len(Z), 1)),
              np.tile([0.0, 1.0], (len(Z), 1))):
        assert np.all((h >= 0) & (h <= 1))
        ratio = _V(dom.P, _step(dom, vertices, Z, h)) / _V(dom.P, Z)
        assert ratio.max() < rho2, ratio.max()


def test_V_decreases_at_the_rate_on_the_sampled_nonlinear_error_dynamics(
        dom: pendubot.Figure3Domain) -> None:
    """Over one sample of the body-frame error dynamics themselves, ζ = (r/w)(ε_R − ε_L)
    varying with the state (RK4, 20 steps; the TS model holds it), u = sat(Σ h_j K_j z_k)
    held: V still contracts by ρ² at the sampled states (a check, not the certificate)."""
    lpv = certified_lpv(dom.params, lookahead=dom.lookahead, heading_rate_max=dom.heading_rate_max)
    A0, B = lpv.evaluate(np.array([0.0]))
    A1 = lpv.evaluate(np.array([1.0]))[0] - A0  # the LPV model is affine in ζ
    k = dom.params.r / dom.params.w
    Z = _level_set_samples(dom, 2000, seed=2)
    u = np.clip(np.einsum("nj,jab,nb->na", _memberships(dom, Z), dom.K, Z),
                -dom.saturation, dom.saturation)

    def f(z: np.ndarray) -> np.ndarray:
        zeta = k * (z[:, 4] - z[:, 5])
        return z @ A0.T + zeta[:, None] * (z @ A1.T) + u @ B.T

    z, n = Z.copy(), 20
    hs = dom.Ts / n
    for _ in range(n):
        k1 = f(z)
        k2 = f(z + hs / 2 * k1)
        k3 = f(z + hs / 2 * k2)
        k4 = f(z + hs * k3)
        z = z + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert (_V(dom.P, z) / _V(dom.P, Z)).max() < dom.radius**2


def test_the_saturated_ts_loop_from_figure3_decays_at_the_rate_inside_the_region(
        dom: pendubot.Figure3Domain, vertices: tuple[np.ndarray, np.ndarray]) -> None:
    k = dom.params.r / dom.params.w
    z = FIGURE3_STATE[None, :].copy()
    v = [float(_V(dom.P, z)[0])]
    for _ in range(1500):  # 15 s
        assert abs(k * (z[0, 4] - z[0, 5])) <= dom.heading_rate_max
        assert np.abs(z[0, 2:4]).max() <= dom.angle_limit
        z = _step(dom, vertices, z, _memberships(dom, z))
        v.append(float(_V(dom.P, z)[0]))
    steps = np.array(v[1:]) / np.array(v[:-1])
    assert steps.max() < dom.radius**2


def test_its_gains_balance_the_nonlinear_plant_from_figure3(dom: pendubot.Figure3Domain) -> None:
    sim = simulate_figure3(dom, T=10.0)
    st = sim.states[0]
    assert np.abs(sim.u).max() <= dom.saturation
    assert np.abs(st[:, 2:4]).max() < dom.angle_limit
    assert np.hypot(*st[-1, :2]) < 0.02 and np.rad2deg(np.abs(st[-1, 2:4])).max() < 0.1


def test_bad_arguments_are_refused() -> None:
    from tstoolbox.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="radius"):
        pendubot.figure3_domain(radius=1.0)
    with pytest.raises(InvalidInputError, match="angle_limit"):
        pendubot.figure3_domain(angle_limit=-0.1)
    with pytest.raises(InvalidInputError, match="lookahead"):
        pendubot.figure3_domain(lookahead=0.0)
