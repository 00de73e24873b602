"""User subclasses of the base classes work in every front end without editing toolbox files."""

from __future__ import annotations

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.backends import BACKENDS, register_backend, resolve
from tstoolbox.lmi.backends.base import Backend, SolveResult
from tstoolbox.lmi.blocks.relaxations import get_relaxation, register_relaxation
from tstoolbox.lmi.engine.relaxation import Combination, Relaxation

A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
MODEL = ts.TSModel.from_vertices(A, B, dt=0.1)


class HalfTW(Relaxation):
    """Tanaka–Wang written by a user: Υ_ii ≺ 0 and Υ_ij + Υ_ji ≺ 0 (i < j)."""

    name = "user-tw"
    description = "user's copy of Tanaka–Wang"

    def combinations(self, r, implied=lambda i, j: False):
        out = [Combination(f"({i},{i})", ((i, i, 1.0),)) for i in range(r)]
        out += [Combination(f"({i},{j})+({j},{i})", ((i, j, 1.0), (j, i, 1.0)))
                for i in range(r) for j in range(i + 1, r)]
        return out


def test_user_relaxation_in_every_front_end():
    d = ts.pdc_synthesis(MODEL, ts.Disk(0, 0.9), relaxation=HalfTW())
    ref = ts.pdc_synthesis(MODEL, ts.Disk(0, 0.9), relaxation="tanaka-wang")
    assert d.status == ref.status == "feasible"
    assert d.relaxation == d.certificate.conditions == "user-tw"
    assert len(d.certificate.lmis) == len(ref.certificate.lmis)
    c = ts.verify_pdc(MODEL, d.K, ts.Disk(0, 0.9), relaxation=HalfTW())
    assert c.status == "feasible" and c.conditions == "user-tw"
    fmap = ts.feasibility_map(lambda a: ts.TSModel.from_vertices(A * a, B, dt=0.1),
                              {"a": [1.0, 1.02]}, [HalfTW()], executor="serial", progress=False)
    assert fmap.methods == ("user-tw",) and fmap.feasible_mask("user-tw").all()


def test_register_relaxation_by_name():
    register_relaxation(HalfTW)
    try:
        assert isinstance(get_relaxation("user-tw"), HalfTW)
        assert ts.pdc_synthesis(MODEL, relaxation="user-tw").certificate.conditions == "user-tw"
    finally:
        from tstoolbox.lmi.blocks.relaxations import RELAXATIONS

        RELAXATIONS.pop("user-tw")
    with pytest.raises(ts.InvalidInputError, match="Relaxation subclass"):
        register_relaxation(object)  # type: ignore[arg-type]


class Ellipse(ts.Region):
    """A user region: the ellipse ((x+c)/a)² + (y/b)² < 1 (Chilali & Gahinet 1996, §II)."""

    def __init__(self, c, a, b):
        self.c, self.a, self.b = c, a, b

    def characteristic_matrices(self):
        c, a, b = self.c, self.a, self.b
        L = np.array([[-1.0, c / a], [c / a, -1.0]])
        M = np.array([[0.0, 0.5 * (1 / a - 1 / b)], [0.5 * (1 / a + 1 / b), 0.0]])
        return L, M

    def __repr__(self):
        return f"Ellipse({self.c}, {self.a}, {self.b})"


def test_user_region_and_lmiregion_place_poles():
    cont = ts.TSModel.from_vertices([[[0.0, 1.0], [2.0, -1.0]], [[0.0, 1.0], [-1.0, -1.0]]],
                                    [[[0.0], [1.0]], [[0.0], [0.8]]])
    E = Ellipse(3.0, 2.0, 1.0)
    # an independent membership test of the user's ellipse
    pts = np.array([-3.0, -1.2, -4.9, -3 + 0.9j, -0.5, -3 + 1.2j])
    inside = ((pts.real + 3) / 2) ** 2 + (pts.imag / 1) ** 2 < 1
    assert np.array_equal(E.distance(pts) < 0, inside)
    for region in (E, ts.LMIRegion(*E.characteristic_matrices(), name="ellipse")):
        d = ts.pdc_synthesis(cont, region)
        assert d.status == "feasible", d.certificate.summary()
        h = np.random.default_rng(0).dirichlet(np.ones(2), size=200)
        G = np.einsum("si,sj,ijab->sab", h, h, cont.A[:, None] + cont.B[:, None] @ d.K[None])
        ev = np.linalg.eigvals(G).ravel()
        assert np.all(((ev.real + 3) / 2) ** 2 + ev.imag**2 < 1)


def test_lmiregion_refuses_bad_matrices():
    with pytest.raises(ts.InvalidInputError, match="symmetric"):
        ts.LMIRegion([[0.0, 1.0], [0.0, 0.0]], np.eye(2))
    with pytest.raises(ts.InvalidInputError, match="same shape"):
        ts.LMIRegion(np.eye(2), np.eye(3))
    with pytest.raises(ts.InvalidInputError, match="real"):
        ts.LMIRegion(np.eye(1) * 1j, np.eye(1))


class Recording(Backend):
    """A user back end that delegates to native Clarabel and records its calls."""

    name = "recording"
    solvers = ("clarabel-rec",)

    def __init__(self):
        self.calls = 0

    def solve(self, program, solver, *, verbose=False, settings=None) -> SolveResult:
        self.calls += 1
        res = BACKENDS["native"].solve(program, "clarabel", verbose=verbose, settings=settings)
        return SolveResult(res.status, res.y, "recording/clarabel-rec", res.solver_time,
                           res.build_time, res.raw_status, res.duals, res.iterations)


def test_user_backend_registered_from_data():
    be = register_backend(Recording())
    try:
        assert resolve("auto", "clarabel-rec")[0] is be      # found by its solver name
        d = ts.pdc_synthesis(MODEL, solver="clarabel-rec")
        assert d.status == "feasible" and d.solver == "recording/clarabel-rec" and be.calls >= 1
        c = ts.quadratic_stability(ts.TSModel.from_vertices(A * 0.5, B, dt=0.1),
                                   options=ts.SolveOptions(backend=be))
        assert c.status == "feasible" and c.solver.startswith("recording/")
    finally:
        BACKENDS.pop("recording")
    with pytest.raises(ts.InvalidInputError, match="solver must be 'auto' or one of"):
        resolve("auto", "clarabel-rec")
