"""Recorded Cortex-M3 cost of the firmware control steps (instructions per 10 ms step).

The numbers in ``firmware/cost.json`` are measured under QEMU (one instruction per translation
block, every block counted; the benchmark's count minus that of an empty step) by
``tests/case_pendubot/test_pendubot_firmware.py``, which fails when they are stale by more than 10 %.
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["COST_FILE", "recorded_cost"]

#: The recorded numbers.
COST_FILE = Path(__file__).resolve().parent / "firmware" / "cost.json"


def recorded_cost() -> dict[str, int]:
    """``{"paper": n, "certified": n, "robust": n, "robust_delay": n}`` instructions per step
    ({} if not recorded).

    Examples
    --------
    >>> sorted(recorded_cost())
    ['certified', 'paper', 'robust', 'robust_delay']
    """
    if not COST_FILE.exists():
        return {}
    data = json.loads(COST_FILE.read_text())
    return {k: int(v) for k, v in data["instructions_per_step"].items()}
