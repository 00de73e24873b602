"""pdc_synthesis: regions, relaxations, performance bounds, randomized closed loops, errors."""

import math

import numpy as np
import pytest

from tstoolbox import (
    ConicSector,
    Disk,
    HalfPlane,
    InvalidInputError,
    TSModel,
    pdc_synthesis,
    verify_pdc,
)


def _closed_loop(model, K, h):
    G = model.A[:, None] + model.B[:, None] @ K[None]  # A_i + B_i K_j
    return np.einsum("ki,kj,ijab->kab", h, h, G)


def _random_model(seed, r=4, n=3, dt=None, spread=0.05, m=1):
    rng = np.random.default_rng(seed)
    if dt is None:
        A = rng.normal(size=(n, n)) + spread * rng.normal(size=(r, n, n))
    else:
        A = np.eye(n) + dt * (rng.normal(size=(n, n)) + spread * rng.normal(size=(r, n, n)))
    B0 = rng.normal(size=(n, m))
    B = (1.0 if dt is None else dt) * (B0 + spread * rng.normal(size=(r, n, m)))
    return TSModel.from_vertices(A, B, dt=dt)


@pytest.mark.parametrize("seed", [0, 1, 3])  # seeds 2 and 5 are infeasible (checked dual)
def test_randomized_discrete_closed_loop_in_disk(seed):
    model = _random_model(seed, dt=0.1)
    region = Disk(0.0, 0.97)
    d = pdc_synthesis(model, region)
    assert d.status == "feasible", d.certificate.summary()
    assert d.certificate.conditions == "tanaka-wang"
    h = np.random.default_rng(100 + seed).dirichlet(np.ones(4), size=300)
    ev = np.linalg.eigvals(_closed_loop(model, d.K, h))
    assert region.contains(ev)
    # the designed gains verify independently
    assert verify_pdc(model, d.K, region).status == "feasible"


@pytest.mark.parametrize("seed", range(2))
def test_randomized_continuous_region_placement(seed):
    model = _random_model(10 + seed, m=2)
    region = HalfPlane(0.5) & ConicSector(math.pi / 4)
    d = pdc_synthesis(model, region, relaxation="tuan")
    assert d.status == "feasible"
    h = np.random.default_rng(seed).dirichlet(np.ones(4), size=300)
    ev = np.linalg.eigvals(_closed_loop(model, d.K, h))
    assert region.contains(ev)
    assert np.all(ev.real < -0.5)


def test_common_B_uses_diagonal_and_decay_rate():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3)) + 0.1 * rng.normal(size=(3, 3, 3))
    model = TSModel.from_vertices(A, rng.normal(size=(3, 1)))
    d = pdc_synthesis(model, decay_rate=1.0)
    assert d.status == "feasible" and d.conditions == "diagonal" and d.relaxation == "tanaka-wang"
    # HalfPlane(0) & HalfPlane(1) simplifies to HalfPlane(1): one region part, 3 diagonal LMIs
    assert d.region == HalfPlane(1.0)
    assert sum(c.name.startswith("region") for c in d.certificate.lmis) == 3
    h = rng.dirichlet(np.ones(3), size=300)
    Acl = np.einsum("ki,iab->kab", h, model.A + model.B @ d.K)
    assert np.linalg.eigvals(Acl).real.max() < -1.0


def _relaxation_case(seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(3, 2, 2)) * 0.6 + np.eye(2) * 0.3
    B = rng.normal(size=(3, 2, 1))
    return TSModel.from_vertices(A, B, dt=1.0)


def test_relaxation_makes_the_difference():
    # seeded cases found by search: feasible with a relaxation, not without
    m = _relaxation_case(2)
    assert pdc_synthesis(m, relaxation="none").status == "infeasible"
    d = pdc_synthesis(m, relaxation="tanaka-wang")
    assert d.status == "feasible"
    h = np.random.default_rng(0).dirichlet(np.ones(3), size=400)
    assert np.abs(np.linalg.eigvals(_closed_loop(m, d.K, h))).max() < 1
    m = _relaxation_case(4)
    assert pdc_synthesis(m, relaxation="tanaka-wang").status == "infeasible"
    d = pdc_synthesis(m, relaxation="tuan")
    assert d.status == "feasible"
    assert np.abs(np.linalg.eigvals(_closed_loop(m, d.K, h))).max() < 1
    # Pólya degree 1 contains Tanaka–Wang (degree 0)
    assert pdc_synthesis(_relaxation_case(2), relaxation="polya").status == "feasible"


