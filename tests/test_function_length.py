"""No function or method in tstoolbox/ is longer than 150 lines (issue 21: split long functions
along their own stages).

Counted with ``ast`` from the ``def`` line to the last line of the body, docstring included;
nested functions count on their own and inside their parent.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 150

# Functions allowed over the limit (each must still be over it: a stale entry fails below).
# Empty since issue 21's floors move split the last four.
ALLOWED: set[str] = set()


def _long_functions() -> dict[str, int]:
    found: dict[str, int] = {}
    for path in sorted((ROOT / "tstoolbox").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()

        def walk(node: ast.AST, prefix: str, rel: str = rel) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                    assert child.end_lineno is not None
                    length = child.end_lineno - child.lineno + 1
                    if length > MAX_LINES:
                        found[f"{rel}::{prefix}{child.name}"] = length
                    walk(child, f"{prefix}{child.name}.")
                elif isinstance(child, ast.ClassDef):
                    walk(child, f"{prefix}{child.name}.")
                else:
                    walk(child, prefix)

        walk(ast.parse(path.read_text(encoding="utf-8")), "")
    return found


def test_no_function_over_150_lines() -> None:
    offenders = {k: v for k, v in _long_functions().items() if k not in ALLOWED}
    assert not offenders, (
        f"functions over {MAX_LINES} lines (split them along their stages): {offenders}"
    )


def test_the_allowlist_is_not_stale() -> None:
    stale = sorted(ALLOWED - set(_long_functions()))
    assert not stale, f"no longer over {MAX_LINES} lines, remove from ALLOWED: {stale}"
