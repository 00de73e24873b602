"""``import tstoolbox`` imports no heavy dependency eagerly (issue 28: it took 0.9 s, longer
than the small design a user came for). Checked in a fresh interpreter; the time itself is
measured by benchmarks/bench_import.py (a timing in a test would be flaky on a shared machine)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("sympy", "mpmath", "matplotlib", "cvxpy", "scipy.optimize", "scipy.integrate",
         "tstoolbox.symbolic", "tstoolbox.codegen", "tstoolbox.model.interval")


def _fresh(code: str) -> dict:
    env = {"PYTHONPATH": f"{ROOT}:{ROOT / 'cases'}", "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=ROOT, timeout=120, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_tstoolbox_imports_no_heavy_dependency() -> None:
    got = _fresh("import json, sys, tstoolbox; print(json.dumps({'file': tstoolbox.__file__, "
                 f"'eager': [m for m in {HEAVY!r} if m in sys.modules]}}))")
    assert got["file"].startswith(str(ROOT)), got  # this worktree's tstoolbox
    assert got["eager"] == [], f"imported eagerly by `import tstoolbox`: {got['eager']}"


def test_the_lazy_names_import_on_first_use_and_are_the_real_objects() -> None:
    got = _fresh(
        "import json, sys, tstoolbox\n"
        "before = 'sympy' in sys.modules\n"
        "f = tstoolbox.from_sympy\n"
        "from tstoolbox.symbolic import from_sympy\n"
        "from tstoolbox import export_c_header\n"
        "import tstoolbox.codegen as cg\n"
        "print(json.dumps({'before': before, 'after': 'sympy' in sys.modules,\n"
        "                  'same': f is from_sympy and export_c_header is cg.export_c_header,\n"
        "                  'all': all(hasattr(tstoolbox, n) for n in tstoolbox.__all__),\n"
        "                  'listed': {'from_sympy', 'export_c_header', 'diagnose'}\n"
        "                            <= set(tstoolbox.__all__)}))")
    assert got == {"before": False, "after": True, "same": True, "all": True, "listed": True}


def test_the_heavy_sub_packages_are_attributes_as_before() -> None:
    got = _fresh(
        "import json, tstoolbox as ts, tstoolbox.model as m\n"
        "ok = [ts.symbolic.NotFactorizableError.__name__, ts.codegen.export_c_header.__name__,\n"
        "      m.interval.enclose.__name__, m.piecewise.to_piecewise.__name__,\n"
        "      m.functions.tanhc.__name__]\n"
        "print(json.dumps(ok))")
    assert got == ["NotFactorizableError", "export_c_header", "enclose", "to_piecewise", "tanhc"]