def test_input_bound_holds_on_simulated_trajectories():
    model = _random_model(7, r=2, n=2, dt=0.1)
    mu, phi = 3.0, 1.0
    d = pdc_synthesis(model, Disk(0, 0.99), x0=phi, input_bound=mu)
    assert d.status == "feasible", d.certificate.summary()
    rng = np.random.default_rng(1)
    x = rng.normal(size=(200, 2))
    x *= phi / np.linalg.norm(x, axis=1, keepdims=True)  # on the boundary of the ball
    umax = 0.0
    for _ in range(150):
        h = rng.dirichlet(np.ones(2), size=200)
        u = np.einsum("kj,jmn,kn->km", h, d.K, x)
        umax = max(umax, float(np.linalg.norm(u, axis=1).max()))
        Ah = np.einsum("ki,iab->kab", h, model.A)
        Bh = np.einsum("ki,iab->kab", h, model.B)
        x = np.einsum("kab,kb->ka", Ah, x) + np.einsum("kab,kb->ka", Bh, u)
    assert umax <= mu


def test_gain_limit_and_output_bound():
    model = _random_model(7, r=2, n=2, dt=0.1)
    d = pdc_synthesis(model, Disk(0, 0.99), max_gain=20.0)
    assert d.status == "feasible"
    assert np.all(d.gain_norms <= 20.0 * (1 + 1e-9))
    C = np.array([[1.0, 0.0]])
    mc = TSModel.from_vertices(model.A, model.B, C=C, dt=0.1)
    d = pdc_synthesis(mc, x0=np.array([0.5, 0.5]), output_bound=2.0)
    assert d.status == "feasible"
    names = [c.name for c in d.certificate.lmis]
    assert "x0 point" in names and any(n.startswith("output bound") for n in names)


def test_design_result_api():
    d = pdc_synthesis(_random_model(0, dt=0.1), Disk(0, 0.97))
    assert d.K.shape == (4, 1, 3) and d.closed_loop_poles.shape == (4, 3)
    X, M0 = d.certificate.variables["X"], d.certificate.variables["M0"]
    np.testing.assert_allclose(d.K[0] @ X, M0, rtol=1e-9, atol=1e-12)  # K_i = M_i X⁻¹
    assert "PDCDesign(" in repr(d) and "gain norms" in d.summary()
    infeasible = pdc_synthesis(_random_model(0, dt=0.1), Disk(0, 0.05), relaxation="none")
    assert infeasible.status == "infeasible" and infeasible.K is None


def test_error_paths():
    model = _random_model(0, dt=0.1)
    with pytest.raises(InvalidInputError, match="relaxation"):
        pdc_synthesis(model, relaxation="best")
    with pytest.raises(InvalidInputError, match="x0"):
        pdc_synthesis(model, input_bound=1.0)
    with pytest.raises(InvalidInputError, match="output matrix"):
        pdc_synthesis(model, x0=1.0, output_bound=1.0)
    with pytest.raises(InvalidInputError, match="x0"):
        pdc_synthesis(model, x0=np.ones(5), input_bound=1.0)
    with pytest.raises(InvalidInputError, match="input_bound"):
        pdc_synthesis(model, x0=1.0, input_bound=-1.0)
    with pytest.raises(InvalidInputError, match="decay_rate"):
        pdc_synthesis(model, decay_rate=float("nan"))
    with pytest.raises(InvalidInputError, match="max_gain"):
        pdc_synthesis(model, max_gain=0)
    with pytest.raises(InvalidInputError, match="unknown option"):
        pdc_synthesis(model, radius=0.9)


