"""Liu–Zhang in the bounded-real-lemma and observer front ends (hinf_*, observer_synthesis).

The slack blocks of these LMIs map back from a state-scaled solve by block-diagonal laws
(``diag(T, I_nw, I_nz)`` for the continuous bounded real lemma, ``diag(T, I, T, I)`` discrete,
``I_q ⊗ T⁻¹`` for the observer's P-form); the plants here have states of very different scales,
so the scaling is applied and the final check in the original coordinates exercises the laws.
Independent checks (own numpy code, no certificate code): frozen-loop norms by a frequency
sweep, switching simulations of the L2 gain and of the observer error.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import tstoolbox as ts
from tstoolbox.lmi.engine.program import side_diagonal

S = np.diag([1.0, 30.0])  # x = S x': the second state 30× smaller than the first
Si = np.linalg.inv(S)


def _family(k: int, scaled: bool = False):
    """Seeded three-rule plants with distinct B_i (optionally in badly scaled coordinates)."""
    rng = np.random.default_rng(12)
    for _ in range(k + 1):
        A = rng.normal(size=(2, 2)) + 0.5 * rng.normal(size=(3, 2, 2))
        B = rng.normal(size=(2, 1)) + 0.7 * rng.normal(size=(3, 2, 1))
    if scaled:
        return ts.TSModel.from_vertices(Si @ A @ S, Si @ B)
    return ts.TSModel.from_vertices(A, B)


HINF = dict(Bw=np.array([[1.0], [0.0]]), Cz=np.array([[1.0, 0.0], [0.0, 0.0]]),
            Dzu=np.array([[0.0], [0.1]]))
HINF_SCALED = dict(Bw=Si @ HINF["Bw"], Cz=HINF["Cz"] @ S, Dzu=HINF["Dzu"])
RTOL = 5e-2


@pytest.fixture(scope="module")
def designs():
    out = {}
    for k in (1, 5):
        model = _family(k)
        out[k] = (model, {rel: ts.hinf_synthesis(model, relaxation=rel, gamma_rtol=RTOL,
                                                 max_solves=15, **HINF)
                          for rel in ("tuan", "liu-zhang")})
    return out


def test_hinf_liu_zhang_no_weaker_than_tuan_on_a_seeded_family(designs) -> None:
    """γ(LZ) ≤ γ(Tuan)·(1 + rtol): both are certified bisections to ``rtol`` (the bracket's
    upper end is within rtol of its lower end), so this is the comparison to that tolerance."""
    for _k, (_model, d) in designs.items():
        lz, tu = d["liu-zhang"], d["tuan"]
        assert tu.status == "feasible" and lz.status == "feasible", lz.summary()
        assert lz.conditions == "liu-zhang"
        assert any(v.startswith("LZ[hinf]") for v in lz.certificate.variables)
        assert lz.gamma <= tu.gamma * (1 + RTOL), (lz.gamma, tu.gamma)
        assert lz.gamma >= lz.frozen_norms.max()


def _sweep_norm(A, B, C, n=1500):
    ev = np.abs(np.linalg.eigvals(A))
    w = np.concatenate([[0.0], np.logspace(np.log10(ev.min() / 1e3), np.log10(ev.max() * 1e3), n)])
    G = C[None] @ np.linalg.solve(1j * w[:, None, None] * np.eye(A.shape[0]) - A[None], B[None])
    return float(np.linalg.svd(G, compute_uv=False)[:, 0].max())


def test_hinf_liu_zhang_controller_frozen_norms_and_switching_gain(designs) -> None:
    model, d = designs[1]
    des = d["liu-zhang"]
    g, K = des.gamma, np.asarray(des.K)
    Bw, Cz, Dzu = HINF["Bw"], HINF["Cz"], HINF["Dzu"]
    rng = np.random.default_rng(0)
    Acl = lambda h: (np.tensordot(h, model.A, 1)  # noqa: E731
                     + np.tensordot(h, model.B, 1) @ np.tensordot(h, K, 1))
    Ccl = lambda h: Cz + Dzu @ np.tensordot(h, K, 1)  # noqa: E731
    hs = np.vstack([np.eye(3), rng.dirichlet(np.ones(3), size=10)])
    frozen = [_sweep_norm(Acl(h), Bw, Ccl(h)) for h in hs]
    assert max(frozen) <= g
    # switching simulation, x(0) = 0, h and w piecewise constant: exact propagation per segment
    dt, steps = 0.01, 1500
    hold = 5  # memberships switch every 5 steps to a fresh random point of the simplex
    hseg = rng.dirichlet(np.ones(3) * 0.3, size=steps // hold)
    t = np.arange(steps) * dt
    w = np.where(t < 9.0, np.sin(2 * np.pi * (0.05 + 0.1 * t) * t), 0.0)
    M = np.zeros((len(hseg), 3, 3))
    for k, h in enumerate(hseg):
        M[k, :2, :2], M[k, :2, 2] = Acl(h), Bw[:, 0]
    E = sla.expm(M * dt)  # batched, one per segment
    x = np.zeros(2)
    zz = ww = 0.0
    for k in range(steps):
        s, h = k // hold, hseg[k // hold]
        z = Ccl(h) @ x
        zz += float(z @ z) * dt
        ww += float(w[k] ** 2) * dt
        x = E[s, :2, :2] @ x + E[s, :2, 2] * w[k]
    ratio = np.sqrt(zz / ww)
    assert 0.05 * g <= ratio <= g, (ratio, g)


def test_hinf_liu_zhang_continuous_block_law_in_scaled_states(designs) -> None:
    """The same plant in coordinates x = S x' (γ is invariant): Liu–Zhang at Tuan's certified
    γ·(1 + rtol), solved in the automatic state scaling (slack law diag(T, I_nw, I_nz)) and
    certified in the original coordinates."""
    _, d = designs[1]
    g = d["tuan"].gamma * (1 + RTOL)
    lz = ts.hinf_synthesis(_family(1, scaled=True), relaxation="liu-zhang", gamma=g,
                           **HINF_SCALED)
    assert lz.status == "feasible", lz.summary()
    assert "scaled states" in lz.certificate.description
    assert np.asarray(lz.certificate.variables["LZ[hinf] X1,2"]).shape == (5, 5)  # [n, nw, nz] = [2, 1, 2]


def test_hinf_liu_zhang_discrete_block_law_under_a_forced_scaling() -> None:
    """Discrete bounded real lemma: Liu–Zhang feasible wherever Tuan is at a fixed γ, solved
    in a forced state scaling (law diag(T, I, T, I) for the slack), certified in the original
    coordinates; and the analysis front end takes it too."""
    dt = 0.05
    A = np.array([[[0.0, 1.0], [1.0, -0.2]], [[0.0, 1.0], [3.0, 0.1]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [0.6]]])
    model = ts.TSModel.from_vertices(np.stack([Si @ (np.eye(2) + dt * a) @ S for a in A]),
                                     Si @ (dt * B), dt=dt)
    kw = dict(Bw=Si @ np.array([[0.0], [dt]]), Cz=np.array([[1.0, 0.0], [0.0, 0.0]]) @ S,
              Dzu=np.array([[0.0], [0.5]]), scaling=np.array([1.0, 1.0 / 30.0]))
    tu = ts.hinf_synthesis(model, relaxation="tuan", gamma_rtol=0.1, max_solves=8, **kw)
    assert tu.status == "feasible"
    lz = ts.hinf_synthesis(model, relaxation="liu-zhang", gamma=tu.gamma, **kw)
    assert lz.status == "feasible", lz.summary()
    assert "scaled states" in lz.certificate.description
    X12 = np.asarray(lz.certificate.variables["LZ[hinf] X0,1"])
    assert X12.shape == (2 + 1 + 2 + 2, 7)  # [n, nw, n, nz] blocks
    an = ts.hinf_analysis(model, lz.K, relaxation="liu-zhang", gamma=lz.gamma * 1.01, **kw)
    assert an.status == "feasible", an.summary()


def test_observer_liu_zhang_error_decays_under_switching() -> None:
    A2 = np.array([[[0.0, 1.0], [1.0, -0.3]], [[0.0, 1.0], [4.0, 0.2]]])
    B2 = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])
    C2 = np.array([[[1.0, 0.0]], [[1.0, 0.3]]])
    model = ts.TSModel.from_vertices(Si @ A2 @ S, Si @ B2)
    C = C2 @ S
    alpha = 1.5
    tu = ts.observer_synthesis(model, C, relaxation="tuan", decay_rate=alpha)
    obs = ts.observer_synthesis(model, C, relaxation="liu-zhang", decay_rate=alpha)
    assert tu.status == "feasible" and obs.status == "feasible", obs.summary()
    assert obs.conditions == "liu-zhang" and "scaled states" in obs.certificate.description
    L, P, kappa = np.asarray(obs.L), np.asarray(obs.P), obs.condition_number
    rng = np.random.default_rng(7)
    dt, steps = 0.01, 500
    for _ in range(2):
        e = rng.normal(size=2) * np.array([1.0, 1.0 / 30.0])
        e0, V0 = np.linalg.norm(e), e @ P @ e
        h = rng.dirichlet(np.ones(2) * 0.2, size=steps // 3 + 1).repeat(3, axis=0)[:steps]
        G = (np.einsum("ki,iab->kab", h, model.A)
             - np.einsum("ki,iab->kab", h, L) @ np.einsum("ki,iab->kab", h, C))
        Phi = sla.expm(G * dt)
        for k in range(steps):
            e = Phi[k] @ e
            tk = (k + 1) * dt
            assert np.linalg.norm(e) <= np.sqrt(kappa) * np.exp(-alpha * tk) * e0 * (1 + 1e-9)
            assert e @ P @ e <= V0 * np.exp(-2 * alpha * tk) * (1 + 1e-9)


def test_discrete_observer_and_output_feedback_with_liu_zhang() -> None:
    """Discrete observer (Disk region: 2n-blocks, slack law I_2 ⊗ T⁻¹) in scaled states: the
    error contracts by ρ per step under switching memberships; the output-feedback front end
    takes Liu–Zhang for both steps."""
    A2 = np.array([[[0.0, 1.0], [1.0, -0.3]], [[0.0, 1.0], [4.0, 0.2]]])
    B2 = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])
    C = np.array([[[1.0, 0.0]], [[1.0, 0.3]]]) @ S
    dt = 0.05
    model = ts.TSModel.from_vertices(np.stack([Si @ (np.eye(2) + dt * a) @ S for a in A2]),
                                     Si @ (dt * B2), dt=dt)
    obs = ts.observer_synthesis(model, C, relaxation="liu-zhang", decay_rate=1.0)
    assert obs.status == "feasible" and "scaled states" in obs.certificate.description
    rho = np.exp(-1.0 * dt)
    L, kappa = np.asarray(obs.L), obs.condition_number
    rng = np.random.default_rng(3)
    h = rng.dirichlet(np.ones(2) * 0.2, size=300)
    G = (np.einsum("ki,iab->kab", h, model.A)
         - np.einsum("ki,iab->kab", h, L) @ np.einsum("ki,iab->kab", h, C))
    e = np.array([1.0, 1.0 / 30.0])
    e0 = np.linalg.norm(e)
    for k in range(len(h)):
        e = G[k] @ e
        assert np.linalg.norm(e) <= np.sqrt(kappa) * rho ** (k + 1) * e0 * (1 + 1e-9)
    of = ts.output_feedback_synthesis(model, C, controller={"relaxation": "liu-zhang"},
                                      observer={"relaxation": "liu-zhang", "decay_rate": 1.0})
    assert of.status == "feasible", of.summary()
    assert of.observer.conditions == "liu-zhang" and of.controller.conditions == "liu-zhang"


def test_block_scale_law() -> None:
    t = np.array([2.0, 0.5])
    assert np.array_equal(side_diagonal(("T", 2, "Tinv"), t, 6), [2.0, 0.5, 1.0, 1.0, 0.5, 2.0])
    with pytest.raises(ValueError, match="rows"):
        side_diagonal(("T", 1), t, 4)
    with pytest.raises(ValueError, match="multiple"):
        side_diagonal("T", t, 3)
    from tstoolbox.lmi.engine.program import LMIProgram

    with pytest.raises(ValueError, match="scale must be"):
        LMIProgram().symmetric("X", 3, scale=(("T", 0), ("T", 0)))
