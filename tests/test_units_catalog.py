"""Verdicts of the catalog theorems do not depend on units (issue 9): the 1e±10 family.

For each theorem — H∞ analysis and synthesis, observers, fuzzy-Lyapunov and non-quadratic
synthesis, domain-of-attraction synthesis — a seeded model is solved as is, with the inputs in
other units (``B``, ``Dzu`` × 1e±10; given gains / returned gains scale inversely) and, for
continuous models, with time in other units (``A, B, Bw`` × 1e±10, rates such as decay rates and
membership-rate bounds × 1e±10, observer gains × 1e±10). The verdict must not change, and the
back-transformed results must agree with the unscaled answer:

* the reference models are chosen within half a decade of unit size (``max‖A_i‖`` and
  ``‖B e_l‖/‖A‖`` round to 10⁰), so the canonical units of the pipeline map every variant to the
  *numbers* of the reference problem; the solver then sees the same problem and the results
  agree to the solver's accuracy: optima (s, γ: the values the returned X, M certify) to
  ``RTOL = 1e-6`` (measured ≤ 1e-9), decision matrices and gains to ``K_RTOL = 1e-3``
  (measured ≤ 3e-5, Liu–Zhang non-quadratic 7e-4: the margin-maximizing solve does not pin
  the decision matrices in directions the margin does not see — slack matrices leave many —
  so a one-ulp difference of the data shows there at the solver's stopping tolerance; each
  answer is checked on its own);
* for a rescaling of the *states* (not a power of ten per state) the solver sees other numbers,
  so only the optimum is compared, within the bisection's tolerance.

Every "feasible" is also checked independently (closed loops sampled over memberships, not the
certificate code). Kept cheap: a few seconds in total.
"""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.problems.hinf import frozen_hinf_norms

RTOL = 1e-6
#: the variants also solved outside the feasibility boundary (infeasible solves cost most: the
#: Farkas check and a re-solve in the answer's own scaling), one per kind of unit
OUTSIDE = ("B×1e-10", "time×1e+10")
K_RTOL = 1e-3
FACTORS = (1e-10, 1e10)

# ----------------------------------------------------------------------------- models
# continuous, 2 vertices, ‖A_i‖ ≈ 2.1 and ‖B‖/‖A‖ ≈ 0.5: within half a decade of unit size
A_C = 0.5 * np.array([[[0.0, 1.0], [1.0, -0.3]], [[0.0, 1.0], [4.0, 0.2]]])
B_C = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])
BOX = np.array([(-0.5, 0.8), (-2.0, 2.0)])


def _close(a: float, b: float, rtol: float = RTOL) -> bool:
    return abs(a - b) <= rtol * max(abs(a), abs(b))


# ----------------------------------------------------------------------------- domain
def _domain_ok(model: ts.TSModel, des: ts.DomainDesign, R: np.ndarray) -> None:
    """Independent checks: X ⪰ sR, the ellipsoid inside the box, V decreasing on sampled loops."""
    X, P, K = np.asarray(des.X), np.asarray(des.P), np.asarray(des.K)
    dg = 1.0 / np.sqrt(np.diag(X))  # equilibrated: the states may span decades
    assert np.linalg.eigvalsh(dg[:, None] * (X - des.scale * R) * dg)[0] >= -1e-6
    v = model.validity
    assert np.all(np.einsum("ki,ij,kj->k", v.H, X, v.H) <= v.b**2 * (1 + 1e-6))
    rng = np.random.default_rng(0)
    H = np.vstack([np.eye(2), rng.dirichlet(np.ones(2), size=30)])
    G = model.A[:, None] + np.einsum("inm,jmk->ijnk", model.B, K)
    Acl = np.einsum("si,sj,ijnk->snk", H, H, G)
    L = np.swapaxes(Acl, 1, 2) @ P + P @ Acl
    Pd = np.sqrt(np.diag(P))
    Ln = L / Pd[None, :, None] / Pd[None, None, :]
    assert np.all(np.linalg.eigvalsh(0.5 * (Ln + np.swapaxes(Ln, 1, 2)))[:, -1] < 0)


