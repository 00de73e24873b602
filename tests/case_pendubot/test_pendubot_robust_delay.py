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
def rd(robust_delay: object) -> object:
    """The design as `pendubot all` makes it: 27 robots, about 6 s CPU, once per session (the
    conftest's ``robust_delay``, shared with the firmware tests). (κ(X) ≈ 9e8 in ξ's units,
    ≈ 900 balanced; the checks below are what this module holds it by.)"""
    d = robust_delay
    assert d.status == "feasible" and d.radius <= 0.998 and len(d.robots) == 27  # type: ignore[attr-defined]
    return d


def _robot(factors: np.ndarray) -> pendubot.Parameters:
    p = pendubot.Parameters()
    return p.replace(**{k: getattr(p, k) * f for k, f in zip(VARIED_PARAMETERS, factors, strict=True)})


def _delayed_vertices(robots: list[pendubot.Parameters], d: object) -> tuple[np.ndarray, np.ndarray]:
    """Each robot's two vertex models (ζ_c = ∓Ω as the nominal controller measures it, i.e.
    ζ = ∓ρΩ with ρ = (r/w)_q / (r/w)_nominal) with one sample of input delay, built here:
    ZOH ``[Φ Γ; 0 0] = expm([[A, B], [0, 0]] Ts)`` of the robot's continuous model and the
    state ``ξ = (z, u_{k−1})``: ``ξ⁺ = [[Φ, Γ], [0, 0]] ξ + [0; I] u`` (Åström & Wittenmark
    §2.3, a delay of one whole sample). Shapes (n_robots, 2, 10, 10), (n_robots, 2, 10, 2)."""
    from scipy.linalg import expm

    p = pendubot.Parameters()
    Om, Ts = d.heading_rate_max, d.model.dt
    M = np.zeros((len(robots), 2, 10, 10))
    for c, q in enumerate(robots):
        rho = (q.r / q.w) / (p.r / p.w)
        lpv = certified_lpv(q, lookahead=d.lookahead, heading_rate_max=rho * Om)
        for i, zeta in enumerate((-rho * Om, rho * Om)):
            M[c, i, :8, :8], M[c, i, :8, 8:] = lpv.evaluate(np.array([zeta]))
    E = expm(M * Ts)  # one batched call
    A = np.zeros_like(M)
    A[..., :8, :] = E[..., :8, :]
    B = np.zeros((*M.shape[:2], 10, 2))
    B[..., 8:, :] = np.eye(2)
    return A, B


