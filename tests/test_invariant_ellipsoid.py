"""``invariant_ellipsoid=`` of pdc_synthesis / robust_pdc_synthesis (issue 21/24).

By default the invariant ellipsoid ``{xᵀX⁻¹x ≤ 1}`` of x0 is kept inside the model's validity
region (``"inside-validity"``); ``"unconstrained"`` drops those LMIs and the engine states the
weaker guarantee in the certificate's "where" sentence (and so in ``summary()``). The model:
two discrete vertices whose x1 follows ``x1⁺ = x1 + 0.1 x2``, a thin slab ``|x2| ≤ 0.3``, x0 =
(1, 0) and the disk of radius 0.9: inside the slab x1 cannot fall at the disk's rate, so no
invariant ellipsoid through x0 fits in the slab (a checked Farkas certificate), while the TS
closed loop from x0 has one.
"""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import tstoolbox as ts

A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
H = np.array([[0.0, 1.0], [0.0, -1.0]])
W = 0.3
X0 = np.array([1.0, 0.0])
MU = 10.0
OPTS: dict[str, Any] = {"x0": X0, "input_bound": MU, "objective": "margin"}
NOTE = 'invariant_ellipsoid="unconstrained"'


def _x2(x: np.ndarray, e: Any = None) -> np.ndarray:
    return x[..., 1]


def _slab(T: np.ndarray | None = None, premised: bool = False) -> ts.TSModel:
    """The slab model, in the states ``x = T x̃`` when ``T`` (a diagonal) is given."""
    t = np.ones(2) if T is None else np.asarray(T, dtype=float)
    At = A * t[None, None, :] / t[None, :, None]
    Bt = B / t[None, :, None]
    v = ts.ValidityRegion(H * t[None, :], [W, W])
    if premised:
        # the premise is the slab's coordinate (as the pendubot's heading rate)
        return ts.TSModel(At, Bt, dt=0.1, premises=[ts.Premise("x2", (-W, W), func=_x2)],
                          validity=v)
    return ts.TSModel.from_vertices(At, Bt, dt=0.1, validity=v)


@pytest.fixture(scope="module")
def designs() -> tuple[Any, Any]:
    model = _slab()
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # nothing to warn about on either call
        inside = ts.pdc_synthesis(model, ts.Disk(0.0, 0.9), **OPTS)
        free = ts.pdc_synthesis(model, ts.Disk(0.0, 0.9), invariant_ellipsoid="unconstrained",
                                **OPTS)
    return inside, free


def test_by_default_the_ellipsoid_stays_inside_and_here_cannot(designs: tuple[Any, Any]) -> None:
    inside, _ = designs
    assert inside.status == "infeasible"
    assert inside.certificate.dual is not None and inside.certificate.dual.passed
    assert "ellipsoid kept inside the validity region" in inside.certificate.description
    assert NOTE not in inside.summary()


def test_unconstrained_certifies_and_the_engine_states_the_weaker_guarantee(
        designs: tuple[Any, Any]) -> None:
    _, free = designs
    assert free.status == "feasible"
    X = np.asarray(free.X)
    # the ellipsoid really leaves the slab (h_kᵀ X h_k > b_k²), x0 is in it
    assert max(float(h @ X @ h) for h in H) > W**2
    assert float(X0 @ np.linalg.solve(X, X0)) <= 1.0 + 1e-9
    where = free.certificate.extra["where"]
    assert "the model's validity region" in where and NOTE in where
    assert "input bound holds for the TS closed loop from x0" in where
    assert "c ≤ 1, that lies inside the validity region" in where
    assert NOTE in free.summary()
    # judged on the model with its region: no "validity region is not known"
    assert free.model.validity is not None
    assert not any("validity region" in w for w in free.warnings), free.warnings


def test_the_weaker_guarantee_holds_by_an_independent_check(designs: tuple[Any, Any]) -> None:
    """The TS closed loop from x0 under random time-varying memberships: ‖u‖ ≤ μ and V falls at
    the disk's rate; the plant's guarantee is on the level sets inside the slab, whose largest
    level is < 1 here (the ellipsoid itself is not inside)."""
    _, free = designs
    K, X = np.asarray(free.K), np.asarray(free.X)
    P = np.linalg.inv(X)
    rng = np.random.default_rng(0)
    x = X0.copy()
    for _ in range(300):
        h = rng.dirichlet([0.3, 0.3])
        u = np.einsum("j,jmn,n->m", h, K, x)
        assert np.linalg.norm(u) <= MU * (1 + 1e-9)
        xn = np.einsum("i,ijk,k->j", h, A, x) + np.einsum("i,ijk,k->j", h, B, u)
        assert xn @ P @ xn <= 0.81 * (x @ P @ x) * (1 + 1e-9)
        x = xn
    level = min(W**2 / float(h @ X @ h) for h in H)
    assert 0 < level < 1


@pytest.mark.parametrize("bad", ["outside", "Unconstrained", True, None, 1])
def test_bad_values_are_refused_naming_the_argument_and_the_values(bad: Any) -> None:
    for call in (lambda: ts.pdc_synthesis(_slab(), invariant_ellipsoid=bad, **OPTS),
                 lambda: ts.robust_pdc_synthesis(_slab(premised=True), ["x2"],
                                                 invariant_ellipsoid=bad, x0=X0)):
        with pytest.raises(ts.InvalidInputError, match=r"invariant_ellipsoid must be one of "
                           r"\('inside-validity', 'unconstrained'\); received"):
            call()


