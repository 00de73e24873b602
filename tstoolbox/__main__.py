"""``python -m tstoolbox``: where to start."""

from __future__ import annotations

import argparse

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Print where to start, or run the small demo."""
    parser = argparse.ArgumentParser(prog="tstoolbox", description=__doc__)
    parser.parse_args(argv)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
