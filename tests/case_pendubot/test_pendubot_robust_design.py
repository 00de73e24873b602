"""The σ6-box design (`sigma_box_design`, issue 24 item 1, prototype): its certificate checked at
sampled σ6 and memberships on models discretized independently, and a Monte Carlo."""

from __future__ import annotations

import numpy as np
import pendubot
import pytest
from pendubot.certified import certified_lpv, validity_slab
from pendubot.robust import VARIED_PARAMETERS, monte_carlo

import tstoolbox


@pytest.fixture(scope="module")
def robust() -> pendubot.SigmaBoxDesign:
    d = pendubot.sigma_box_design()
    assert d.status == "feasible"
    return d


def _worst(P: np.ndarray, K: np.ndarray, radius: float, factors: np.ndarray) -> float:
    """max over σ6 = factor·nominal and heading-rate memberships of
    λ_max(P^{-1/2} (Aclᵀ P Acl − radius² P) P^{-1/2}), the ZOH model from tstoolbox.discretize."""
    cont = tstoolbox.sector_nonlinearity(certified_lpv())
    s6 = pendubot.sigmas()["sigma6"]
    L = np.linalg.cholesky(P)
    Li = np.linalg.inv(L)
    rng = np.random.default_rng(0)
    worst = -np.inf
    for f in factors:
        B = np.array(cont.B)
        B[:, 7, :] = f * s6
        md = tstoolbox.discretize(cont.replace(B=B), 0.01, method="zoh")
        for w1 in np.concatenate([[0.0, 1.0], rng.random(6)]):
            w = np.array([1.0 - w1, w1])
            Acl = np.tensordot(w, md.A, 1) + np.tensordot(w, md.B, 1) @ np.tensordot(w, K, 1)
            M = Li @ (Acl.T @ P @ Acl - radius**2 * P) @ Li.T
            worst = max(worst, float(np.linalg.eigvalsh(M)[-1]))
    return worst


def test_certificate_at_sampled_sigma6(robust: pendubot.SigmaBoxDesign) -> None:
    lo, hi = (v / pendubot.sigmas()["sigma6"] for v in robust.box["sigma6"])
    factors = np.concatenate([[lo, hi], np.random.default_rng(1).uniform(lo, hi, 6)])
    assert _worst(robust.P, robust.K, robust.radius, factors) < 0


def test_the_nominal_certificate_does_not_cover_the_box(
        certified: pendubot.CertifiedDesign) -> None:
    # the check has teeth: the nominal design's V is no certificate at σ6 = 0.15 × nominal
    assert _worst(certified.P, certified.K, certified.radius, np.array([1.0])) < 0
    assert _worst(certified.P, certified.K, certified.radius, np.array([0.15])) > 0


def test_monte_carlo(robust: pendubot.SigmaBoxDesign, certified: pendubot.CertifiedDesign) -> None:
    # 100 robots (±15 % on all ten parameters, beyond the certified box), seed 5: the nominal
    # certified design loses some (measured 98/100), the robust one none
    rob = monte_carlo(robust.controller, n=100, seed=5)
    nom = monte_carlo(certified.controller, n=100, seed=5)
    assert rob.success.all(), rob
    assert not nom.success.all(), nom


def test_bad_ranges() -> None:
    with pytest.raises(tstoolbox.InvalidInputError, match="sigma6_range"):
        pendubot.sigma_box_design(sigma6_range=(1.2, 0.5))
    with pytest.raises(tstoolbox.SolverError, match="infeasible"):
        pendubot.sigma_box_design(sigma6_range=(0.3, 2.0))


def test_states_its_validity_region(robust: pendubot.SigmaBoxDesign) -> None:
    # the family records the slab |ζ| ≤ Ω (tests/case_pendubot/test_pendubot_validity.py)
    res = robust.design
    np.testing.assert_array_equal(res.model.validity.H, validity_slab().H)
    assert robust.model.validity is not None and robust.family.validity is not None
    assert not any("validity region is not known" in w for w in res.warnings), res.warnings
    assert "no validity region" not in res.summary() and "validity region" in res.summary()


