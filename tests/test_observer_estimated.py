"""Issue 22 item 2: the observer with estimated premises (Lipschitz approach, Ichalal et al.
2010) — checked by means the certificate code does not use: sampled gradients against the proven
Lipschitz constants, sampled mismatches ω against ``eᵀWe``, and a simulation of the nonlinear
truck–trailer with the observer written here."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.problems.observer_estimated import premise_lipschitz

# Tanaka & Wang (2001) truck–trailer, v = −1, t = 2, t0 = 0.5, l = 2.8, L = 5.5
A_, B_, C_, D_ = -0.7273, -1.4286, -4.0, -0.1818
Y = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])          # y = (x2, x3): x1 unmeasured
LO, HI = np.array([-1.0, -1.5, -10.0]), np.array([1.0, 1.5, 10.0])


def plant(x: np.ndarray, u: np.ndarray | float) -> np.ndarray:
    return np.stack([-A_ * x[..., 0] + B_ * u, A_ * x[..., 0],
                     C_ * np.sin(x[..., 1] + D_ * x[..., 0])], axis=-1)


@pytest.fixture(scope="module")
def truck() -> ts.TSModel:
    x1, x2, x3, u = sp.symbols("x1 x2 x3 u")
    return ts.from_sympy([-A_ * x1 + B_ * u, A_ * x1, C_ * sp.sin(x2 + D_ * x1)], [x1, x2, x3],
                         [u], dict(zip((x1, x2, x3), zip(LO, HI, strict=True), strict=True)))


@pytest.fixture(scope="module")
def design(truck: ts.TSModel) -> ts.EstimatedObserverDesign:
    d = ts.observer_synthesis(truck, Y, premises="estimated", decay_rate=0.1, n_bound=1.0)
    assert d.status == "feasible", d.summary()
    return d


def _h(model: ts.TSModel, x: np.ndarray) -> np.ndarray:
    """Memberships written here: sector weights of z = sinc(x2 + d x1) (vertex 0 at the lower
    bound), checked below to reproduce the plant."""
    lo, hi = model.premises[0].bounds
    z = np.sinc((x[..., 1] + D_ * x[..., 0]) / np.pi)
    return np.stack([(hi - z) / (hi - lo), (z - lo) / (hi - lo)], axis=-1)


def test_memberships_written_here_reproduce_the_plant(truck: ts.TSModel) -> None:
    rng = np.random.default_rng(1)
    x = rng.uniform(LO, HI, size=(200, 3))
    u = rng.uniform(-2, 2, size=200)
    h = _h(truck, x)
    f_ts = np.einsum("ni,ijk,nk->nj", h, truck.A, x) + np.einsum("ni,ijk,n->nj", h, truck.B, u)
    assert np.allclose(f_ts, plant(x, u), atol=1e-9)


def test_lipschitz_constants_bound_sampled_gradients(truck: ts.TSModel) -> None:
    G, lo, _ = premise_lipschitz(truck)
    assert G.shape == (1, 3) and G[0, 2] == 0.0
    rng = np.random.default_rng(2)
    x = rng.uniform(LO, HI, size=(20000, 3))
    th = x[:, 1] + D_ * x[:, 0]
    ds = (th * np.cos(th) - np.sin(th)) / th**2          # sinc'(θ)
    sampled = np.abs(ds)[:, None] * np.array([abs(D_), 1.0, 0.0])
    assert np.all(sampled.max(axis=0) <= G[0] + 1e-15)
    assert np.all(G[0, :2] <= 1.5 * sampled.max(axis=0)[:2])   # proven, and not loose
    assert lo[:2].tolist() == [-1.0, -1.5] and np.isinf(lo[2])


def test_mismatch_bound_holds_at_sampled_points(truck: ts.TSModel,
                                                design: ts.EstimatedObserverDesign) -> None:
    """‖ω‖² ≤ eᵀWe with ω = f(x, u) − Σ h_i(ẑ)(A_i x + B_i u), ẑ at clip(x̂): x in the box, x̂
    anywhere, any u (B is common)."""
    rng = np.random.default_rng(3)
    x = rng.uniform(LO, HI, size=(20000, 3))
    xh = x + rng.normal(scale=rng.choice([0.01, 0.3, 3.0], size=(20000, 1)), size=(20000, 3))
    u = rng.uniform(-5, 5, size=20000)
    hh = _h(truck, np.clip(xh, LO, HI))
    omega = plant(x, u) - (np.einsum("ni,ijk,nk->nj", hh, truck.A, x)
                           + np.einsum("ni,ijk,n->nj", hh, truck.B, u))
    e = x - xh
    lhs = np.sum(omega**2, axis=1)
    rhs = np.einsum("ni,ij,nj->n", e, design.W, e)
    assert np.all(lhs <= rhs * (1 + 1e-12) + 1e-15)
    assert lhs.max() > 0.05 * rhs[np.argmax(lhs)]           # the bound is not vacuous


def test_truck_trailer_observer_converges_on_the_nonlinear_plant(
        truck: ts.TSModel, design: ts.EstimatedObserverDesign) -> None:
    """Plant (nonlinear, under a PDC state feedback that keeps it in the box) + the observer
    x̂' = Σ h_i(ẑ)(A_i x̂ + B_i u + L_i(y − C x̂)), ẑ = z(clip(x̂)), from x0 = [0, 1, 2], x̂0 = 0."""
    K = ts.pdc_synthesis(truck, decay_rate=0.2, max_gain=5.0).K
    L = np.asarray(design.L)

    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        x, xh = s[:3], s[3:]
        u = float(np.tensordot(_h(truck, x), K, 1)[0] @ x)
        hh = _h(truck, np.clip(xh, LO, HI))
        Ah, Bh, Lh = (np.tensordot(hh, M, 1) for M in (truck.A, truck.B, L))
        return np.concatenate([plant(x, u), Ah @ xh + Bh[:, 0] * u + Lh @ (Y @ x - Y @ xh)])

    sol = solve_ivp(rhs, (0.0, 30.0), [0.0, 1.0, 2.0, 0.0, 0.0, 0.0], method="LSODA",
                    rtol=1e-9, atol=1e-12, dense_output=True)
    assert sol.status == 0
    t = np.linspace(0.0, 30.0, 3001)
    s = sol.sol(t).T
    assert np.all((s[:, :3] >= LO) & (s[:, :3] <= HI))      # the hypothesis held on this run
    e = np.linalg.norm(s[:, :3] - s[:, 3:], axis=1)
    bound = np.sqrt(design.condition_number) * np.exp(-design.decay_rate * t) * e[0]
    assert np.all(e <= bound * (1 + 1e-6))
    assert e[-1] < 1e-6 * e[0]


