"""The export lists are built from the imports (tstoolbox._exports.public_names), and every
re-exported name is in the ``__all__`` of the sub-module that defines it."""

from __future__ import annotations

import importlib
import sys

import pytest

import tstoolbox


@pytest.mark.parametrize("package", ["tstoolbox", "tstoolbox.lmi"])
def test_every_exported_name_comes_from_a_submodule_all(package: str) -> None:
    pkg = importlib.import_module(package)
    assert pkg.__all__ == sorted(set(pkg.__all__))
    for name in pkg.__all__:
        if name == "__version__":
            continue
        obj = getattr(pkg, name)
        home = sys.modules[obj.__module__]
        assert name in getattr(home, "__all__", ()), f"{package}.{name}: not in {home.__name__}.__all__"


def test_top_level_names_match_lmi_names() -> None:
    import tstoolbox.lmi as lmi

    for name in tstoolbox.__all__:
        obj = getattr(tstoolbox, name)
        if getattr(obj, "__module__", "").startswith("tstoolbox.lmi."):
            assert name in lmi.__all__ and getattr(lmi, name) is obj
    assert tstoolbox.__version__ == importlib.import_module("tstoolbox._version").__version__
