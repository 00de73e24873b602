"""The figure of docs/examples.md: runs the page's python blocks (as tests/test_docs.py does)
and saves the ``fig`` they leave to docs/img/neuron_observer.png.

    PYTHONPATH=. python benchmarks/examples_figures.py
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FENCE = re.compile(r"^```python[^\n]*\n(?P<body>.*?)^```", re.M | re.S)


def main() -> None:
    text = (ROOT / "docs" / "examples.md").read_text(encoding="utf-8")
    namespace: dict[str, object] = {"__name__": "docs_examples"}
    for i, m in enumerate(FENCE.finditer(text)):
        exec(compile(m.group("body"), f"docs/examples.md [python block {i + 1}]", "exec"),
             namespace)
    out = ROOT / "docs" / "img" / "neuron_observer.png"
    namespace["fig"].savefig(out, dpi=110)  # type: ignore[attr-defined]
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