def test_domain_synthesis_does_not_depend_on_input_or_time_units() -> None:
    # one solve of the bisection each (max_solves=1: its certified s and gains); the bisection
    # is a function of its solves, so equal solves give equal brackets
    box = [tuple(b) for b in BOX]
    one = ts.domain_synthesis(ts.TSModel.from_vertices(A_C, B_C, validity=box),
                              input_bound=15.0, max_solves=1)
    assert one.status == "feasible", one.summary()
    R = np.diag(np.minimum(-BOX[:, 0], BOX[:, 1]) ** 2)
    for f in FACTORS:
        # (label, A, B, gain factor, input bound): inputs in units 1/f (‖u‖ ≤ 15/f), or time
        for label, A, B, kf, mu in ((f"B×{f:g}", A_C, B_C * f, 1.0 / f, 15.0 / f),
                                    (f"time×{f:g}", A_C * f, B_C * f, 1.0, 15.0)):
            model = ts.TSModel.from_vertices(A, B, validity=box)
            des = ts.domain_synthesis(model, input_bound=mu, max_solves=1)
            assert des.status == "feasible", (label, des.summary())
            assert _close(des.scale, one.scale), (label, des.scale, one.scale)
            np.testing.assert_allclose(des.K, kf * one.K, rtol=K_RTOL, err_msg=label)
            _domain_ok(model, des, R)


@pytest.mark.parametrize(("a", "D", "mu"), [(1.0, (1e-3, 1e2), None), (2.0, (1e2, 1e-3), 15.0)])
def test_domain_synthesis_does_not_depend_on_state_units(a: float, D: tuple[float, float],
                                                         mu: float | None) -> None:
    """The reported case: states rescaled by diag(1e-3, 1e2) changed the certified s (here
    from 0.97 to 0.66; diag(1e2, 1e-3): 0.91): the default ‖M_j‖ ≤ m̄ bound depended on the
    state units (m̄ ≈ 1.6e11, an LMI spanning 17 decades when solved; a step "inaccurate").
    Now the bounds are stated in the domain's shape coordinates: the same s within the
    bisection's tolerance. The third case needs the input bound in balanced form: stated as
    [[X̃, M̃ᵀ], [M̃, μ² S⁻²]] in canonical input units (S = 1e8, μ² S⁻² ≈ 2e-14 next to X̃ ~ 1)
    it was below the margin's resolution and every step was "inaccurate"."""
    d = np.asarray(D)
    A, B, box = d[:, None] * a * A_C / d[None, :], d[:, None] * B_C, BOX * d[:, None]
    R = np.diag(np.minimum(-box[:, 0], box[:, 1]) ** 2)
    ref = ts.domain_synthesis(
        ts.TSModel.from_vertices(a * A_C, B_C, validity=[tuple(b) for b in BOX]),
        input_bound=mu, rtol=5e-2)
    model = ts.TSModel.from_vertices(A, B, validity=[tuple(b) for b in box])
    des = ts.domain_synthesis(model, input_bound=mu, rtol=5e-2)
    assert ref.status == des.status == "feasible", des.summary()
    # both are lower ends of brackets of relative width 5e-2 around the same optimum
    assert _close(des.scale, ref.scale, 5e-2), (des.scale, ref.scale)
    _domain_ok(model, des, R)


# ----------------------------------------------------------------------------- H∞
BW = np.array([[0.0], [1.0]])
CZ = np.array([[1.0, 0.0], [0.0, 0.0]])
DZU = np.array([[0.0], [0.1]])


def _variants(discrete: bool = False):
    """(label, A factor, B factor (and Dzu), rate factor (Bw, α, φ, observer gain), gain
    factor (K, M, F))."""
    out = [(f"B×{f:g}", 1.0, f, 1.0, 1.0 / f) for f in FACTORS]
    if not discrete:
        out += [(f"time×{f:g}", f, f, f, 1.0) for f in FACTORS]
    return out


