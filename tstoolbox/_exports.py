"""``__all__`` of a package built from its imports: one export list, the import statements."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping

__all__ = ["deprecated_names", "public_names"]


def public_names(namespace: Mapping[str, object], package: str,
                 extra: tuple[str, ...] = ()) -> list[str]:
    """The public classes and functions a package's ``__init__`` imported from its sub-modules.

    Every name not starting with ``_`` whose object was defined in a sub-module of ``package``
    (its ``__module__`` starts with ``package + "."``), plus ``extra`` (e.g. ``__version__``),
    sorted. Names re-exported this way must be in their sub-module's own ``__all__``
    (tests/test_exports.py checks it).

    Examples
    --------
    >>> import tstoolbox
    >>> names = public_names(vars(tstoolbox), "tstoolbox", extra=("__version__",))
    >>> sorted(set(names) | set(tstoolbox._LAZY)) == tstoolbox.__all__  # + the lazy names
    True
    """
    return sorted(
        [*extra]
        + [name for name, obj in namespace.items() if not name.startswith("_")
           and str(getattr(obj, "__module__", "")).startswith(package + ".")]
    )


def deprecated_names(module: str, renamed: Mapping[str, tuple[str, object]]) -> Callable[[str], object]:
    """A module-level ``__getattr__`` that serves old names for one release.

    ``renamed`` maps an old name to ``(new name, object)``; reading the old name issues a
    ``DeprecationWarning`` naming the new one and returns the same object.

    Examples
    --------
    >>> import warnings
    >>> get = deprecated_names("pkg", {"Old": ("New", int)})
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     get("Old") is int, str(w[0].message)
    (True, 'pkg.Old is deprecated: use pkg.New (the old name goes in the next release).')
    """

    def __getattr__(name: str) -> object:
        if name in renamed:
            new, obj = renamed[name]
            warnings.warn(f"{module}.{name} is deprecated: use {module}.{new} (the old name "
                          "goes in the next release).", DeprecationWarning, stacklevel=2)
            return obj
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__
