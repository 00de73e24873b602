"""The pipeline's second opinion (tstoolbox/lmi/engine/pipeline.py, step 8): with solver="auto", an
answer that is still "inaccurate" is solved once more by another solver and the better-ranked
verdict is kept; a solver the user names is used alone.

The example is a marginal one: Tanaka–Wang conditions on a 2-rule plant whose input matrix
changes sign (a seeded random plant, rounded to 6 digits), where the best margin is t* = 0
(homogeneous conditions), so that "infeasible" needs a dual certificate bounding every
solution's relative margin below 1e-7. Clarabel's duals do not reach that bound (2.6e-7),
CVXOPT's do (1.8e-8)."""

from __future__ import annotations

import numpy as np
import pytest

from tstoolbox import Premise, SolveOptions, TSModel, pdc_synthesis
from tstoolbox.lmi.engine.pipeline import SECOND_OPINION

A = np.array([[[-0.44, -1.17], [1.74, -0.5]], [[0.33, -0.26], [1.58, 1.32]]])
B = np.array([[[0.0], [0.63]], [[0.0], [-2.2]]])


@pytest.fixture(scope="module")
def model() -> TSModel:
    return TSModel.from_vertices(A, B, premises=[Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])])


A2 = np.array([[[1.192244, -1.266096], [-0.493515, -0.892566]],
               [[-0.531942, -0.69261], [-0.120541, -0.017247]]])
B2 = np.array([[[0.0], [-0.040985]], [[0.0], [0.555524]]])


def test_an_inaccurate_automatic_answer_gets_a_second_opinion(monkeypatch) -> None:
    import tstoolbox.lmi.engine.pipeline as pipeline

    model = TSModel.from_vertices(
        A2, B2, premises=[Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])])
    # Clarabel's answers in the first coordinates are "inaccurate"; in the equivariant ones of
    # the units retry it gives a checked Farkas certificate itself (issue "units")
    retried = pdc_synthesis(model, relaxation="tanaka-wang", solver="clarabel")
    assert retried.status == "infeasible" and "equivariant" in retried.certificate.message
    assert retried.certificate.dual is not None and retried.certificate.dual.passed
    # without that retry: the second opinion
    monkeypatch.setattr(pipeline, "_retry_equivariant",
                        lambda run, problem, sol, scaling, t0: (sol, scaling))
    alone = pdc_synthesis(model, relaxation="tanaka-wang", solver="clarabel")
    assert alone.status == "inaccurate" and "Second opinion" not in alone.certificate.message
    assert alone.certificate.dual is not None and not alone.certificate.dual.passed
    auto = pdc_synthesis(model, relaxation="tanaka-wang")
    c = auto.certificate
    assert auto.status == "infeasible", c.summary()
    assert c.dual is not None and c.dual.passed and c.dual.margin_bound <= c.required_margin
    assert "Second opinion after an 'inaccurate' answer" in c.message
    assert c.solver.endswith(SECOND_OPINION[0])
    # the bound is made of the residuals (homogeneous conditions: no constant part)
    assert c.dual.residual <= c.dual.margin_bound and np.isnan(c.dual.value)


def test_a_confident_answer_is_not_asked_again(model: TSModel) -> None:
    d = pdc_synthesis(model, relaxation="tanaka-wang")
    assert d.status == "infeasible" and "Second opinion" not in d.certificate.message
    opts = SolveOptions(solver="clarabel")
    assert "Second opinion" not in pdc_synthesis(model, relaxation="liu-zhang", options=opts).certificate.message
