"""The package version, in a module of its own so that any sub-module can import it at module
level without importing the package ``tstoolbox`` itself (an import cycle)."""

from __future__ import annotations

__all__ = ["__version__"]

__version__ = "0.1.0"
