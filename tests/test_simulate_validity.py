"""simulate reports exits from the model's validity region, not only from the premise box
(issue 26 item 2): a run can leave the region where the certificates hold while its premises
stay in their bounds."""

from __future__ import annotations

import numpy as np
import pytest

from tstoolbox import InvalidInputError, PDCController, Premise, TSModel, ValidityRegion, simulate


def model_with_validity() -> tuple[TSModel, np.ndarray]:
    """x1' = x2, x2' = a(x1) x1 + u, premise z = x1 on [-1, 1]; valid on |x1| <= 0.5, |x2| <= 2."""
    z = Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    A = np.array([[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]]])
    model = TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[z],
                    validity=[(-0.5, 0.5), (-2.0, 2.0)], state_names=["angle", "rate"])
    return model, np.array([[[-1.0, -2.0]], [[-3.0, -2.0]]])


def test_exit_from_the_validity_box_inside_the_premise_box_is_reported():
    model, K = model_with_validity()
    pdc = PDCController(model, K)
    x0 = [[0.3, 1.0], [0.1, 0.0], [0.0, -2.5]]
    res = simulate(model, pdc, x0, T=5.0, n_sub=1)
    assert res.left_box.tolist() == [False, False, False]  # the premise box never left ...
    assert res.left_validity.tolist() == [True, False, True]  # ... the validity region was
    assert np.isnan(res.validity_exit_time[1]) and res.validity_exit_time[2] == 0.0
    # run 0 crosses x1 = 0.5 between two integration steps (n_sub=1: every step is recorded)
    k = int(np.flatnonzero(res.t == res.validity_exit_time[0])[0])
    assert res.x[0, k - 1, 0] <= 0.5 < res.x[0, k, 0] < 1.0
    assert np.abs(res.x[0, :, 0]).max() < 1.0  # premise in its box the whole time
    assert res.validity_exit_state.tolist() == [0, -1, 1]
    assert [res._face_text(i) for i in (0, 2)] == ["angle ≤ 0.5", "rate ≥ -2"]
    text = res.summary()
    assert "2/3 runs left it" in text and "run 0: left at t=" in text
    assert "angle ≤ 0.5 (premises still in their box)" in text
    assert "2/3 left the validity region" in repr(res)
    assert res.stayed_in_box.all() and res.stayed_valid.tolist() == [False, True, False]


def test_validity_of_the_controller_model_on_a_nonlinear_plant_and_a_polytope():
    model, K = model_with_validity()
    pdc = PDCController(model, K)
    f = lambda x, u: np.stack([x[:, 1], np.sin(x[:, 0]) + u[:, 0]], axis=1)  # noqa: E731
    res = simulate(f, pdc, [[0.3, 1.0], [0.1, 0.0]], T=3.0, output_dt=0.01)  # the controller's model's region
    assert res.validity is model.validity and res.left_validity.tolist() == [True, False]
    # a polytope given by hand: |x1 + x2| <= 0.5; its faces are not along one state
    poly = ValidityRegion([[1.0, 1.0], [-1.0, -1.0]], [0.5, 0.5])
    res = simulate(f, pdc, [[0.3, 1.0], [0.1, 0.0]], T=3.0, output_dt=0.01, validity=poly)
    assert res.left_validity.tolist() == [True, False] and res.validity_exit_time[0] == 0.0
    assert res.validity_exit_face[0] == 0 and res.validity_exit_state[0] == -1
    assert "half-space 0 of H x ≤ b" in res.summary()


def test_no_validity_is_said_and_a_wrong_one_refused():
    z = Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    m = TSModel(np.zeros((2, 1, 1)), np.ones((2, 1, 1)), premises=[z])
    res = simulate(m, PDCController(m, -np.ones((2, 1, 1))), [0.5], T=1.0, output_dt=0.01)
    assert res.validity is None and not res.left_validity.any()
    assert "validity region: none known" in res.summary()
    with pytest.raises(InvalidInputError, match="validity"):
        simulate(m, PDCController(m, -np.ones((2, 1, 1))), [0.5], T=1.0, validity=[(-1, 1), (-1, 1)])


def test_exit_time_does_not_depend_on_the_scale_of_the_state():
    # x' = u = -x + 1 from 0 reaches 0.5 at t = ln 2; scaled by 1e8 the same exit time
    for s in (1.0, 1e8, 1e-8):
        m = TSModel.from_vertices([[[0.0]]], [[1.0]], validity=[(-0.5 * s, 0.5 * s)])
        res = simulate(m, lambda t, x, s=s: -x + s, [0.0], T=2.0, output_dt=1e-3, n_sub=1)
        assert res.validity_exit_time[0] == pytest.approx(np.log(2.0), abs=1.5e-3)
