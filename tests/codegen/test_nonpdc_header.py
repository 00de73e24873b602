"""The non-PDC header (u = F(h) G(h)⁻¹ x): compiled for the host and the Cortex-M3, against Python.

Error measure. The C law works in float32: the memberships, the blended G(h), the solve and the
output sum. Gaussian elimination with partial pivoting is backward stable: the computed v solves
(G + δG) v = x with |δG| ≲ c n ε |G| (ε = 2⁻²⁴, small growth for these sizes), so
δu = −K δG v + (rounding of F v) and the error of u_k is divided by the componentwise sizes
    s_k = (|K(h)| (Σ_i h_i |G_i|) |v|)_k + ((Σ_i h_i |F_i|) |v|)_k     (v = G(h)⁻¹ x, float64)
and must stay below 8 n ε (the rounding of the stored F_i, G_i alone is ε s_k). The Python side is the design's own
`control(x, h)` in float64, with h from `model.memberships(z)` of the float32 inputs.
"""

from __future__ import annotations

from pathlib import Path

import cbuild
import numpy as np
import pytest
from cg_cases import ARM_TOOLS, INSTALL_HINT

import tstoolbox
from tstoolbox import InvalidInputError, Premise, TSModel, nonquadratic_synthesis

EPS32 = 2.0**-24


def _hard_model() -> TSModel:
    A = np.array([[[0.42, 0.47], [1.24, -1.63]], [[1.57, 1.14], [0.52, 2.15]]])
    B = np.array([[[0.0], [0.06]], [[0.0], [0.25]]])
    return TSModel.from_vertices(A, B, dt=1.0, premises=[Premise("sin_x1", (-1.0, 1.0))])


def _three_state_model() -> TSModel:
    rng = np.random.default_rng(33)
    n, m, r = 3, 2, 4
    A = np.eye(n) + 0.1 * (rng.normal(size=(n, n)) + 0.3 * rng.normal(size=(r, n, n))) / np.sqrt(n)
    B = 0.1 * (rng.normal(size=(n, m)) + 0.3 * rng.normal(size=(r, n, m)))
    prem = [Premise("alpha", (-1.0, 2.0)), Premise("beta", (0.3, 4.1))]
    return TSModel.from_vertices(A, B, dt=0.1, premises=prem)


