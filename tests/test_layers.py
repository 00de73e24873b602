"""The floors of ``tstoolbox/lmi`` (issue 21 item 1), read from the import statements with ``ast``.

- ``engine/`` (problem, program, pipeline, scaling, options, bisection, certificate, svec, …) and
  ``backends/`` import no block and no theorem;
- ``blocks/`` (the inequality vocabulary) imports the engine, never a theorem nor a back end;
- ``problems/`` (one theorem per module) imports the engine, the blocks and the model level of
  the toolbox (``MODEL_LEVEL``) — never a back end (only through the engine) and never another
  theorem, except the compositions listed in ``COMPOSED`` (a front end that calls another one),
  and then only names in that module's ``__all__``; the package ``problems/__init__.py`` is
  the registration and imports the public names of every theorem;
- nothing in ``tstoolbox/lmi`` imports a private name (``_x``) of another package;
- no import cycle among the modules of ``tstoolbox/lmi``, not even with the ``TYPE_CHECKING``
  imports;
- imports are module-level, except the heavy or optional external ones in ``LAZY``;
- the old flat module paths are deprecation shims that re-export their public names.

The top level of ``tstoolbox`` (issue 21 item 1), by the same reading:

- ``model/`` imports nothing from ``lmi``, ``closed_loop`` or ``codegen`` (nor the package root);
- ``lmi`` never imports ``closed_loop``; ``closed_loop`` uses the ``lmi`` package's public API only;
- the theorems of ``lmi/problems`` take their models from ``model/``;
- nothing in the repository imports an old flat path of issue 21 (``tstoolbox._aliases``);
- no import cycle among the sub-packages and top-level modules, nor among the modules of
  ``tstoolbox``.
"""

from __future__ import annotations

