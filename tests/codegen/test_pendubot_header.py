"""The committed pendubot header is what `pendubot export-header` writes today (up to solver noise:
tests/codegen/header_equiv.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
from cg_cases import COMMITTED_HEADER, paper_design_function
from header_equiv import assert_header_current

REGENERATE = "pendubot export-header --design paper --out cases/pendubot/firmware"


def test_committed_header_is_current(tmp_path: Path, pendubot_design) -> None:
    if paper_design_function() is None:
        pytest.skip("pendubot.paper_design is not available yet, so the committed header "
                    "cannot be regenerated and compared")
    from pendubot.export import write_header

    assert COMMITTED_HEADER.is_file(), f"{COMMITTED_HEADER} is missing; run {REGENERATE}"
    fresh = write_header(tmp_path)
    assert fresh == tmp_path / "pdc_pendubot.h"
    # `pendubot export-header` passes the design it already computed: same bytes
    assert pendubot_design.name == "pendubot"
    again = write_header(tmp_path / "cli", design=pendubot_design.design_info)
    assert again.read_bytes() == fresh.read_bytes()
    # the committed copy: same text, tables within solver noise, same compiled law
    assert_header_current(COMMITTED_HEADER, fresh, REGENERATE, tmp_path)


def test_committed_header_records_the_design() -> None:
    text = COMMITTED_HEADER.read_text()
    assert "#define PDC_NX 8" in text and "#define PDC_NU 2" in text
    assert "#define PDC_NZ 2" in text and "#define PDC_NR 4" in text
    assert "#define PDC_TS 1e-02f" in text
    assert "z[0] cos_theta3 in [-1, 1]" in text and "z[1] sin_theta3 in [-1, 1]" in text
