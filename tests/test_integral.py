"""Integral action (issue 22 item 6): augment_integral and constant-reference tracking.

Checked by simulating the *nonlinear* plant (RK4, written out here, not the toolbox's simulator)
under the PDC law of a design on the augmented model, with a constant reference: the tracking
error goes to zero — also on plants whose parameters differ from the nominal ones, with the
robust design over the parameter box.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import InvalidInputError, Premise, TSModel

X1MAX = 1.2
ZLO = float(np.sin(X1MAX) / X1MAX)


def plant(a: float, b: float) -> TSModel:
    """x1' = x2, x2' = a sin x1 − 0.2 x2 + b u; premise sinc(x1), exact for |x1| ≤ 1.2."""
    A = [[[0.0, 1.0], [a * z, -0.2]] for z in (ZLO, 1.0)]
    z = Premise("z", (ZLO, 1.0), func=lambda x, e: np.sinc(x[..., 0] / np.pi))
    return TSModel.from_vertices(A, [[0.0], [b]], premises=[z], state_names=["x1", "x2"],
                                 validity=[(-X1MAX, X1MAX), (-4.0, 4.0)])


def _track(Kx: np.ndarray, a: Any, b: Any, ref: Any, T: float = 60.0,
           dt: float = 0.01) -> np.ndarray:
    """RK4 of the nonlinear plants (a, b arrays) with ξ' = ref − x1 and u = Σ_j h_j K_j [x; ξ]
    (memberships of z = sinc x1); returns the final states (N, 3)."""
    a, b, ref = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, float)) for v in (a, b, ref)))
    s = np.zeros((len(a), 3))

    def f(s: np.ndarray) -> np.ndarray:
        w1 = (np.sinc(s[:, 0] / np.pi) - ZLO) / (1.0 - ZLO)
        K = (1.0 - w1)[:, None] * Kx[0, 0] + w1[:, None] * Kx[1, 0]
        u = np.sum(K * s, axis=1)
        return np.stack([s[:, 1], a * np.sin(s[:, 0]) - 0.2 * s[:, 1] + b * u,
                         ref - s[:, 0]], axis=1)

    for _ in range(round(T / dt)):
        k1 = f(s)
        k2 = f(s + dt / 2 * k1)
        k3 = f(s + dt / 2 * k2)
        k4 = f(s + dt * k3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        assert np.all(np.abs(s[:, 0]) <= X1MAX) and np.all(np.abs(s[:, 1]) <= 4.0)
    return s


def test_augmented_matrices() -> None:
    m = plant(1.0, 2.0)
    C = np.array([[1.0, 0.5]])
    aug = ts.augment_integral(m, C)
    assert aug.n_states == 3 and aug.n_inputs == 1 and aug.n_vertices == 2
    for i in range(2):
        top = np.hstack([m.A[i], np.zeros((2, 1))])
        np.testing.assert_array_equal(aug.A[i], np.vstack([top, [[-1.0, -0.5, 0.0]]]))
        np.testing.assert_array_equal(aug.B[i], [[0.0], [2.0], [0.0]])
    assert aug.state_names == ("x1", "x2", "∫e0")
    # premises read the plant's states; the validity region leaves ξ free
    np.testing.assert_allclose(aug.premise_values(np.array([0.5, 0.0, 7.0])), [np.sinc(0.5 / np.pi)])
    assert aug.validity.contains(np.array([1.0, 3.0, 1e6]))
    assert not aug.validity.contains(np.array([1.3, 0.0, 0.0]))


def test_discrete_and_per_vertex_outputs() -> None:
    md = TSModel.from_vertices([np.eye(2), 2 * np.eye(2)], np.ones((2, 1)), dt=0.1)
    aug = ts.augment_integral(md, [[[1.0, 0.0]], [[0.0, 1.0]]])
    np.testing.assert_array_equal(aug.A[0][2], [-0.1, 0.0, 1.0])
    np.testing.assert_array_equal(aug.A[1][2], [0.0, -0.1, 1.0])
    assert aug.dt == 0.1


@pytest.fixture(scope="module")
def nominal() -> ts.PDCDesign:
    aug = ts.augment_integral(plant(1.0, 1.0), [[1.0, 0.0]])
    d = ts.pdc_synthesis(aug, decay_rate=0.3, max_gain=50.0)
    assert d.status == "feasible"
    return d


def test_constant_reference_zero_error_nonlinear_plant(nominal: ts.PDCDesign) -> None:
    # the nominal plant with two references, and a plant with other parameters (a, b) =
    # (1.6, 0.7): the integrator removes the steady-state error of the model mismatch too
    # (600 s: the default design's smaller gains settle the mismatched plant, which no
    # certificate covers, slower: error 1.8e-2 at 100 s, 1.5e-5 at 400 s)
    ref = np.array([0.5, -0.8, 0.5])
    s = _track(nominal.K, [1.0, 1.0, 1.6], [1.0, 1.0, 0.7], ref, T=600.0)
    np.testing.assert_allclose(s[:, 0], ref, rtol=1e-6)
    np.testing.assert_allclose(s[:, 1], 0.0, atol=1e-5)
    # the equilibrium is the plant's: a sin(x1) + b u = 0 at x1 = r
    w1 = (np.sinc(s[0, 0] / np.pi) - ZLO) / (1.0 - ZLO)
    u = ((1 - w1) * nominal.K[0, 0] + w1 * nominal.K[1, 0]) @ s[0]
    assert abs(np.sin(s[0, 0]) + u) < 1e-6


def test_without_the_integrator_the_error_stays(nominal: ts.PDCDesign) -> None:
    # the same design's state part with a feedforward computed for the nominal plant: on the
    # mismatched plant a steady-state error remains (what the integrator removes, above)
    Kx = nominal.K[:, :, :2]
    a, b, ref, dt = 1.6, 0.7, 0.5, 0.01
    x = np.zeros(2)
    uff = -np.sin(ref)  # the nominal plant's equilibrium input (a = b = 1)

    def f(x: np.ndarray) -> np.ndarray:
        w1 = (np.sinc(x[0] / np.pi) - ZLO) / (1.0 - ZLO)
        K = (1 - w1) * Kx[0, 0] + w1 * Kx[1, 0]
        u = uff + K @ (x - [ref, 0.0])
        return np.array([x[1], a * np.sin(x[0]) - 0.2 * x[1] + b * u])

    for _ in range(3000):
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert abs(f(x)).max() < 1e-6 and abs(x[0] - ref) > 1e-2


def test_robust_integral_design_tracks_every_plant_of_the_box() -> None:
    box = {"a": (0.5, 2.0), "b": (0.4, 1.5)}
    fam = ts.augment_integral(ts.with_parameters(plant, box), [[1.0, 0.0]])
    assert [p.name for p in fam.premises] == ["z", "a", "b"]
    d = ts.robust_pdc_synthesis(fam, schedule=["z"], decay_rate=0.1, max_gain=40.0)
    assert d.status == "feasible"
    rng = np.random.default_rng(0)
    a, b = rng.uniform(*box["a"], 12), rng.uniform(*box["b"], 12)
    s = _track(d.K_scheduled, a, b, 0.4)
    np.testing.assert_allclose(s[:, 0], 0.4, rtol=1e-6)


def test_discrete_ts_loop_tracks() -> None:
    # discrete TS model (Euler of the plant), memberships from x1, the TS loop itself
    m = plant(1.0, 1.0)
    Ts = 0.05
    md = TSModel(np.eye(2) + Ts * m.A, Ts * m.B, dt=Ts, premises=m.premises)
    aug = ts.augment_integral(md, [[1.0, 0.0]])
    d = ts.pdc_synthesis(aug, ts.Disk(0, 0.98))
    assert d.status == "feasible"
    s, ref = np.zeros(3), 0.3
    for _ in range(3000):
        h = aug.memberships(aug.premise_values(s))
        A, B = aug.blend_weights(h)
        u = np.tensordot(h, d.K, 1) @ s
        s = A @ s + B @ u + np.array([0.0, 0.0, Ts * ref])
    assert abs(s[0] - ref) < 1e-6 * ref


def test_bad_inputs() -> None:
    m = plant(1.0, 1.0)
    with pytest.raises(InvalidInputError, match="C_track must have shape"):
        ts.augment_integral(m, [[1.0, 0.0, 0.0]])
    with pytest.raises(InvalidInputError, match="C_track must have shape"):
        ts.augment_integral(m, np.ones((3, 1, 2)))
    with pytest.raises(InvalidInputError, match="model must be a TSModel"):
        ts.augment_integral(m.A, [[1.0, 0.0]])
