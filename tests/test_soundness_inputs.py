"""Misuse paths of issue 9 (points 3 and 4): wrong-domain regions, complex or huge data, bad
solver settings, missing solver modules, unwritable output paths — each a clear error raised
before any solve, naming the argument and what is accepted."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox import ConicSector, Disk, HalfPlane, TSModel, VerticalStrip
from tstoolbox.errors import InvalidInputError, SolverError

A2 = np.array([[[0.0, 1.0], [2.0, -1.0]], [[0.0, 1.0], [-1.0, -1.0]]])
B2 = np.array([[[0.0], [1.0]], [[0.0], [0.5]]])
CONT = TSModel.from_vertices(A2, B2)
DISC = ts.discretize(CONT, 0.1)
K2 = np.array([[[-4.0, -3.0]], [[-5.0, -3.0]]])


@pytest.mark.parametrize("region", [HalfPlane(0.5), ConicSector(math.pi / 4),
                                    VerticalStrip(-1.0, 0.5), Disk(0, 0.9) & HalfPlane(-0.5)])
def test_s_plane_regions_are_refused_on_a_discrete_model(region) -> None:
    for call in (lambda: ts.pdc_synthesis(DISC, region),
                 lambda: ts.quadratic_stability(DISC, region),
                 lambda: ts.verify_pdc(DISC, K2 * 0.1, region)):
        with pytest.raises(InvalidInputError, match=r"continuous-time .*decay_rate"):
            call()


def test_a_disk_reaching_into_the_right_half_plane_is_refused_on_a_continuous_model() -> None:
    with pytest.raises(InvalidInputError, match=r"reaches into Re s >= 0.*dt="):
        ts.pdc_synthesis(CONT, Disk(0.0, 1.0))
    with pytest.raises(InvalidInputError, match=r"reaches into Re s >= 0"):
        ts.verify_pdc(CONT, K2, Disk(-0.5, 1.0))
    # plain D-stability analysis may ask about any disk (Chilali–Gahinet pole location)
    assert ts.quadratic_stability(CONT, Disk(0.0, 5.0)).region == Disk(0.0, 5.0)
    # inside the left half-plane, or bounded by a half-plane: meant, accepted
    assert ts.pdc_synthesis(CONT, Disk(-3.0, 2.5)).status == "feasible"
    assert ts.pdc_synthesis(CONT, Disk(0.0, 20.0) & HalfPlane(0.5)).status == "feasible"


def test_synthesis_intersects_a_region_outside_the_stability_region_and_says_so() -> None:
    d = ts.pdc_synthesis(DISC, Disk(0.0, 1.5))
    assert d.status == "feasible" and d.region == Disk(0.0, 1.0)
    assert "not inside the stability region" in d.certificate.message
    assert np.abs(d.closed_loop_poles).max() < 1.0
    d = ts.pdc_synthesis(CONT, VerticalStrip(-5.0, 2.0))
    assert d.status == "feasible" and "intersection" in d.certificate.message
    assert d.closed_loop_poles.real.max() < 0.0
    # analysis keeps the region as asked (a radius above 1 is a meaningful question there)
    c = ts.quadratic_stability(DISC, Disk(0.0, 1.5))
    assert c.region == Disk(0.0, 1.5)


def test_decay_rate_in_both_domains_and_the_deadbeat_message() -> None:
    d = ts.pdc_synthesis(DISC, decay_rate=0.5)
    assert d.status == "feasible"
    assert np.abs(d.closed_loop_poles).max() < math.exp(-0.5 * 0.1)
    with pytest.raises(InvalidInputError, match=r"decay_rate = 1e\+06 .*deadbeat"):
        ts.pdc_synthesis(DISC, decay_rate=1e6)


def test_complex_data_is_refused_not_truncated() -> None:
    with pytest.raises(InvalidInputError, match="A must be real"):
        TSModel.from_vertices(A2 + 1e-3j, B2)
    with pytest.raises(InvalidInputError, match="K must be real"):
        ts.verify_pdc(CONT, K2 + 0.5j)
    # a zero imaginary part loses nothing: accepted
    assert TSModel.from_vertices(A2 + 0j, B2).A.dtype == float


def test_huge_finite_data_is_refused_with_a_message() -> None:
    with pytest.raises(InvalidInputError, match=r"K has an entry of magnitude 5e\+200 at index \(1, 0, 0\)"):
        ts.verify_pdc(CONT, K2 * 1e200)
    with pytest.raises(InvalidInputError, match=r"A has an entry of magnitude"):
        TSModel.from_vertices(A2 * 1e150, B2)
    # 1e±10 is fine
    assert ts.verify_pdc(TSModel.from_vertices(A2, B2 * 1e-10), K2 * 1e10).status == "feasible"


@pytest.mark.parametrize(("backend", "solver", "settings", "match"), [
    ("native", "ipm", {"maxiter": 5}, r"'maxiter' is not a setting of the ipm solver \(did you mean 'max_iter'\?\)"),
    ("native", "ipm", {"max_iter": "x"}, r"solver_settings\['max_iter'\] .* non-negative integer"),
    ("native", "clarabel", {"maxiter": 5}, r"'maxiter' is not a setting of the clarabel .*max_iter"),
    ("native", "clarabel", {"max_iter": "x"}, r"solver_settings\['max_iter'\]"),
    ("native", "cvxopt", {"max_iters": 5}, r"did you mean 'maxiters'"),
    ("cvxpy", "scs", {"eps": 1e-6}, r"'eps' is not a setting of the scs solver"),
    ("cvxpy", "clarabel", {"tol_gap_abs": True}, r"finite real number"),
    ("native", "ipm", [("max_iter", 5)], r"solver_settings must be a dict"),
])
def test_solver_settings_are_checked_before_the_solve(backend, solver, settings, match) -> None:
    with pytest.raises(InvalidInputError, match=match):
        ts.quadratic_stability(CONT, backend=backend, solver=solver, solver_settings=settings)


def test_valid_solver_settings_still_work() -> None:
    d = ts.pdc_synthesis(DISC, solver="ipm", solver_settings={"max_iter": 60})
    assert d.status == "feasible"
    d = ts.pdc_synthesis(DISC, solver="clarabel", solver_settings={"max_iter": 80})
    assert d.status == "feasible"


def test_verbose_must_be_bool() -> None:
    with pytest.raises(InvalidInputError, match="verbose must be True or False"):
        ts.quadratic_stability(CONT, verbose="yes")


def test_missing_solver_module_is_a_solver_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "clarabel", None)  # import clarabel → ImportError
    with pytest.raises(SolverError, match=r"needs the Python package 'clarabel'.*pip install"):
        ts.quadratic_stability(CONT, solver="clarabel")


def test_discretize_with_a_huge_sample_time_names_Ts() -> None:
    with pytest.raises(InvalidInputError, match=r"Ts = 1e\+06 s is too long .* overflow"):
        ts.discretize(CONT, 1e6)


def test_output_path_whose_parent_cannot_be_created(tmp_path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    model = TSModel.from_vertices(DISC.A, DISC.B, dt=DISC.dt,
                                  premises=[ts.Premise("z", bounds=(-1.0, 1.0))])
    with pytest.raises(InvalidInputError, match=r"directory .* cannot be created"):
        ts.export_c_header(model, K2 * 0.1, blocker / "sub" / "pdc.h")