def _tanaka_wang(K: np.ndarray, L: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Per robot ``max ‖L⁻¹ G L‖₂`` over ``G_ii`` and ``(G_ij + G_ji)/2``, ``G_ij = A_i + B_i K_j``,
    ``X = L Lᵀ``: below the radius, ``V = ξᵀX⁻¹ξ`` contracts by radius² per sample on that
    model for every heading-rate membership (``Gᵀ X⁻¹ G ≺ r² X⁻¹ ⇔ ‖L⁻¹ G L‖ < r``)."""
    worst = np.zeros(A.shape[0])
    for i in range(2):
        for j in range(i, 2):
            G = 0.5 * (A[:, i] + B[:, i] @ K[j] + A[:, j] + B[:, j] @ K[i])
            worst = np.maximum(worst, np.linalg.norm(np.linalg.solve(L, G @ L), 2, axis=(-2, -1)))
    return worst


def test_family_vertices_are_the_delayed_robots_built_here(rd: object) -> None:
    n = len(rd.robots)
    half = rd.family.n_vertices // 2
    assert rd.factors.shape == (n, 10) and half >= n
    A, B = _delayed_vertices([_robot(f) for f in rd.factors], rd)
    for c in range(n):
        np.testing.assert_allclose(rd.family.A[[c, half + c]], A[c], rtol=0, atol=1e-9)
        np.testing.assert_allclose(rd.family.B[[c, half + c]], B[c], rtol=0, atol=1e-12)
    # the padding repeats the first robot (no extra robot slipped in)
    np.testing.assert_array_equal(rd.family.A[n:half], np.repeat(rd.family.A[:1], half - n, axis=0))


def test_tanaka_wang_at_every_corner_and_random_robots(rd: object) -> None:
    """All 2¹⁰ corners of the ±15 % box and 200 random robots (seed 11): the conditions with the
    returned X and K hold on each robot's delayed model (measured: all 1024 corners pass, worst
    0.997755; random robots worst 0.997664; radius 0.998). Sampled robots, not a proof for
    every robot of the box."""
    L = np.linalg.cholesky(rd.X)
    signs = (np.arange(1024)[:, None] >> np.arange(10)) & 1
    corners = np.where(signs == 1, 1 + rd.spread, 1 - rd.spread)
    inner = np.random.default_rng(11).uniform(1 - rd.spread, 1 + rd.spread, (200, 10))
    worst_c = _tanaka_wang(rd.K, L, *_delayed_vertices([_robot(f) for f in corners], rd))
    worst_r = _tanaka_wang(rd.K, L, *_delayed_vertices([_robot(f) for f in inner], rd))
    assert worst_c.max() < rd.radius and worst_r.max() < rd.radius, (worst_c.max(), worst_r.max())
    # the package's check agrees with this one on a robot of the set
    assert RD.robot_condition(rd, rd.robots[5]) == pytest.approx(
        _tanaka_wang(rd.K, L, *_delayed_vertices([rd.robots[5]], rd))[0], rel=1e-9)


def test_the_check_has_teeth(rd: object) -> None:
    # the same check fails without the gains on the previous command (the delay ignored) on the
    # nominal robot (measured 1.99), and on corners of a ±20 % box (920 of the 1024, up to 1.08)
    L = np.linalg.cholesky(rd.X)
    K0 = rd.K.copy()
    K0[..., 8:] = 0.0
    assert _tanaka_wang(K0, L, *_delayed_vertices([pendubot.Parameters()], rd))[0] > 1.0
    signs = (np.arange(64)[:, None] >> np.arange(10)) & 1
    wide = _tanaka_wang(rd.K, L, *_delayed_vertices([_robot(f) for f in np.where(signs, 1.2, 0.8)], rd))
    assert (wide > rd.radius).sum() > 32, wide


def test_v_contracts_under_switching_on_a_few_robots(rd: object) -> None:
    """V = ξᵀPξ along the delayed TS loop with random heading-rate memberships at every sample
    (100 states × 100 steps) on the nominal robot, two corners of the robot set and a random
    corner outside it: V(ξ⁺) ≤ radius² V(ξ) at every step."""
    rng = np.random.default_rng(4)
    rows = [rd.factors[0], rd.factors[1], rd.factors[4], np.where(rng.random(10) < 0.5, 0.85, 1.15)]
    worst = 0.0
    As, Bs = _delayed_vertices([_robot(f) for f in rows], rd)
    for A, B in zip(As, Bs, strict=True):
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
    """24 random robots (±15 %, seed 5): all succeed with the one sample of plant delay the
    design assumes (1000 robots, seed 0: 100 %, beyond.md); without it the controller, which
    compensates a delay that is not there, loses them (1000 robots: 0 %)."""
    mc = monte_carlo(rd.controller, n=24, seed=5, delay=1)
    assert mc.success.all() and mc.delay == 1, mc
    assert "1-sample delay" in repr(mc)
    bare = monte_carlo(rd.controller, n=24, seed=5, T=1.0)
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


def test_plant_delay_is_realisms_delay_block(certified: pendubot.CertifiedDesign) -> None:
    """The same Delay block as Realism.delay: equal to the realistic plant with every other part
    switched off, bit for bit; and both at once is refused."""
    c = certified.controller
    kw = {"T": 0.3, "noise_std": 10.0, "scheme": "velocity"}
    off = Realism(alpha_max=None, omega_max=None, angle_noise=(0.0, 0.0), rate_noise=0.0, delay=1)
    a = simulate_plant(c, initial_state(), delay=1, **kw)
    b = simulate_plant(c, initial_state(), realism=off, **kw)
    np.testing.assert_array_equal(a.states, b.states)
    assert not np.array_equal(a.states, simulate_plant(c, initial_state(), **kw).states)
    with pytest.raises(tstoolbox.InvalidInputError, match=r"Realism\.delay"):
        simulate_plant(c, initial_state(), realism=off, delay=1, **kw)
    with pytest.raises(tstoolbox.InvalidInputError, match="delay"):
        simulate_plant(c, initial_state(), delay=0.5, **kw)
