"""Issue 22 item 5: ``discretize(model, Ts, input_delay=τ)`` — the exact augmented model of a
ZOH input delayed by τ, checked against a fine simulation of the delayed continuous system, and
a PDC design on it that stabilizes the delayed nonlinear plant (delay line simulated here)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError
from tstoolbox.model.discretize import delay_split


def _delayed_run(f, x0: np.ndarray, inputs: dict[int, np.ndarray], Ts: float, tau: float,
                 n_steps: int, control=None, rtol: float = 1e-12, stop=None
                 ) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """Integrate ``x' = f(x, u(t − τ))`` with ``u(t) = u_j`` on ``[j Ts, (j+1) Ts)``, split at
    every instant where ``floor((t − τ)/Ts)`` changes; ``inputs`` holds ``u_j`` (the past ones
    given, ``j < 0``); ``control(k, x_k, inputs)`` appends ``u_k`` at each sample. Returns the
    samples ``x_k`` (n_steps + 1, n), fewer when ``stop(x_k)`` ends the run."""
    xs = [np.asarray(x0, dtype=float)]
    x = xs[0]
    for k in range(n_steps):
        if control is not None:
            inputs[k] = np.atleast_1d(control(k, x, inputs))
        t0, t1 = k * Ts, (k + 1) * Ts
        cuts = sorted({t0, t1, *[j * Ts + tau for j in range(k - 3 - int(tau / Ts), k + 2)
                                 if t0 < j * Ts + tau < t1]})
        for a, b in itertools.pairwise(cuts):
            j = int(np.floor(((a + b) / 2 - tau) / Ts))
            uj = inputs[j]
            sol = solve_ivp(lambda t, s, uj=uj: f(s, uj), (a, b), x, rtol=rtol,
                            atol=rtol * 1e-2, method="DOP853")
            x = sol.y[:, -1]
        xs.append(x)
        if stop is not None and stop(x):
            break
    return np.array(xs), inputs


@pytest.mark.parametrize("tau", [0.04, 0.1, 0.13, 0.2, 0.25, 0.3])
def test_augmented_vertex_model_equals_fine_simulation(tau: float) -> None:
    rng = np.random.default_rng(7)
    n, m, Ts = 3, 2, 0.1
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    model = ts.TSModel.from_vertices([A], [B])
    d = ts.discretize(model, Ts, input_delay=tau)
    ell, frac = delay_split(Ts, tau)
    D = ell + (1 if frac > 0 else 0)
    assert d.n_states == n + D * m and d.discretization.input_delay == tau
    n_steps = 12
    inputs = {j: rng.normal(size=m) for j in range(-D - 2, n_steps)}
    x0 = rng.normal(size=n)
    xs, _ = _delayed_run(lambda x, u: A @ x + B @ u, x0, inputs, Ts, tau, n_steps)
    xi = np.concatenate([x0, *[inputs[-lag] for lag in range(D, 0, -1)]])
    for k in range(n_steps):
        xi = d.A[0] @ xi + d.B[0] @ inputs[k]
        np.testing.assert_allclose(xi[:n], xs[k + 1], rtol=1e-8, atol=1e-9 * np.abs(xs).max())
        # the delay line: the last D inputs, oldest first
        want = [inputs[k + 1 - lag] for lag in range(D, 0, -1)]
        assert np.array_equal(xi[n:], np.concatenate(want) if want else np.zeros(0))


def test_delay_split_and_refusals() -> None:
    assert delay_split(0.1, 0.3) == (3, 0.0)
    ell, fr = delay_split(0.1, 0.13)
    assert ell == 1 and abs(fr - 0.03) < 1e-15
    m = ts.TSModel.from_vertices([[[0.0]]], [[1.0]])
    with pytest.raises(InvalidInputError, match="input_delay"):
        ts.discretize(m, 0.1, input_delay=-0.1)
    with pytest.raises(InvalidInputError, match="method='zoh'"):
        ts.discretize(m, 0.1, "euler", input_delay=0.1)
    assert ts.discretize(m, 0.1, input_delay=0.0).n_states == 1


A_PEND = 10.0   # x1' = x2, x2' = a sin(x1) − 0.1 x2 + u (inverted pendulum, |x1| ≤ 1.2)


@pytest.fixture(scope="module")
def pendulum() -> ts.TSModel:
    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, A_PEND * sp.sin(x1) - 0.1 * x2 + u], [x1, x2], [u],
                         {x1: (-1.2, 1.2), x2: (-4, 4)})


def _pdc_run(model: ts.TSModel, K: np.ndarray, Ts: float, tau: float, D: int, n_steps: int):
    """The delayed nonlinear plant under u_k = Σ h_i(z(x_k)) K_i ξ_k, ξ_k = (x_k, last D
    inputs): memberships written here (z = sinc(x1), vertex 0 at the lower bound)."""
    lo, hi = model.premises[0].bounds

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.array([x[1], A_PEND * np.sin(x[0]) - 0.1 * x[1] + u[0]])

    def control(k: int, x: np.ndarray, inputs: dict) -> np.ndarray:
        z = np.sinc(x[0] / np.pi)
        h = np.array([(hi - z) / (hi - lo), (z - lo) / (hi - lo)])
        xi = np.concatenate([x, *[inputs[k - lag] for lag in range(D, 0, -1)]])
        return np.tensordot(h, K, 1) @ xi

    inputs = {j: np.zeros(1) for j in range(-D - 2, 0)}
    return _delayed_run(f, np.array([0.5, 0.0]), inputs, Ts, tau, n_steps, control, rtol=1e-9,
                        stop=lambda x: bool(np.any(np.abs(x) > [1.2, 4.0])))[0]


def test_pdc_on_the_augmented_model_stabilizes_the_delayed_plant(pendulum: ts.TSModel) -> None:
    Ts, tau = 0.05, 0.125                      # two and a half samples of delay
    d = ts.discretize(pendulum, Ts, input_delay=tau)
    D = d.n_states - 2
    assert D == 3
    design = ts.pdc_synthesis(d, decay_rate=1.0)
    assert design.status == "feasible", design.summary()
    xs = _pdc_run(pendulum, np.asarray(design.K), Ts, tau, D, 100)
    assert len(xs) == 101
    assert np.all(np.abs(xs[:, 0]) <= 1.2) and np.all(np.abs(xs[:, 1]) <= 4.0)
    assert np.abs(xs[-1]).max() < 1e-2 * 0.5
    # the same requirement designed without the delay does not survive it
    d0 = ts.discretize(pendulum, Ts)
    K0 = np.asarray(ts.pdc_synthesis(d0, decay_rate=1.0).K)
    K0 = np.concatenate([K0, np.zeros((2, 1, D))], axis=-1)
    with np.errstate(all="ignore"):
        xs0 = _pdc_run(pendulum, K0, Ts, tau, D, 100)
    assert len(xs0) < 101 or np.abs(xs0[-1]).max() >= 1e-2 * 0.5
