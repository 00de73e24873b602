"""Issue 30, items 3 and 4: every stability claim lives inside the stability region of the
model's time domain (decided by ``model.dt``), domains of attraction only from the plant's own
Lyapunov matrix, and validity regions only where the premises stay in their bounds.

Each repro of the issue is a regression test (they fail on the code before the fix); the
property tests draw random regions (disks, strips, half-planes, sectors, intersections, both
time domains, time scales 1e±13) and random models, and check every "feasible" claim by
sampling: frozen eigenvalues inside the stability region, an observer error that decays in a
switching simulation, a domain's level set on which the premises stay in bounds and V decreases
along simulated trajectories of the plant.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError
from tstoolbox.model.regions import (
    ConicSector,
    Disk,
    HalfPlane,
    VerticalStrip,
    decay_rate_of,
    decay_region,
    stability_note,
    stabilizing_region,
)

A_OBS = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]


def _obs_model(dt=None):
    if dt is None:
        return ts.TSModel.from_vertices(A_OBS, [[0.0], [1.0]])
    return ts.discretize(ts.TSModel.from_vertices(A_OBS, [[0.0], [1.0]]), dt)


def _switching_error(model, L, C, P, alpha, rng, steps=400):
    """Simulate the observer error under random switching memberships; check
    ‖e(t)‖ ≤ √κ(P) e^{−αt} ‖e(0)‖ and V(e) non-increasing. Returns the final ‖e‖ ratio."""
    r = model.n_vertices
    w = np.linalg.eigvalsh(P)
    kappa = w[-1] / w[0]
    e = rng.normal(size=model.n_states)
    e0 = np.linalg.norm(e)
    # continuous: steps of 0.05 / ‖A‖ (any time unit)
    dt = model.dt if model.is_discrete else 0.05 / float(np.abs(model.A).max())
    for k in range(steps):
        h = rng.dirichlet(np.full(r, 0.3))
        G = sum(h[i] * h[j] * (model.A[i] - L[i] @ C[j]) for i in range(r) for j in range(r))
        v0 = e @ P @ e
        e = G @ e if model.is_discrete else sla.expm(G * dt) @ e
        assert e @ P @ e <= v0 * (1 + 1e-9)
        t = (k + 1) * dt
        assert np.linalg.norm(e) <= math.sqrt(kappa) * math.exp(-alpha * t) * e0 * (1 + 1e-6)
    return np.linalg.norm(e) / e0


# ------------------------------------------------------------------ item 3: the observer

def test_observer_region_outside_the_stability_region_is_intersected() -> None:
    """Issue 30 item 3: VerticalStrip(0.5, 2) (Re s > 0) was certified FEASIBLE with
    ‖e(t)‖ ≤ 2.06 e^(−0 t) ‖e(0)‖ — the error reached 99 by t = 5."""
    m = _obs_model()
    obs = ts.observer_synthesis(m, [[1.0, 0.0]], region=VerticalStrip(0.5, 2.0))
    assert obs.status != "feasible"
    assert obs.region == VerticalStrip(0.5, 2.0) & HalfPlane(0.0)
    assert "not inside the stability region" in obs.certificate.message
    # a strip that overlaps the left half-plane: feasible, and the error decays
    obs = ts.observer_synthesis(m, [[1.0, 0.0]], region=VerticalStrip(-6.0, 0.5))
    assert obs.status == "feasible"
    assert obs.region.within_stability_region(False)
    _switching_error(m, obs.L, obs.C, obs.P, obs.decay_rate, np.random.default_rng(3))


def test_observer_on_a_discrete_model_keeps_the_error_in_the_unit_disk() -> None:
    m = _obs_model(0.1)
    obs = ts.observer_synthesis(m, [[1.0, 0.0]], region=Disk(0.0, 1.5))
    assert obs.status == "feasible" and obs.region == Disk(0.0, 1.0)
    ratio = _switching_error(m, obs.L, obs.C, obs.P, obs.decay_rate, np.random.default_rng(5))
    assert ratio < 1.0


def test_observer_decay_rate_uses_the_shared_rule_with_its_deadbeat_guard() -> None:
    """Issue 21/30: the observer's copy of the decay-rate rule lacked the deadbeat guard."""
    m = _obs_model(0.1)
    with pytest.raises(InvalidInputError, match="deadbeat"):
        ts.observer_synthesis(m, [[1.0, 0.0]], decay_rate=1e6)
    obs = ts.observer_synthesis(m, [[1.0, 0.0]], decay_rate=2.0)
    assert obs.region == decay_region(2.0, 0.1)
    assert obs.decay_rate == pytest.approx(2.0, rel=1e-12)


