"""Robust PDC for norm-bounded uncertainty (issue 22 item 1, second kind): checks that do not
reuse the theorem's LMIs.

The claim — ``V = xᵀPx`` decreases along ``ΣΣ h_i h_j (A_i + D F Ea_i + (B_i + D F Eb_i) K_j)``
for every membership and every ``‖F‖ ≤ 1`` — is checked at sampled contractions ``F`` (random
ones, rank-one ``u vᵀ`` with unit vectors, ``±I``) and memberships, in numpy; by simulations
with memberships and ``F(t)`` switching at random; and on the scalar plant
``x' = a x + (1 + δF) u``, which a linear gain stabilizes for every ``|F| ≤ 1`` iff ``δ < 1``
(at ``F = −1/δ`` the input vanishes): Petersen's lemma is exact for one vertex, so the verdict
must flip at δ = 1, with a checked Farkas certificate above it.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import tstoolbox as ts
from tstoolbox import InvalidInputError, NormBounded, TSModel

SEED = 122


def _model(dt: float | None = None) -> TSModel:
    if dt is None:
        A = [[[0.0, 1.0], [1.0, -1.0]], [[0.0, 1.0], [2.0, -1.0]]]
        B = [[[0.0], [1.0]], [[0.0], [0.8]]]
    else:
        A = [[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]]
        B = [[[0.0], [0.1]], [[0.0], [0.15]]]
    return TSModel.from_vertices(A, B, dt=dt)


def _uncertainty(dt: float | None) -> NormBounded:
    """Two uncertain channels (q = k = 2): stiffness and input gain, per-vertex Ea."""
    D = [[0.0, 0.0], [1.0, 0.5]]
    if dt is None:
        return NormBounded(D, [[[0.4, 0.0], [0.0, 0.0]], [[0.6, 0.1], [0.0, 0.0]]],
                           [[0.0], [0.3]])
    return NormBounded(np.asarray(D) * 0.1, [[0.5, 0.0], [0.0, 0.0]], [[0.0], [0.2]])


def _contractions(q: int, k: int, rng: np.random.Generator, n: int) -> list[np.ndarray]:
    out = [np.eye(q, k), -np.eye(q, k), np.zeros((q, k))]
    for _ in range(n):
        G = rng.standard_normal((q, k))
        out.append(G / np.linalg.norm(G, 2) * rng.uniform(0.5, 1.0))
        u, v = rng.standard_normal(q), rng.standard_normal(k)
        out.append(np.outer(u / np.linalg.norm(u), v / np.linalg.norm(v)))  # worst-case-like
    return out


def _flow(G: np.ndarray, t: float) -> np.ndarray:
    """``exp(G t)`` by the eigendecomposition (scipy's expm when it is ill-conditioned)."""
    w, V = np.linalg.eig(G)
    if np.linalg.cond(V) > 1e6:
        return scipy.linalg.expm(G * t)
    return np.real(V @ np.diag(np.exp(w * t)) @ np.linalg.inv(V))


def _loop(model: TSModel, unc: NormBounded, K: np.ndarray, h: np.ndarray,
          F: np.ndarray) -> np.ndarray:
    D, Ea, Eb = (np.asarray(a) for a in (unc.D, unc.Ea, unc.Eb))
    r = model.n_vertices
    Ea = np.broadcast_to(Ea, (r, *Ea.shape[-2:]))
    Eb = np.broadcast_to(Eb, (r, *Eb.shape[-2:]))
    return sum(h[i] * h[j] * (model.A[i] + D @ F @ Ea[i] + (model.B[i] + D @ F @ Eb[i]) @ K[j])
               for i in range(r) for j in range(r))


@pytest.mark.parametrize("dt", [None, 0.1])
def test_sampled_uncertainties_and_memberships_decrease_V(dt: float | None) -> None:
    model, unc = _model(dt), _uncertainty(dt)
    d = ts.norm_bounded_pdc_synthesis(model, unc, decay_rate=0.1)
    assert d.status == "feasible", d.summary()
    assert d.K is not None and d.P is not None and d.epsilon > 0
    P = np.asarray(d.P)
    rng = np.random.default_rng(SEED)
    hs = [*np.eye(2), *rng.dirichlet(np.ones(2), 40)]
    Fs = _contractions(2, 2, rng, 40)
    rate = np.exp(-2 * 0.1 * dt) if dt else 0.2   # V(x⁺) ≤ ρ² V, V' ≤ −2αV
    worst = -np.inf
    for h in hs:
        for F in Fs:
            G = _loop(model, unc, d.K, h, F)
            Q = G.T @ P @ G - rate * P if dt else G.T @ P + P @ G + rate * P
            worst = max(worst, np.linalg.eigvalsh(0.5 * (Q + Q.T))[-1] / np.linalg.norm(P, 2))
    assert worst < 0


def test_random_switching_simulation_with_time_varying_F_converges() -> None:
    model, unc = _model(), _uncertainty(None)
    alpha = 0.5
    d = ts.norm_bounded_pdc_synthesis(model, unc, decay_rate=alpha)
    K, P = np.asarray(d.K), np.asarray(d.P)
    rng = np.random.default_rng(SEED + 1)
    h_step, n_steps = 0.1, 120                     # 12 s, h and F redrawn every 0.1 s
    for x0 in ([1.0, 0.0], [-0.3, 2.0], [0.5, -1.5]):
        x = np.array(x0)
        V = [x @ P @ x]
        for _ in range(n_steps):
            h = rng.dirichlet(np.ones(2)) if rng.uniform() < 0.7 else np.eye(2)[rng.integers(2)]
            F = _contractions(2, 2, rng, 1)[rng.integers(5)]
            G = _loop(model, unc, K, h, F)
            x = _flow(G, h_step) @ x                # exact on the interval's frozen loop
            V.append(x @ P @ x)
        Va = np.array(V)
        # V' ≤ −2αV on every interval, whatever h(t) and F(t)
        assert np.all(Va[1:] <= np.exp(-2 * alpha * h_step) * Va[:-1] * (1 + 1e-9)), "V rate"
        assert Va[-1] < np.exp(-2 * alpha * h_step * n_steps) * Va[0] < 1e-5 * Va[0]


def test_discrete_random_switching_converges() -> None:
    model, unc = _model(0.1), _uncertainty(0.1)
    d = ts.norm_bounded_pdc_synthesis(model, unc)
    K, P = np.asarray(d.K), np.asarray(d.P)
    rng = np.random.default_rng(SEED + 2)
    x = np.array([1.0, -1.0])
    V0 = x @ P @ x
    prev = V0
    for _ in range(600):
        G = _loop(model, unc, K, rng.dirichlet(np.ones(2)), _contractions(2, 2, rng, 1)[
            rng.integers(5)])
        x = G @ x
        v = x @ P @ x
        assert v < prev
        prev = v
    assert prev < 1e-4 * V0


@pytest.mark.parametrize("dt", [None, 0.1])
@pytest.mark.parametrize("scale", [1.0, 1e-7, 1e7])
def test_threshold_of_the_scalar_plant(dt: float | None, scale: float) -> None:
    # x' = a x + (1 + δF) u: robustly stabilizable iff δ < 1 (F = −1/δ gives x' = a x)
    a = [[[1.0]], [[2.0]]] if dt is None else [[[1.05]], [[1.1]]]
    b = [[1.0]] if dt is None else [[0.1]]
    A = np.asarray(a) * (scale if dt is None else 1.0)
    B = np.asarray(b) * (scale if dt is None else 1.0)
    m = TSModel.from_vertices(A, B, dt=dt)
    bb = float(np.asarray(B).ravel()[0])
    for delta, expect in ((0.9, "feasible"), (1.1, "infeasible")):
        d = ts.norm_bounded_pdc_synthesis(m, NormBounded([[bb]], [[0.0]], [[delta]]))
        assert d.status == expect, (delta, d.summary())
        if expect == "infeasible":
            assert d.certificate.dual is not None and d.certificate.dual.passed
            assert d.K is None and np.isnan(d.epsilon)
            # independently: F = −1/δ is admissible and removes the input, whatever the gain
            F = -1.0 / delta
            assert abs(F) <= 1
            for k in np.linspace(-1e3, 1e3, 21) / bb:
                g = A[1, 0, 0] + bb * (1 + delta * F) * k
                assert (abs(g) >= 1) if dt else (g >= 0)
        else:
            assert ts.pdc_synthesis(m).status == "feasible"
            K = np.asarray(d.K)
            for F in (-1.0, -0.5, 0.0, 0.5, 1.0):          # every frozen loop is stable
                for i in range(2):
                    g = float(A[i, 0, 0] + bb * (1 + delta * F) * K[i, 0, 0])
                    assert (abs(g) < 1) if dt else (g < 0)


def test_nominal_feasible_but_uncertainty_too_large() -> None:
    model = _model()
    assert ts.pdc_synthesis(model).status == "feasible"
    # the input gain of the second state uncertain by ±150 %: u may vanish (b₂ = 0 reachable)
    unc = NormBounded([[0.0], [1.0]], [[0.0, 0.0]], [[1.5]])
    d = ts.norm_bounded_pdc_synthesis(model, unc)
    assert d.status == "infeasible" and d.certificate.dual is not None
    assert d.certificate.dual.passed


def test_refusals() -> None:
    m = _model()
    with pytest.raises(InvalidInputError, match="uncertainty must be"):
        ts.norm_bounded_pdc_synthesis(m, ([[1.0]], [[1.0]]))  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match=r"NormBounded\.D must have 2 rows"):
        ts.norm_bounded_pdc_synthesis(m, NormBounded([[1.0]], [[1.0, 0.0]]))
    with pytest.raises(InvalidInputError, match=r"NormBounded\.Ea must have shape"):
        ts.norm_bounded_pdc_synthesis(m, NormBounded([[1.0], [0.0]], [[1.0, 0.0, 0.0]]))
    with pytest.raises(InvalidInputError, match=r"NormBounded\.Eb must have shape"):
        ts.norm_bounded_pdc_synthesis(m, NormBounded([[1.0], [0.0]], [[1.0, 0.0]], [[1.0, 2.0]]))
    with pytest.raises(InvalidInputError, match="D must contain only finite"):
        NormBounded([[np.nan], [0.0]], [[1.0, 0.0]])
    with pytest.raises(InvalidInputError, match="decay_rate"):
        ts.norm_bounded_pdc_synthesis(m, _uncertainty(None), decay_rate=-1.0)
    with pytest.raises(InvalidInputError, match="liu-zhang"):
        ts.norm_bounded_pdc_synthesis(m, _uncertainty(None), relaxation="liu-zhang")


