"""Save a result to one ``.npz`` file and load it back: [save][tstoolbox.save], [load][tstoolbox.load].

The file is a NumPy ``.npz`` archive (no pickle inside, ``allow_pickle=False`` on loading) with

- ``__header__``: a JSON document ``{"format": "tstoolbox-result", "version": 1,
  "tstoolbox": <version>, "class": "<module>:<qualname>", "data": <tree>}``;
- ``a0``, ``a1``, …: every array of the result (the certificate's ``X``, ``P``, ``K``, its
  variables, the gains, …), stored as themselves (bit-exact); read-only arrays load read-only.

The tree mirrors the result: a dataclass is ``{"__class__": "<module>:<qualname>", "fields":
{...}}`` (only classes of ``tstoolbox`` are written and read back), an array ``{"__array__":
"a3", "writeable": false}``, a tuple ``{"__tuple__": [...]}``, a read-only mapping ``{"__mappingproxy__": ...}``, a
mapping ``{"__items__": [[key, value], ...]}``, another tstoolbox object (a region, a validity
region) ``{"__object__": "<module>:<qualname>", "state": {...}}``, a non-finite or complex number ``{"__float__":
"nan"}`` / ``{"__complex__": [re, im]}``. See docs/saving.md.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ._aliases import ALIASES
from ._version import __version__
from .errors import InvalidInputError

__all__ = ["FORMAT", "FORMAT_VERSION", "decode_tree", "encode_field", "encode_tree", "load",
           "save"]

FORMAT = "tstoolbox-result"
FORMAT_VERSION = 1


def encode_tree(obj: Any, arrays: dict[str, np.ndarray] | None, where: str) -> Any:
    """The tree of ``obj`` (the ``data`` of the file format); its arrays are stored in
    ``arrays`` under ``a0``, ``a1``, … or, with ``arrays=None``, kept in the tree as they are
    (``Design.to_dict``). ``where`` names ``obj`` in the messages."""
    return _encode(obj, arrays, where)


def decode_tree(tree: Any, arrays: Any) -> Any:
    """The object of a tree of `encode_tree` (``arrays=None``: the arrays are in the tree)."""
    return _decode(tree, arrays)


def _encode(obj: Any, arrays: dict[str, np.ndarray] | None, where: str) -> Any:
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, np.generic):
        return _encode(obj.item(), arrays, where)
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else {"__float__": repr(obj)}
    if isinstance(obj, complex):
        return {"__complex__": [_encode(obj.real, arrays, where), _encode(obj.imag, arrays, where)]}
    if isinstance(obj, np.ndarray):
        if obj.dtype.hasobject:
            raise InvalidInputError(f"save: {where} is an object array, which has no file format.")
        if arrays is None:
            return obj
        key = f"a{len(arrays)}"
        arrays[key] = obj
        return {"__array__": key, "writeable": bool(obj.flags.writeable)}
    if isinstance(obj, tuple):
        return {"__tuple__": [_encode(v, arrays, f"{where}[{k}]") for k, v in enumerate(obj)]}
    if isinstance(obj, list):
        return [_encode(v, arrays, f"{where}[{k}]") for k, v in enumerate(obj)]
    if isinstance(obj, MappingProxyType):
        return {"__mappingproxy__": _encode(dict(obj), arrays, where)}
    if isinstance(obj, dict):
        return {"__items__": [[_encode(k, arrays, where), _encode(v, arrays, f"{where}[{k!r}]")]
                              for k, v in obj.items()]}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        cls = type(obj)
        if not cls.__module__.startswith("tstoolbox."):
            raise InvalidInputError(
                f"save: {where} is a {cls.__module__}.{cls.__qualname__}; only tstoolbox classes "
                "are written."
            )
        return {"__class__": f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: encode_field(obj, f, arrays, where)
                           for f in dataclasses.fields(obj)}}
    cls = type(obj)
    if (cls.__module__.startswith("tstoolbox.") and hasattr(obj, "__dict__")
            and not isinstance(obj, type) and not callable(obj)):
        return {"__object__": f"{cls.__module__}:{cls.__qualname__}",
                "state": {k: _encode(v, arrays, f"{where}.{k}") for k, v in vars(obj).items()}}
    raise InvalidInputError(
        f"save: {where} is a {type(obj).__name__} ({obj!r:.60}), which has no file format (a "
        "function, e.g. a premise's func, cannot be saved: pickle the result instead)."
    )


def encode_field(obj: Any, f: Any, arrays: dict[str, np.ndarray] | None, where: str) -> Any:
    """A field's tree; a field marked ``optional_state`` (``Design.model``) that has no file
    format (a premise ``func``) is written as None: the result still saves, and the steps that
    need the model ask for ``model=`` after loading."""
    value = getattr(obj, f.name)
    if not f.metadata.get("optional_state") or value is None:
        return _encode(value, arrays, f"{where}.{f.name}")
    trial = None if arrays is None else dict(arrays)
    try:
        out = _encode(value, trial, f"{where}.{f.name}")
    except InvalidInputError:
        return None
    if arrays is not None and trial is not None:
        arrays.update(trial)
    return out


def _class(name: str, dataclass: bool = True) -> type:
    module, _, qualname = name.partition(":")
    if not module.startswith("tstoolbox.") or not qualname:
        raise InvalidInputError(f"load: the file names the class {name!r}, not a tstoolbox class.")
    # a file written before issue 21 names the old module path: the file is data, not an
    # import, so it loads without the old path's DeprecationWarning
    obj: Any = importlib.import_module(ALIASES.get(module, module))
    for part in qualname.split("."):
        obj = getattr(obj, part)
    if not (isinstance(obj, type) and (dataclasses.is_dataclass(obj) or not dataclass)):
        raise InvalidInputError(f"load: {name!r} is not a tstoolbox result class.")
    return obj


def _decode(tree: Any, arrays: Any) -> Any:
    if isinstance(tree, np.ndarray):  # a tree of to_dict(): the array is in place
        return tree
    if isinstance(tree, list):
        return [_decode(v, arrays) for v in tree]
    if not isinstance(tree, dict):
        return tree
    if "__array__" in tree:
        out = np.array(arrays[tree["__array__"]])
        out.setflags(write=bool(tree.get("writeable", True)))
        return out
    if "__float__" in tree:
        return float(tree["__float__"])
    if "__complex__" in tree:
        re, im = (_decode(v, arrays) for v in tree["__complex__"])
        return complex(re, im)
    if "__tuple__" in tree:
        return tuple(_decode(v, arrays) for v in tree["__tuple__"])
    if "__mappingproxy__" in tree:
        return MappingProxyType(_decode(tree["__mappingproxy__"], arrays))
    if "__items__" in tree:
        return {_key(_decode(k, arrays)): _decode(v, arrays) for k, v in tree["__items__"]}
    if "__object__" in tree:
        plain: Any = object.__new__(_class(tree["__object__"], dataclass=False))
        for name, value in tree["state"].items():
            object.__setattr__(plain, name, _decode(value, arrays))
        return plain
    if "__class__" in tree:
        cls = _class(tree["__class__"])
        obj: Any = object.__new__(cls)  # the saved state as it was: no re-validation, no re-solve
        for name, value in tree["fields"].items():
            object.__setattr__(obj, name, _decode(value, arrays))
        for f in dataclasses.fields(cls):  # a field added since the file was written: its default
            if f.name not in tree["fields"]:
                if f.default is not dataclasses.MISSING:
                    object.__setattr__(obj, f.name, f.default)
                elif f.default_factory is not dataclasses.MISSING:
                    object.__setattr__(obj, f.name, f.default_factory())
        return obj
    raise InvalidInputError(f"load: unknown node {sorted(tree)} in the file.")


def _key(k: Any) -> Any:
    return tuple(k) if isinstance(k, list) else k


def save(result: Any, path: str | os.PathLike[str]) -> Path:
    """Write a result (any front end's, or any tstoolbox dataclass) to one ``.npz`` file.

    The format (versioned, documented in docs/saving.md and in this module's docstring) is a
    JSON header with the class name and the tree of fields, and the arrays bit-exact; the
    certificate, the region and the model are included. Functions (a premise's ``func``)
    cannot be saved.

    Parameters
    ----------
    result : dataclass instance of tstoolbox
        E.g. a [PDCDesign][tstoolbox.PDCDesign] or a [SimulationResult][tstoolbox.SimulationResult].
    path : str or path-like
        The file; ``.npz`` is appended when missing (as ``numpy.savez`` does).

    Returns
    -------
    pathlib.Path
        The file written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> import tstoolbox as ts
    >>> m = ts.TSModel.from_vertices([[[1.0]], [[1.2]]], [[1.0]], dt=0.1)
    >>> d = ts.pdc_synthesis(m)
    >>> path = ts.save(d, pathlib.Path(tempfile.mkdtemp()) / "design.npz")
    >>> back = ts.load(path)
    >>> back.summary() == d.summary(), bool(np.array_equal(back.K, d.K))
    (True, True)
    """
    if not (dataclasses.is_dataclass(result) and not isinstance(result, type)):
        raise InvalidInputError(
            f"result must be a tstoolbox result (a dataclass); received {type(result).__name__}."
        )
    arrays: dict[str, np.ndarray] = {}
    data = _encode(result, arrays, type(result).__name__)
    cls = type(result)
    header = {"format": FORMAT, "version": FORMAT_VERSION, "tstoolbox": __version__,
              "class": f"{cls.__module__}:{cls.__qualname__}", "data": data}
    out = Path(path)
    if out.suffix != ".npz":
        out = out.with_name(out.name + ".npz")
    out.parent.mkdir(parents=True, exist_ok=True)
    text = np.array(json.dumps(header, allow_nan=False))
    np.savez(out, __header__=text, **arrays)  # type: ignore[arg-type]
    return out


def load(path: str | os.PathLike[str]) -> Any:
    """Read a result written by [save][tstoolbox.save].

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    object
        The result, of the class it was saved as, with equal arrays, ``repr`` and ``summary()``.

    Raises
    ------
    InvalidInputError
        Not a tstoolbox result file, a format version newer than this tstoolbox reads, or a
        class that is not a tstoolbox class.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import tstoolbox as ts
    >>> m = ts.TSModel.from_vertices([[[-1.0]], [[-2.0]]], [[1.0]])
    >>> res = ts.quadratic_stability(m)
    >>> ts.load(ts.save(res, pathlib.Path(tempfile.mkdtemp()) / "stability")).status
    'feasible'
    """
    with np.load(Path(path), allow_pickle=False) as f:
        if "__header__" not in f.files:
            raise InvalidInputError(f"load: {path} is not a tstoolbox result file (no header).")
        header = json.loads(str(f["__header__"]))
        if header.get("format") != FORMAT:
            raise InvalidInputError(
                f"load: {path} has format {header.get('format')!r}, expected {FORMAT!r}.")
        if not isinstance(header.get("version"), int) or header["version"] > FORMAT_VERSION:
            raise InvalidInputError(
                f"load: {path} has format version {header.get('version')!r}; this tstoolbox "
                f"({__version__}) reads versions up to {FORMAT_VERSION}."
            )
        arrays = {k: f[k] for k in f.files if k != "__header__"}
    data = header.get("data")
    _class(str(header.get("class")))
    if not isinstance(data, dict) or data.get("__class__") != header["class"]:
        raise InvalidInputError(f"load: {path}: the header's class and data do not agree.")
    return _decode(data, arrays)