def test_output_feedback_joint_region_is_intersected() -> None:
    m = ts.TSModel.from_vertices(A_OBS, [[[0.0], [1.0]], [[0.0], [0.8]]])
    d = ts.output_feedback_synthesis(m, [[1.0, 0.0]], joint_region=VerticalStrip(-50.0, 1.0))
    assert d.joint_region.within_stability_region(False)


# ------------------------------------------------------------------ analyses say what they prove

def _unstable_continuous(validity=((-1.0, 1.0), (-1.0, 1.0))):
    A = [[[0.1, 0.0], [0.0, -0.5]], [[0.1, 0.05], [0.0, -0.45]]]
    return ts.TSModel.from_vertices(A, np.zeros((2, 1)), validity=list(validity))


def test_quadratic_stability_outside_the_stability_region_says_so() -> None:
    m = _unstable_continuous()
    cert = ts.quadratic_stability(m, Disk(-0.3, 0.5))
    assert cert.status == "feasible"  # the eigenvalues (0.1, −0.5) are in the disk ...
    assert "proves no stability" in cert.message  # ... but that is no stability
    assert "proves no stability" not in ts.quadratic_stability(m, Disk(-3.0, 2.9)).message


def test_verify_pdc_on_a_growth_disk_says_so() -> None:
    dt = 0.1
    m = ts.discretize(ts.TSModel.from_vertices(A_OBS, [[0.0], [1.0]]), dt)
    K = ts.pdc_synthesis(m).K
    wide = ts.verify_pdc(m, K, Disk(0.0, 1.2))
    assert wide.status == "feasible" and "proves no stability" in wide.message
    assert "proves no stability" not in ts.verify_pdc(m, K).message


# ------------------------------------------------------------------ item 4: domains

def test_domain_time_domain_comes_from_dt_not_from_the_region() -> None:
    """Issue 30 item 4(a): on a continuous model with eigenvalue +0.1, Disk(−0.3, 0.5) was taken
    for a discrete stability region and its 'domain' promised convergence (x(30) = 10)."""
    m = _unstable_continuous()
    cert = ts.quadratic_stability(m, Disk(-0.3, 0.5))
    assert cert.status == "feasible"
    with pytest.raises(InvalidInputError, match="not inside the stability region"):
        ts.domain_of_attraction(cert, model=m)
    with pytest.raises(InvalidInputError, match="not inside the stability region"):
        ts.domain_of_attraction(cert, [(-1.0, 1.0), (-1.0, 1.0)])  # dt from the certificate
    # the state from inside the would-be level set diverges
    x = np.array([0.05, 0.0])
    assert np.linalg.norm(sla.expm(m.A[0] * 30.0) @ x) > 0.5


def test_domain_of_a_continuous_disk_inside_the_left_half_plane_is_accepted() -> None:
    """Issue 30 item 4(a), converse: Disk(−3, 2) lies in Re s < 0, a continuous design on it is
    a stability certificate (it was refused: the disk was read as discrete, |−3| + 2 > 1)."""
    A = np.array([[[0.0, 1.0], [1.0, -0.3]], [[0.0, 1.0], [4.0, 0.2]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])
    m = ts.TSModel.from_vertices(A, B, validity=[(-0.5, 0.8), (-2.0, 2.0)])
    des = ts.pdc_synthesis(m, Disk(-3.0, 2.0), max_gain=40.0)
    assert des.status == "feasible"
    doa = ts.domain_of_attraction(des, model=m)
    _check_domain_decreases(m, des.K, doa, np.random.default_rng(1))
    # a mismatched time domain is refused
    md = ts.discretize(m, 0.01)
    with pytest.raises(InvalidInputError, match="pass the model the design was made for"):
        ts.domain_of_attraction(des, model=md)


def test_domain_refuses_an_observer_design() -> None:
    """Issue 30 item 4(b): an ObserverDesign's P is the error's; the plant (u = 0) reached 28."""
    m = ts.TSModel.from_vertices(A_OBS, [[0.0], [1.0]], validity=[(-1.0, 1.0), (-2.0, 2.0)])
    obs = ts.observer_synthesis(m, [[1.0, 0.0]], decay_rate=1.0)
    assert obs.status == "feasible"
    with pytest.raises(InvalidInputError, match="estimation error"):
        ts.domain_of_attraction(obs, model=m)
    with pytest.raises(InvalidInputError, match="estimation error"):
        ts.domain_of_attraction(obs.certificate, model=m)
    m2 = ts.TSModel.from_vertices(A_OBS, [[[0.0], [1.0]], [[0.0], [0.8]]],
                                  validity=[(-1.0, 1.0), (-2.0, 2.0)])
    of = ts.output_feedback_synthesis(m2, [[1.0, 0.0]], controller={"decay_rate": 0.5},
                                      observer={"decay_rate": 2.0})
    assert of.status == "feasible"
    # issue 27 item 4: an OutputFeedbackDesign gets the domain of its joint loop in (x, e)
    # (its joint certificate's P, 4 × 4), never a level set of the controller's P alone (which
    # is for u = K x, not u = K x̂)
    joint = ts.domain_of_attraction(of, model=m2)
    assert joint.P.shape == (4, 4) and "joint loop" in joint.source
    np.testing.assert_array_equal(joint.P, of.certificate.P)


def _premise_model(x1_bound_deg: float, validity_deg: float):
    X = np.deg2rad(x1_bound_deg)
    z = ts.Premise("cos_x1", (math.cos(X), 1.0), func=lambda x, e: np.cos(x[..., 0]))
    A = np.array([[[0.0, 1.0], [9.8 * math.cos(X), -0.1]], [[0.0, 1.0], [9.8, -0.1]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.0]]])
    V = np.deg2rad(validity_deg)
    return ts.TSModel(A, B, premises=[z], validity=[(-V, V), (-3.0, 3.0)])


