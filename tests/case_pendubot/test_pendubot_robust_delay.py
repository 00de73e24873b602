"""`pendubot.robust_design()` (issue 24 item 1): the ±15 % box robots with one sample of
computation delay. The certificate is re-checked without the toolbox's discretization or
certificate code: each robot's delayed vertex models rebuilt here (scipy expm + the delay
augmentation), the Tanaka–Wang conditions with the returned X and K at all 2¹⁰ corners of the
box and at random robots, switching simulations of V, the input bound on the x0 ellipsoid; and
the design on the nonlinear plant with (and without) the delay it was designed for."""

from __future__ import annotations

import importlib

import numpy as np
import pendubot
import pytest
from pendubot.certified import certified_lpv
from pendubot.robust import VARIED_PARAMETERS, monte_carlo
from pendubot.simulate import Realism, initial_state, run_plant, simulate_plant

import tstoolbox

# `import pendubot.robust_design` would give the function (the package re-exports it)
RD = importlib.import_module("pendubot.robust_design")


@pytest.fixture(scope="module")
def rd() -> object:
    """The design as `pendubot all` makes it: 27 robots, about 6 s CPU, once per module."""
    with pytest.warns(tstoolbox.FragileDesignWarning, match="nearly singular"):
        d = RD.robust_design()
    assert d.status == "feasible" and d.radius <= 0.998 and len(d.robots) == 27
    return d


def _robot(factors: np.ndarray) -> pendubot.Parameters:
    p = pendubot.Parameters()
    return p.replace(**{k: getattr(p, k) * f for k, f in zip(VARIED_PARAMETERS, factors, strict=True)})


def _delayed_vertices(q: pendubot.Parameters, d: object) -> tuple[np.ndarray, np.ndarray]:
    """Robot ``q``'s two vertex models (ζ_c = ∓Ω as the nominal controller measures it, i.e.
    ζ = ∓ρΩ with ρ = (r/w)_q / (r/w)_nominal) with one sample of input delay, built here:
    ZOH ``[Φ Γ; 0 0] = expm([[A, B], [0, 0]] Ts)`` of the robot's continuous model and the
    state ``ξ = (z, u_{k−1})``: ``ξ⁺ = [[Φ, Γ], [0, 0]] ξ + [0; I] u`` (Åström & Wittenmark
    §2.3, a delay of one whole sample)."""
    from scipy.linalg import expm

    p = pendubot.Parameters()
    rho = (q.r / q.w) / (p.r / p.w)
    Om, Ts = d.heading_rate_max, d.model.dt
    lpv = certified_lpv(q, lookahead=d.lookahead, heading_rate_max=rho * Om)
    A, B = [], []
    for zeta in (-rho * Om, rho * Om):
        Ac, Bc = lpv.evaluate(np.array([zeta]))
        E = expm(np.block([[Ac, Bc], [np.zeros((2, 10))]]) * Ts)
        A.append(np.block([[E[:8, :8], E[:8, 8:]], [np.zeros((2, 10))]]))
        B.append(np.vstack([np.zeros((8, 2)), np.eye(2)]))
    return np.array(A), np.array(B)


def _tanaka_wang(d: object, L: np.ndarray, A: np.ndarray, B: np.ndarray) -> float:
    """``max ‖L⁻¹ G L‖₂`` over ``G_ii`` and ``(G_ij + G_ji)/2``, ``G_ij = A_i + B_i K_j``,
    ``X = L Lᵀ``: below the radius, ``V = ξᵀX⁻¹ξ`` contracts by radius² per sample on this
    model for every heading-rate membership (``Gᵀ X⁻¹ G ≺ r² X⁻¹ ⇔ ‖L⁻¹ G L‖ < r``)."""
    worst = 0.0
    for i in range(2):
        for j in range(i, 2):
            G = 0.5 * (A[i] + B[i] @ d.K[j] + A[j] + B[j] @ d.K[i])
            worst = max(worst, float(np.linalg.norm(np.linalg.solve(L, G @ L), 2)))
    return worst


