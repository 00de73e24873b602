"""Models without inputs (issue 28): ``TSModel.from_vertices(A)`` and
``from_sympy(rhs, states, [], box)`` give ``m = 0``; analysis and observers take them, every
synthesis refuses them with the front ends that do."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import tstoolbox as ts
from tstoolbox import InvalidInputError, TSModel

x1, x2 = sp.symbols("x1 x2")
A = [np.array([[-1.0, 1.0], [0.0, -2.0]]), np.array([[-1.0, 0.5], [-0.5, -3.0]])]


def test_from_vertices_without_B_is_an_autonomous_model() -> None:
    m = TSModel.from_vertices(A)
    assert (m.n_inputs, m.B.shape) == (0, (2, 2, 0))
    assert repr(m) == "TSModel(r=2, n=2, m=0, continuous, autonomous)"
    cert = ts.quadratic_stability(m)
    assert cert.status == "feasible"
    P = np.asarray(cert.P)  # the certificate: A_i' P + P A_i < 0 at every vertex
    assert all(np.linalg.eigvalsh(Ai.T @ P + P @ Ai).max() < 0 for Ai in A)
    C = np.array([[1.0, 0.0]])
    obs = ts.observer_synthesis(m, C, region=ts.HalfPlane(0.5))
    assert obs.status == "feasible"
    assert all(np.linalg.eigvals(Ai - Li @ C).real.max() < -0.5
               for Ai, Li in zip(A, np.asarray(obs.L), strict=True))
    unstable = TSModel.from_vertices([np.array([[0.5, 0.0], [0.0, -1.0]])])
    assert ts.quadratic_stability(unstable).status == "infeasible"


@pytest.mark.parametrize("design", [
    lambda m: ts.pdc_synthesis(m),
    lambda m: ts.max_decay_rate(m),
    lambda m: ts.output_feedback_synthesis(m, np.array([[1.0, 0.0]])),
])
def test_synthesis_refuses_an_autonomous_model_naming_what_takes_it(design) -> None:
    with pytest.raises(InvalidInputError, match=r"the model has no inputs \(m = 0.*a synthesis "
                       r"needs B.*observer_synthesis, quadratic_stability"):
        design(TSModel.from_vertices(A))
    # the fix named: give the model its inputs
    assert ts.pdc_synthesis(TSModel.from_vertices(A, np.array([[0.0], [1.0]]))).status == "feasible"


def test_from_sympy_without_inputs() -> None:
    rhs = [x2, -sp.sin(x1) - x2]
    m = ts.from_sympy(rhs, [x1, x2], [], {x1: (-1.0, 1.0), x2: (-2.0, 2.0)}, outputs=[x1])
    assert (m.n_inputs, m.n_vertices) == (0, 2)
    assert m.symbolic.reconstruction_error <= 1e-9
    rng = np.random.default_rng(0)
    X = rng.uniform([-1, -2], [1, 2], (500, 2))
    Az, _ = m.blend(m.premise_values(X))
    F = np.stack([X[:, 1], -np.sin(X[:, 0]) - X[:, 1]], axis=1)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", Az, X), F, atol=1e-12)
    assert ts.quadratic_stability(m).status == "feasible"
    assert ts.observer_synthesis(m, np.array([[1.0, 0.0]])).status == "feasible"
