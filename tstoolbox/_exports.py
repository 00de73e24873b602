"""``__all__`` of a package built from its imports: one export list, the import statements."""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ["public_names"]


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
    >>> public_names(vars(tstoolbox), "tstoolbox", extra=("__version__",)) == tstoolbox.__all__
    True
    """
    return sorted(
        [*extra]
        + [name for name, obj in namespace.items() if not name.startswith("_")
           and str(getattr(obj, "__module__", "")).startswith(package + ".")]
    )
