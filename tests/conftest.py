"""Session-wide test machinery: the subprocess checks queued for the second core
(tests/_background.py; ``TSTOOLBOX_TEST_BACKGROUND=0`` turns the queue off, and each test then
runs its command itself, as it does in the workers of ``pytest -n``) and the MkDocs build
shared by tests/test_docs.py and tests/test_docs_browser.py."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import _background
import pytest

ROOT = Path(__file__).resolve().parents[1]

# With --doctest-modules pytest would import this file a second time, as a plain module named
# "conftest" that clashes with the other rootless conftest.py files (tests/codegen/,
# tests/case_pendubot/). Conftest loading itself is not affected.
collect_ignore = ["conftest.py"]


_TEMPORARY: list[Path] = []  # removed at the end of the session


def _build_site() -> tuple[Path, subprocess.CompletedProcess]:
    """``mkdocs build --strict`` into a fresh temporary folder: (site folder, the process)."""
    folder = Path(tempfile.mkdtemp(prefix="tstoolbox-site-"))
    _TEMPORARY.append(folder)
    site = folder / "site"
    proc = _background.run_command(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT,
        env=dict(os.environ, NO_MKDOCS_2_WARNING="1"),
        timeout=300,
    )
    return site, proc


SITE_KEY = ("mkdocs build --strict",)


def background_jobs(item: pytest.Item) -> list[tuple[Any, Any]]:
    """The commands the item's test runs (see tests/_background.py)."""
    module = getattr(item, "module", None)
    jobs = list(getattr(module, "background_jobs", lambda item: [])(item))
    if "built_site" in getattr(item, "fixturenames", ()):
        jobs.append((SITE_KEY, _build_site))
    return jobs


def pytest_collection_finish(session: pytest.Session) -> None:
    if os.environ.get("TSTOOLBOX_TEST_BACKGROUND", "1") == "0":  # every test runs its own
        return
    if os.environ.get("PYTEST_XDIST_WORKER"):  # pytest -n: the workers share the cores, and
        return  # each collects every test, so a queue per worker would run each command twice
    for item in session.items:
        for key, run in background_jobs(item):
            _background.queue_command(key, run)
    _background.start()


def pytest_sessionfinish(session: pytest.Session) -> None:
    _background.stop()
    for folder in _TEMPORARY:
        shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(scope="session")
def built_site() -> tuple[Path, subprocess.CompletedProcess]:
    """The site built once per run by ``mkdocs build --strict``, and that build's process (its
    output is judged by tests/test_docs.py; the browser test opens a copy of the folder)."""
    pytest.importorskip(
        "mkdocs", reason="mkdocs is part of the test extra: pip install -e '.[test]'"
    )
    return _background.result(SITE_KEY, _build_site)
