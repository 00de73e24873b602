"""The committed-header check (header_equiv.py) accepts solver noise and catches real changes.

Solver noise: gains moved by ~1e-7 relative, enough to change float32 literals and, through the
exact-equality sharing of _fast_law, the factoring of the fast law. Real changes: a design whose
gains moved by 1e-4 relative, a changed comment or declaration, a changed fast-law body.
"""

from __future__ import annotations

import re
from pathlib import Path

import cbuild
import header_equiv
import numpy as np
import pytest
from cg_cases import Design
from header_equiv import assert_header_current, compare_headers

from tstoolbox import render_c_header

REGEN = "pendubot export-header --design paper --out cases/pendubot/firmware"
NEEDS_GCC = pytest.mark.skipif(bool(cbuild.missing_tools("gcc")), reason="no host C compiler (gcc)")


def _render(design: Design, K: np.ndarray) -> str:
    return render_c_header(design.model, K, design.prefix, design_info=design.design_info)


def _cost(text: str) -> tuple[int, int]:
    m = re.search(r"Cost per call: (\d+) float multiplies and (\d+) float adds", text)
    assert m is not None
    return int(m.group(1)), int(m.group(2))


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="ascii")
    return path


@pytest.fixture(scope="module")
def base(pendubot_design: Design) -> str:
    return _render(pendubot_design, pendubot_design.K)


def test_tolerances_match_the_c_export_tests() -> None:
    from test_c_compare import TOL

    assert header_equiv.IMPL_TOL == TOL
    assert header_equiv.RTOL == 1e-5 and header_equiv.FLOOR == 1e-7


def test_solver_noise_changing_literals_and_factoring_is_equivalent(
    pendubot_design: Design, base: str, tmp_path: Path
) -> None:
    # The paper's gains are mirror-symmetric, so _fast_law shares products between the inputs;
    # noise of 2e-7 relative (a LAPACK/solver change) breaks the exact float32 equalities.
    rng = np.random.default_rng(3)
    K = pendubot_design.K * (1 + 2e-7 * rng.standard_normal(pendubot_design.K.shape))
    noisy = _render(pendubot_design, K)
    assert noisy != base
    assert _cost(noisy) != _cost(base), "the noise should change the factoring of the fast law"
    res = assert_header_current(_write(tmp_path, "committed.h", base),
                                _write(tmp_path, "fresh.h", noisy), REGEN, tmp_path)
    assert res.ok and res.max_table_error < 0.1
    if not cbuild.missing_tools("gcc"):
        assert res.compiled and res.max_output_error < 0.5


@pytest.mark.parametrize("how", ["uniform", "random", "smallest gain 1e-3"])
def test_design_moved_by_1e_4_is_stale(pendubot_design: Design, base: str, tmp_path: Path,
                                       how: str) -> None:
    rng = np.random.default_rng(4)
    K = pendubot_design.K
    if how == "uniform":
        d = np.full(K.shape, 1e-4)
    elif how == "random":
        d = 1e-4 * rng.choice([-1.0, 1.0], K.shape)
    else:  # one of the smallest gains (5e-4 of the largest) alone
        d = np.zeros(K.shape)
        d[np.unravel_index(np.argmin(np.abs(K)), K.shape)] = 1e-3
    moved = _render(pendubot_design, K * (1 + d))
    res = compare_headers(base, moved)
    assert not res.ok and any("pdc_K" not in p and "relative change" in p for p in res.problems)
    with pytest.raises(AssertionError, match=re.escape(f"Regenerate it with `{REGEN}`")):
        assert_header_current(_write(tmp_path, "c.h", base), _write(tmp_path, "f.h", moved), REGEN)


def test_generator_changes_in_text_are_stale(base: str) -> None:
    changes = {
        "comment": ("Sector bounds of the premises", "Sector limits of the premises"),
        "declaration": ("static inline void pdc_memberships", "static void pdc_memberships"),
        "reference law": ("acc += g * x[j];", "acc += g * x[j] * 1.0f;"),
        "a define": ("#define PDC_NR 4", "#define PDC_NR 5"),
        "the sample time": ("#define PDC_TS 1e-02f", "#define PDC_TS 1.0001e-02f"),
        "a printed margin": ("Certificate margin: 1.34e-05", "Certificate margin: 1.36e-05"),
        "a version": ("tstoolbox 0.1.0", "tstoolbox 0.1.1"),
        "a bound": ("pdc_z_lo[PDC_NZ] = {-1e+00f", "pdc_z_lo[PDC_NZ] = {-9.999e-01f"),
    }
    for what, (old, new) in changes.items():
        assert old in base, what
        res = compare_headers(base, base.replace(old, new, 1))
        assert not res.ok, f"a change of {what} was not caught"
    # a printed margin one unit in its last digit away is a rounding of a nearby value: fine
    near = base.replace("Certificate margin: 1.34e-05", "Certificate margin: 1.35e-05")
    assert compare_headers(base, near, compile=False).ok


def _body(text: str) -> str:
    start = text.index("static inline void pdc_control(")
    return text[start : text.index("\n}\n", start)]


@NEEDS_GCC
@pytest.mark.parametrize("edit", ["coefficient", "small-gain coefficient", "sign", "state"])
def test_fast_law_body_changes_are_caught_by_the_compiled_check(base: str, edit: str) -> None:
    body = _body(base)
    if edit == "coefficient":  # the largest gain, off by 1e-4 relative
        new = body.replace("1.1208867e+04f", "1.1210e+04f")
    elif edit == "small-gain coefficient":  # a coefficient of the smallest gains, off by 1e-3
        new = body.replace("5.3673096e+00f * x[5]", "5.373e+00f * x[5]")
    elif edit == "sign":
        new = body.replace("+ t2 * (p4 - p5)", "+ t2 * (p4 + p5)")
    else:
        new = body.replace("5.261258e+01f * x[4]", "5.261258e+01f * x[5]", 1)
    assert new != body
    res = compare_headers(base, base.replace(body, new))
    assert res.compiled and not res.ok, edit
    assert all(p.startswith("compiled pdc_control differs") for p in res.problems), res.problems


def test_without_gcc_text_and_tables_are_still_checked(
    base: str, pendubot_design: Design, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(cbuild, "missing_tools", lambda *tools: list(tools))
    rng = np.random.default_rng(3)
    noisy = _render(pendubot_design,
                    pendubot_design.K * (1 + 2e-7 * rng.standard_normal(pendubot_design.K.shape)))
    with pytest.warns(UserWarning, match=r"gcc not found.*\(c\).*skipped"):
        res = assert_header_current(_write(tmp_path, "c.h", base), _write(tmp_path, "f.h", noisy),
                                    REGEN)
    assert res.ok and not res.compiled
    moved = _render(pendubot_design, pendubot_design.K * (1 + 1e-4))
    assert not compare_headers(base, moved).ok
