"""Validity regions and certified domains of attraction: touch the box, never leave it."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError

A2 = np.array([[[0.0, 1.0], [1.0, -0.3]], [[0.0, 1.0], [4.0, 0.2]]])
B2 = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])
BOX = [(-0.5, 0.8), (-2.0, 2.0)]


def _boundary(P, level, k=400):
    """Points on the ellipse xᵀPx = level (own parametrization)."""
    w, V = np.linalg.eigh(P)
    th = np.linspace(0, 2 * np.pi, k, endpoint=False)
    circ = np.stack([np.cos(th), np.sin(th)], 1)
    return (circ * np.sqrt(level / w)) @ V.T


def test_validity_region_basics() -> None:
    v = ts.ValidityRegion.box(BOX, names=["angle", "rate"])
    assert "angle" in repr(v) and v.bounded and v.H.shape == (4, 2)
    assert v.contains(np.array([0.79, -1.99])) and not v.contains(np.array([-0.51, 0.0]))
    half = ts.ValidityRegion.box([(-1.0, np.inf), (-1.0, 1.0)])
    assert not half.bounded and half.H.shape == (3, 2)
    with pytest.raises(InvalidInputError, match="lo < 0 < hi"):
        ts.ValidityRegion.box([(0.1, 1.0), (-1.0, 1.0)])
    with pytest.raises(InvalidInputError, match="b must be > 0"):
        ts.ValidityRegion([[1.0, 0.0]], [-1.0])
    with pytest.raises(InvalidInputError, match="validity must describe the 2 states"):
        ts.TSModel.from_vertices(A2, B2, validity=[(-1.0, 1.0)])
    m = ts.TSModel.from_vertices(A2, B2, validity=BOX)
    assert ts.discretize(m, 0.01).validity is m.validity  # kept by discretization


def test_domain_touches_the_box_and_never_leaves_it() -> None:
    model = ts.TSModel.from_vertices(A2, B2, validity=BOX)
    des = ts.pdc_synthesis(model, ts.HalfPlane(0.5), max_gain=30.0)
    doa = ts.domain_of_attraction(des, model=model)
    P, c = np.asarray(des.P), doa.level
    pts = _boundary(P, c)
    H, b = model.validity.H, model.validity.b
    slack = b[None] - pts @ H.T
    assert slack.min() >= -1e-9 * b.max()          # never leaves the box ...
    assert slack.min() <= 1e-3 * b.max()           # ... and touches it (on the sampled boundary)
    assert abs(doa.extent() @ np.abs(H[doa.face]) - b[doa.face]) <= 1e-9 * b.max()
    assert doa.contains(0.999 * pts).all() and not doa.contains(1.001 * pts).any()
    # switching simulation of the TS closed loop from the boundary: stays in the set and box
    K = np.asarray(des.K)
    rng = np.random.default_rng(4)
    hs = rng.dirichlet(np.ones(2) * 0.2, size=120).repeat(3, axis=0)
    Phi = sla.expm(np.stack([np.tensordot(h, A2, 1) + np.tensordot(h, B2, 1) @
                             np.tensordot(h, K, 1) for h in hs]) * 0.01)
    for x in pts[::20]:
        for k in range(len(hs)):
            x = Phi[k] @ x
            assert x @ P @ x <= c * (1 + 1e-9)
            assert np.all(H @ x <= b * (1 + 1e-9))
    assert "inside ValidityRegion" in doa.summary()


def test_unstable_certificate_is_refused() -> None:
    dt = 0.05
    model = ts.TSModel.from_vertices(np.stack([sla.expm(a * dt) for a in A2]), dt * B2, dt=dt)
    # synthesis now designs for Disk(0, 1.2) ∩ unit disk (issue 9); a certificate on the wide
    # disk comes from verifying the gains there
    wide = ts.verify_pdc(model, ts.pdc_synthesis(model).K, ts.Disk(0.0, 1.2))
    assert wide.status == "feasible"
    with pytest.raises(InvalidInputError, match="not inside the stability region"):
        ts.domain_of_attraction(wide, BOX)
    with pytest.raises(InvalidInputError, match="needs the validity region"):
        ts.domain_of_attraction(ts.pdc_synthesis(model))


def test_domain_synthesis_enlarges_the_domain_and_respects_the_input_bound() -> None:
    model = ts.TSModel.from_vertices(A2, B2, validity=BOX)
    plain = ts.domain_of_attraction(ts.pdc_synthesis(model, max_gain=30.0), model=model)
    mu = 15.0
    big = ts.domain_synthesis(model, input_bound=mu, rtol=1e-3)
    assert big.status == "feasible" and big.domain.level >= 1.0 * (1 - 1e-9)
    area = lambda d: np.prod(d.semi_axes)  # noqa: E731
    assert area(big.domain) > area(plain)
    # X ⪰ s R and the ellipsoid {xᵀPx <= 1} inside the box (independent numpy checks)
    X = np.asarray(big.X)
    R = np.diag([0.5**2, 2.0**2])
    assert np.linalg.eigvalsh(X - big.scale * R)[0] >= -1e-7 * np.abs(X).max()
    pts = _boundary(np.asarray(big.P), 1.0)
    assert np.all(pts @ model.validity.H.T <= model.validity.b * (1 + 1e-6))
    # ‖u‖ <= μ on the certified ellipsoid, for any membership
    K = np.asarray(big.K)
    for h in np.random.default_rng(0).dirichlet(np.ones(2), size=20):
        u = pts @ np.tensordot(h, K, 1)[0]
        assert np.abs(u).max() <= mu * (1 + 1e-6)


def test_x0_and_input_bound_respect_the_validity_region() -> None:
    """The issue's TORA symptom: with x0 and an input bound, the invariant ellipsoid reached far
    outside the region where the TS model holds. Now an x0 set outside the validity region is
    refused, the ellipsoid is kept inside it, and without a validity region a warning says the
    bound is unchecked against it."""
    model = ts.TSModel.from_vertices(A2, B2, validity=BOX)
    with pytest.raises(InvalidInputError, match="not inside the model's validity region"):
        ts.pdc_synthesis(model, x0=1.0, input_bound=50.0)  # the ball reaches |x1| = 1 > 0.8
    with pytest.raises(InvalidInputError, match="not inside"):
        ts.pdc_synthesis(model, x0=np.array([0.9, 0.0]), input_bound=50.0)
    des = ts.pdc_synthesis(model, x0=0.3, input_bound=50.0)
    assert des.status == "feasible"
    assert "kept inside the validity region" in des.certificate.description
    X = np.asarray(des.X)
    ext = np.sqrt(np.diag(X))  # largest |x_i| on {xᵀ X⁻¹ x <= 1}
    assert ext[0] <= 0.5 * (1 + 1e-6) and ext[1] <= 2.0 * (1 + 1e-6)
    pts = _boundary(np.linalg.inv(X), 1.0)
    assert np.all(pts @ model.validity.H.T <= model.validity.b * (1 + 1e-6))
    K = np.asarray(des.K)
    for h in np.random.default_rng(0).dirichlet(np.ones(2), size=10):
        assert np.abs(pts @ np.tensordot(h, K, 1)[0]).max() <= 50.0 * (1 + 1e-6)
    with pytest.warns(UserWarning, match="no validity region"):
        ts.pdc_synthesis(ts.TSModel.from_vertices(A2, B2), x0=0.3, input_bound=50.0)


def test_domain_problem_is_solved_in_scaled_states_by_congruence() -> None:
    """DomainProblem states X ⪰ sR, the faces and its bounds with role-carrying data: in scaled
    states (X = T X̃ T, M_j = M̃_j T) every LMI keeps its inertia and the face values are equal."""
    from tstoolbox.lmi.blocks.combine import combos_for
    from tstoolbox.lmi.blocks.relaxations import get_relaxation
    from tstoolbox.lmi.engine.program import LMIProgram
    from tstoolbox.lmi.problems.domain import DomainProblem

    model = ts.TSModel.from_vertices(A2, B2, validity=BOX)
    big = ts.domain_synthesis(model, input_bound=15.0, rtol=1e-2)
    assert big.status == "feasible"
    combos, cond = combos_for(get_relaxation("tanaka-wang"), 2, [model.B])
    R = np.diag([0.5**2, 2.0**2])
    prob = DomainProblem(model, model.validity, big.region, combos, cond, R, 15.0, 1e3,
                         0.5 * big.scale)
    assert prob.scalable
    t = np.array([4.0, 0.25])
    p0, p1 = LMIProgram(), LMIProgram()
    prob.build(p0, prob.data())
    prob.build(p1, prob.data().scaled(t))
    X, K = np.asarray(big.X), np.asarray(big.K)
    v0 = {"X": X, **{f"M{j}": K[j] @ X for j in range(2)}}
    v1 = {"X": X / np.outer(t, t), **{f"M{j}": K[j] @ X / t for j in range(2)}}
    y0, y1 = p0.vector(v0), p1.vector(v1)
    faces = 0
    for a, b in zip(p0.lmis, p1.lmis, strict=True):
        assert a.name == b.name
        ea, eb = np.linalg.eigvalsh(a.expr.value(y0)), np.linalg.eigvalsh(b.expr.value(y1))
        ta, tb = 1e-9 * np.abs(ea).max(), 1e-9 * np.abs(eb).max()
        assert (np.sum(ea > ta), np.sum(ea < -ta)) == (np.sum(eb > tb), np.sum(eb < -tb)), a.name
        if a.name.startswith("ellipsoid in face"):
            np.testing.assert_allclose(ea, eb, rtol=1e-10)
            faces += 1
    assert faces == 4