@pytest.fixture(scope="module")
def nq_cases(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    work = tmp_path_factory.mktemp("nonpdc")
    out = {}
    for key, model, prefix in (("hard", _hard_model(), "nq"), ("three", _three_state_model(), "nq3")):
        design = nonquadratic_synthesis(model)
        assert design.status == "feasible", design.certificate.summary()
        header = tstoolbox.export_c_header(model, design, work / f"{key}.h", prefix=prefix)
        rng = np.random.default_rng(9)
        N = 64
        lo = np.array([q.lo for q in model.premises])
        hi = np.array([q.hi for q in model.premises])
        z = lo + (hi - lo) * rng.uniform(size=(N, len(lo)))
        z[:4] = np.array([lo, hi, lo, hi])[:, : len(lo)]  # vertices / bounds included
        x = rng.normal(size=(N, model.n_states)) * 10.0 ** rng.uniform(-2, 2, size=(N, 1))
        x32, z32 = cbuild.write_vectors(work / f"{key}_vectors.h", x, z)
        h = model.memberships(z32.astype(float))
        u = design.control(x32.astype(float), h)
        Gh = np.einsum("ki,iab->kab", h, design.G)
        v = np.linalg.solve(Gh, x32.astype(float)[..., None])[..., 0]
        # componentwise (Skeel) sizes: |K(h)| (Σ h_i |G_i|) |v| + (Σ h_i |F_i|) |v|
        Gabs = np.einsum("ki,iab->kab", h, np.abs(design.G))
        Fabs = np.einsum("ki,imj->kmj", h, np.abs(design.F))
        K = design.gain(h)
        scale = (np.einsum("kmj,kj->km", np.abs(K), np.einsum("kab,kb->ka", Gabs, np.abs(v)))
                 + np.einsum("kmj,kj->km", Fabs, np.abs(v)))
        out[key] = dict(model=model, design=design, header=header, prefix=prefix, work=work,
                        vectors=work / f"{key}_vectors.h", u=u, scale=scale, x=x32, z=z32)
    return out


def _check(case: dict, got: np.ndarray, what: str) -> None:
    n = case["model"].n_states
    err = np.abs(got.astype(float) - case["u"]) / case["scale"]
    assert np.all(np.isfinite(err)), what
    assert err.max() <= 8 * n * EPS32, f"{what}: max relative error {err.max() / EPS32:.2f} ε"
    # sharp: at most vectors |u| is far above the tolerance, so a wrong sign or coefficient fails
    ratio = np.abs(case["u"]) / case["scale"]
    assert np.median(ratio) > 100 * 8 * n * EPS32, np.median(ratio)


@pytest.mark.parametrize("key", ["hard", "three"])
def test_host_matches_python(key: str, nq_cases) -> None:
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    case = nq_cases[key]
    exe = cbuild.build_host(case["header"], case["vectors"], case["prefix"],
                            case["work"] / f"host_{key}")
    res = cbuild.parse_harness(cbuild._run([exe]), case["model"].n_inputs)
    _check(case, res.fast, f"{key} host {case['prefix']}_control")
    _check(case, res.reference, f"{key} host {case['prefix']}_control_reference")
    case["host"] = res


@pytest.mark.parametrize("key", ["hard", "three"])
def test_cortex_m3_matches_python_and_host(key: str, nq_cases) -> None:
    missing = cbuild.missing_tools(*ARM_TOOLS)
    if missing:
        pytest.skip(f"Cortex-M3 toolchain/emulator not installed ({', '.join(missing)}); "
                    f"install with: {INSTALL_HINT}")
    case = nq_cases[key]
    elf = cbuild.build_target(cbuild.HARNESS, case["header"], case["vectors"], case["prefix"],
                              case["work"] / f"target_{key}.elf")
    res = cbuild.parse_harness(cbuild.run_qemu(elf), case["model"].n_inputs)
    _check(case, res.fast, f"{key} Cortex-M3 control")
    _check(case, res.reference, f"{key} Cortex-M3 control_reference")
    host = case.get("host")
    if host is not None and host.flt_eval_method == 0 and res.flt_eval_method == 0:
        np.testing.assert_array_equal(res.fast.view(np.uint32), host.fast.view(np.uint32))


def test_strict_warnings_and_two_prefixes_together(nq_cases, tmp_path: Path) -> None:
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    src = tmp_path / "both.c"
    a, b = nq_cases["hard"], nq_cases["three"]
    src.write_text(
        f'#include "{a["header"]}"\n#include "{b["header"]}"\n'
        "int main(void)\n{\n    float x[3] = {1.0f, 2.0f, 3.0f}, z[2] = {0.5f, 1.0f}, u[2];\n"
        "    return nq_control(x, z, u) + nq3_control(x, z, u);\n}\n", encoding="ascii")
    cbuild._run(["gcc", *cbuild.HOST_CFLAGS, *cbuild.EXTRA_WARNINGS, str(src), "-o",
                 str(tmp_path / "both")])
    cbuild._run([tmp_path / "both"])


def test_zero_pivot_returns_minus_one(tmp_path: Path) -> None:
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    # a premise far outside its bounds makes G(h) an extrapolation; NaN input poisons the pivots
    case_model = _hard_model()
    design = nonquadratic_synthesis(case_model)
    header = tstoolbox.export_c_header(case_model, design, tmp_path / "nq.h", prefix="nq")
    src = tmp_path / "nan.c"
    src.write_text(
        f'#include "{header}"\n'
        "int main(void)\n{\n    float x[2] = {1.0f, 1.0f}, z[1], u[1] = {5.0f};\n"
        "    volatile float zero = 0.0f;\n    z[0] = zero / zero;\n"
        "    if (nq_control(x, z, u) != -1) return 1;\n"
        "    return u[0] < 0.0f || u[0] > 0.0f;\n}\n", encoding="ascii")
    cbuild._run(["gcc", *cbuild.HOST_CFLAGS, str(src), "-o", str(tmp_path / "nan")])
    cbuild._run([tmp_path / "nan"])


def test_header_text_and_errors(nq_cases, tmp_path: Path) -> None:
    case = nq_cases["three"]
    text = Path(case["header"]).read_text()
    assert "int nq3_control(const float *x, const float *z, float *u)" in text
    assert "static const float nq3_G[NQ3_NR][NQ3_NX][NQ3_NX]" in text
    assert "malloc" not in text and "#include" not in text
    assert "Certificate status: feasible" in text
    # same design, same bytes
    again = tstoolbox.export_c_header(case["model"], case["design"], tmp_path / "again.h",
                                      prefix="nq3")
    assert again.read_text() == text
    bad = nonquadratic_synthesis(_hard_model(), decay_rate=5.0)
    with pytest.raises(InvalidInputError, match="no law"):
        tstoolbox.export_c_header(_hard_model(), bad, tmp_path / "bad.h")
    with pytest.raises(InvalidInputError, match="does not fit"):
        tstoolbox.export_c_header(case["model"], nq_cases["hard"]["design"], tmp_path / "x.h")
    with pytest.raises(InvalidInputError, match="prefix"):
        tstoolbox.export_c_header(case["model"], case["design"], tmp_path / "y.h", prefix="1x")


def _neighbours(b: float) -> tuple[np.float32, np.float32]:
    """The two float32 values around the exact bound b (equal when b is representable)."""
    f = np.float32(b)
    if float(f) == b:
        return f, f
    lo, hi = (np.nextafter(f, np.float32(-np.inf)), f) if float(f) > b else (
        f, np.nextafter(f, np.float32(np.inf)))
    return lo, hi


def test_premise_exactly_on_its_bound_is_accepted_on_the_host(nq_cases, tmp_path: Path) -> None:
    """Bounds 0.3 and 4.1 are not float32 numbers: a value exactly on the bound reaches C as
    either neighbouring float32, and both must pass ``nq3_premises_in_bounds`` (the tables are
    rounded outward, as in the PDC header: before the shared emitter the non-PDC header stored
    the nearest float and rejected 0.29999998f and 4.1000004f); two floats further out fail."""
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    case = nq_cases["three"]
    model = case["model"]
    lo = [q.lo for q in model.premises]
    hi = [q.hi for q in model.premises]
    mid = [0.5 * (a + b) for a, b in zip(lo, hi, strict=True)]
    zs, want = [], []
    for j in range(len(lo)):
        for b, out_dir in ((lo[j], -np.inf), (hi[j], np.inf)):
            for v in _neighbours(b):
                z = list(mid)
                z[j] = float(v)
                zs.append(z)
                want.append("1")
            far = _neighbours(b)[0 if out_dir < 0 else 1]
            for _ in range(2):
                far = np.nextafter(far, np.float32(out_dir))
            z = list(mid)
            z[j] = float(far)
            zs.append(z)
            want.append("0")
    rows = ",\n".join("    {" + ", ".join(f"{np.float32(v).item()!r}f" for v in z) + "}"
                      for z in zs)
    src = tmp_path / "bounds.c"
    src.write_text(
        f'#include <stdio.h>\n#include "{case["header"]}"\n'
        f"static const float zs[{len(zs)}][NQ3_NZ] = {{\n{rows}\n}};\n"
        "int main(void)\n{\n    int k;\n"
        f"    for (k = 0; k < {len(zs)}; ++k) {{\n"
        '        printf("%d", nq3_premises_in_bounds(zs[k]));\n    }\n    return 0;\n}\n',
        encoding="ascii")
    exe = tmp_path / "bounds"
    cbuild._run(["gcc", *cbuild.STRICT, str(src), "-o", str(exe)])
    assert cbuild._run([exe]) == "".join(want)


def test_bound_tables_are_the_pdc_headers(nq_cases) -> None:
    """One emitter (``_ctext.premise_bound_tables``): the same lines in both headers."""
    case = nq_cases["three"]
    model = case["model"]
    pdc = tstoolbox.codegen.render_c_header(model, np.zeros((4, 2, 3)), prefix="nq3")
    nonpdc = Path(case["header"]).read_text()
    tables = [ln for ln in pdc.splitlines() if ln.startswith("static const float nq3_z_")]
    assert len(tables) == 3 and all(ln in nonpdc.splitlines() for ln in tables)
