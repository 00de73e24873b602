"""Verdicts that must not depend on units (issue "units"): pdc_synthesis with an x0 point and
an input bound, on a 2-state, 2-vertex discrete model (Disk(0, 0.9), ‖u‖ ≤ 10).

In SI units the design is feasible, and with a validity slab that keeps the invariant
ellipsoid inside (the default) it is Farkas-infeasible. Before the fix the same problems in
other units came back "inaccurate": a state in units 10³ got the input scale 10⁴ from
partially balanced data (LAPACK ``gebal``), which left the input bound's ``μ² S⁻²`` at 10⁻⁶
next to ``X̃ ~ 10⁻²``; a state in units 10⁻⁶ needed ``X₂₂ ~ 10¹²`` against the normalization
``X ⪯ 10⁴ I`` stated in the user's states. Now an "inaccurate" answer is solved once more in
the pipeline's *equivariant* coordinates (`equivariant_scaling`: the same solved problem,
normalizations included, in every unit)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.engine.pipeline import equivariant_scaling
from tstoolbox.lmi.problems.pdc import PDCProblem

A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
X0 = np.array([1.0, 0.0])
H = np.array([[0.0, 1.0], [0.0, -1.0]])


def _model(t: list[float], s: float = 1.0, slab: bool = False) -> ts.TSModel:
    """The model in states x̃ = x / t and inputs ũ = u / s."""
    tt = np.asarray(t, dtype=float)
    kw = {"validity": ts.ValidityRegion(H * tt[None, :], [0.3, 0.3])} if slab else {}
    return ts.TSModel.from_vertices(A * tt[None, None, :] / tt[None, :, None],
                                    B / tt[None, :, None] * s, dt=0.1, **kw)


def _design(t: list[float], s: float = 1.0, slab: bool = False, **kw: object) -> ts.PDCDesign:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ts.pdc_synthesis(_model(t, s, slab), ts.Disk(0.0, 0.9), x0=X0 / np.asarray(t),
                                input_bound=10.0 / s, objective="margin", **kw)


# the units (each state alone and both) that came back "inaccurate" before, per solver
CASES = [
    *[("auto", t) for t in ([1e-10, 1.0], [1.0, 1e-10], [1.0, 1e-6], [1.0, 1e3], [1.0, 1e6],
                            [1e10, 1.0], [1.0, 1e10])],
    *[("ipm", t) for t in ([1e-10, 1e-10], [1.0, 1e6], [1e10, 1e10])],
    *[("clarabel", t) for t in ([1e-6, 1.0], [1e3, 1e3], [1.0, 1e10])],
]


@pytest.mark.parametrize(("solver", "t"), CASES)
def test_feasible_x0_input_bound_design_in_every_unit(solver: str, t: list[float]) -> None:
    d = _design(t, solver=solver)
    assert d.status == "feasible", d.certificate.summary()
    assert d.certificate.margin >= 1e-5  # (1.3e-3 in SI units; 4e-5 … 1.6e-3 in the others)
    G = d.model.A + d.model.B @ d.K  # the vertex closed loops, in the user's units
    assert np.abs(np.linalg.eigvals(G)).max() < 0.9


@pytest.mark.parametrize("t", [[1e10, 1e10], [1.0, 1e-10], [1e-6, 1.0]])
def test_infeasible_slab_design_in_every_unit(t: list[float]) -> None:
    """Keeping the invariant ellipsoid of x0 inside the slab |x₂| ≤ 0.3 is impossible: a
    checked Farkas proof in every unit (uniform ×1e10 was "inaccurate")."""
    d = _design(t, slab=True)
    assert d.status == "infeasible", d.certificate.summary()
    assert "Farkas" in d.certificate.message


def test_equivariant_coordinates_give_the_same_solved_problem() -> None:
    """The coordinates of the units retry map the problem in any units to the same numbers."""
    def solved(t: list[float], s: float) -> tuple[np.ndarray, ...]:
        tt = np.asarray(t)
        p = PDCProblem(_model(t, s), ts.Disk(0.0, 0.9), x0=X0 / tt, input_bound=10.0 / s)
        d = equivariant_scaling(p, p.data()).apply(p.data())
        assert d.solved_frame
        return d.A, d.B, d["x0 point"]

    ref = solved([1.0, 1.0], 1.0)
    for t, s in (([1.0, 1e-6], 1.0), ([1e10, 1.0], 1.0), ([1e3, 1e3], 1e6)):
        for a, b in zip(solved(t, s), ref, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-12)
