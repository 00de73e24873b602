"""C premise functions of a model from sympy: <prefix>_premises and <prefix>_control_state,
compiled for the host and for the Cortex-M3 (QEMU), against the Python premises and law.

Error measures. Premises: |z_C - z| / (|z| + w_j), w_j = hi_j - lo_j; float32 evaluation of a
premise with k roundings is off by about k 2**-24 |z| (the TORA premises have k <= ~12, plus
1 ulp for each of sinf/cosf), so 2e-6 allows ~30 unit roundoffs. Law: as test_c_compare (1e-6 of
the size of the terms) plus the effect of the premise error through K(z):
Σ_j |∂K/∂z_j| |Δz_j| |x| with |Δz_j| <= 2e-6 (|z_j| + w_j).
"""

from __future__ import annotations

from pathlib import Path

import cbuild
import numpy as np
import pytest
import sympy as sp
from cg_cases import ARM_TOOLS, INSTALL_HINT

import tstoolbox as ts

ZTOL = 2e-6
UTOL = 1e-6
HARNESS = cbuild.CDIR / "premises_harness.c"


@pytest.fixture(scope="module")
def tora(tmp_path_factory: pytest.TempPathFactory):
    x1, x2, x3, x4, u = sp.symbols("x1:5 u")
    eps = sp.Rational(1, 5)
    D = 1 - eps**2 * sp.cos(x3) ** 2
    rhs = [x2, (-x1 + eps * x4**2 * sp.sin(x3) - eps * sp.cos(x3) * u) / D, x4,
           (eps * sp.cos(x3) * (x1 - eps * x4**2 * sp.sin(x3)) + u) / D]
    box = {x1: (-1.0, 1.0), x2: (-1.0, 1.0), x3: (-1.0, 1.0), x4: (-2.0, 2.0)}
    model = ts.discretize(ts.from_sympy(rhs, [x1, x2, x3, x4], [u], box), 0.01)
    design = ts.pdc_synthesis(model)
    assert design.status == "feasible"
    work = tmp_path_factory.mktemp("premises_c")
    header = ts.export_c_header(model, design.K, work / "tora.h", "tora", design_info=design)
    rng = np.random.default_rng(13)
    lo = np.array([-1.0, -1.0, -1.0, -2.0])
    hi = -lo
    corners = np.where(ts.vertex_bits(4) == 1, hi, lo)
    special = np.array([[0, 0, 0, 0], [0.3, -0.2, 0.0, 1.5], [0, 0, 1e-6, 2.0],
                        [0, 0, -3e-5, -2.0], [0.1, 0.1, 1e-4, 0.5]])
    x = np.vstack([rng.uniform(lo, hi, (300, 4)), corners, special])
    x32, _ = cbuild.write_vectors(work / "vectors.h", x, np.zeros((len(x), 1)))
    return model, design, header, work, x32.astype(float)


def _expected(model, K, x):
    z = model.premise_values(x)
    h = model.memberships(z, tol=1e-6)
    u = np.einsum("nv,vkj,nj->nk", h, K, x)
    scale = np.einsum("nv,vkj,nj->nk", h, np.abs(K), np.abs(x))
    width = np.array([q.hi - q.lo for q in model.premises])
    dz = ZTOL * (np.abs(z) + width)
    # |∂K/∂z_j| = |K at z_j = hi - K at z_j = lo| / w_j, blended over the other premises (affine)
    bits = ts.vertex_bits(model.n_premises)
    sens = np.zeros_like(u)
    for j in range(model.n_premises):
        hi_i, lo_i = np.flatnonzero(bits[:, j] == 1), np.flatnonzero(bits[:, j] == 0)
        dK = np.abs(K[hi_i] - K[lo_i]) / width[j]  # (r/2, m, n)
        hj = h[:, hi_i] + h[:, lo_i]
        sens += np.einsum("nv,vkj,nj->nk", hj, dK, np.abs(x)) * dz[:, [j]]
    return z, u, UTOL * scale + sens, width


def _parse(text: str, p: int, m: int) -> tuple[int, np.ndarray, np.ndarray]:
    lines = text.strip().splitlines()
    fem = int(lines[0].split()[1])
    words = np.array([[int(w, 16) for w in ln.split()] for ln in lines[1:-1]], dtype=np.uint32)
    f = words.view(np.float32)
    return fem, f[:, :p].astype(float), f[:, p:].astype(float)


