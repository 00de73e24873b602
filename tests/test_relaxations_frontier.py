"""The frontier relaxations: Kim–Lee (2000) and Fang et al. (2006, Thm 5), their place in the hierarchy.

Model: Fang, Liu, Kau, Hong & Lee, IEEE TFS 14(3), 2006, Example 1 (also the classic three-rule
family of benchmarks/sweep_relaxations.py, on another range of (a, b)). The full 285-point grid
is benchmarks/relaxations.py; here a handful of points. Independent checks use numpy only:
sampled closed-loop Lyapunov decrease with the returned X, K.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi import Fang, KimLee, Polya, Relaxation
from tstoolbox.lmi.blocks.relaxations import get_relaxation
from tstoolbox.lmi.engine.program import LMIProgram


def fang_example1(a: float, b: float) -> ts.TSModel:
    A = [[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]], [[-a, -4.33], [0.0, 0.05]]]
    B = [[[1.0], [0.0]], [[8.0], [0.0]], [[-b + 6.0], [-1.0]]]
    return ts.TSModel.from_vertices(A, B)


def _pdc(model: ts.TSModel, rel: object) -> ts.PDCDesign:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ts.FragileDesignWarning)
        return ts.pdc_synthesis(model, relaxation=rel)


def _sampled_decrease(model: ts.TSModel, X: np.ndarray, K: np.ndarray) -> float:
    """max over sampled h of λ_max(A(h)X + XA(h)ᵀ)/‖A(h)X‖, A(h) = Σ h_i h_j (A_i + B_i K_j)."""
    r = model.A.shape[0]
    h = np.vstack([np.eye(r), np.random.default_rng(0).dirichlet(np.ones(r) * 0.5, size=300)])
    G = model.A[:, None] + model.B[:, None] @ K[None]
    Acl = np.einsum("si,sj,ijab->sab", h, h, G)
    L = Acl @ X + X @ np.swapaxes(Acl, 1, 2)
    return float(np.max(np.linalg.eigvalsh(L)[:, -1] / np.linalg.norm(Acl @ X, 2, axis=(1, 2))))


def test_fang_feasible_where_liu_zhang_is_not_with_both_verdicts_checked() -> None:
    model = fang_example1(6.0, 6.0)
    lz, kl, fang = (_pdc(model, r) for r in ("liu-zhang", "kim-lee", "fang"))
    for d in (lz, kl):  # infeasible, with a passed Farkas check
        assert d.status == "infeasible", d.certificate.summary()
        assert d.certificate.dual is not None and d.certificate.dual.passed
    assert fang.status == "feasible", fang.certificate.summary()
    assert fang.certificate.conditions == "fang"
    assert any(v.startswith("FANG[") for v in fang.certificate.variables)
    assert _sampled_decrease(model, np.asarray(fang.X), np.asarray(fang.K)) < 0
    v = ts.verify_pdc(model, fang.K, relaxation="fang")  # the gains re-verify
    assert v.status == "feasible", v.summary()


def test_kim_lee_feasible_point_passes_the_sampled_check() -> None:
    model = fang_example1(2.0, 1.0)  # Kim–Lee's largest b at a = 2 (benchmark map)
    d = _pdc(model, "kim-lee")
    assert d.status == "feasible", d.certificate.summary()
    assert _sampled_decrease(model, np.asarray(d.X), np.asarray(d.K)) < 0
    # its slack is symmetric by construction: X_ij = X_ji
    Xs = d.certificate.variables
    x01 = np.asarray(next(v for k, v in Xs.items() if k.startswith("KL[") and "X0,1" in k))
    assert np.allclose(x01, x01.T)


STRONGER = [  # (weaker, stronger): each a theorem (substitution) in the class docstrings
    ("tanaka-wang", "kim-lee"), ("kim-lee", "liu-zhang"), ("liu-zhang", "fang"),
    ("polya1", "fang"),
]


@pytest.mark.parametrize("grid", [
    # Fang 2006 Example 1 (a sub-grid: Kim–Lee ⊊ Liu–Zhang ⊊ Fang are all strict here)
    {"a": np.array([2.0, 6.0, 9.0]), "b": np.array([0.0, 1.0, 3.0, 6.0, 9.0])},
    # the classic range of benchmarks/sweep_relaxations.py, where Tanaka–Wang and Pólya are not empty
    {"a": np.array([-2.0, 0.0, 2.5]), "b": np.array([-150.0, -50.0, 0.0, 50.0])},
])
def test_hierarchy_on_small_maps(grid: dict) -> None:
    methods = {"tanaka-wang": "tanaka-wang", "polya1": Polya(1), "kim-lee": "kim-lee",
               "liu-zhang": "liu-zhang", "fang": "fang"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ts.FragileDesignWarning)
        fm = ts.feasibility_map(fang_example1, grid, methods, executor="serial", progress=False)
    mask = {k: fm.feasible_mask(k) for k in methods}
    for weak, strong in STRONGER:
        bad = mask[weak] & ~mask[strong]
        assert not bad.any(), (weak, strong, np.argwhere(bad))
    if grid["a"][0] > 0:  # the Fang grid: the published ordering, strict
        assert mask["kim-lee"].sum() < mask["liu-zhang"].sum() < mask["fang"].sum()
    else:
        assert mask["tanaka-wang"].sum() >= 3 and mask["polya1"].sum() >= 3


def _hinf_kw(S: np.ndarray | None = None) -> dict:
    Bw, Cz, Dzu = np.array([[1.0], [0.0]]), np.eye(2), np.array([[0.0], [0.1]])
    if S is not None:
        Bw, Cz = np.linalg.inv(S) @ Bw, Cz @ S
    return dict(Bw=Bw, Cz=Cz, Dzu=Dzu)


@pytest.mark.parametrize("rel", ["kim-lee", "fang"])
def test_every_front_end_takes_the_new_relaxations(rel: str) -> None:
    model = fang_example1(3.0, 0.0)
    prefix = {"kim-lee": "KL[", "fang": "FANG["}[rel]
    C = np.array([[[1.0, 0.0]], [[1.0, 0.5]], [[0.5, 0.2]]])  # rule-wise C: no implied pairs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ts.FragileDesignWarning)
        runs = {
            "pdc": _pdc(model, rel),
            "hinf": ts.hinf_synthesis(model, relaxation=rel, gamma=1e3, **_hinf_kw()),
            "observer": ts.observer_synthesis(model, C, relaxation=rel),
            "decay": ts.max_decay_rate(model, relaxation=rel, max_solves=4),
            "fuzzy-lyapunov": ts.fuzzy_lyapunov_synthesis(model, hdot_bound=1.0, relaxation=rel),
        }
    for name, d in runs.items():
        assert d.status == "feasible", (name, d.summary())
        cert = d.certificate
        assert cert.conditions == rel, name
        assert any(v.startswith(prefix) for v in cert.variables), (name, list(cert.variables))


@pytest.mark.parametrize("rel", ["kim-lee", "fang"])
def test_slack_maps_back_from_a_state_scaled_solve(rel: str) -> None:
    """The plant in coordinates x = S x' (states 30× apart, as tests/test_liu_zhang_catalog.py):
    the H∞ solve runs in scaled states and the certificate, checked in the original
    coordinates, holds (the slack blocks map back by the builder's law)."""
    S = np.diag([1.0, 30.0])
    Si = np.linalg.inv(S)
    base = fang_example1(3.0, 0.0)
    model = ts.TSModel.from_vertices(Si @ base.A @ S, Si @ base.B)
    d = ts.hinf_synthesis(model, relaxation=rel, gamma=50.0, **_hinf_kw(S))
    assert d.status == "feasible", d.summary()
    assert "scaled states" in d.certificate.description


def test_structure_and_registration() -> None:
    for name, cls in (("kim-lee", KimLee), ("fang", Fang)):
        rel = get_relaxation(name)
        assert isinstance(rel, cls) and isinstance(rel, Relaxation) and not rel.dedup
        assert rel.reference and rel.description
    combos = Fang().combinations(3)
    assert len(combos) == 10  # C(5, 3) multisets {i, j, k}
    # Γ_{0,1,2} is every ordered pair of distinct indices once
    g = next(c for c in combos if c.label == "{0,1,2}")
    assert sorted((i, j) for i, j, _ in g.weights) == [
        (0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]
    prog = LMIProgram()
    X = prog.symmetric("X", 2)
    combos[0].owner.add_lmis(prog, [(c, -1.0 * X) for c in combos], tag="t")
    names = [lmi.name for lmi in prog.lmis]
    assert sum("𝕏" in n for n in names) == 3 and len(names) == 13
    with pytest.raises(ValueError, match="every multiset"):
        Fang().combinations(3)[0].owner.add_lmis(prog, [(c, -1.0 * X) for c in combos[:4]],
                                                 tag="u")
