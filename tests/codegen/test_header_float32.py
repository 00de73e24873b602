"""Headers that cannot be silently wrong: one set of float32 values behind every table, narrow
sectors refused with the reason (and the suggested widening works), the monomial law's
worst-case error stated and the vertex form used when it is too large; premises of linear forms
(sinc, tanhc, atanc, exprel) in C. Compiled with the host gcc and compared with Python."""

from __future__ import annotations

import re
from pathlib import Path

import cbuild
import numpy as np
import pytest
import sympy as sp

import tstoolbox as ts
from tstoolbox import InvalidInputError, Premise, TSModel, export_c_header

pytestmark = pytest.mark.skipif(bool(cbuild.missing_tools("gcc")), reason="no host C compiler")


def _one_premise(bounds, K) -> TSModel:
    K = np.asarray(K, dtype=float)
    return TSModel(np.zeros((2, 1, 1)), np.zeros((2, 1, 1)), dt=0.01,
                   premises=[Premise("q", bounds)])


def _run(model, K, work: Path, z: np.ndarray, x: np.ndarray, prefix: str = "hf"):
    header = export_c_header(model, K, work / f"{prefix}.h", prefix)
    vec = work / f"{prefix}_vectors.h"
    x32, z32 = cbuild.write_vectors(vec, x, z)
    exe = cbuild.build_host(header, vec, prefix, work / prefix)
    out = cbuild.parse_harness(cbuild._run([exe]), model.n_inputs)
    return header.read_text(), out, x32.astype(float), z32.astype(float)


@pytest.mark.parametrize(("bounds", "wider"), [((1000.0, 1000.00001), (999.0, 1001.0)),
                                              ((1.0, 1.0 + 1e-9), (0.9, 1.1))])
def test_narrow_sectors_are_refused_and_the_widening_works(bounds, wider, tmp_path) -> None:
    K = np.array([[[1.0]], [[2.0]]])  # u = (1 + h_1(z)) x: at x = 1, u - 1 is a membership
    with pytest.raises(InvalidInputError, match=r"premise 'q': its sector .* spans only \d+ "
                       r"float32 steps \(fewer than 4096\).*Widen the premise's bounds"):
        export_c_header(_one_premise(bounds, K), K, tmp_path / "narrow.h", "hf")
    model = _one_premise(wider, K)  # the advice: a wider sector (still exact, more conservative)
    z = np.concatenate([np.linspace(*bounds, 9), np.linspace(*wider, 9)])[:, None]
    text, out, _, z32 = _run(model, K, tmp_path, z, np.ones((len(z), 1)))
    assert "at least 4096 are required" in " ".join(text.replace(" * ", " ").split())
    for h in (out.fast[:, 0] - 1.0, out.reference[:, 0] - 1.0):
        assert np.all((h >= -1e-6) & (h <= 1 + 1e-6))
        np.testing.assert_allclose(h, model.memberships(z32, tol=1e-6)[:, 1], atol=1e-5)