def _check(model, design, x, zc, uc) -> None:
    z, u, utol, width = _expected(model, design.K, x)
    zerr = np.abs(zc - z) / (np.abs(z) + width)
    assert zerr.max() <= ZTOL, f"premise error {zerr.max():.3g}"
    assert np.all(np.abs(uc - u) <= utol), f"law error {(np.abs(uc - u) / utol).max():.3g} x tol"
    # sharp: a wrong sign or premise would be far outside (z varies over its whole range)
    assert np.all(np.ptp(z, axis=0) > 0.5 * width)


def test_header_with_premises_compiles_alone_strictly(tora, tmp_path: Path) -> None:
    header = tora[2]
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler")
    text = header.read_text()
    assert "static inline void tora_premises(const float *x, float *z)" in text
    assert "static inline void tora_control_state(const float *x, float *u)" in text
    import re

    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    for banned in ("double", "malloc", "static float", " sin(", " cos("):
        assert banned not in code
    cbuild._run(["gcc", *cbuild.STRICT, *cbuild.EXTRA_WARNINGS, "-O2", "-x", "c", "-c", header,
                 "-o", tmp_path / "alone.o"])


def test_host_premises_and_control_state_match_python(tora) -> None:
    model, design, header, work, x = tora
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler")
    exe = work / "host_premises"
    cbuild._run(["gcc", *cbuild.HOST_CFLAGS, "-include", header, "-include", work / "vectors.h",
                 "-DPFX=tora", "-DPFXU=TORA", HARNESS, "-lm", "-o", exe])
    _, zc, uc = _parse(cbuild._run([exe]), model.n_premises, model.n_inputs)
    _check(model, design, x, zc, uc)


def test_cortex_m3_premises_and_control_state_match_python(tora) -> None:
    model, design, header, work, x = tora
    missing = cbuild.missing_tools(*ARM_TOOLS)
    if missing:
        pytest.skip(f"Cortex-M3 toolchain/emulator not installed ({', '.join(missing)}); "
                    f"install with: {INSTALL_HINT}")
    elf = cbuild.build_target(HARNESS, header, work / "vectors.h", "tora", work / "prem.elf",
                              libs=["-lm"])
    _, zc, uc = _parse(cbuild.run_qemu(elf), model.n_premises, model.n_inputs)
    _check(model, design, x, zc, uc)


def test_exogenous_premises_in_c_on_the_host(tmp_path: Path) -> None:
    """Premises of the state and of a measured signal e: <prefix>_premises(x, e, z)."""
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler")
    x1, x2, u, e1 = sp.symbols("x1 x2 u e1")
    box = {x1: (-1.0, 1.0), x2: (-2.0, 2.0), e1: (0.5, 2.0)}
    model = ts.from_sympy([x2, -e1 * sp.sin(x1) - x2 + u], [x1, x2], [u], box, exogenous=[e1])
    K = -np.ones((model.n_vertices, 1, 2))
    header = ts.export_c_header(model, K, tmp_path / "exo.h", "exo")
    text = header.read_text()
    assert "static inline void exo_premises(const float *x, const float *e, float *z)" in text
    assert "#define EXO_NE 1" in text
    assert [q.name for q in model.premises] == ["e1_sinc_x1"]
    assert "z[0] = e1*exo_sincf(x1);  /* e1_sinc_x1 = e1*sinc(x1) */" in text
    rng = np.random.default_rng(4)
    X = rng.uniform([-1, -2], [1, 2], (50, 2)).astype(np.float32)
    E = rng.uniform(0.5, 2.0, (50, 1)).astype(np.float32)
    rows = ",".join(f"{{{float(a)!r}, {float(b)!r}, {float(c)!r}}}"
                    for (a, b), (c,) in zip(X, E, strict=True))
    src = tmp_path / "exo.c"
    src.write_text(
        "#include <stdio.h>\n"
        f"static const float v[50][3] = {{{rows}}};\n"
        "int main(void)\n{\n    int k;\n    float z[EXO_NZ], uu[1];\n"
        "    for (k = 0; k < 50; ++k) {\n"
        "        exo_premises(v[k], &v[k][2], z);\n"
        "        exo_control_state(v[k], &v[k][2], uu);\n"
        "        printf(\"%.9g %.9g\\n\", (double)z[0], (double)uu[0]);\n"
        "    }\n    return 0;\n}\n")
    exe = tmp_path / "exo"
    cbuild._run(["gcc", *cbuild.STRICT, "-include", header, src, "-lm", "-o", exe])
    out = np.array([[float(w) for w in ln.split()] for ln in cbuild._run([exe]).splitlines()])
    Xd, Ed = X.astype(float), E.astype(float)
    z = model.premise_values(Xd, Ed)
    np.testing.assert_allclose(out[:, :1], z, rtol=2e-6)
    np.testing.assert_allclose(out[:, 1], -Xd.sum(axis=1), rtol=1e-6, atol=1e-6)
