"""Every generated header compiles as its own translation unit under the strict flags, and
records the provenance of whatever result the toolbox returned (issue 9, item 6)."""

from __future__ import annotations

import re
import types
from pathlib import Path

import cbuild
import numpy as np
import pytest

from tstoolbox import (
    Disk,
    Premise,
    TSModel,
    lqr_then_verify,
    pdc_synthesis,
    render_c_header,
    verify_pdc,
)


def _compile_alone(header: Path, tmp_path: Path, *, cxx: bool = False) -> None:
    """Compile the header as the main file: unused static data would be reported here."""
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    cbuild._run(["gcc", *cbuild.STRICT, *cbuild.EXTRA_WARNINGS, "-O2", "-x", "c", "-c", header,
                 "-o", tmp_path / "alone.o"])
    if cxx and not cbuild.missing_tools("g++"):
        cbuild._run(["g++", "-x", "c++", "-std=c++11", "-Wall", "-Wextra", "-Werror", "-pedantic",
                     "-c", header, "-o", tmp_path / "alone_cxx.o"])


@pytest.fixture(scope="module")
def model() -> TSModel:
    A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
    return TSModel(A, B, dt=0.1, premises=[Premise("z", (-0.5, 2.0))])


@pytest.mark.parametrize("key", ["pendubot", "generic"])
def test_generated_headers_compile_alone(key: str, cases, tmp_path: Path) -> None:
    _compile_alone(cases[key].header, tmp_path, cxx=True)


def test_minimal_header_compiles_alone_without_any_use(model, tmp_path: Path) -> None:
    """Before the fix: 'pdc_z_lo defined but not used' under -Wall -Werror (gcc, C)."""
    header = tmp_path / "one.h"
    header.write_text(render_c_header(model, np.zeros((2, 1, 2))))
    _compile_alone(header, tmp_path)


def test_premises_in_bounds_uses_the_bounds(model, tmp_path: Path) -> None:
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler")
    header = tmp_path / "b.h"
    header.write_text(render_c_header(model, np.ones((2, 1, 2))))
    src = tmp_path / "b.c"
    src.write_text(
        "#include <stdio.h>\n#include <math.h>\n"
        "int main(void)\n{\n"
        "    const float zs[6] = {-0.5f, 2.0f, 0.0f, -0.5000001f, 2.0000002f, NAN};\n"
        "    int k;\n"
        "    for (k = 0; k < 6; ++k) {\n"
        "        printf(\"%d\", pdc_premises_in_bounds(&zs[k]));\n"
        "    }\n"
        "    return 0;\n}\n")
    exe = tmp_path / "b"
    cbuild._run(["gcc", *cbuild.STRICT, "-include", header, src, "-o", exe])
    assert cbuild._run([exe]) == "111000"


def _fields(text: str) -> dict[str, str]:
    out = {}
    for label in ("Design method", "Certificate status", "Certificate margin", "Region",
                  "Relaxation", "Bounds", "Radius", "Solver"):
        m = re.search(rf"^ \* {label}: +(.*(?:\n \*  {{10,}}.*)*)", text, re.M)
        assert m, f"{label} missing from the header"
        out[label] = re.sub(r"\s*\n \*\s+", " ", m.group(1))
    return out


def test_design_info_pdc_design(model) -> None:
    design = pdc_synthesis(model, Disk(0.0, 0.95), relaxation="tuan")
    assert design.status == "feasible"
    f = _fields(render_c_header(model, design.K, design_info=design))
    assert f["Design method"].startswith("pdc_synthesis (")
    assert f["Certificate status"] == "feasible"
    assert f["Certificate margin"].startswith(f"{design.certificate.margin:.3g} (relative")
    assert f["Region"] == repr(design.region)
    assert f["Relaxation"] == design.relaxation
    # the default M bound is a normalization of the solve, not a constraint of the design
    # (issue 27: the header named the solver's internal bound as if the user had set it)
    assert f["Bounds"] == "none"
    bounded = pdc_synthesis(model, Disk(0.0, 0.95), relaxation="tuan", max_gain=50.0)
    assert bounded.status == "feasible"
    # the user's bound as given (Design.call_options), not the certificate's row names
    assert _fields(render_c_header(model, bounded.K,
                                   design_info=bounded))["Bounds"] == "max_gain = 50"
    assert f["Solver"] == design.certificate.solver
    assert "not recorded" not in f["Design method"] + f["Region"] + f["Relaxation"]


def test_design_info_pdc_design_with_performance_bounds(model) -> None:
    design = pdc_synthesis(model, input_bound=80.0, x0=1.0)
    assert design.status == "feasible"
    f = _fields(render_c_header(model, design.K, design_info=design))
    # the user's bounds as given, not the certificate's row names ("x0 ball", "input bound")
    assert f["Bounds"] == "input_bound = 80; x0 = 1"


def test_design_info_lqr_verify_result(model) -> None:
    res = lqr_then_verify(model, np.eye(2), np.eye(1))
    f = _fields(render_c_header(model, res.K, design_info=res))
    assert f["Design method"].startswith("lqr_then_verify")
    assert f["Certificate status"] == res.status
    assert f["Region"] == repr(res.certificate.region)
    assert f["Relaxation"] == res.certificate.extra["relaxation"]
    assert f["Radius"].startswith(f"{res.radius:.7g} (smallest certified")


def test_design_info_bare_certificate(model) -> None:
    K = pdc_synthesis(model).K
    cert = verify_pdc(model, K)
    f = _fields(render_c_header(model, K, design_info=cert))
    assert f["Design method"] == f"verify_pdc (certificate only, {cert.conditions} conditions)"
    assert f["Certificate status"] == cert.status
    assert f["Region"] == repr(cert.region)


def test_design_info_future_result_by_duck_typing(model) -> None:
    """A result type the header code has never heard of: anything with a .certificate."""
    K = pdc_synthesis(model).K
    cert = verify_pdc(model, K)

    class FuzzyLyapunovDesign:  # e.g. issue 12's non-quadratic design
        def __init__(self) -> None:
            self.certificate = cert
            self.region = Disk(0.0, 0.99)
            self.decay_rate = 0.5

    f = _fields(render_c_header(model, K, design_info=FuzzyLyapunovDesign()))
    assert f["Design method"] == f"verify_pdc (from FuzzyLyapunovDesign, {cert.conditions} conditions)"
    assert f["Region"] == "Disk(center=0, radius=0.99)"  # the result's own field wins
    assert f["Bounds"].startswith("decay_rate = 0.5")
    assert f["Certificate margin"] != "not recorded"


def test_design_info_mapping_and_nothing(model) -> None:
    K = np.zeros((2, 1, 2))
    text = render_c_header(model, K)
    f = _fields(text)
    assert set(f.values()) == {"not recorded"}
    hint = "gains given alone: export_c_header(design, path) records the design above"
    assert hint in text  # how to record it; not where something was given
    text = render_c_header(model, K, design_info=types.MappingProxyType(
        {"method": "pole placement", "region": "Re s < -1", "relaxation": "none"}))
    assert hint not in text
    f = _fields(text)
    assert (f["Design method"], f["Region"], f["Relaxation"]) == ("pole placement", "Re s < -1",
                                                                  "none")
