"""Every script in examples/ runs to completion and checks its own result.

Each script is run as a user would run it (``python examples/<name>.py``, in a subprocess, from
the repository root) and must exit with status 0. A script that asserts nothing proves nothing,
so each must contain at least one ``assert`` (or raise on failure explicitly).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def test_there_are_examples() -> None:
    names = {p.name for p in EXAMPLES}
    assert "cart_pendulum_model.py" in names, names


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_and_checks_itself(script: Path, tmp_path: Path) -> None:
    source = script.read_text(encoding="utf-8")
    assert "assert " in source or "raise SystemExit(" in source, (
        f"{script.name} checks nothing: every example must assert its own result"
    )
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONHASHSEED="0")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(ROOT / "cases"), env.get("PYTHONPATH", "")])
    proc = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,  # scripts must not depend on the working directory (outputs go here)
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, (
        f"{script.name} exited with {proc.returncode}\n--- stdout\n{proc.stdout}\n--- stderr\n{proc.stderr}"
    )
