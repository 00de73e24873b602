"""The mutation catalogue (tools/mutation.py) stays current — checked without running a mutant.

A refactor that changes a catalogued snippet must update the catalogue (or the mutant would
silently stop mutating anything); a renamed or deleted guard test must be renamed there too.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load():
    spec = importlib.util.spec_from_file_location("tstoolbox_mutation_tool",
                                                  ROOT / "tools" / "mutation.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


TOOL = _load()
MUTANTS = TOOL.MUTANTS


def _test_functions(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {n.name for n in tree.body if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)}


@pytest.mark.parametrize("m", MUTANTS, ids=[m.id for m in MUTANTS])
def test_snippet_occurs_exactly_once(m):
    n = TOOL.snippet_count(m, ROOT)
    assert n == 1, (f"mutant {m.id!r}: its snippet occurs {n} times in {m.file} — update "
                    f"tools/mutation.py (snippet: {m.old!r})")
    assert m.new != m.old


def test_catalogue_is_well_formed():
    ids = Counter(m.id for m in MUTANTS)
    assert not [k for k, v in ids.items() if v > 1], "duplicate mutant ids"
    assert len(MUTANTS) >= 60
    judged = [m for m in MUTANTS if not m.equivalent]
    assert len(judged) >= 60
    classes = {m.cls for m in MUTANTS}
    for cls in ("implied-approx", "cross-first-only", "weights-ignored", "recheck-any",
                "recheck-skip", "bare-infeasible", "nonstrict-ignored", "farkas-constant-sign",
                "psd-fold", "nonstrict-in-strict-terms", "disk-abs", "strip-or", "sign-flip",
                "off-by-one", "comparison", "constant", "normalization"):
        assert cls in classes, cls
    files = {m.file for m in MUTANTS}
    for f in ("tstoolbox/lmi/engine/certificate.py", "tstoolbox/lmi/blocks/combine.py",
              "tstoolbox/lmi/engine/results.py", "tstoolbox/lmi/blocks/bounds.py",
              "tstoolbox/lmi/blocks/relaxations.py", "tstoolbox/lmi/engine/pipeline.py",
              "tstoolbox/lmi/engine/bisect.py", "tstoolbox/lmi/engine/optimize.py",
              "tstoolbox/lmi/problems/hinf.py",
              "tstoolbox/lmi/problems/domain.py", "tstoolbox/model/validity.py",
              "tstoolbox/model/regions.py"):
        assert f in files, f
    # the bisection drivers are one labelled group (refreshed when they are rewritten): the
    # one certified routine every bisection runs through and the bisection under it
    for m in MUTANTS:
        if m.file in ("tstoolbox/lmi/engine/bisect.py", "tstoolbox/lmi/engine/optimize.py") \
                or "bisection" in m.id:
            assert m.cls.startswith("bisection:"), (m.id, m.cls)
    # the rules of issue 27 item 7 each have a mutant (a step's `about` ignored, an inaccurate
    # step moving the proved end, `converged` on an unproved end, the tightening nudge)
    for mid in ("optimize-bare-status", "optimize-about-ignored", "optimize-nudge-removed",
                "bisect-about-ignored", "bisect-inaccurate-moves-proved-end",
                "bisect-converged-unproved", "hinf-lower-above-frozen"):
        assert mid in ids and not next(m for m in MUTANTS if m.id == mid).equivalent, mid
    # no mutant of a deprecation shim: the code lives in engine/, blocks/, problems/
    for f in files:
        assert (ROOT / f).is_file(), f
        assert "deprecat" not in (ROOT / f).read_text(encoding="utf-8")[:2000].lower(), f
    for m in MUTANTS:
        assert m.tests, f"{m.id}: no targeted tests"
        if m.equivalent:
            assert len(m.equivalent) > 20, f"{m.id}: give the reason it is equivalent"


def test_targeted_tests_exist():
    cache: dict[str, set[str]] = {}
    for m in MUTANTS:
        for node in m.node_ids():
            path, _, name = node.partition("::")
            assert (ROOT / path).is_file(), f"{m.id}: no test file {path}"
            if name:
                if path not in cache:
                    cache[path] = _test_functions(ROOT / path)
                funcs = cache[path]
                assert name.split("[")[0] in funcs, f"{m.id}: no test {node}"


def test_apply_mutant_changes_one_place_and_is_restorable(tmp_path):
    m = MUTANTS[0]
    (tmp_path / Path(m.file).parent).mkdir(parents=True)
    src = (ROOT / m.file).read_text(encoding="utf-8")
    (tmp_path / m.file).write_text(src, encoding="utf-8")
    original = TOOL.apply_mutant(m, tmp_path)
    mutated = (tmp_path / m.file).read_text(encoding="utf-8")
    assert original == src and mutated != src
    assert mutated == src.replace(m.old, m.new, 1)
    # a stale mutant is reported, not applied
    stale = TOOL.Mutant("stale", m.file, "this snippet is in no file", "x", "logic", ("t",))
    out = TOOL.run_mutant(stale, tmp_path, timeout=1.0)
    assert out.status == "stale"
    assert (ROOT / m.file).read_text(encoding="utf-8") == src  # the working tree untouched


def test_score_table_counts():
    O = TOOL.Outcome
    outs = [O("a", "regions", "x", "killed"), O("b", "regions", "x", "survived"),
            O("c", "regions", "y", "equivalent"), O("d", "bisect", "y", "timeout")]
    table = TOOL.score_table(outs, "module")
    assert "| regions | 1 | 1 | 1 | 0 | 3 | 1/2 (50 %) |" in table
    assert "| bisect | 1 | 0 | 0 | 0 | 1 | 1/1 (100 %) |" in table
    assert "| **all** | 2 | 1 | 1 | 0 | 4 | 2/3 (67 %) |" in table
