"""The old flat module paths of issue 21, kept working for one release by one import hook.

``tstoolbox.tsmodel``, ``tstoolbox.simulate``, … moved to ``tstoolbox.model`` and
``tstoolbox.closed_loop``. Instead of a shim file at each old path, a ``sys.meta_path`` finder
answers for the old names: importing one returns the *same* module object as its new path (so
``isinstance`` checks, monkeypatching and pickles keep working) and emits a
``DeprecationWarning`` naming the new path. Installed once, from ``tstoolbox/__init__.py``.

Examples
--------
>>> import warnings
>>> import tstoolbox.model.tsmodel
>>> with warnings.catch_warnings(record=True) as caught:
...     warnings.simplefilter("always")
...     from tstoolbox.tsmodel import TSModel
>>> TSModel is tstoolbox.model.tsmodel.TSModel
True
>>> "tstoolbox.model.tsmodel" in str(caught[0].message)
True
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import Any

__all__ = ["ALIASES", "install"]

_MODEL = ("discretize", "premise", "quasilpv", "regions", "sector", "tsmodel", "validity")
_CLOSED_LOOP = ("_wiring", "blocks", "controller", "observer_controller", "plotting", "simulate")

#: old module path → new module path (issue 21; removed one release later)
ALIASES: dict[str, str] = {
    **{f"tstoolbox.{m}": f"tstoolbox.model.{m}" for m in _MODEL},
    **{f"tstoolbox.{m}": f"tstoolbox.closed_loop.{m}" for m in _CLOSED_LOOP},
    # the proven enclosures are model-level (premise bounds; the estimated-premise observer's
    # Lipschitz constants), so the LMI layer needs no import of the symbolic front end
    **{f"tstoolbox.symbolic.{m}": f"tstoolbox.model.{m}" for m in ("functions", "interval")},
}


def _warn(old: str, new: str, stacklevel: int) -> None:
    warnings.warn(f"{old} is deprecated: import from {new} (moved in issue 21)",
                  DeprecationWarning, stacklevel=stacklevel)


class _AliasLoader(importlib.abc.Loader):
    """Loads an old path as the module already at its new path (no second copy)."""

    def __init__(self, new: str) -> None:
        self.new = new
        self._spec: Any = None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        module = importlib.import_module(self.new)
        self._spec = module.__spec__    # the import system overwrites it with the alias spec
        return module

    def exec_module(self, module: ModuleType) -> None:
        module.__spec__ = self._spec    # restore the real spec; the module already ran


class _AliasFinder(importlib.abc.MetaPathFinder):
    """Finds the old paths in ``ALIASES`` (and nothing else)."""

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        new = ALIASES.get(fullname)
        if new is None:
            return None
        # stacklevel 3 (_warn, find_spec, …): the warnings machinery skips the frozen importlib frames, so the warning
        # points at the importing line
        _warn(fullname, new, stacklevel=3)
        return importlib.machinery.ModuleSpec(fullname, _AliasLoader(new))


class _Package(ModuleType):
    """The ``tstoolbox`` package: old sub-module attributes resolve through the aliases, and
    importing an old path does not overwrite a function of the same name
    (``tstoolbox.simulate`` and ``tstoolbox.discretize`` stay the functions)."""

    def __getattr__(self, name: str) -> Any:
        old = f"{self.__name__}.{name}"
        if old in ALIASES:
            return importlib.import_module(old)
        raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        if (isinstance(value, ModuleType) and f"{self.__name__}.{name}" in ALIASES
                and name in self.__dict__):
            return      # the import system binding an alias onto the package: keep the name
        super().__setattr__(name, value)


def install(package: ModuleType) -> None:
    """Install the finder (once) and the package's attribute rules."""
    if not any(isinstance(f, _AliasFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _AliasFinder())
    package.__class__ = _Package
