"""Fixtures of the C-export tests: designs, test vectors, and binaries compiled once per session."""

from __future__ import annotations

from pathlib import Path

import cbuild
import numpy as np
import pytest
from cg_cases import (
    ARM_TOOLS,
    INSTALL_HINT,
    Case,
    Design,
    generic_vectors,
    make_case,
    paper_design_function,
    pendubot_standin,
    pendubot_vectors,
)

import tstoolbox
from tstoolbox import Premise, TSModel

# With --doctest-modules pytest would import this file (and the helpers, which hold no doctests)
# a second time, as a plain module named "conftest" that clashes with any other rootless
# conftest.py (tests/case_pendubot/conftest.py). Conftest loading itself is not affected.
collect_ignore = ["conftest.py", "cbuild.py", "cg_cases.py", "header_equiv.py"]


@pytest.fixture(scope="session")
def pendubot_design() -> Design:
    """``pendubot.paper_design(Parameters())`` when available, else the stand-in recipe."""
    fn = paper_design_function()
    if fn is None:
        return pendubot_standin()
    import pendubot

    res = fn(pendubot.Parameters())
    return Design("pendubot", res.model, np.asarray(res.K), "pdc", res)


@pytest.fixture(scope="session")
def generic_design() -> Design:
    """Three premises with off-centre bounds, m = 3, n = 5, some structure and exact zeros."""
    rng = np.random.default_rng(20261212)
    premises = [
        Premise("alpha", (-2.0, 3.0)),
        Premise("beta", (0.3, 4.1)),  # centre 2.2 is not a float32
        Premise("gamma", (-1.0, 1.0)),
    ]
    r, m, n = 8, 3, 5
    K = rng.normal(scale=[1.0, 10.0, 100.0, 0.1, 3.0], size=(r, m, n))
    K[:, :, 3] = K[0, :, 3]  # a column shared by all vertices
    K[:, 1, 0] = 0.0  # an exactly zero entry
    bits = tstoolbox.vertex_bits(3)
    K[:, 2, :] = K[bits[:, 2] == 0, 2, :][bits[:, 0] * 2 + bits[:, 1]]  # row 2: no gamma
    model = TSModel(
        rng.normal(size=(r, n, n)), rng.normal(size=(r, n, m)), dt=0.002, premises=premises
    )
    return Design("generic", model, K, "ctl3", None)


@pytest.fixture(scope="session")
def work_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("codegen")


@pytest.fixture(scope="session")
def cases(work_dir: Path, pendubot_design: Design, generic_design: Design) -> dict[str, Case]:
    """Headers generated fresh from the designs (the committed one is checked separately)."""
    out = {}
    for design, vec in ((pendubot_design, pendubot_vectors), (generic_design, generic_vectors)):
        header = tstoolbox.export_c_header(
            design.model, design.K, work_dir / f"{design.name}.h", design.prefix,
            design_info=design.design_info,
        )
        x, z = vec(design)
        out[design.name.split("-")[0]] = make_case(design, header, work_dir, x, z)
    return out


@pytest.fixture(scope="session")
def host_outputs(cases: dict[str, Case], work_dir: Path) -> dict[str, cbuild.HarnessOutput]:
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    out = {}
    for key, case in cases.items():
        exe = cbuild.build_host(case.header, case.vectors, case.design.prefix,
                                work_dir / f"host_{key}")
        out[key] = cbuild.parse_harness(cbuild._run([exe]), case.design.model.n_inputs)
    return out


@pytest.fixture(scope="session")
def arm_tools() -> None:
    missing = cbuild.missing_tools(*ARM_TOOLS)
    if missing:
        pytest.skip(f"Cortex-M3 toolchain/emulator not installed ({', '.join(missing)}); "
                    f"install with: {INSTALL_HINT}")


@pytest.fixture(scope="session")
def target_outputs(
    arm_tools: None, cases: dict[str, Case], work_dir: Path
) -> dict[str, cbuild.HarnessOutput]:
    out = {}
    for key, case in cases.items():
        elf = cbuild.build_target(cbuild.HARNESS, case.header, case.vectors, case.design.prefix,
                                  work_dir / f"target_{key}.elf")
        out[key] = cbuild.parse_harness(cbuild.run_qemu(elf), case.design.model.n_inputs)
    return out