def test_refusals(truck: ts.TSModel) -> None:
    z = ts.Premise("z", (-1.0, 1.0), func=lambda x, e: np.sin(x[..., 0]))
    m = ts.TSModel.from_vertices([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [-2.0, -1.0]]],
                                 [[0.0], [1.0]], premises=[z],
                                 validity=ts.ValidityRegion.box([(-1.0, 1.0), (-1.0, 1.0)]))
    with pytest.raises(InvalidInputError, match=r"premise 'z' has none.*from_sympy"):
        ts.observer_synthesis(m, [[0.0, 1.0]], premises="estimated")
    with pytest.raises(InvalidInputError, match="continuous-time"):
        ts.observer_synthesis(ts.discretize(truck, 0.1), Y, premises="estimated")
    with pytest.raises(InvalidInputError, match="relaxation, max_gain or p_bound"):
        ts.observer_synthesis(truck, Y, premises="estimated", max_gain=3.0)
    with pytest.raises(InvalidInputError, match="region"):
        ts.estimated_observer_synthesis(truck, Y, region=ts.HalfPlane(1.0))


def test_input_bound_enters_when_b_varies() -> None:
    x1, x2, u = sp.symbols("x1 x2 u")
    m = ts.from_sympy([x2, -x1 - x2 + (1 + 0.5 * sp.sin(x1)) * u], [x1, x2], [u],
                      {x1: (-1, 1), x2: (-1, 1)})
    d0 = ts.estimated_observer_synthesis(m, [[1.0, 0.0]], decay_rate=0.1)
    d1 = ts.estimated_observer_synthesis(m, [[1.0, 0.0]], decay_rate=0.1, input_bound=2.0)
    assert d1.mismatch[0] > d0.mismatch[0] and d1.input_bound == 2.0



