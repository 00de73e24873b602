"""The README's "Where things are" table names files that exist (issue 21: the table matches
the layout). A row's second column is a folder or file in backticks, optionally followed by a
parenthesized list of files in that folder; every path must exist."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_TOP = {"tstoolbox", "cases", "docs", "tools", "tests", "benchmarks", "examples"}


def _rows() -> list[tuple[str, str]]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    part = text.split("## Where things are", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in part.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 2 and cells[1] and not set(cells[1]) <= {"-", " "} and cells[0] != "you look for":
            rows.append((cells[0], cells[1]))
    return rows


def test_every_path_in_the_where_things_are_table_exists() -> None:
    rows = _rows()
    assert len(rows) >= 15, rows
    missing = []
    for what, where in rows:
        base: Path | None = None
        for token in re.findall(r"`([^`]+)`", where):
            token = token.replace("<theorem>.py", "pdc.py")
            if token.split("/")[0] in _TOP:  # a path from the repository root
                path = ROOT / token
                base = path if token.endswith("/") else path.parent
            else:  # relative to the row's folder
                assert base is not None, (what, where)
                path = base / token
            if not path.exists():
                missing.append(f"{what}: {path.relative_to(ROOT)}")
    assert not missing, missing


def test_every_theorem_module_is_named_in_the_table() -> None:
    row = next(w for w, _ in _rows() if w.startswith("one LMI theorem per module"))
    named = set(re.search(r"\((.*)\)", row).group(1).replace(" ", "").split(","))
    modules = {p.stem for p in (ROOT / "tstoolbox/lmi/problems").glob("*.py")} - {"__init__"}
    assert modules <= named, sorted(modules - named)