def _frozen_ok(res, model: ts.TSModel, Bw: np.ndarray, Dzu: np.ndarray) -> None:
    """Independent necessary check: every frozen closed loop is stable with H∞ norm ≤ γ
    (python-control's norm, not the certificate code)."""
    norms = frozen_hinf_norms(model, res.K, Bw=Bw, Cz=CZ, Dzu=Dzu)
    assert np.all(np.isfinite(norms)) and norms.max() <= res.gamma * (1 + 1e-6)


def _hinf_family(run, discrete: bool = False) -> None:
    """``run(model, Bw, Dzu, kf, **kw)`` for the reference and every variant: one solve of
    the bisection each (``max_solves=1``: the γ its X, M certify, tightened and re-checked —
    the bisection is a function of its solves), then a γ below the frozen-loop norms, which
    no solution certifies: the same verdict as the reference's ("infeasible")."""
    Ad, Bd = (np.eye(2) + 0.1 * A_C, 0.5 * B_C) if discrete else (A_C, B_C)
    dt = 0.1 if discrete else None
    bw = 0.1 * BW if discrete else BW
    ref = run(ts.TSModel.from_vertices(Ad, Bd, dt=dt), bw, DZU, 1.0, max_solves=1)
    assert ref.status == "feasible", ref.summary()
    below = 0.5 * ref.frozen_norms.max()
    low_ref = run(ts.TSModel.from_vertices(Ad, Bd, dt=dt), bw, DZU, 1.0, gamma=below)
    assert low_ref.status == "infeasible", low_ref.summary()
    outside = OUTSIDE if not discrete else ("B×1e-10",)
    for label, fa, fb, fw, kf in _variants(discrete):
        model = ts.TSModel.from_vertices(Ad * fa, Bd * fb, dt=dt)
        dzu = DZU * fb if label.startswith("B") else DZU
        res = run(model, bw * fw, dzu, kf, max_solves=1)
        assert res.status == "feasible", (label, res.summary())
        assert _close(res.gamma, ref.gamma), (label, res.gamma, ref.gamma)
        np.testing.assert_allclose(res.K, kf * ref.K, rtol=K_RTOL, err_msg=label)
        # the storage function xᵀ X⁻¹ x is in units of time: X → X × A-factor
        np.testing.assert_allclose(res.X, fa * ref.X, rtol=K_RTOL, err_msg=label)
        _frozen_ok(res, model, bw * fw, dzu)
        if label in outside:
            low = run(model, bw * fw, dzu, kf, gamma=below)
            assert low.status == low_ref.status, (label, low.summary())


@pytest.mark.parametrize("relaxation", ["tanaka-wang", "liu-zhang"])
def test_hinf_synthesis_does_not_depend_on_input_or_time_units(relaxation: str) -> None:
    def run(model, Bw, Dzu, kf, **kw):
        return ts.hinf_synthesis(model, Bw=Bw, Cz=CZ, Dzu=Dzu, relaxation=relaxation, **kw)
    _hinf_family(run)


def test_hinf_analysis_does_not_depend_on_input_or_time_units() -> None:
    K = ts.pdc_synthesis(ts.TSModel.from_vertices(A_C, B_C), ts.HalfPlane(0.5)).K

    def run(model, Bw, Dzu, kf, **kw):
        return ts.hinf_analysis(model, K * kf, Bw=Bw, Cz=CZ, Dzu=Dzu, **kw)
    _hinf_family(run)


def test_discrete_hinf_synthesis_does_not_depend_on_input_units() -> None:
    def run(model, Bw, Dzu, kf, **kw):
        return ts.hinf_synthesis(model, Bw=Bw, Cz=CZ, Dzu=Dzu, **kw)
    _hinf_family(run, discrete=True)


