"""Cortex-M3 cost of the generated non-PDC law u = F(h) G(h)⁻¹ x, 8 states, 4 vertices.

    python benchmarks/bench_nonpdc_c.py

Designs ``nonquadratic_synthesis`` on a seeded random discrete plant (8 states, 2 inputs, 2
premises, 4 vertices), exports the header with ``export_c_header`` and counts the instructions
of one call under QEMU (tests/codegen/cbuild.py: -singlestep, every translation block logged,
minus an empty call, divided by the number of calls), for ``-O2`` and ``-Os``. Baseline in the
same process: the PDC header (``pdc_synthesis`` gains) of the same plant. Needs gcc-arm-none-eabi,
libnewlib-arm-none-eabi and qemu-system-arm.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "codegen"))

import cbuild  # noqa: E402

import tstoolbox as ts  # noqa: E402


def plant(seed: int = 81) -> ts.TSModel:
    n, m, r = 8, 2, 4
    rng = np.random.default_rng(seed)
    A = np.eye(n) + 0.1 * (rng.normal(size=(n, n)) + 0.3 * rng.normal(size=(r, n, n))) / np.sqrt(n)
    B = 0.1 * (rng.normal(size=(n, m)) + 0.3 * rng.normal(size=(r, n, m)))
    prem = [ts.Premise("z1", (-1.0, 2.0)), ts.Premise("z2", (0.5, 3.0))]
    return ts.TSModel.from_vertices(A, B, dt=0.1, premises=prem)


def main() -> int:
    missing = cbuild.missing_tools("arm-none-eabi-gcc", "arm-none-eabi-size", "qemu-system-arm")
    if missing:
        print(f"missing tools: {missing}; apt-get install gcc-arm-none-eabi "
              "libnewlib-arm-none-eabi qemu-system-arm")
        return 1
    model = plant()
    t0 = time.perf_counter()
    nq = ts.nonquadratic_synthesis(model)
    t1 = time.perf_counter()
    pdc = ts.pdc_synthesis(model)
    print(f"nonquadratic_synthesis: {nq.status} in {t1 - t0:.1f} s; pdc_synthesis: {pdc.status}")
    assert nq.status == "feasible" and pdc.status == "feasible"
    ops = ts.codegen.nonpdc_operation_count(8, 2, 4, 2)
    print(f"float operations per nq_control call (worst-case pivoting): {ops}")
    rng = np.random.default_rng(0)
    N = 16
    x = rng.normal(size=(N, 8))
    z = np.column_stack([rng.uniform(-1, 2, N), rng.uniform(0.5, 3, N)])
    with tempfile.TemporaryDirectory() as d:
        work = Path(d)
        cbuild.write_vectors(work / "vectors.h", x, z)
        hn = ts.export_c_header(model, nq, work / "nq.h", prefix="nq")
        hp = ts.export_c_header(model, pdc.K, work / "pdc.h", prefix="pdc")
        for flags in ([], ["-Os"]):
            cn = cbuild.measure(hn, "nq", work / "vectors.h", work, flags=flags)
            cp = cbuild.measure(hp, "pdc", work / "vectors.h", work, flags=flags)
            opt = " ".join(flags) or "-O2"
            print(f"{opt}: nq_control {cn.fast_instructions:.0f} instructions "
                  f"({cn.fast_text_bytes} B), nq_control_reference "
                  f"{cn.reference_instructions:.0f} ({cn.reference_text_bytes} B); "
                  f"baseline pdc_control {cp.fast_instructions:.0f} ({cp.fast_text_bytes} B), "
                  f"pdc_control_reference {cp.reference_instructions:.0f}; ratio nq/pdc "
                  f"{cn.fast_instructions / cp.fast_instructions:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
