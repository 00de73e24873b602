"""Every script in examples/ runs to completion and checks its own result.

Each script is run as a user would run it (``python examples/<name>.py``, in a subprocess, from
the repository root) and must exit with status 0. A script that asserts nothing proves nothing,
so each must contain at least one ``assert`` (or raise on failure explicitly).
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import _background
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def test_there_are_examples() -> None:
    names = {p.name for p in EXAMPLES}
    assert "cart_pendulum_model.py" in names, names


def _run_example(script: Path) -> subprocess.CompletedProcess:
    """``python examples/<name>.py`` as a user runs it, in a fresh empty working directory."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONHASHSEED="0")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(ROOT / "cases"), env.get("PYTHONPATH", "")])
    # scripts must not depend on the working directory (outputs go here)
    with tempfile.TemporaryDirectory(prefix=f"example-{script.stem}-") as cwd:
        return _background.run_command([sys.executable, str(script)], cwd=cwd, env=env,
                                       timeout=300)


def background_jobs(item: pytest.Item) -> list[tuple[Any, Any]]:
    """The example scripts run on tests/_background.py's worker (tests/conftest.py)."""
    if item.name.startswith("test_example_runs_and_checks_itself["):
        script = item.callspec.params["script"]
        return [(("example", str(script)), functools.partial(_run_example, script))]
    return []


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_and_checks_itself(script: Path) -> None:
    source = script.read_text(encoding="utf-8")
    assert "assert " in source or "raise SystemExit(" in source, (
        f"{script.name} checks nothing: every example must assert its own result"
    )
    proc = _background.result(("example", str(script)), functools.partial(_run_example, script))
    assert proc.returncode == 0, (
        f"{script.name} exited with {proc.returncode}\n--- stdout\n{proc.stdout}\n--- stderr\n{proc.stderr}"
    )
    # the docs' examples make no fragile design (issue 27: a fragile one is fixed with the
    # option its warning names, not by a threshold)
    assert "FragileDesignWarning" not in proc.stderr, proc.stderr


def _run_module(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), env_path()]))
    return subprocess.run(
        [sys.executable, "-m", "tstoolbox", *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def env_path() -> str:
    return os.environ.get("PYTHONPATH", "")


def test_cli_help_points_to_existing_pages() -> None:
    import re

    proc = _run_module("--help")
    assert proc.returncode == 0, proc.stderr
    assert "docs/modelling.md" in proc.stdout and "python -m tstoolbox demo" in proc.stdout
    pages = re.findall(r"docs/[\w./-]+", proc.stdout)
    assert len(pages) >= 5
    for page in pages:
        assert (ROOT / page).exists(), f"--help points to {page}, which does not exist"


def test_cli_demo_is_verified() -> None:
    proc = _run_module("demo")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "demo: verified" in proc.stdout and "FEASIBLE" in proc.stdout
    # the showcase is not flagged fragile: its model says where it holds (|x0| <= 1)
    assert "Warning" not in proc.stderr, proc.stderr
    assert "validity region ValidityRegion(|x0| ≤ 1, x1 free)" in proc.stdout


def test_cli_info() -> None:
    proc = _run_module("info")
    assert proc.returncode == 0, proc.stderr
    assert "tstoolbox" in proc.stdout and "cvxpy" in proc.stdout