# ----------------------------------------------------------------------------- observer
C_OBS = np.array([[[1.0, 0.0]], [[1.0, 0.3]]])


def _error_decays(model: ts.TSModel, L: np.ndarray, P: np.ndarray, alpha: float) -> bool:
    """``V = eᵀPe`` certifies the decay for ``G(h) = ΣΣ h_i h_j (A_i − L_i C_j)``, sampled h
    (continuous ``GᵀP + PG + 2αP ≺ 0``, discrete ``GᵀPG ≺ e^{−2α dt} P``), equilibrated."""
    rng = np.random.default_rng(1)
    H = np.vstack([np.eye(2), rng.dirichlet(np.ones(2), size=30)])
    G = model.A[:, None] - np.einsum("inp,jpk->ijnk", L, C_OBS)
    Gh = np.einsum("si,sj,ijnk->snk", H, H, G)
    Gt = np.swapaxes(Gh, 1, 2)
    if model.is_discrete:
        F = Gt @ P @ Gh - np.exp(-2 * alpha * model.dt) * P
    else:
        F = Gt @ P + P @ Gh + 2 * alpha * P
    dg = 1.0 / np.sqrt(np.diag(P))
    F = dg[None, :, None] * F * dg[None, None, :]
    return bool(np.all(np.linalg.eigvalsh(0.5 * (F + np.swapaxes(F, 1, 2)))[:, -1] < 0))


@pytest.mark.parametrize(("discrete", "relaxation"), [(False, "liu-zhang"), (True, "tanaka-wang")])
def test_observer_does_not_depend_on_input_or_time_units(discrete: bool, relaxation: str) -> None:
    # the error dynamics do not contain B: input units change nothing; time units scale the
    # observer gains (a rate) and the decay rate
    A, B, dt = (np.eye(2) + 0.1 * A_C, 0.5 * B_C, 0.1) if discrete else (A_C, B_C, None)
    alpha = 0.5

    def run(fa: float, fb: float) -> ts.ObserverDesign:
        return ts.observer_synthesis(ts.TSModel.from_vertices(A * fa, B * fb, dt=dt), C_OBS,
                                     decay_rate=alpha * (1.0 if discrete else fa),
                                     relaxation=relaxation)
    ref = run(1.0, 1.0)
    assert ref.status == "feasible", ref.summary()
    for label, fa, fb, fw, _ in _variants(discrete):
        obs = run(fa, fb)
        assert obs.status == "feasible", (label, obs.summary())
        np.testing.assert_allclose(obs.L, fw * ref.L, rtol=K_RTOL, err_msg=label)
        np.testing.assert_allclose(obs.P, ref.P, rtol=K_RTOL, err_msg=label)
        m = ts.TSModel.from_vertices(A * fa, B * fb, dt=dt)
        assert _error_decays(m, np.asarray(obs.L), np.asarray(obs.P),
                             alpha * (1.0 if discrete else fa)), label
    # outside the feasibility boundary: the same verdict
    far = 1e4
    ref_far = ts.observer_synthesis(ts.TSModel.from_vertices(A, B, dt=dt), C_OBS,
                                    decay_rate=far * (1e-3 if discrete else 1.0),
                                    relaxation=relaxation, max_gain=1.0)
    assert ref_far.status == "infeasible", ref_far.summary()
    for label, fa, fb, fw, _ in _variants(discrete):
        if label not in OUTSIDE:
            continue
        far_obs = ts.observer_synthesis(
            ts.TSModel.from_vertices(A * fa, B * fb, dt=dt), C_OBS,
            decay_rate=far * (1e-3 if discrete else fa), relaxation=relaxation,
            max_gain=1.0 * fw)
        assert far_obs.status == ref_far.status, (label, far_obs.summary())