def test_max_gain_bounds_the_gains_and_is_named_by_a_proof() -> None:
    # x' = a x + (1 + 0.5 F) u, a ∈ {1, 2}: the vertex a = 2 needs 2 + 0.5 k < 0, i.e. |k| > 4
    m = TSModel.from_vertices([[[1.0]], [[2.0]]], [[1.0]])
    unc = NormBounded([[1.0]], [[0.0]], [[0.5]])
    d = ts.norm_bounded_pdc_synthesis(m, unc, max_gain=4.5)
    assert d.status == "feasible"
    K = np.asarray(d.K)
    assert np.all(np.linalg.norm(K, 2, axis=(1, 2)) <= 4.5 * (1 + 1e-9))
    for i, a in enumerate((1.0, 2.0)):
        for F in (-1.0, 0.0, 1.0):
            assert a + (1 + 0.5 * F) * K[i, 0, 0] < 0
    tight = ts.norm_bounded_pdc_synthesis(m, unc, max_gain=3.9)
    assert tight.status == "infeasible" and tight.certificate.dual.passed
    assert "max_gain" in " ".join(tight.certificate.extra["within"])
    # the same plant without the bound is feasible: the proof rests on it
    assert ts.norm_bounded_pdc_synthesis(m, unc).status == "feasible"
