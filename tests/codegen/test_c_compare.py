"""The generated C law, compiled for the host and for the Cortex-M3 (QEMU), against Python.

Error measure: for input k the error |u_C − u_exact|_k is divided by
    s_k = Σ_j (Σ_i h_i(z) |K_i,kj|) |x_j|,
the size of the terms the law adds up. Storing the vertex gains in float32 alone perturbs u_k by
up to 2**-24 s_k, so s_k is the natural scale of any float32 implementation; 1e-6 s_k allows
about 17 unit roundoffs (the longest chain of roundings in the generated code is ~12).
"""

from __future__ import annotations

import numpy as np
import pytest
from cg_cases import Case

TOL = 1e-6


def _relative_error(u: np.ndarray, case: Case) -> np.ndarray:
    return np.abs(u.astype(float) - case.u_exact) / case.scale


@pytest.mark.parametrize("key", ["pendubot", "generic"])
def test_host_matches_python(key: str, cases: dict[str, Case], host_outputs) -> None:
    case, out = cases[key], host_outputs[key]
    assert out.fast.shape == case.u_exact.shape
    err_fast = _relative_error(out.fast, case)
    err_ref = _relative_error(out.reference, case)
    assert np.all(np.isfinite(err_fast)) and np.all(np.isfinite(err_ref))
    assert err_fast.max() <= TOL, f"{key}: pdc_control max relative error {err_fast.max():.3g}"
    assert err_ref.max() <= TOL, f"{key}: reference max relative error {err_ref.max():.3g}"
    # the comparison is sharp: a single wrong coefficient or sign would be far above TOL
    assert np.abs(case.u_exact).max() > 1e3 * TOL * case.scale.max()


@pytest.mark.parametrize("key", ["pendubot", "generic"])
def test_target_matches_python(key: str, cases: dict[str, Case], target_outputs) -> None:
    case, out = cases[key], target_outputs[key]
    assert out.fast.shape == case.u_exact.shape
    err_fast = _relative_error(out.fast, case)
    err_ref = _relative_error(out.reference, case)
    assert err_fast.max() <= TOL, f"{key}: Cortex-M3 max relative error {err_fast.max():.3g}"
    assert err_ref.max() <= TOL, f"{key}: Cortex-M3 reference max relative error {err_ref.max():.3g}"


@pytest.mark.parametrize("key", ["pendubot", "generic"])
def test_target_bitwise_equals_host(key: str, host_outputs, target_outputs) -> None:
    """IEEE single arithmetic in C99 order, no contraction: both targets give the same bits."""
    host, target = host_outputs[key], target_outputs[key]
    if host.flt_eval_method != 0 or target.flt_eval_method != 0:
        pytest.skip(f"FLT_EVAL_METHOD host={host.flt_eval_method}, target={target.flt_eval_method}: "
                    "float expressions may be evaluated in wider precision, bits can differ")
    np.testing.assert_array_equal(target.fast.view(np.uint32), host.fast.view(np.uint32))
    np.testing.assert_array_equal(target.reference.view(np.uint32), host.reference.view(np.uint32))


def test_headers_coexist_and_degenerate_laws_compile(cases, host_outputs, tmp_path) -> None:
    """Two prefixes in one translation unit; laws without z- or x-dependence stay warning-free,
    also under -Wdouble-promotion -Wconversion -Wshadow and friends."""
    import cbuild

    from tstoolbox import Premise, TSModel, export_c_header

    prem = [Premise("z", (0.0, 1.0))]
    model = TSModel(np.zeros((2, 2, 2)), np.zeros((2, 2, 1)), premises=prem)
    const = export_c_header(model, np.ones((2, 1, 2)), tmp_path / "const.h", "k_const")
    zero = export_c_header(model, np.zeros((2, 1, 2)), tmp_path / "zero.h", "k_zero")
    src = tmp_path / "tu.c"
    src.write_text(
        "void f(const float *x, const float *z, float *u);\n"
        "void f(const float *x, const float *z, float *u)\n{\n"
        "    pdc_control(x, z, u);\n    ctl3_control(x, z, u);\n"
        "    k_const_control(x, z, u);\n    k_zero_control(x, z, u);\n}\n"
    )
    cbuild._run(["gcc", *cbuild.HOST_CFLAGS, *cbuild.EXTRA_WARNINGS, "-c",
                 "-include", cases["pendubot"].header, "-include", cases["generic"].header,
                 "-include", const, "-include", zero, src, "-o", tmp_path / "tu.o"])
    if not cbuild.missing_tools("g++"):  # firmware written in C++ can include it as well
        cbuild._run(["g++", "-x", "c++", "-std=c++11", "-Wall", "-Wextra", "-Werror", "-pedantic",
                     "-c", "-include", cases["pendubot"].header, "-include",
                     cases["generic"].header, "-include", const, "-include", zero, src,
                     "-o", tmp_path / "tu_cxx.o"])
