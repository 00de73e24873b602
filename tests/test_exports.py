"""The export lists are built from the imports (tstoolbox._exports.public_names), and every
re-exported name is in the ``__all__`` of the sub-module that defines it.

A theorem registers its front ends and its ``Design`` with one line in
``tstoolbox/lmi/problems/__init__.py`` (issue 21); ``tstoolbox.lmi`` and ``tstoolbox``
star-import that package, so nothing else lists them. The tests below check that every front end
and Design of every theorem module reaches both export lists, that the two ``__init__`` files
list none by name, and simulate a registration on a copy of the package."""

from __future__ import annotations

import ast
import importlib
import os
import pkgutil
import shutil
import subprocess
import sys
from pathlib import Path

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


# ---------------------------------------------------------------- the registration (issue 21)
PROBLEMS = Path(tstoolbox.__file__).parent / "lmi" / "problems"

#: a toy theorem module, as an author writes it (a Design and a front end)
TOY = '''"""A toy theorem for the registration test."""

from __future__ import annotations

from dataclasses import dataclass

from ..engine.design import Design, front_end

__all__ = ["ToyDesign", "toy_synthesis"]


@dataclass(frozen=True, repr=False)
class ToyDesign(Design):
    """The toy's result."""

    status: str = "feasible"


@front_end
def toy_synthesis(model: object = None) -> ToyDesign:
    """The toy's front end."""
    return ToyDesign()
'''

#: the checker run on a package: every front end and Design of every theorem module
#: (tstoolbox/lmi/problems/*.py) must be the same object in tstoolbox and tstoolbox.lmi
CHECK = '''
import importlib, pkgutil, sys
import tstoolbox, tstoolbox.lmi as lmi, tstoolbox.lmi.problems as problems
from tstoolbox.lmi.engine.design import Design
missing = []
for info in pkgutil.iter_modules(problems.__path__):
    mod = importlib.import_module("tstoolbox.lmi.problems." + info.name)
    for name in mod.__all__:
        obj = getattr(mod, name)
        meant = getattr(obj, "front_end", False) is True or (
            isinstance(obj, type) and issubclass(obj, Design) and obj.__module__ == mod.__name__)
        if not meant:
            continue
        for pkg in (tstoolbox, lmi):
            if name not in pkg.__all__ or getattr(pkg, name, None) is not obj:
                missing.append(pkg.__name__ + "." + name)
print(repr(sorted(missing)))
'''


def _missing(root: Path) -> list[str]:
    """The names the checker finds missing for the package under ``root``."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    proc = subprocess.run([sys.executable, "-c", CHECK], cwd=root, env=env, capture_output=True,
                          text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    return list(ast.literal_eval(proc.stdout.strip().splitlines()[-1]))


def test_every_front_end_and_design_of_a_theorem_is_registered() -> None:
    """A public name missing from the top level fails here: every ``@front_end`` function and
    ``Design`` of a theorem module is in ``tstoolbox.__all__`` and ``tstoolbox.lmi.__all__``."""
    assert _missing(Path(tstoolbox.__file__).parents[1]) == []


def test_only_the_registration_lists_the_theorems() -> None:
    """``tstoolbox/__init__.py`` and ``lmi/__init__.py`` name no front end nor Design of a
    theorem: they star-import the registration (``lmi/problems/__init__.py``)."""
    from tstoolbox.lmi.engine.design import Design

    meant = set()
    for info in pkgutil.iter_modules([str(PROBLEMS)]):
        mod = importlib.import_module(f"tstoolbox.lmi.problems.{info.name}")
        meant |= {n for n in mod.__all__ if getattr(getattr(mod, n), "front_end", False) is True
                  or (isinstance(getattr(mod, n), type) and issubclass(getattr(mod, n), Design))}
    assert {"pdc_synthesis", "PDCDesign", "guaranteed_cost_synthesis"} <= meant
    for init in (PROBLEMS.parents[1] / "__init__.py", PROBLEMS.parent / "__init__.py"):
        tree = ast.parse(init.read_text(encoding="utf-8"))
        named = {a.asname or a.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                 for a in node.names}
        assert not named & meant, f"{init}: lists {sorted(named & meant)}"
        stars = [node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                 and any(a.name == "*" for a in node.names)]
        assert stars and all(m in ("problems", "lmi.problems") for m in stars), stars


def test_registering_a_theorem_is_one_line(tmp_path: Path) -> None:
    """A new theorem module plus ONE line in ``lmi/problems/__init__.py`` reaches
    ``tstoolbox.__all__`` and ``tstoolbox.lmi.__all__``; without the line the check fails."""
    pkg = tmp_path / "tstoolbox"
    shutil.copytree(Path(tstoolbox.__file__).parent, pkg,
                    ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "lmi" / "problems" / "toy.py").write_text(TOY, encoding="utf-8")
    assert _missing(tmp_path) == ["tstoolbox.ToyDesign", "tstoolbox.lmi.ToyDesign",
                                  "tstoolbox.lmi.toy_synthesis", "tstoolbox.toy_synthesis"]
    init = pkg / "lmi" / "problems" / "__init__.py"
    text = init.read_text(encoding="utf-8")
    anchor = "from .verify import verify_many, verify_pdc\n"
    assert anchor in text
    init.write_text(text.replace(anchor, anchor + "from .toy import ToyDesign, toy_synthesis\n"),
                    encoding="utf-8")
    assert _missing(tmp_path) == []