def test_validity_region_wider_than_the_proven_box_refused() -> None:
    x1, x2, u = sp.symbols("x1 x2 u")
    m = ts.from_sympy([x2, -sp.sin(x1) - x2 + u], [x1, x2], [u], {x1: (-1, 0.5), x2: (-1, 1)})
    assert ts.estimated_observer_synthesis(m, [[0.0, 1.0]]).status == "feasible"
    # sinc(x1) keeps its bounds on |x1| <= 1, but its Lipschitz constant is proven on [-1, 0.5]
    wide = m.replace(validity=ts.ValidityRegion.box([(-1.0, 1.0), (-1.0, 1.0)]))
    with pytest.raises(InvalidInputError, match="beyond the premises' box"):
        ts.estimated_observer_synthesis(wide, [[0.0, 1.0]])


def test_truck_trailer_output_feedback_with_estimated_premises() -> None:
    """The issue's case: observer-based output feedback, y = (x2, x3), x0 = [0, 1, 2], x̂0 = 0.
    Refused under the measured-premise theorem (tests/test_unmeasured_premises.py); certified
    with estimated premises, and the nonlinear plant (simulated here) converges, inside the
    validity box (|x1| ≤ 3 here: the transient of the estimate drives x1 to about 2.5)."""
    x1, x2, x3, u = sp.symbols("x1 x2 x3 u")
    lo_w, hi_w = np.array([-3.0, -1.5, -10.0]), np.array([3.0, 1.5, 10.0])
    truck = ts.from_sympy([-A_ * x1 + B_ * u, A_ * x1, C_ * sp.sin(x2 + D_ * x1)], [x1, x2, x3],
                          [u], dict(zip((x1, x2, x3), zip(lo_w, hi_w, strict=True), strict=True)))
    of = ts.output_feedback_synthesis(truck, Y, premises="estimated",
                                      controller={"decay_rate": 0.2, "max_gain": 5.0},
                                      observer={"decay_rate": 0.1, "n_bound": 1.0})
    assert of.status == "feasible", of.summary()
    K, L = np.asarray(of.K), np.asarray(of.L)

    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        x, xh = s[:3], s[3:]
        hh = _h(truck, np.clip(xh, lo_w, hi_w))             # controller and observer: ẑ
        u = float(np.tensordot(hh, K, 1)[0] @ xh)
        Ah, Bh, Lh = (np.tensordot(hh, M, 1) for M in (truck.A, truck.B, L))
        return np.concatenate([plant(x, u), Ah @ xh + Bh[:, 0] * u + Lh @ (Y @ x - Y @ xh)])

    sol = solve_ivp(rhs, (0.0, 40.0), [0.0, 1.0, 2.0, 0.0, 0.0, 0.0], method="LSODA",
                    rtol=1e-9, atol=1e-12, dense_output=True)
    s = sol.sol(np.linspace(0.0, 40.0, 4001)).T
    assert sol.status == 0 and np.all((s[:, :3] >= lo_w) & (s[:, :3] <= hi_w))
    assert np.abs(s[-1]).max() < 1e-3                        # x → 0 and x̂ → 0
    with pytest.raises(InvalidInputError, match="joint_region"):
        ts.output_feedback_synthesis(truck, Y, premises="estimated", joint_region=ts.HalfPlane(1))