def test_validity_beyond_the_premise_bounds_is_refused() -> None:
    """Issue 30 item 4(c): premises bounded for |x1| ≤ 60°, validity |x1| ≤ 85°: a premise was
    out of bounds on 17.7 % of the certified level set, silently."""
    with pytest.raises(InvalidInputError, match="leaves the bounds of premise 'cos_x1'"):
        _premise_model(60.0, 85.0)
    m = _premise_model(60.0, 60.0)
    with pytest.raises(InvalidInputError, match="leaves the bounds"):
        m.replace(validity=[(-1.5, 1.5), (-3.0, 3.0)])
    # a box given to domain_of_attraction is checked against the model's premises too
    des = ts.pdc_synthesis(m, max_gain=50.0)
    with pytest.raises(InvalidInputError, match="leaves the bounds"):
        ts.domain_of_attraction(des, [(-1.5, 1.5), (-3.0, 3.0)], model=m)
    doa = ts.domain_of_attraction(des, model=m)
    _check_domain_decreases(m, des.K, doa, np.random.default_rng(2))


def test_affine_premise_is_checked_exactly_at_the_vertices() -> None:
    """A premise affine in the states takes its extremes at the polytope's vertices: a
    non-box validity region whose vertex (not its axes) leaves the bounds is refused."""
    z = ts.Premise("x1_plus_x2", (-1.0, 1.0), func=lambda x, e: x[..., 0] + x[..., 1])
    A = np.array([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [1.0, -1.0]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.0]]])
    H = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    ok = ts.ValidityRegion(H, [0.5, 0.5, 0.5, 0.5])
    ts.TSModel(A, B, premises=[z], validity=ok)  # |x1 + x2| ≤ 1 at the corners: exact fit
    bad = ts.ValidityRegion(np.vstack([H, [[1.0, 1.0]]]), [0.6, 0.6, 0.6, 0.6, 1.1])
    with pytest.raises(InvalidInputError, match="leaves the bounds"):
        ts.TSModel(A, B, premises=[z], validity=bad)


def test_symbolic_premises_are_proven_on_the_validity_region() -> None:
    sp = pytest.importorskip("sympy")
    x1, x2, u = sp.symbols("x1 x2 u")
    m = ts.from_sympy([x2, sp.sin(x1) + u], [x1, x2], [u],
                      box={x1: (-1.0, 1.0), x2: (-2.0, 2.0)})
    assert m.validity is not None
    m.replace(validity=[(-0.5, 0.5), (-1.0, 1.0)])  # inside the box the bounds were proven on
    with pytest.raises(InvalidInputError, match="premise"):
        m.replace(validity=[(-2.0, 2.0), (-2.0, 2.0)])


# ------------------------------------------------------------------ property tests