def test_family_vertices_are_the_delayed_robots_built_here(rd: object) -> None:
    n = len(rd.robots)
    half = rd.family.n_vertices // 2
    assert rd.factors.shape == (n, 10) and half >= n
    for c, f in enumerate(rd.factors):
        A, B = _delayed_vertices(_robot(f), rd)
        np.testing.assert_allclose(rd.family.A[[c, half + c]], A, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rd.family.B[[c, half + c]], B, rtol=0, atol=1e-12)
    # the padding repeats the first robot (no extra robot slipped in)
    np.testing.assert_array_equal(rd.family.A[n:half], np.repeat(rd.family.A[:1], half - n, axis=0))


def test_tanaka_wang_at_every_corner_and_random_robots(rd: object) -> None:
    """All 2¹⁰ corners of the ±15 % box and 200 random robots (seed 11): the conditions with the
    returned X and K hold on each robot's delayed model (measured: worst 0.997961 at the
    corners, 0.997839 at the random robots, radius 0.998). Sampled robots, not a proof for
    every robot of the box."""
    L = np.linalg.cholesky(rd.X)
    signs = (np.arange(1024)[:, None] >> np.arange(10)) & 1
    corners = np.where(signs == 1, 1 + rd.spread, 1 - rd.spread)
    inner = np.random.default_rng(11).uniform(1 - rd.spread, 1 + rd.spread, (200, 10))
    worst_c = max(_tanaka_wang(rd, L, *_delayed_vertices(_robot(f), rd)) for f in corners)
    worst_r = max(_tanaka_wang(rd, L, *_delayed_vertices(_robot(f), rd)) for f in inner)
    assert worst_c < rd.radius and worst_r < rd.radius, (worst_c, worst_r)
    # the package's check agrees with this one on a robot of the set
    assert RD.robot_condition(rd, rd.robots[5]) == pytest.approx(
        _tanaka_wang(rd, L, *_delayed_vertices(rd.robots[5], rd)), rel=1e-9)


def test_the_check_has_teeth(rd: object) -> None:
    # the box design's gains (no delay in its model) with the delay ignored by the controller:
    # the same check fails on the nominal delayed robot for the undelayed certified design
    cert = pendubot.certified_design(radius=0.998, lookahead=0.2)
    K = np.concatenate([cert.K, np.zeros((2, 2, 2))], axis=-1)
    fake = type("D", (), {"K": K})()
    A, B = _delayed_vertices(pendubot.Parameters(), rd)
    assert _tanaka_wang(fake, np.linalg.cholesky(rd.X), A, B) > 1.0


def test_v_contracts_under_switching_on_a_few_robots(rd: object) -> None:
    """V = ξᵀPξ along the delayed TS loop with random heading-rate memberships at every sample
    (100 states × 100 steps) on the nominal robot, two corners of the robot set and a random
    corner outside it: V(ξ⁺) ≤ radius² V(ξ) at every step."""
    rng = np.random.default_rng(4)
    rows = [rd.factors[0], rd.factors[1], rd.factors[4], np.where(rng.random(10) < 0.5, 0.85, 1.15)]
    worst = 0.0
    for f in rows:
        A, B = _delayed_vertices(_robot(f), rd)
        xi = rng.standard_normal((100, 10))
        for _ in range(100):
            h = rng.uniform(size=(100, 1))
            hh = np.concatenate([1 - h, h], axis=1)
            Acl = np.einsum("nj,jab->nab", hh, A) + np.einsum("nj,jab->nab", hh, B) @ np.einsum(
                "nj,jmk->nmk", hh, rd.K)
            nxt = np.einsum("nab,nb->na", Acl, xi)
            v0 = np.einsum("na,ab,nb->n", xi, rd.P, xi)
            v1 = np.einsum("na,ab,nb->n", nxt, rd.P, nxt)
            worst = max(worst, float((v1 / v0).max()))
            xi = nxt / np.sqrt(v1)[:, None]
    assert worst <= rd.radius**2, worst


def test_input_bound_on_the_x0_ellipsoid(rd: object) -> None:
    """x0 = {ξ : ξᵀ S⁻¹ ξ ≤ 1} lies in {ξᵀPξ ≤ 1} (S ⪯ X) and on that level set every vertex
    gain, hence every blend, gives ‖u‖₂ ≤ input_bound: ‖K_j X^{1/2}‖₂ ≤ μ."""
    L = np.linalg.cholesky(rd.X)
    Li = np.linalg.inv(L)
    assert np.linalg.eigvalsh(Li @ rd.x0 @ Li.T).max() <= 1.0 + 1e-9
    gains = [np.linalg.norm(rd.K[j] @ L, 2) for j in range(2)]
    assert max(gains) <= rd.input_bound * (1 + 1e-9), gains
    assert rd.input_bound == pendubot.ACTUATOR_LIMITS.alpha_max
    # the Figure 3 state with no previous command is in x0
    z3 = np.r_[0, 0, 0.15, 0.15, 0, 0, 0, 0, 0, 0]
    assert z3 @ np.linalg.solve(rd.x0, z3) < 1