def test_unconstrained_needs_x0_and_is_refused_with_sample_time() -> None:
    with pytest.raises(ts.InvalidInputError, match=r"invariant_ellipsoid='unconstrained'.*x0=None"):
        ts.pdc_synthesis(_slab(), invariant_ellipsoid="unconstrained")
    cont = ts.TSModel.from_vertices(np.array([[[0.0, 1.0], [1.0, 0.0]]]), [[0.0], [1.0]])
    with pytest.raises(ts.InvalidInputError, match="invariant_ellipsoid are not supported"):
        ts.pdc_synthesis(cont, sample_time=0.01, invariant_ellipsoid="unconstrained")


def test_the_option_is_recorded_saved_and_loaded(designs: tuple[Any, Any], tmp_path: Path) -> None:
    _, free = designs
    assert free.call_options["invariant_ellipsoid"] == "unconstrained"
    back = ts.load(ts.save(free, tmp_path / "free"))
    assert back.call_options["invariant_ellipsoid"] == "unconstrained"
    assert back.summary() == free.summary()
    again = pickle.loads(pickle.dumps(free))
    assert again.call_options["invariant_ellipsoid"] == "unconstrained"


def test_the_gain_phase_keeps_the_option() -> None:
    """objective="gain": every step of the gain search is the unconstrained problem (with the
    ellipsoid kept inside each step would be infeasible and phase one would be returned)."""
    d = ts.pdc_synthesis(_slab(), ts.Disk(0.0, 0.9), x0=X0, input_bound=MU,
                         invariant_ellipsoid="unconstrained")
    assert d.status == "feasible" and np.isfinite(d.gain_bound), d.gain_note
    assert NOTE in d.certificate.extra["where"]
    assert max(float(h @ np.asarray(d.X) @ h) for h in H) > W**2


def test_robust_pdc_takes_the_option() -> None:
    model = _slab(premised=True)
    kw: dict[str, Any] = {"region": ts.Disk(0.0, 0.9), "x0": X0, "input_bound": MU}
    assert ts.robust_pdc_synthesis(model, ["x2"], **kw).status == "infeasible"
    d = ts.robust_pdc_synthesis(model, ["x2"], invariant_ellipsoid="unconstrained", **kw)
    assert d.status == "feasible"
    assert NOTE in d.certificate.extra["where"] and NOTE in d.summary()
    assert d.call_options["invariant_ellipsoid"] == "unconstrained"


@pytest.mark.parametrize(("c", "s"), [(1e-6, 1e6), (1e6, 1e-6), (1e6, 1e6)])
def test_the_verdicts_do_not_depend_on_the_units(c: float, s: float) -> None:
    """States in other units (x = c x̃: A, H c, x0 / c) and inputs (u = s ũ: B s, μ / s)."""
    T = np.array([c, c])
    model = _slab(T).replace(B=_slab(T).B * s)
    opts = {**OPTS, "x0": X0 / T, "input_bound": MU / s}
    assert ts.pdc_synthesis(model, ts.Disk(0.0, 0.9), **opts).status == "infeasible"
    d = ts.pdc_synthesis(model, ts.Disk(0.0, 0.9), invariant_ellipsoid="unconstrained", **opts)
    assert d.status == "feasible" and NOTE in d.summary()


def test_without_a_validity_region_the_option_changes_nothing() -> None:
    bare = _slab().replace(validity=None)
    with pytest.warns(UserWarning, match="the model has no validity region"):
        a = ts.pdc_synthesis(bare, ts.Disk(0.0, 0.9), **OPTS)
    with pytest.warns(UserWarning, match="the model has no validity region"):
        b = ts.pdc_synthesis(bare, ts.Disk(0.0, 0.9), invariant_ellipsoid="unconstrained",
                             **OPTS)
    assert a.status == b.status == "feasible"
    np.testing.assert_array_equal(a.K, b.K)
    assert NOTE not in b.summary()


def test_the_c_header_states_the_weaker_guarantee(tmp_path: Path) -> None:
    model = _slab(premised=True)  # the premise is the slab's coordinate: a header can be made
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        free = ts.pdc_synthesis(model, ts.Disk(0.0, 0.9), invariant_ellipsoid="unconstrained",
                                **OPTS)
        # the default keeps the ellipsoid inside the slab: feasible there with a smaller x0
        inside = ts.pdc_synthesis(model, ts.Disk(0.0, 0.9), x0=0.05 * X0, input_bound=MU,
                                  objective="margin")
    assert free.status == "feasible" and inside.status == "feasible"
    text = ts.export_c_header(free, tmp_path / "free.h", "free").read_text()
    flat = " ".join(" ".join(ln.strip(" */") for ln in text.splitlines()).split())
    assert "invariant_ellipsoid = 'unconstrained' (the bounds hold for the TS closed loop" in flat
    text = ts.export_c_header(inside, tmp_path / "in.h", "inside").read_text()
    assert "invariant_ellipsoid" not in text
