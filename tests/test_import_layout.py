"""No folder under tests/ may shadow an importable package.

pytest puts ``tests/`` itself on ``sys.path`` (top-level helper modules such as
``tests/_soundness.py`` are imported from there). A folder ``tests/<name>`` without
``__init__.py`` is then a namespace package ``<name>`` that Python's path finder returns before
the editable install's finder is asked — ``import pendubot`` gave an empty namespace package in
a fresh venv while the test folder was called ``tests/pendubot``.
"""

from __future__ import annotations

from pathlib import Path

import pendubot

import tstoolbox

ROOT = Path(__file__).resolve().parents[1]


def test_no_test_folder_is_named_like_a_package() -> None:
    packages = {p.name for p in (ROOT / "cases").iterdir() if (p / "__init__.py").is_file()}
    packages |= {"tstoolbox"}
    clashes = sorted(p.name for p in (ROOT / "tests").iterdir() if p.is_dir() and p.name in packages)
    assert not clashes, f"tests/ folders named like importable packages: {clashes}"


def test_case_and_toolbox_import_as_regular_packages() -> None:
    assert pendubot.__file__ is not None and Path(pendubot.__file__).parent.parent.name == "cases"
    assert tstoolbox.__file__ is not None