def _random_region(rng, discrete: bool, c: float):
    """A random region of the time domain, in time units ``c`` (continuous only)."""
    if discrete:
        parts = [Disk(rng.uniform(-0.8, 0.8), rng.uniform(0.2, 1.6)) for _ in range(2)]
        return parts[0] if rng.random() < 0.5 else parts[0] & parts[1]
    kind = rng.integers(5)
    if kind == 0:
        reg = Disk(c * rng.uniform(-3.0, 1.0), c * rng.uniform(0.5, 4.0))
    elif kind == 1:
        reg = HalfPlane(c * rng.uniform(-1.0, 1.0))
    elif kind == 2:
        lo = rng.uniform(-8.0, 0.0)
        reg = VerticalStrip(c * lo, c * (lo + rng.uniform(0.5, 8.0)))
    elif kind == 3:
        reg = ConicSector(rng.uniform(0.3, 1.4)) & HalfPlane(c * rng.uniform(-1.0, 0.5))
    else:
        reg = VerticalStrip(c * -10.0, c * rng.uniform(-1.0, 2.0)) & ConicSector(1.2)
    return reg


def _random_model(rng, discrete: bool, c: float):
    n, r = 2, 2
    A = rng.normal(size=(r, n, n))
    B = rng.normal(size=(r, n, 1))
    if discrete:
        A = 0.6 * A / np.abs(np.linalg.eigvals(A)).max()
        return ts.TSModel.from_vertices(A, B, dt=0.1)
    return ts.TSModel.from_vertices(c * A, c * B)


def _frozen(model, K, rng, k=60):
    r = model.n_vertices
    for h in rng.dirichlet(np.full(r, 0.4), size=k):
        G = np.tensordot(h, model.A, 1) + np.tensordot(h, model.B, 1) @ np.tensordot(h, K, 1)
        yield np.linalg.eigvals(G)


