"""The built-in IPM certifies the saturating-domain LMIs of the pendubot (stop 34, "found, not
fixed": it answered "inaccurate" at every step where CVXOPT certified).

The problem: `pendubot.figure3_domain`'s LMIs on the slab |ζ| ≤ Ω alone (no angle box, so the
validity region is unbounded and the theorem adds its default bounds ``X ⪯ 10³ x_z R`` and
``‖M_j‖ ≤ m̄``), at ``s = 0`` (the step of the certified optimization that certifies its first
domain). The IPM's first answer stops at the absolute target margin, below the relative margin
the certificate requires on the two decrease LMIs (4·10⁻⁸ < 10⁻⁷); the re-solve maximizing the
relative margin weighted the strict LMIs by their scale over the largest scale of *all* LMIs —
the default ``‖M_j‖`` bound, ~10⁶ times the strict ones — so every strict weight sat on the
floor 10⁻⁶ and ``t ≤ t_cap = 1`` capped the margin at 10⁻⁶ absolute, far below the rule: the
re-solve could never certify. Weighted relative to the largest strict LMI it does.

The answer is checked without the certificate code: V = xᵀX⁻¹x contracts by ρ² over one step
of the saturated TS loop (``np.clip``) at seeded states of {V ≤ 1} with random memberships, and
{V ≤ 1} lies in the slab and in every sector set |(K_j − G_j)_k x| ≤ ū_k (max of g·x on the
ellipsoid is √(g X gᵀ)).
"""

from __future__ import annotations

import numpy as np
import pytest
from pendubot.certified import ACTUATOR_LIMITS, body_frame_model
from pendubot.domain import domain_shape
from pendubot.parameters import Parameters

from tstoolbox import Disk
from tstoolbox.lmi.blocks.bounds import shape_units
from tstoolbox.lmi.blocks.combine import combos_for
from tstoolbox.lmi.blocks.relaxations import get_relaxation
from tstoolbox.lmi.engine.options import SolveOptions
from tstoolbox.lmi.engine.pipeline import Solution, solve_problem
from tstoolbox.lmi.problems.saturation import SaturatingDomainProblem

RHO = 0.998


@pytest.fixture(scope="module")
def solved() -> tuple[Solution, object]:
    model = body_frame_model(Parameters(), Ts=0.01, lookahead=0.2, heading_rate_max=1.0)
    v, R = model.validity, domain_shape()
    assert v is not None and not v.bounded  # the slab: the default bounds are in the program
    ubar = np.full(model.n_inputs, ACTUATOR_LIMITS.alpha_max)
    combos, cond = combos_for(get_relaxation("tanaka-wang"), model.n_vertices, [model.B],
                              None, shape_model=model)
    x_z, s0, mb = shape_units(model, v, R)  # the front end's default bounds
    problem = SaturatingDomainProblem(model, v, ubar, R, combos, cond, Disk(0.0, RHO), RHO,
                                      mb, 1.0 / s0, x_z, None, 0.0, False)
    return solve_problem(problem, SolveOptions(solver="ipm")), model


def test_the_ipm_certifies_it(solved: tuple[Solution, object]) -> None:
    sol, _ = solved
    c = sol.certificate
    assert c.status == "feasible", c.summary()
    assert c.solver == "native/ipm"
    assert c.margin >= c.required_margin


def test_V_contracts_in_the_slab_and_the_sector_sets(solved: tuple[Solution, object]) -> None:
    sol, model = solved
    X = np.asarray(sol.values["X"])
    K, G = np.asarray(sol.outputs["K"]), np.asarray(sol.outputs["G"])
    P = np.linalg.inv(X)
    P = 0.5 * (P + P.T)
    ubar = ACTUATOR_LIMITS.alpha_max
    v = model.validity
    faces = [(h, b) for h, b in zip(v.H, v.b, strict=True)]
    faces += [((K[j] - G[j])[k], ubar) for j in range(2) for k in range(2)]
    for g, b in faces:  # {xᵀPx ≤ 1} ⊂ {|g x| ≤ b}
        assert np.sqrt(float(g @ X @ g)) <= b * (1 + 1e-9)
    rng = np.random.default_rng(0)
    lam, U = np.linalg.eigh(P)
    Z = rng.standard_normal((3000, 8)) / np.sqrt(lam) @ U.T
    Z /= np.sqrt(np.einsum("ni,ij,nj->n", Z, P, Z))[:, None]  # on the boundary V = 1 …
    Z[1500:] *= rng.uniform(0.0, 1.0, (1500, 1)) ** (1 / 8)  # … and inside
    w = rng.uniform(0.0, 1.0, len(Z))
    for h in (np.stack([1 - w, w], 1), np.tile([1.0, 0.0], (len(Z), 1)),
              np.tile([0.0, 1.0], (len(Z), 1))):
        u = np.clip(np.einsum("nj,jab,nb->na", h, K, Z), -ubar, ubar)
        Zn = np.einsum("nj,jab,nb->na", h, model.A, Z) + np.einsum("nj,jab,nb->na", h,
                                                                    model.B, u)
        ratio = np.einsum("ni,ij,nj->n", Zn, P, Zn) / np.einsum("ni,ij,nj->n", Z, P, Z)
        assert ratio.max() < RHO**2, ratio.max()