import ast
import importlib
import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LMI = ROOT / "tstoolbox" / "lmi"
FLOORS = ("engine", "blocks", "problems", "backends")
#: what the LMI floors may import from the rest of the toolbox (the model level and utilities)
MODEL_LEVEL = {
    "tstoolbox._validation", "tstoolbox._pickling", "tstoolbox._exports", "tstoolbox._display",
    "tstoolbox.errors",
    "tstoolbox.saving", "tstoolbox.model.tsmodel", "tstoolbox.model.regions",
    "tstoolbox.model.validity", "tstoolbox.model.premise", "tstoolbox.model.sector",
    "tstoolbox.model.quasilpv", "tstoolbox.model.discretize",
    "tstoolbox.model.descriptor",  # descriptor TS models (issue 23 item 4)
    "tstoolbox.model.interval",   # proven enclosures (observer_estimated's Lipschitz bounds)
    "tstoolbox.model.memberships",  # proven membership bounds (the membership-shape relaxations)
    "tstoolbox._lazy",            # sympy and the enclosures imported on first use (issue 28)
}
#: theorem → theorems whose public front end it calls (composition, not shared helpers)
COMPOSED = {
    "pdc": {"sampled"},                     # sample_time= dispatches to sampled_pdc_synthesis
    "decay": {"pdc", "verify"},             # synthesis mode designs with pdc_synthesis, re-verifies
    "lqr_verify": {"verify"},               # the LQR gains are verified with verify_pdc
    "output_feedback": {"observer", "pdc", "verify", "observer_estimated"},  # separation
    "observer": {"observer_estimated"},     # premises="estimated" calls the other theorem
    "observer_estimated": {"pdc"},          # its output feedback designs K with pdc_synthesis
    "robust_pdc": {"pdc"},                  # the PDC problem with scheduled gains (a subclass)
    "domain": {"saturation"},               # saturation=ū calls the saturating-actuator theorem
    "tradeoff": {"pdc", "decay"},           # one pdc_synthesis / max_decay_rate per gain bound
}
#: function-level imports allowed inside tstoolbox/lmi (heavy or optional external packages)
LAZY = {"control", "cvxpy", "threadpoolctl", "matplotlib"}  # (matplotlib: Tradeoff.plot)
#: old flat module → its new home (the deprecation shims)
SHIMS = {
    "bisect": "engine.bisect", "certificate": "engine.certificate", "options": "engine.options",
    "pipeline": "engine.pipeline", "problem": "engine.problem", "program": "engine.program",
    "scaling": "engine.scaling", "svec": "engine.svec", "conditions": "blocks.conditions",
    "relaxations": "blocks.relaxations", "decay": "problems.decay", "domain": "problems.domain",
    "fuzzy_lyapunov": "problems.fuzzy_lyapunov", "hinf": "problems.hinf",
    "lqr": "problems.lqr_verify", "nonquadratic": "problems.nonquadratic",
    "observer": "problems.observer", "stability": "problems.stability",
    "synthesis": "problems.pdc", "verify": "problems.verify",
}


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted((ROOT / "tstoolbox").rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


MODULES = _modules()     # every module of tstoolbox
LMI_MODULES = {m: p for m, p in MODULES.items()
               if m == "tstoolbox.lmi" or m.startswith("tstoolbox.lmi.")}


def _package(module: str) -> str:
    return module if MODULES[module].name == "__init__.py" else module.rsplit(".", 1)[0]


def _is_type_checking(node: ast.If) -> bool:
    return isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"


def _imports(module: str, *, top_only: bool) -> list[tuple[str, list[str], int]]:
    """``(imported module, names, line)`` for every import of ``module`` (resolved, absolute);
    ``from pkg import sub`` of a sub-module counts as an import of ``pkg.sub``."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    nodes: list[ast.stmt] = []
    if top_only:
        for node in tree.body:
            if isinstance(node, ast.If) and _is_type_checking(node):
                continue
            nodes.append(node)
        nodes = [n for n in nodes if isinstance(n, ast.Import | ast.ImportFrom)]
    else:
        nodes = [n for n in ast.walk(tree) if isinstance(n, ast.Import | ast.ImportFrom)]
    out: list[tuple[str, list[str], int]] = []
    for node in nodes:
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names]
            continue
        assert isinstance(node, ast.ImportFrom)
        if node.level:
            base = _package(module).split(".")
            base = base[:len(base) - node.level + 1]
            target = ".".join(base + ([node.module] if node.module else []))
        else:
            target = node.module or ""
        names = [a.name for a in node.names]
        subs = [n for n in names if f"{target}.{n}" in MODULES]
        out += [(f"{target}.{n}", [], node.lineno) for n in subs]
        rest = [n for n in names if n not in subs]
        if rest or not subs:
            out.append((target, rest, node.lineno))
    return out


def _floor(module: str) -> str | None:
    parts = module.split(".")
    return parts[2] if len(parts) > 2 and parts[2] in FLOORS else None


def test_every_module_of_lmi_is_on_a_floor() -> None:
    """Only the package, the documented ``analysis`` location and the shims stay flat."""
    flat = {m.split(".")[2] for m in LMI_MODULES if m.count(".") == 2 and _floor(m) is None}
    assert flat <= set(SHIMS) | {"analysis"}, sorted(flat - set(SHIMS) - {"analysis"})


def test_the_floors_import_only_downwards() -> None:
    bad = []
    for module in LMI_MODULES:
        floor = _floor(module)
        if floor is None:
            continue
        for target, names, line in _imports(module, top_only=False):
            if not target.startswith("tstoolbox"):
                continue
            where = f"{MODULES[module].relative_to(ROOT)}:{line} imports {target}"
            tfloor = _floor(target)
            if not target.startswith("tstoolbox.lmi"):
                if target not in MODEL_LEVEL:
                    bad.append(f"{where} (not the model level)")
            elif tfloor is None:
                bad.append(f"{where} (a flat lmi module)")
            elif floor in ("engine", "backends") and tfloor in ("blocks", "problems"):
                bad.append(f"{where} ({floor} is below {tfloor})")
            elif floor == "blocks" and tfloor in ("problems", "backends"):
                bad.append(f"{where} (blocks import the engine only)")
            elif floor == "problems" and tfloor == "backends":
                bad.append(f"{where} (a theorem reaches the back ends through the engine)")
            elif floor == "problems" and tfloor == "problems" and target != module:
                me, other = module.rsplit(".", 1)[1], target.rsplit(".", 1)[1]
                registry = module == "tstoolbox.lmi.problems"  # the registration lines
                if not registry and other not in COMPOSED.get(me, set()):
                    bad.append(f"{where} (a theorem imports another theorem)")
                public = set(importlib.import_module(target).__all__)
                if not set(names) <= public:
                    bad.append(f"{where}: {sorted(set(names) - public)} not in its __all__")
    assert not bad, "\n".join(bad)


def test_no_private_name_crosses_a_package() -> None:
    bad = []
    for module in LMI_MODULES:
        for target, names, line in _imports(module, top_only=False):
            if not target.startswith("tstoolbox"):
                continue
            tpkg = _package(target) if target in MODULES else target.rsplit(".", 1)[0]
            private = [n for n in names if n.startswith("_") and n != "__version__"]
            private_module = (target.rsplit(".", 1)[1].startswith("_")
                              and tpkg.startswith("tstoolbox.lmi"))
            if tpkg != _package(module) and (private or private_module):
                bad.append(f"{MODULES[module].relative_to(ROOT)}:{line}: {target} {private}")
    assert not bad, "\n".join(bad)


def test_no_import_cycle_in_lmi() -> None:
    graph = {m: {t for t, _, _ in _imports(m, top_only=True) if t in LMI_MODULES and t != m}
             for m in LMI_MODULES}
    # an import of a sub-module runs its package's __init__ first
    for m in list(graph):
        graph[m] |= {p for t in set(graph[m]) for p in _parents(t) if p in LMI_MODULES and p != m
                     and not m.startswith(p + ".")}
    cycles = _cycles(graph)
    assert not cycles, f"import cycles in tstoolbox/lmi: {cycles}"


def test_no_import_cycle_in_lmi_even_for_the_type_checker() -> None:
    """The import graph of ``tstoolbox/lmi`` with the ``if TYPE_CHECKING:`` imports (and any
    other non-top-level one) included is acyclic too — the engine's in particular: an
    annotation takes its name from a lower module (``Objective`` lives in
    ``engine/problem.py``, which ``Problem.objective()`` returns; ``optimize`` re-exports it)."""
    graph = {m: {t for t, _, _ in _imports(m, top_only=False) if t in LMI_MODULES and t != m}
             for m in LMI_MODULES}
    for m in list(graph):
        graph[m] |= {p for t in set(graph[m]) for p in _parents(t) if p in LMI_MODULES and p != m
                     and not m.startswith(p + ".")}
    cycles = _cycles(graph)
    assert not cycles, f"import cycles in tstoolbox/lmi (TYPE_CHECKING included): {cycles}"


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return cycles


def _parents(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[:k]) for k in range(3, len(parts))]


def test_imports_are_module_level() -> None:
    bad = []
    for module in LMI_MODULES:
        top = {line for _, _, line in _imports(module, top_only=True)}
        tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
        checking = {getattr(n, "lineno", -1) for node in tree.body if isinstance(node, ast.If)
                    and _is_type_checking(node) for n in ast.walk(node)}
        for target, _, line in _imports(module, top_only=False):
            if line in top or line in checking or target.split(".")[0] in LAZY:
                continue
            bad.append(f"{MODULES[module].relative_to(ROOT)}:{line} imports {target}")
    assert not bad, "function-level imports:\n" + "\n".join(bad)


def test_synthesis_shim_warns_and_re_exports() -> None:
    import tstoolbox

    sys.modules.pop("tstoolbox.lmi.synthesis", None)
    with pytest.warns(DeprecationWarning, match=r"tstoolbox\.lmi\.problems\.pdc"):
        shim = importlib.import_module("tstoolbox.lmi.synthesis")
    assert shim.pdc_synthesis is tstoolbox.pdc_synthesis
    assert shim.PDCDesign is tstoolbox.lmi.PDCDesign


@pytest.mark.parametrize("old", sorted(SHIMS))
def test_every_old_path_still_exports_its_names(old: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        shim = importlib.import_module(f"tstoolbox.lmi.{old}")
    new = importlib.import_module(f"tstoolbox.lmi.{SHIMS[old]}")
    assert shim.__all__, old
    for name in shim.__all__:
        assert hasattr(shim, name), f"tstoolbox.lmi.{old}.{name}"
    assert set(new.__all__) <= set(shim.__all__) | _moved_in(SHIMS[old]), old


def _moved_in(new: str) -> set[str]:
    """Names a new module exports that its old path did not: helpers moved in from elsewhere,
    and the units of theorem authors (issue 21 item 5), added after the move."""
    return {
        "engine.certificate": {"CheckPlan"},  # issue 25: the checks of one certification
        "blocks.conditions": {"ellipsoid_in_polytope_lmis", "lyapunov_variable", "region_block",
                              "region_law"},
        "engine.program": {"VARIABLE_ROLES", "block_law", "variable_law", "with_law",
                           "symmetrized"},  # issue 25: batched dense coefficients
        "engine.problem": {"Objective"},  # from engine.optimize (no TYPE_CHECKING circle)
    }.get(new, set())


#: top-level sub-package → the sub-packages it must never import (at any level of the code)
TOP_FORBIDDEN = {
    "model": {"lmi", "closed_loop", "codegen"},
    "lmi": {"closed_loop"},
}


def _unit(module: str) -> str:
    """``tstoolbox.model.tsmodel`` → ``model``; ``tstoolbox.errors`` → ``errors``; the root → ``""``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_model_and_lmi_respect_the_top_level_floors() -> None:
    bad = []
    for module in MODULES:
        forbidden = TOP_FORBIDDEN.get(_unit(module))
        if forbidden is None:
            continue
        for target, _, line in _imports(module, top_only=False):
            if target == "tstoolbox" or (target.startswith("tstoolbox.")
                                         and _unit(target) in forbidden):
                bad.append(f"{MODULES[module].relative_to(ROOT)}:{line} imports {target}")
    assert not bad, "\n".join(bad)


def test_closed_loop_uses_only_the_public_lmi_api() -> None:
    bad = []
    for module in MODULES:
        if _unit(module) != "closed_loop":
            continue
        for target, names, line in _imports(module, top_only=False):
            if _unit(target) != "lmi" or not target.startswith("tstoolbox."):
                continue
            public = set(importlib.import_module("tstoolbox.lmi").__all__)
            if target != "tstoolbox.lmi" or not set(names) <= public:
                bad.append(f"{MODULES[module].relative_to(ROOT)}:{line} imports {target} {names}")
    assert not bad, "\n".join(bad)


def test_the_theorems_take_their_models_from_model() -> None:
    theorems = [m for m in MODULES if m.startswith("tstoolbox.lmi.problems.")]
    assert theorems
    for module in theorems:
        targets = {t for t, _, _ in _imports(module, top_only=True)}
        # a TS model, or a descriptor TS model (the descriptor theorems take no TSModel)
        assert targets & {"tstoolbox.model.tsmodel", "tstoolbox.model.descriptor"}, module


def _python_files() -> list[Path]:
    out: list[Path] = []
    for top in ("tstoolbox", "cases", "tests", "benchmarks", "examples", "tools"):
        out += sorted((ROOT / top).rglob("*.py"))
    return [p for p in out if p.name != "test_aliases.py"]


def test_nothing_imports_an_old_top_level_path() -> None:
    import tstoolbox
    from tstoolbox._aliases import ALIASES

    bad = []
    for path in _python_files():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        rel = path.relative_to(ROOT)
        parts = list(rel.with_suffix("").parts)
        package = parts[:-1]
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package[:len(package) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                # ``from tstoolbox import simulate`` is the function (in tstoolbox.__all__)
                targets = [base] + [f"{base}.{a.name}" for a in node.names
                                    if not (base == "tstoolbox" and a.name in tstoolbox.__all__)]
            else:
                continue
            for target in targets:
                if any(target == old or target.startswith(old + ".") for old in ALIASES):
                    bad.append(f"{rel}:{node.lineno} imports {target}")
    assert not bad, "old module paths (see tstoolbox/_aliases.py):\n" + "\n".join(bad)


def test_no_import_cycle_at_the_top_level() -> None:
    """Among the sub-packages and top-level modules (module-level imports; the root package,
    which imports them all, left out), and among all the modules of ``tstoolbox``."""
    units: dict[str, set[str]] = {}
    modules: dict[str, set[str]] = {}
    for module in MODULES:
        targets = {t for t, _, _ in _imports(module, top_only=True)
                   if t.startswith("tstoolbox.")}
        modules[module] = {t for t in targets if t in MODULES and t != module}
        if module != "tstoolbox":
            units.setdefault(_unit(module), set()).update(
                _unit(t) for t in targets if _unit(t) != _unit(module))
    for unit in units:
        units[unit] &= set(units)
    assert not _cycles(units), f"import cycles among the top-level floors: {_cycles(units)}"
    assert not _cycles(modules), f"import cycles among the modules: {_cycles(modules)}"
