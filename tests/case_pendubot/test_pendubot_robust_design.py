"""The robust design over a box of σ6 (issue 24 item 1, prototype): its certificate checked at
sampled σ6 and memberships on models discretized independently, and a Monte Carlo."""

from __future__ import annotations

import numpy as np
import pendubot
import pytest
from pendubot.certified import certified_lpv
from pendubot.robust import monte_carlo

import tstoolbox


@pytest.fixture(scope="module")
def robust() -> pendubot.RobustDesign:
    d = pendubot.robust_design()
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


def test_certificate_at_sampled_sigma6(robust: pendubot.RobustDesign) -> None:
    lo, hi = (v / pendubot.sigmas()["sigma6"] for v in robust.box["sigma6"])
    factors = np.concatenate([[lo, hi], np.random.default_rng(1).uniform(lo, hi, 6)])
    assert _worst(robust.P, robust.K, robust.radius, factors) < 0


def test_the_nominal_certificate_does_not_cover_the_box(
        certified: pendubot.CertifiedDesign) -> None:
    # the check has teeth: the nominal design's V is no certificate at σ6 = 0.15 × nominal
    assert _worst(certified.P, certified.K, certified.radius, np.array([1.0])) < 0
    assert _worst(certified.P, certified.K, certified.radius, np.array([0.15])) > 0


def test_monte_carlo(robust: pendubot.RobustDesign, certified: pendubot.CertifiedDesign) -> None:
    # 100 robots (±15 % on all ten parameters, beyond the certified box), seed 5: the nominal
    # certified design loses some (measured 98/100), the robust one none
    rob = monte_carlo(robust.controller, n=100, seed=5)
    nom = monte_carlo(certified.controller, n=100, seed=5)
    assert rob.success.all(), rob
    assert not nom.success.all(), nom


def test_bad_ranges() -> None:
    with pytest.raises(tstoolbox.InvalidInputError, match="sigma6_range"):
        pendubot.robust_design(sigma6_range=(1.2, 0.5))
    with pytest.raises(tstoolbox.SolverError, match="infeasible"):
        pendubot.robust_design(sigma6_range=(0.3, 2.0))