def test_badly_scaled_synthesis_maps_gains_back():
    rng = np.random.default_rng(9)
    A0 = np.eye(3) + 0.1 * (rng.normal(size=(3, 3)) + 0.05 * rng.normal(size=(2, 3, 3)))
    B0 = 0.1 * (rng.normal(size=(3, 1)) + 0.05 * rng.normal(size=(2, 3, 1)))
    S = np.diag([1e-2, 1.0, 1e2])
    model = TSModel.from_vertices(S @ A0 @ np.linalg.inv(S), S @ B0, dt=0.1)
    d = pdc_synthesis(model, Disk(0, 0.98))
    assert d.status == "feasible" and "scaled states" in d.certificate.description
    h = np.random.default_rng(0).dirichlet(np.ones(2), size=300)
    assert np.abs(np.linalg.eigvals(_closed_loop(model, d.K, h))).max() < 0.98
    X, M0 = d.certificate.variables["X"], d.certificate.variables["M0"]
    np.testing.assert_allclose(d.K[0] @ X, M0, rtol=1e-8, atol=1e-12)



@pytest.mark.parametrize("x0_kind", ["ball", "point", "ellipsoid"])
def test_bounded_synthesis_is_scaled_by_congruence(x0_kind):
    """With x0, input/output bounds and a validity region the problem is solved in scaled states
    (x = T x̃): every solved LMI is congruent to the original one — each LMI's inertia and the
    face values h_kᵀ X h_k are the same at corresponding values — so the verdict is the same."""
    from tstoolbox.lmi.engine.program import LMIProgram
    from tstoolbox.lmi.problems.pdc import PDCProblem

    base = _random_model(7, r=2, n=3, dt=0.1)
    model = TSModel.from_vertices(base.A, base.B, C=np.array([[1.0, 0.0, 0.0]]), dt=0.1,
                                  validity=[(-1.0, 1.0)] * 3)
    x0 = {"ball": 0.3, "point": np.array([0.3, -0.2, 0.1]),
          "ellipsoid": np.diag([0.3, 0.2, 0.1]) ** 2 + 0.01}[x0_kind]
    kw = {"x0": x0, "input_bound": 50.0, "output_bound": 2.0}
    prob = PDCProblem(model, Disk(0, 0.99), **kw)
    assert prob.scalable
    s = np.array([20.0, 1.0, 0.05])  # forced: the solve runs in x̃ = diag(s)⁻¹ x
    # the margin design: its certificate is the scaled solve's (the gain phase returns the
    # one re-checked at its tightened k̄, described by that step)
    d = pdc_synthesis(model, Disk(0, 0.99), scaling=s, objective="margin", **kw)
    assert d.status == "feasible", d.certificate.summary()
    assert "solved in scaled states" in d.certificate.description
    assert d.certificate.original_margin >= d.certificate.required_margin
    assert pdc_synthesis(model, Disk(0, 0.99), scaling=None, **kw).status == "feasible"
    d0 = prob.data()
    p0, p1 = LMIProgram(), LMIProgram()
    prob.build(p0, d0)
    prob.build(p1, d0.scaled(s))
    X = d.X
    vals0 = {"X": X, **{f"M{j}": d.K[j] @ X for j in range(2)}}
    vals1 = {"X": X / np.outer(s, s), **{f"M{j}": d.K[j] @ X / s for j in range(2)}}
    y0, y1 = p0.vector(vals0), p1.vector(vals1)
    assert [lmi.name for lmi in p0.lmis] == [lmi.name for lmi in p1.lmis]
    n_faces = 0
    for a, b in zip(p0.lmis, p1.lmis, strict=True):
        ea = np.linalg.eigvalsh(a.expr.value(y0))
        eb = np.linalg.eigvalsh(b.expr.value(y1))
        ta, tb = 1e-9 * np.abs(ea).max(), 1e-9 * np.abs(eb).max()
        assert (np.sum(ea > ta), np.sum(ea < -ta)) == (np.sum(eb > tb), np.sum(eb < -tb)), a.name
        if a.name.startswith("ellipsoid in face"):  # h_kᵀ X h_k = (T h_k)ᵀ X̃ (T h_k)
            np.testing.assert_allclose(ea, eb, rtol=1e-10)
            n_faces += 1
    assert n_faces == 6