def test_fields_and_method(rd: object) -> None:
    assert rd.K.shape == (2, 2, 10) and rd.P.shape == rd.X.shape == rd.x0.shape == (10, 10)
    assert rd.delay == 0.01 and rd.lookahead == 0.2 and rd.spread == 0.15
    assert rd.controller.heading_rate_max == rd.heading_rate_max == 1.0
    assert rd.model.n_states == 8 and rd.model.validity is not None
    assert rd.certificate is rd.design.certificate and rd.certificate.margin > 0
    assert "1 sample of input delay" in rd.method and "27 robots" in rd.method
    assert "\n" not in rd.method


def test_monte_carlo_with_the_plant_delay_and_without(rd: object) -> None:
    """40 random robots (±15 %, seed 5): all succeed with the one sample of plant delay the
    design assumes (1000 robots, seed 0: 100 %, beyond.md); without it the controller, which
    compensates a delay that is not there, loses them."""
    mc = monte_carlo(rd.controller, n=40, seed=5, delay=1)
    assert mc.success.all() and mc.delay == 1, mc
    assert "1-sample delay" in repr(mc)
    bare = monte_carlo(rd.controller, n=40, seed=5, T=2.0)
    assert bare.success.mean() < 0.5, bare


def test_bad_arguments() -> None:
    with pytest.raises(tstoolbox.InvalidInputError, match="robots"):
        RD.robust_design(robots=["+-+"])
    with pytest.raises(tstoolbox.InvalidInputError, match="lookahead"):
        RD.robust_design(lookahead=-0.2)
    with pytest.raises(tstoolbox.InvalidInputError, match="delay"):
        monte_carlo(pendubot.PDC(np.zeros((4, 2, 8)), pendubot.discrete_ts_model()), n=2, delay=-1)


# ---------------------------------------------------------------- the delay in the simulations
def _ramp_law(k: int, s: np.ndarray) -> np.ndarray:
    return np.full((s.shape[0], 2), float(k + 1))


def test_plant_delay_applies_the_command_k_samples_later() -> None:
    """Acceleration scheme, a law commanding α = k + 1 at sample k: with a delay of d samples the
    wheel speed at sample n is Ts Σ_{j<n} α_applied[j], α_applied[j] = j + 1 − d (0 for j < d);
    one delay per run in one simulation."""
    x0 = np.repeat(initial_state(0.0, 0.0, 0.0)[None], 3, axis=0)
    sim = run_plant(_ramp_law, x0, T=0.05, delay=np.array([0, 1, 2]))
    for d, st in enumerate(sim.states):
        applied = np.array([max(0.0, j + 1.0 - d) for j in range(5)])
        np.testing.assert_allclose(st[1:, 4], 0.01 * np.cumsum(applied), rtol=1e-9)


def test_plant_delay_is_realisms_delay_block() -> None:
    """The same Delay block as Realism.delay: equal to the realistic plant with every other part
    switched off, bit for bit; and both at once is refused."""
    c = pendubot.certified_design().controller
    kw = {"T": 0.3, "noise_std": 10.0, "scheme": "velocity"}
    off = Realism(alpha_max=None, omega_max=None, angle_noise=(0.0, 0.0), rate_noise=0.0, delay=1)
    a = simulate_plant(c, initial_state(), delay=1, **kw)
    b = simulate_plant(c, initial_state(), realism=off, **kw)
    np.testing.assert_array_equal(a.states, b.states)
    assert not np.array_equal(a.states, simulate_plant(c, initial_state(), **kw).states)
    with pytest.raises(tstoolbox.InvalidInputError, match="Realism.delay"):
        simulate_plant(c, initial_state(), realism=off, delay=1, **kw)
    with pytest.raises(tstoolbox.InvalidInputError, match="delay"):
        simulate_plant(c, initial_state(), delay=0.5, **kw)
