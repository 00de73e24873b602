"""Pickling that gives a result back as it was (the one shared place for every result type).

Two things of a result do not survive plain pickling: its read-only mappings
(``types.MappingProxyType``, e.g. ``Certificate.variables``: pickle refuses them, "cannot pickle
'mappingproxy'") and the read-only flag of its arrays (an unpickled array is writable, so a
loaded certificate's ``X`` could be changed in place). [ResultPickling][tstoolbox._pickling.ResultPickling]
carries both: mappings travel as dicts and are unpickled as ``MappingProxyType`` again, and the
paths of the read-only arrays (in the attributes, and inside their tuples, lists, mappings and
tstoolbox objects) are recorded and frozen again on loading. ``copy.copy``/``copy.deepcopy``
use the same state.
"""

from __future__ import annotations

import pickle
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

__all__ = ["ResultPickling"]


def _optional_state(obj: Any) -> list[str]:
    """Names of the dataclass fields of ``obj`` kept only when they can be written (metadata
    ``optional_state``: ``Design.model``)."""
    fields = getattr(type(obj), "__dataclass_fields__", {})
    return [k for k, f in fields.items() if f.metadata.get("optional_state")]

_MAX_DEPTH = 12


def _mappingproxy(items: dict[Any, Any]) -> MappingProxyType:
    """Unpickling side of a read-only mapping."""
    return MappingProxyType(items)


class _Proxy:
    """Stands in for a MappingProxyType in the pickled state; unpickles as one."""

    __slots__ = ("items",)

    def __init__(self, items: dict[Any, Any]) -> None:
        self.items = items

    def __reduce__(self) -> tuple[Any, tuple[dict[Any, Any]]]:
        return _mappingproxy, (self.items,)


def _readonly_paths(obj: Any, path: tuple[Any, ...], out: list[tuple[Any, ...]],
                    seen: set[int]) -> None:
    if isinstance(obj, np.ndarray):
        if not obj.flags.writeable:
            out.append(path)
        return
    if len(path) > _MAX_DEPTH or id(obj) in seen:
        return
    if isinstance(obj, tuple | list):
        seen.add(id(obj))
        for k, v in enumerate(obj):
            _readonly_paths(v, (*path, ("i", k)), out, seen)
    elif isinstance(obj, Mapping):
        seen.add(id(obj))
        for k, v in obj.items():
            _readonly_paths(v, (*path, ("k", k)), out, seen)
    elif type(obj).__module__.startswith("tstoolbox.") and hasattr(obj, "__dict__"):
        seen.add(id(obj))
        for k, v in vars(obj).items():
            _readonly_paths(v, (*path, ("a", k)), out, seen)


def _at(obj: Any, path: tuple[Any, ...]) -> Any:
    for kind, key in path:
        obj = getattr(obj, key) if kind == "a" else obj[key]
    return obj


class ResultPickling:
    """Mixin: ``pickle`` (and ``copy``) round-trips read-only mappings and read-only arrays.

    Examples
    --------
    >>> import pickle
    >>> import tstoolbox as ts
    >>> cert = ts.quadratic_stability(ts.TSModel.from_vertices([[[-1.0]], [[-2.0]]], [[1.0]]))
    >>> back = pickle.loads(pickle.dumps(cert))
    >>> type(back.variables).__name__, back.X.flags.writeable, back.variables["X"].flags.writeable
    ('mappingproxy', False, False)
    """

    def __getstate__(self) -> dict[str, Any]:
        attrs = dict(vars(self))
        for k in _optional_state(self):
            # kept when it pickles (a model whose premise func is a lambda does not): the
            # result stays picklable, and the steps that need the dropped part ask for it
            if attrs.get(k) is not None:
                try:
                    pickle.dumps(attrs[k])
                except Exception:
                    attrs[k] = None
        paths: list[tuple[Any, ...]] = []
        seen: set[int] = {id(self)}
        for k, v in attrs.items():
            _readonly_paths(v, (("a", k),), paths, seen)
        state = {k: _Proxy(dict(v)) if isinstance(v, MappingProxyType) else v
                 for k, v in attrs.items()}
        return {"state": state, "readonly": paths}

    def __setstate__(self, state: dict[str, Any]) -> None:
        vars(self).update(state["state"])
        for path in state["readonly"]:
            _at(self, path).setflags(write=False)
