"""Cost of the generated law on the Cortex-M3: instructions per call and code size.

Instructions are counted by QEMU with one instruction per translation block (-singlestep) and
every block execution logged (-d exec,nochain); the cost of a call is the count of a benchmark
doing N calls minus the count of the same program with an empty call, divided by N. The numbers
are recorded in docs/performance.md (section "Cortex-M3").
"""

from __future__ import annotations

from pathlib import Path

import cbuild
import pytest

BUDGET = 3000  # instructions per pdc_control call for the 8-state, 4-vertex pendubot law


@pytest.fixture(scope="module")
def pendubot_cost(arm_tools, cases, work_dir: Path) -> cbuild.Cost:
    case = cases["pendubot"]
    work = work_dir / "cost"
    work.mkdir(exist_ok=True)
    return cbuild.measure(case.header, case.design.prefix, case.vectors, work, n_calls=32)


def test_counting_is_per_instruction(arm_tools, cases, work_dir: Path) -> None:
    case = cases["pendubot"]
    elf = cbuild.build_target(cbuild.BENCH, case.header, case.vectors, "pdc",
                              work_dir / "bench_check.elf", ["-DN_CALLS=2"])
    assert cbuild.one_instruction_per_block(elf, work_dir / "in_asm.log")


def test_pendubot_law_within_budget(pendubot_cost: cbuild.Cost) -> None:
    assert pendubot_cost.fast_instructions < BUDGET, pendubot_cost
    # the monomial form is much cheaper than the plain vertex form it replaces
    assert pendubot_cost.fast_instructions < 0.5 * pendubot_cost.reference_instructions
    # and it is real work: at least one soft-float call per kept coefficient (~20 instructions)
    assert pendubot_cost.fast_instructions > 20 * 20


def test_code_size_is_small(pendubot_cost: cbuild.Cost) -> None:
    assert 0 < pendubot_cost.fast_text_bytes < 1024, pendubot_cost
    assert 0 < pendubot_cost.fast_image_growth_bytes < 4096, pendubot_cost
