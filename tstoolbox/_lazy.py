"""Heavy dependencies imported on first use, so that ``import tstoolbox`` stays fast (issue 28).

sympy (with mpmath), the symbolic front end and the C generator take longer to import than a
small design takes to solve, and most sessions never need them. Two mechanisms, both standard
Python:

* a package's module-level ``__getattr__`` (PEP 562) serves the names of a heavy sub-package on
  first access: ``tstoolbox.from_sympy`` imports `tstoolbox.symbolic` then, and the name is
  cached in the package namespace (`lazy_attributes`);
* `LazyModule`, a module object standing for a third-party module that is imported on its first
  attribute access (for modules that use sympy only on premises that came from sympy, such as
  the observer with estimated premises: a user who built such a model has imported sympy
  already). Type checkers see the real module through ``if TYPE_CHECKING:`` imports.

tests/test_lazy_import.py checks in a fresh interpreter that ``import tstoolbox`` imports none
of sympy, mpmath, matplotlib and cvxpy, and benchmarks/bench_import.py measures the time.

Examples
--------
>>> import sys
>>> m = LazyModule("json")
>>> m.dumps([1])
'[1]'
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, MutableMapping
from types import ModuleType
from typing import Any

__all__ = ["LazyModule", "lazy_attributes"]


class LazyModule(ModuleType):
    """A stand-in for the module ``name``, imported at the first attribute access."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.__dict__["_lazy_target"] = None

    def _load(self) -> ModuleType:
        mod = self.__dict__["_lazy_target"]
        if mod is None:
            mod = importlib.import_module(self.__name__)
            self.__dict__["_lazy_target"] = mod
        return mod

    def __getattr__(self, attr: str) -> Any:
        return getattr(self._load(), attr)

    def __dir__(self) -> list[str]:
        return dir(self._load())

    def __reduce__(self) -> Any:
        return importlib.import_module, (self.__name__,)


def lazy_attributes(namespace: MutableMapping[str, Any], package: str,
                    attributes: Mapping[str, str],
                    fallback: Callable[[str], Any] | None = None,
                    submodules: tuple[str, ...] = ()) -> Callable[[str], Any]:
    """A module ``__getattr__`` (PEP 562) for ``package``: ``attributes`` maps a name to the
    sub-module (relative, e.g. ``".symbolic"``) that defines it; the first access imports it,
    stores the object in ``namespace`` (no second lookup) and returns it. ``submodules`` are
    sub-modules served the same way (``tstoolbox.symbolic`` without ``import
    tstoolbox.symbolic``, as when it was imported eagerly). Other names go to ``fallback`` (e.g.
    the deprecated names), else AttributeError.

    Examples
    --------
    >>> ns: dict = {}
    >>> get = lazy_attributes(ns, "tstoolbox", {"from_sympy": ".symbolic"})
    >>> get("from_sympy").__name__, "from_sympy" in ns
    ('from_sympy', True)
    """

    def __getattr__(name: str) -> Any:
        if name in submodules:
            mod = importlib.import_module(f".{name}", package)
            namespace[name] = mod
            return mod
        where = attributes.get(name)
        if where is not None:
            obj = getattr(importlib.import_module(where, package), name)
            namespace[name] = obj
            return obj
        if fallback is not None:
            return fallback(name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