# ----------------------------------------------------------------------------- fuzzy Lyapunov
def _frozen_decrease(model: ts.TSModel, X: np.ndarray, M: np.ndarray, alpha: float) -> bool:
    """Frozen memberships (ḣ = 0): ``A(h)X(h) + B(h)M(h) + (·)ᵀ + 2αX(h) ≺ 0`` (Φ ⪰ 0 is
    dropped, so this is implied by the conditions), equilibrated by ``X(h)``."""
    rng = np.random.default_rng(2)
    H = np.vstack([np.eye(2), rng.dirichlet(np.ones(2), size=30)])
    Ah, Bh = np.tensordot(H, model.A, 1), np.tensordot(H, model.B, 1)
    Xh, Mh = np.tensordot(H, X, 1), np.tensordot(H, M, 1)
    S = Ah @ Xh + Bh @ Mh
    F = S + np.swapaxes(S, 1, 2) + 2 * alpha * Xh
    dg = 1.0 / np.sqrt(np.diagonal(Xh, axis1=1, axis2=2))
    F = dg[:, :, None] * F * dg[:, None, :]
    return bool(np.all(np.linalg.eigvalsh(F)[:, -1] < 0))


@pytest.mark.parametrize("relaxation", ["liu-zhang"])  # (its slack has the time law)
def test_fuzzy_lyapunov_does_not_depend_on_input_or_time_units(relaxation: str) -> None:
    def run(fa: float, fb: float, fw: float, alpha: float,
            A: np.ndarray = A_C) -> ts.FuzzyLyapunovDesign:
        return ts.fuzzy_lyapunov_synthesis(ts.TSModel.from_vertices(A * fa, B_C * fb),
                                           hdot_bound=1.0 * fw, decay_rate=alpha * fw,
                                           relaxation=relaxation)
    ref = run(1.0, 1.0, 1.0, 0.3)
    assert ref.status == "feasible", ref.certificate.summary()
    # x1' = 0.3 x1 at both vertices, and u does not reach x1: no gain stabilizes it
    A_unc = A_C.copy()
    A_unc[:, 0] = [0.3, 0.0]
    far = run(1.0, 1.0, 1.0, 0.3, A_unc)
    assert far.status == "infeasible", far.certificate.summary()
    for label, fa, fb, fw, kf in _variants():
        d = run(fa, fb, fw, 0.3)
        assert d.status == "feasible", (label, d.certificate.summary())
        assert _close(d.certificate.margin, ref.certificate.margin, K_RTOL), label
        np.testing.assert_allclose(d.M, kf * ref.M, rtol=K_RTOL, err_msg=label)
        np.testing.assert_allclose(d.X, ref.X, rtol=K_RTOL, err_msg=label)
        m = ts.TSModel.from_vertices(A_C * fa, B_C * fb)
        assert _frozen_decrease(m, np.asarray(d.X), np.asarray(d.M), 0.3 * fw), label
        if label in OUTSIDE:
            assert run(fa, fb, fw, 0.3, A_unc).status == far.status, label


# ----------------------------------------------------------------------------- non-quadratic
def _nq_decrease(model: ts.TSModel, d: ts.NonQuadraticDesign, rho: float) -> bool:
    """Frozen h, any next vertex k: ``A_clᵀ P_k⁻¹ A_cl ≺ ρ² P(h)⁻¹``, ``A_cl = A(h) + B(h)K(h)``."""
    rng = np.random.default_rng(3)
    H = np.vstack([np.eye(2), rng.dirichlet(np.ones(2), size=30)])
    P, G, F = (np.asarray(v) for v in (d.P, d.G, d.F))
    for h in H:
        K = np.tensordot(h, F, 1) @ np.linalg.inv(np.tensordot(h, G, 1))
        Acl = np.tensordot(h, model.A, 1) + np.tensordot(h, model.B, 1) @ K
        Pi = np.linalg.inv(np.tensordot(h, P, 1))
        for Pk in P:
            E = Acl.T @ np.linalg.inv(Pk) @ Acl - rho**2 * Pi
            dg = 1.0 / np.sqrt(np.diag(Pi))
            if np.linalg.eigvalsh(dg[:, None] * E * dg[None, :])[-1] >= 0:
                return False
    return True