def test_interval_premises_over_the_full_15_percent_box_are_farkas_infeasible() -> None:
    # Issue 24 item 1 asks for the σ's as unscheduled interval premises over the ±15 % box of
    # the ten parameters. Any such enclosure contains the σ3, σ6 values that corner robots
    # attain — σ3 ∈ [0.723, 1.359], σ6 ∈ [0.156, 2.57] × nominal — with the other σ's nominal,
    # and a certificate over the enclosure is one over this sub-box (exact ZOH vertices). The
    # sub-box has none at radius 0.998, not even without the input bound: a checked Farkas
    # certificate. So the full box is not certifiable this way at any radius <= 0.998.
    from pendubot.robust_design import _factory, attained_sigma_ranges

    s0 = pendubot.sigmas()
    att = attained_sigma_ranges(0.15)
    box = {}
    for k in ("sigma3", "sigma6"):
        lo, hi, c_lo, c_hi = att[k]
        for f, c in ((lo, c_lo), (hi, c_hi)):  # attained: the corner robot has that σ
            p0 = pendubot.Parameters()
            robot = p0.replace(**{n: getattr(p0, n) * ci
                                  for n, ci in zip(VARIED_PARAMETERS, c, strict=True)})
            assert pendubot.sigmas(robot)[k] == pytest.approx(f * s0[k], rel=1e-12)
        box[k] = tuple(sorted((lo * s0[k], hi * s0[k])))
    assert box["sigma6"][0] < 0.16 * s0["sigma6"] and box["sigma6"][1] > 2.5 * s0["sigma6"]
    make = _factory(tstoolbox.sector_nonlinearity(certified_lpv()).replace(
        validity=validity_slab()), 0.01)
    fam = tstoolbox.with_parameters(make, box)
    res = tstoolbox.robust_pdc_synthesis(fam, schedule=["heading_rate"],
                                         region=tstoolbox.Disk(0.0, 0.998))
    assert res.status == "infeasible", res.certificate.message
    assert "Farkas certificate" in res.certificate.message


def test_the_two_sigma6_extreme_robots_have_a_common_certificate() -> None:
    # ... while the two robots of the box with the extreme σ6 (0.156 and 2.57 × nominal, every
    # parameter at a corner) have one, certified on their exact ZOH models and re-checked here
    # at the vertex loops: the obstruction is the interval enclosure, which forgets that σ3,
    # σ6 and the others move together, not the physics.
    from pendubot.robust_design import attained_sigma_ranges, robot_pair_family

    p = pendubot.Parameters()
    _, _, c_lo, c_hi = attained_sigma_ranges(0.15)["sigma6"]
    robots = tuple(p.replace(**{n: getattr(p, n) * f for n, f in zip(VARIED_PARAMETERS, c, strict=True)})
                   for c in (c_lo, c_hi))
    fam = robot_pair_family(robots)
    res = tstoolbox.robust_pdc_synthesis(fam, schedule=["heading_rate"],
                                         region=tstoolbox.Disk(0.0, 0.998))
    assert res.status == "feasible", res.certificate.message
    X = np.asarray(res.certificate.X)
    K = np.asarray(res.K_scheduled)
    L = np.linalg.cholesky(X)
    for q in robots:  # each robot's own ZOH model, built again
        md = tstoolbox.discretize(tstoolbox.sector_nonlinearity(certified_lpv(q)), 0.01)
        for i in range(2):
            for j in range(2):  # Tanaka–Wang: G_ii and (G_ij + G_ji)/2
                G = 0.5 * (md.A[i] + md.B[i] @ K[j] + md.A[j] + md.B[j] @ K[i])
                assert np.linalg.norm(np.linalg.solve(L, G @ L), 2) < 0.998


def _robot(factors: np.ndarray) -> pendubot.Parameters:
    p = pendubot.Parameters()
    return p.replace(**{k: getattr(p, k) * f for k, f in zip(VARIED_PARAMETERS, factors, strict=True)})


def test_box_design_holds_at_corners_and_random_robots(box: object) -> None:
    # independent of the certificate code: each robot's own ZOH (scipy expm) and the
    # Tanaka–Wang conditions with the design's X and gains, at 32 random corners of the
    # ±15 % box (all 1024 in benchmarks/pendubot_box.py) and 8 random robots, seed 3
    from pendubot.robust_design import robot_condition

    assert box.status == "feasible" and box.radius <= 0.998
    rng = np.random.default_rng(3)
    corners = np.where(rng.random((32, 10)) < 0.5, 0.85, 1.15)
    inner = rng.uniform(0.85, 1.15, (8, 10))
    worst = max(robot_condition(box, _robot(f)) for f in np.vstack([corners, inner]))
    assert worst < box.radius, worst
    # the check has teeth: the certified design's own V and gains fail on some of them
    cert = pendubot.certified_design(radius=0.998)
    assert max(robot_condition(cert, _robot(f)) for f in corners[:16]) > 0.998


def test_box_design_robot_condition_matches_the_family(box: object) -> None:
    # robot_condition (scipy expm) agrees with the certificate's own model of the robots
    from pendubot.robust_design import robot_condition, robot_model

    f = box.factors[3]
    md = robot_model(_robot(f))
    np.testing.assert_allclose(md.A, box.family.A[[3, 32 + 3]], rtol=0, atol=1e-12)
    assert robot_condition(box, _robot(f)) < box.radius


def test_box_design_monte_carlo(box: object) -> None:
    # 100 robots, seed 5 (beyond.md: 1000 robots, seed 0)
    mc = monte_carlo(box.controller, n=100, seed=5)
    assert mc.success.all(), mc


def test_box_design_bad_robots() -> None:
    from pendubot.robust_design import box_design

    with pytest.raises(tstoolbox.InvalidInputError, match="robots"):
        box_design(robots=["+-+"])
    with pytest.raises(tstoolbox.InvalidInputError, match="spread"):
        box_design(spread=1.5)
