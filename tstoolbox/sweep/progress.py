"""Feasibility maps: the progress bar (tqdm; plain lines in a log file)."""

from __future__ import annotations

import sys
from typing import Any

__all__: list[str] = []

# ----------------------------------------------------------------------------- progress
class _LogLines:
    """File wrapper for tqdm when stderr is not a terminal: one line per update, no ``\\r``."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream

    def write(self, text: str) -> None:
        text = text.replace("\r", "").strip()
        if text:
            self.stream.write(text + "\n")

    def flush(self) -> None:
        self.stream.flush()


class _Progress:
    """A tqdm bar on stderr; in a log file (stderr not a terminal) one line every few seconds."""

    def __init__(self, total: int, enabled: bool, desc: str = "feasibility_map") -> None:
        self.enabled = enabled
        self._bar: Any = None
        if enabled:
            from tqdm import tqdm

            tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
            self._bar = tqdm(total=total, desc=desc, unit="pt",
                             file=sys.stderr if tty else _LogLines(sys.stderr),
                             mininterval=0.1 if tty else 5.0, ascii=not tty)

    def update(self, k: int) -> None:
        if self._bar is not None:
            self._bar.update(k)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
