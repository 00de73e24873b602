"""PDCController: the blended law against a hand-written sum, vectorization, validation, bounds."""

from __future__ import annotations

import numpy as np
import pytest

from tstoolbox import (
    InvalidInputError,
    OutOfBoundsError,
    PDCController,
    Premise,
    TSModel,
    pdc_synthesis,
)


def model_2p(seed: int = 0) -> TSModel:
    rng = np.random.default_rng(seed)
    prem = [
        Premise("a", (-1.0, 2.0), func=lambda x, e: x[..., 0]),
        Premise("b", (0.0, 1.0), func=lambda x, e: np.sin(x[..., 1]) ** 2),
    ]
    return TSModel(rng.normal(size=(4, 3, 3)), rng.normal(size=(4, 3, 2)), premises=prem)


def test_law_equals_the_sum_over_vertices_written_out():
    m = model_2p()
    K = np.random.default_rng(1).normal(size=(4, 2, 3))
    pdc = PDCController(m, K)
    rng = np.random.default_rng(2)
    x = rng.uniform([-1, -3, -5], [2, 3, 5], size=(200, 3))
    u = pdc(x)
    assert u.shape == (200, 2)
    for xi, ui in zip(x[:20], u[:20], strict=True):
        # independent: weights from the formula w^1 = (z - lo)/(hi - lo), paper vertex order
        a, b = xi[0], np.sin(xi[1]) ** 2
        wa, wb = (a + 1) / 3, b
        h = [(1 - wa) * (1 - wb), (1 - wa) * wb, wa * (1 - wb), wa * wb]
        np.testing.assert_allclose(ui, sum(h[j] * K[j] @ xi for j in range(4)), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pdc(x[5]), u[5])  # single state (n,) -> (m,)
    assert pdc(x.reshape(10, 20, 3)).shape == (10, 20, 2)
    np.testing.assert_allclose(pdc.gain(x) @ x[:, :, None], u[:, :, None], atol=1e-12)


def test_explicit_premises_override_and_memberships():
    m = model_2p()
    pdc = PDCController(m, np.ones((4, 2, 3)))
    h = pdc.memberships([0.0, 0.0, 0.0], z=[2.0, 1.0])  # corner (hi, hi) = vertex 3
    np.testing.assert_allclose(h, [0, 0, 0, 1])
    np.testing.assert_allclose(pdc.memberships(np.zeros((5, 3)), z=[0.5, 0.5]).sum(axis=1), 1.0)
    with pytest.raises(InvalidInputError, match="z must have shape"):
        pdc(np.zeros((5, 3)), z=np.zeros((4, 2)))


def test_out_of_bounds_is_refused_not_clipped():
    m = model_2p()
    pdc = PDCController(m, np.ones((4, 2, 3)))
    with pytest.raises(OutOfBoundsError, match="'a'"):
        pdc([2.5, 0.0, 0.0])
    # evaluate(check=False) is the multi-affine formula beyond the box, not a clipped value
    y = np.array([2.5, 0.3, 1.0])
    a, b = 2.5, np.sin(0.3) ** 2
    wa = (a + 1) / 3  # > 1
    h = [(1 - wa) * (1 - b), (1 - wa) * b, wa * (1 - b), wa * b]
    np.testing.assert_allclose(pdc.evaluate(y, check=False), sum(h[j] * pdc.K[j] @ y for j in range(4)))
    assert pdc.in_bounds([[0.0, 0.5], [2.5, 0.5], [0.0, -0.1]]).tolist() == [True, False, False]


