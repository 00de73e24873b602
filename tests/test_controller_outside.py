"""PDCController(outside=...): the law outside the premise box follows an explicit policy
(issue 29 item 5) — raise by default, clip or hold-last on request, counted."""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts


def _x1(x, e=None):
    return x[..., 0]


def _model() -> ts.TSModel:
    A = np.array([[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]]])
    return ts.TSModel(A, np.array([[[0.0], [1.0]]] * 2),
                      premises=[ts.Premise("x1", (-1.0, 1.0), func=_x1)])


K = np.array([[[-1.0, -2.0]], [[-3.0, -2.0]]])


def test_default_raises_and_bad_policy_is_refused():
    pdc = ts.PDCController(_model(), K)
    assert pdc.outside == "raise"
    with pytest.raises(ts.OutOfBoundsError):
        pdc([1.5, 0.0])
    with pytest.raises(ts.InvalidInputError, match="outside must be one of"):
        ts.PDCController(_model(), K, outside="extend")


def test_clip_uses_the_clipped_premises_and_counts():
    pdc = ts.PDCController(_model(), K, outside="clip")
    x = np.array([[1.5, 0.3], [0.2, 0.1], [-4.0, 1.0]])
    u = pdc(x)
    h = _model().memberships(np.clip(x[:, :1], -1.0, 1.0))          # by hand
    want = np.einsum("ni,imk,nk->nm", h, K, x)
    assert np.allclose(u, want, rtol=1e-14, atol=0)
    assert pdc.outside_count == 2
    pdc.reset()
    assert pdc.outside_count == 0


def test_hold_uses_the_last_premises_inside():
    pdc = ts.PDCController(_model(), K, outside="hold")
    with pytest.raises(ts.OutOfBoundsError, match="no earlier value"):
        pdc([2.0, 0.0])
    u_in = pdc(np.array([[0.4, 0.0], [-0.2, 1.0]]))
    u = pdc(np.array([[3.0, 0.5], [-0.1, 1.0]]))                 # row 0 out: holds z = 0.4
    h0 = _model().memberships([[0.4]])[0]
    assert np.allclose(u[0], np.tensordot(h0, K, 1) @ [3.0, 0.5], rtol=1e-14)
    assert np.allclose(u[1], ts.PDCController(_model(), K)([-0.1, 1.0]), rtol=1e-14)
    assert pdc.outside_count == 1 and u_in.shape == (2, 1)


def test_simulation_counts_the_policy_per_run():
    """on_exit="continue": a run that leaves the box has its law evaluated with the policy
    (counted), one that stays has none; the recorded input is the clipped law's."""
    model = _model()
    x0 = [[0.95, 2.0], [0.1, 0.0]]
    clip = ts.PDCController(model, K, outside="clip")
    res = ts.simulate(model, clip, x0, T=2.0, dt=0.05, on_exit="continue")
    assert res.left_box.tolist() == [True, False]
    counts = res.controller_outside
    assert counts is not None and counts[0] > 0 and counts[1] == 0
    k = int(np.argmax(np.abs(res.x[0, :-1, 0]) > 1.0))              # a sample outside the box
    xk = res.x[0, k]
    h = model.memberships(np.clip(xk[:1], -1.0, 1.0)[None])[0]
    assert np.allclose(res.u[0, k], np.tensordot(h, K, 1) @ xk, rtol=1e-12)
    plain = ts.simulate(model, ts.PDCController(model, K), x0, T=2.0, dt=0.05,
                        on_exit="continue")
    assert plain.controller_outside is None
    assert not np.allclose(plain.u[0], res.u[0], equal_nan=True)     # the policy changed it