def test_a_narrow_premise_from_sympy_is_refused_and_a_larger_box_works(tmp_path) -> None:
    x1, x2, u = sp.symbols("x1 x2 u")
    rhs = [x2, -sp.sin(x1) - x2 + u]
    tiny = ts.from_sympy(rhs, [x1, x2], [u], {x1: (-1e-3, 1e-3), x2: (-1, 1)})
    K = -np.ones((2, 1, 2))
    with pytest.raises(InvalidInputError, match=r"premise 'sinc_x1'.*spans only \d+ float32 "
                       r"steps.*a larger box in the states it depends on"):
        export_c_header(tiny, K, tmp_path / "tiny.h", "hf")
    model = ts.from_sympy(rhs, [x1, x2], [u], {x1: (-0.1, 0.1), x2: (-1, 1)})
    rng = np.random.default_rng(3)
    x = rng.uniform([-0.1, -1], [0.1, 1], (40, 2))
    K = np.array([[[-1.0, -2.0]], [[-3.0, -1.0]]])
    _, out, x32, _ = _run(model, K, tmp_path, model.premise_values(x), x)
    z = model.premise_values(x32)
    u_py = np.einsum("nv,vkj,nj->nk", model.memberships(z), K, x32)
    np.testing.assert_allclose(out.reference, u_py, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(out.fast, u_py, rtol=1e-4, atol=1e-6)


def _stated_bounds(text: str) -> tuple[float, float]:
    flat = " ".join(text.replace("\n *", " ").split())
    m = re.search(r"_control_reference <= ([0-9.e+-]+); monomial form <= ([0-9.e+-]+) ", flat)
    assert m, text[:3000]
    return float(m.group(1)), float(m.group(2).rstrip("."))


@pytest.mark.parametrize("spread", [1e4, 1e7])
def test_the_monomial_law_states_its_error_and_is_not_used_beyond_it(spread, tmp_path) -> None:
    """Vertex gains 1 and `spread`: at the vertex of gain 1 the monomial form sums terms of
    size `spread` (10⁷: 45 % error in float). The header states both worst-case bounds; the
    monomial form is used only when its bound is within fast_rtol, and then it holds."""
    K = np.array([[[1.0]], [[spread]]])
    model = _one_premise((0.0, 1.0), K)
    rng = np.random.default_rng(8)
    z = np.concatenate([[0.0, 1.0, 1e-7, 0.3], rng.uniform(0, 1, 60)])[:, None]
    x = rng.normal(size=(len(z), 1))
    text, out, x32, z32 = _run(model, K, tmp_path, z, x)
    e_ref, e_fast = _stated_bounds(text)
    u = np.einsum("nv,vkj,nj->nk", model.memberships(z32), K, x32)
    scale = np.einsum("nv,vkj,nj->nk", model.memberships(z32), np.abs(K), np.abs(x32))
    assert np.all(np.abs(out.reference - u) <= e_ref * scale)
    if e_fast <= ts.codegen.FAST_RTOL:
        pytest.fail(f"spread {spread:g}: the bound {e_fast:g} should exceed fast_rtol")
    assert "so hf_control is the vertex form" in " ".join(text.replace("\n *", " ").split())
    np.testing.assert_array_equal(out.fast, out.reference)
    # at the vertex of gain 1 the control is right to float accuracy
    assert abs(out.fast[0, 0] - x32[0, 0]) <= 1e-6 * abs(x32[0, 0])
    # with a looser tolerance the monomial form is used, and its stated bound holds
    loose = export_c_header(model, K, tmp_path / "loose.h", "hf", fast_rtol=10.0)
    assert "The monomial form is used" in loose.read_text()
    vec = tmp_path / "loose_vectors.h"
    cbuild.write_vectors(vec, x, z)
    out2 = cbuild.parse_harness(cbuild._run([cbuild.build_host(loose, vec, "hf",
                                                              tmp_path / "loose")]), 1)
    err = np.abs(out2.fast - u)
    assert np.all(err <= e_fast * scale)
    if spread >= 1e7:
        rel = err[:4, 0] / scale[:4, 0]  # at z = 0, 1, 1e-7, 0.3
        assert rel.max() > 1e-2, rel  # the failure the fallback avoids


def test_linear_form_premises_in_c_match_python(tmp_path) -> None:
    """sinc, tanhc, atanc, exprel of linear forms (and near 0, where the helpers switch to the
    series): C premises against Python to float accuracy, the law from them too."""
    x1, x2, u = sp.symbols("x1 x2 u")
    v = x2 + x1 / 2
    rhs = [x2 - sp.tanh(x1), sp.sin(v) - x2 - sp.atan(x1 - x2) + (sp.exp(x1) - 1) + u]
    box = {x1: (-1.0, 1.0), x2: (-1.0, 1.0)}
    model = ts.discretize(ts.from_sympy(rhs, [x1, x2], [u], box), 0.01)
    funcs = {type(a).__name__ for q in model.premises for a in q.expr.atoms(sp.Function)}
    assert {"tanhc", "sinc", "atanc", "exprel"} <= funcs, funcs
    r = model.n_vertices
    rng = np.random.default_rng(2)
    K = -rng.uniform(0.5, 2.0, (1, 1, 2)) * np.ones((r, 1, 1))  # a common gain: u = K x
    header = export_c_header(model, K, tmp_path / "lf.h", "lf")
    text = header.read_text()
    for helper in ("lf_tanhcf", "lf_atancf", "lf_exprelf", "lf_sincf"):
        assert f"static inline float {helper}(float t)" in text
    X = np.vstack([rng.uniform(-1, 1, (200, 2)), [[0, 0], [1e-5, -2e-5], [-3e-5, 0], [1, -1]]])
    vec = tmp_path / "lf_vectors.h"
    x32, _ = cbuild.write_vectors(vec, X, np.zeros((len(X), 1)))
    exe = tmp_path / "lf"
    cbuild._run(["gcc", *cbuild.HOST_CFLAGS, "-include", header, "-include", vec, "-DPFX=lf",
                 "-DPFXU=LF", cbuild.CDIR / "premises_harness.c", "-lm", "-o", exe])
    lines = cbuild._run([exe]).strip().splitlines()
    words = np.array([[int(w, 16) for w in ln.split()] for ln in lines[1:-1]], dtype=np.uint32)
    f = words.view(np.float32).astype(float)
    p = model.n_premises
    zc, uc = f[:, :p], f[:, p:]
    z = model.premise_values(x32.astype(float))
    width = np.array([q.hi - q.lo for q in model.premises])
    assert np.max(np.abs(zc - z) / (np.abs(z) + width)) <= 2e-6
    np.testing.assert_allclose(uc[:, 0], x32.astype(float) @ K[0, 0], rtol=1e-5, atol=1e-6)


def test_bounds_beyond_float32_are_refused_naming_the_premise(tmp_path) -> None:
    K = np.array([[[1.0]], [[2.0]]])
    with pytest.raises(InvalidInputError, match=r"premise 'q': bounds \(0, 1e\+39\) are beyond "
                       r"float32 .*rescale the premise"):
        export_c_header(_one_premise((0.0, 1e39), K), K, tmp_path / "big.h", "hf")
    export_c_header(_one_premise((0.0, 1e30), K), K, tmp_path / "ok.h", "hf")  # rescaled: fine