@pytest.mark.parametrize("seed", range(12))
def test_property_every_feasible_claim_is_inside_the_stability_region(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    discrete = bool(seed % 3 == 0)
    c = 1.0 if discrete else float(10.0 ** rng.choice([-13, 0, 13]))
    m = _random_model(rng, discrete, c)
    reg = _random_region(rng, discrete, c)
    # the shared rule itself: the design region is inside both the request and stability
    design_reg, note = stabilizing_region(reg, discrete)
    assert design_reg.within_stability_region(discrete)
    assert (note == "") == (stability_note(reg, discrete) == "")
    stab = Disk() if discrete else HalfPlane(0.0)
    try:
        des = ts.pdc_synthesis(m, reg)
    except InvalidInputError:  # a continuous disk reaching Re s >= 0: refused (closed loop)
        assert not discrete and not reg.within_stability_region(False)
        return
    if des.status == "feasible":
        for ev in _frozen(m, des.K, rng):
            # relative to the size of the eigenvalues (time units c)
            tol = 1e-9 * max(1.0, float(np.abs(ev).max()))
            assert stab.contains(ev, tol=tol if discrete else 1e-9 * c)
            assert reg.contains(ev, tol=tol if discrete else 1e-9 * c)
    obs = ts.observer_synthesis(m, np.ones((1, 2)), reg)
    assert obs.region.within_stability_region(discrete)
    if obs.status == "feasible":
        # the claimed rate: V' ≤ −2αV (continuous), V(e⁺) ≤ e^{−2α dt} V(e) at sampled points
        P, L, C, a = obs.P, obs.L, obs.C, obs.decay_rate
        for h in rng.dirichlet(np.full(2, 0.4), size=40):
            G = sum(h[i] * h[j] * (m.A[i] - L[i] @ C[j]) for i in range(2) for j in range(2))
            if discrete:
                Q = G.T @ P @ G - math.exp(-2 * a * m.dt) * P
            else:
                Q = G.T @ P + P @ G + 2 * a * P
            scale = np.abs(P).max() * max(1.0, float(np.linalg.norm(G, 2)))
            assert np.linalg.eigvalsh(Q)[-1] <= 1e-8 * scale
        _switching_error(m, L, C, P, a, rng, steps=150)


@pytest.mark.parametrize("seed", range(12))
def test_property_domain_only_from_a_decreasing_v(seed: int) -> None:
    """Random polytopic models, stable or not, on both time domains (continuous in time units
    1e±13), asked about a disk around their eigenvalues or a half-plane: a domain of attraction
    is granted exactly when the shared rule puts the region inside the stability region of the
    model's dt — then V decreases at every vertex and along switching trajectories."""
    rng = np.random.default_rng(200 + seed)
    discrete = bool(seed % 2)
    c = 1.0 if discrete else float(10.0 ** (-13, 0, 13)[seed // 2 % 3])
    A0 = rng.normal(size=(2, 2))
    A = np.stack([A0, A0 + 0.03 * rng.normal(size=(2, 2))])
    ev = np.linalg.eigvals(A).ravel()
    if discrete:
        A = rng.uniform(0.3, 1.15) * A / np.abs(ev).max()
    else:
        A = A - (ev.real.max() + rng.uniform(-1.0, 0.25)) * np.eye(2)
    ev = np.linalg.eigvals(A).ravel()
    box = [(-1.0, 1.0), (-1.0, 1.0)]
    if discrete:
        m = ts.TSModel.from_vertices(A, np.zeros((2, 2, 1)), dt=0.05, validity=box)
    else:
        m = ts.TSModel.from_vertices(c * A, np.zeros((2, 2, 1)), validity=box)
    ctr = float(ev.real.mean())
    rad = 1.15 * float(np.abs(ev - ctr).max()) + 0.02 * float(np.abs(ev).max())
    reg = (Disk(ctr, rad) if discrete else Disk(c * ctr, c * rad)) if seed % 4 < 3 else (
        Disk(0.0, 1.0) if discrete else HalfPlane(c * rng.uniform(-0.3, 0.3)))
    cert = ts.quadratic_stability(m, reg)
    if cert.status != "feasible":
        return
    if not reg.within_stability_region(discrete):
        assert "proves no stability" in cert.message
        with pytest.raises(InvalidInputError, match="not inside the stability region"):
            ts.domain_of_attraction(cert, model=m)
        return
    doa = ts.domain_of_attraction(cert, model=m)
    P = doa.P
    for Ai in m.A:
        Q = Ai.T @ P @ Ai - P if discrete else Ai.T @ P + P @ Ai
        assert np.linalg.eigvalsh(Q)[-1] < 0
    _check_domain_decreases(m, np.zeros((2, 1, 2)), doa, rng, n_start=4, steps=120)


def _check_domain_decreases(model, K, doa, rng, n_start=6, steps=150):
    """Sample the level set: the premises stay in bounds there, and V decreases along simulated
    trajectories of the closed loop — memberships of the *states* when the model has premises
    (the plant inside the validity region), random switching otherwise."""
    P, c = doa.P, doa.level
    w, V = np.linalg.eigh(P)
    d = rng.normal(size=(400, model.n_states))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    pts = (d * np.sqrt(c / w)) @ V.T * rng.uniform(0.2, 1.0, size=(400, 1)) ** 0.5
    assert np.all(model.validity.contains(pts, tol=1e-9))
    if model.premises:
        model.memberships(model.premise_values(pts))  # OutOfBoundsError if a premise leaves
    K = np.asarray(K)
    hs = np.full(model.n_vertices, 1.0 / model.n_vertices)

    def loop(h):
        return np.tensordot(h, model.A, 1) + np.tensordot(h, model.B, 1) @ np.tensordot(h, K, 1)

    def h_of(x):
        if model.premises:
            return model.memberships(model.premise_values(x))
        return hs

    for x in pts[:n_start]:
        v = x @ P @ x
        for _ in range(steps):
            hs = rng.dirichlet(np.full(model.n_vertices, 0.3))
            if model.is_discrete:
                x = loop(h_of(x)) @ x
            else:
                G = loop(h_of(x))
                assert x @ (G.T @ P + P @ G) @ x < 0  # V' < 0 at x
                dt = 0.05 / max(float(np.linalg.norm(G, 2)), 1e-300)

                def f(y):
                    return loop(h_of(y)) @ y

                k1 = f(x)
                k2 = f(x + 0.5 * dt * k1)
                k3 = f(x + 0.5 * dt * k2)
                k4 = f(x + dt * k3)
                x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            v1 = x @ P @ x
            assert v1 <= v * (1 + 1e-9) and v1 <= c * (1 + 1e-9)
            v = v1


@pytest.mark.parametrize("dt", [1e-13, 1.0, 1e13])
def test_property_decay_rule_is_invariant_to_the_time_unit(dt: float) -> None:
    """decay_region and its inverse decay_rate_of agree at every sample time (1e±13); the
    same ρ for the same α·dt."""
    for a_dt in (0.0, 1e-6, 0.5, 10.0, 27.0):
        reg = decay_region(a_dt / dt, dt)
        assert isinstance(reg, Disk) and reg.center == 0.0
        assert reg.radius == pytest.approx(math.exp(-a_dt), rel=1e-12)
        assert decay_rate_of(reg, dt) == pytest.approx(a_dt / dt, rel=1e-9, abs=1e-300)
    with pytest.raises(InvalidInputError, match="deadbeat"):
        decay_region(28.0 / dt, dt)
    # continuous: the half-plane of α in any time unit
    assert decay_rate_of(decay_region(3.0 / dt, None), None) == pytest.approx(3.0 / dt)