@pytest.mark.parametrize("relaxation", ["tanaka-wang"])
def test_nonquadratic_does_not_depend_on_input_units(relaxation: str) -> None:
    Ad, Bd = np.eye(2) + 0.1 * A_C, 0.5 * B_C

    def run(fb: float, alpha: float, A: np.ndarray = Ad) -> ts.NonQuadraticDesign:
        return ts.nonquadratic_synthesis(ts.TSModel.from_vertices(A, Bd * fb, dt=0.1),
                                         decay_rate=alpha, relaxation=relaxation)
    ref = run(1.0, 0.5)
    assert ref.status == "feasible", ref.certificate.summary()
    # x1⁺ = 1.2 x1 at both vertices, and u does not reach x1: no law stabilizes it
    A_unc = Ad.copy()
    A_unc[:, 0] = [1.2, 0.0]
    far = run(1.0, 0.5, A_unc)
    assert far.status == "infeasible", far.certificate.summary()
    for label, _, fb, _, kf in _variants(discrete=True):
        d = run(fb, 0.5)
        assert d.status == "feasible", (label, d.certificate.summary())
        np.testing.assert_allclose(d.F, kf * ref.F, rtol=K_RTOL, err_msg=label)
        np.testing.assert_allclose(d.G, ref.G, rtol=K_RTOL, err_msg=label)
        m = ts.TSModel.from_vertices(Ad, Bd * fb, dt=0.1)
        assert _nq_decrease(m, d, np.exp(-0.5 * 0.1)), label
        if label in OUTSIDE:
            assert run(fb, 0.5, A_unc).status == far.status, label


# ----------------------------------------------------------------------------- PDC, Liu–Zhang
def test_liu_zhang_pdc_design_and_verification_in_time_units() -> None:
    """pdc_synthesis / verify_pdc with Liu–Zhang slack matrices now take time units too (the
    slack of region LMIs that are c times themselves maps back as ("T", "T", -1)). The optimal
    margin t of the solve agrees to 1e-6 (measured 1.4e-8); the gains do not — measured 2.6 %:
    with the slack matrices the margin-maximizing set is flat in K — so the loops are checked
    on their own."""
    # the margin design (objective="margin"): its solve's optimal t is what is compared
    ref = ts.pdc_synthesis(ts.TSModel.from_vertices(A_C, B_C), ts.HalfPlane(0.5),
                           relaxation="liu-zhang", objective="margin")
    assert ref.status == "feasible", ref.summary()
    rng = np.random.default_rng(5)
    H = np.vstack([np.eye(2), rng.dirichlet(np.ones(2), size=30)])
    for f in FACTORS:
        model = ts.TSModel.from_vertices(A_C * f, B_C * f)
        d = ts.pdc_synthesis(model, ts.HalfPlane(0.5 * f), relaxation="liu-zhang",
                             objective="margin")
        assert d.status == "feasible" and "time scaled" in d.certificate.description, f
        assert _close(d.certificate.t, ref.certificate.t), (f, d.certificate.t)
        G = model.A[:, None] + np.einsum("inm,jmk->ijnk", model.B, d.K)
        Acl = np.einsum("si,sj,ijnk->snk", H, H, G)
        P = np.asarray(d.P)
        L = np.swapaxes(Acl, 1, 2) @ P + P @ Acl + 2 * 0.5 * f * P
        assert np.all(np.linalg.eigvalsh(L)[:, -1] < 0), f
        c = ts.verify_pdc(model, d.K, ts.HalfPlane(0.5 * f), relaxation="liu-zhang")
        assert c.status == "feasible", (f, c.summary())
        far = ts.verify_pdc(model, d.K, ts.HalfPlane(50.0 * f), relaxation="liu-zhang")
        assert far.status == "infeasible", (f, far.summary())