def test_state_index_and_premise_fn_like_the_pendubot():
    # The pendubot measures 9 signals: 8 states, then a heading used only by the premises.
    prem = [Premise("cos", (-1, 1)), Premise("sin", (-1, 1))]
    rng = np.random.default_rng(3)
    m = TSModel(rng.normal(size=(4, 8, 8)), rng.normal(size=(4, 8, 2)), premises=prem)
    K = rng.normal(size=(4, 2, 8))
    pdc = PDCController(
        m, K, state_index=range(8), n_measured=9,
        premise_fn=lambda y: np.stack([np.cos(y[..., 8]), np.sin(y[..., 8])], axis=-1),
    )
    assert pdc.n_measured == 9
    y = rng.normal(size=(7, 9))
    z = np.stack([np.cos(y[:, 8]), np.sin(y[:, 8])], axis=1)
    want = np.einsum("nr,rij,nj->ni", m.memberships(z), K, y[:, :8])
    np.testing.assert_allclose(pdc(y), want, atol=1e-12)
    with pytest.raises(InvalidInputError, match=r"shape \(9,\) or \(N, 9\)"):
        pdc(y[:, :8])
    with pytest.raises(InvalidInputError, match="state_index"):
        PDCController(m, K, state_index=[0, 1])
    with pytest.raises(InvalidInputError, match="n_measured"):
        PDCController(m, K, state_index=range(8), n_measured=5)
    with pytest.raises(InvalidInputError, match="premise_fn"):
        PDCController(m, K, premise_fn=lambda y: y[..., :1], state_index=range(8), n_measured=9)(y)
    # premises that read an exogenous signal e cannot come from the state: a clear error
    exo = [Premise(q.name, q.bounds, func=lambda x, e: np.cos(np.asarray(e)[..., 0])) for q in prem]
    m_exo = m.replace(premises=tuple(exo))
    with pytest.raises(InvalidInputError, match="exogenous signals"):
        PDCController(m_exo, K)(y[:, :8])
    np.testing.assert_allclose(PDCController(m_exo, K)(y[:, :8], z=z), want, atol=1e-12)


def test_validation_names_the_argument():
    m = model_2p()
    with pytest.raises(InvalidInputError, match=r"K must have shape \(r, m, n\) = \(4, 2, 3\)"):
        PDCController(m, np.ones((4, 3, 2)))
    with pytest.raises(InvalidInputError, match="finite"):
        PDCController(m, np.full((4, 2, 3), np.nan))
    with pytest.raises(InvalidInputError, match="TSModel"):
        PDCController("model", np.ones((4, 2, 3)))  # type: ignore[arg-type]
    no_prem = TSModel(np.zeros((2, 1, 1)), np.ones((2, 1, 1)))
    with pytest.raises(InvalidInputError, match="no premises"):
        PDCController(no_prem, np.zeros((2, 1, 1)))
    nofunc = TSModel(np.zeros((2, 1, 1)), np.ones((2, 1, 1)), premises=[Premise("z", (0, 1))])
    with pytest.raises(InvalidInputError, match="have no func"):
        PDCController(nofunc, np.zeros((2, 1, 1)))([0.5])
    with pytest.raises(InvalidInputError, match="finite"):
        PDCController(m, np.ones((4, 2, 3)))([np.nan, 0, 0])
    # a linear model (one vertex, no premises) is plain state feedback
    lin = PDCController(TSModel.from_vertices([[[1.0]]], [[1.0]]), [[-2.0]])
    assert lin([3.0]).tolist() == [-6.0]


def test_accepts_a_design_and_refuses_one_without_gains():
    A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
    prem = [Premise("z", (-1.0, 1.0), func=lambda x, e: x[..., 0])]
    m = TSModel(A, B, dt=0.1, premises=prem)
    design = pdc_synthesis(m)
    pdc = PDCController(m, design)
    np.testing.assert_array_equal(pdc.K, design.K)
    assert pdc.dt == 0.1 and pdc.is_discrete

    class Infeasible:
        K = None
        status = "infeasible"

    with pytest.raises(InvalidInputError, match="infeasible"):
        PDCController(m, Infeasible())
    assert "PDCController(r=2, n=2, m=1, dt=0.1" in repr(pdc)
    assert not pdc.K.flags.writeable
