"""Case studies as a template: a new package cases/<name>/ is installed, tested and documented
without editing the toolbox or pyproject.toml (docs/cases.md)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _setuptools_packages(project: Path, build_lib: Path | None = None) -> tuple[list[str], dict]:
    """What setuptools itself makes of the project's pyproject.toml (and, with ``build_lib``,
    the files its build_py step copies), run in a subprocess so that its cwd is ``project``."""
    code = f"""
import json, warnings
warnings.simplefilter("ignore")
from setuptools.dist import Distribution
from setuptools.config.pyprojecttoml import apply_configuration
dist = Distribution()
dist.script_name = "setup.py"
apply_configuration(dist, "pyproject.toml")
if {str(build_lib)!r} != "None":
    cmd = dist.get_command_obj("build_py")
    cmd.build_lib = {str(build_lib)!r}
    dist.run_command("build_py")
print(json.dumps([sorted(dist.packages), dist.package_dir]))
"""
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=project, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    import json

    packages, package_dir = json.loads(proc.stdout.strip().splitlines()[-1])
    return packages, package_dir


def test_every_case_package_is_installed_and_nothing_else():
    packages, package_dir = _setuptools_packages(ROOT)
    cases = sorted(p.parent.name for p in (ROOT / "cases").glob("*/__init__.py"))
    assert "pendubot" in cases
    for name in cases:
        assert name in packages and package_dir[name] == f"cases/{name}"
    top = {p.split(".")[0] for p in packages}
    assert top == {"tstoolbox", *cases}, top  # no tests/, examples/, benchmarks/, no "cases"


def test_a_new_case_needs_no_edit(tmp_path: Path):
    """Copy pyproject.toml as it is into a fresh tree with a new case (and data files, and a
    tests folder that must stay out), and let setuptools build it."""
    proj = tmp_path / "proj"
    (proj / "tstoolbox").mkdir(parents=True)
    (proj / "tstoolbox" / "__init__.py").write_text("")
    case = proj / "cases" / "tora"
    (case / "data").mkdir(parents=True)
    (case / "__init__.py").write_text('"""TORA case study."""\n')
    (case / "model.py").write_text("X = 1\n")
    (case / "data" / "parameters.csv").write_text("eps,0.2\n")
    (proj / "tests").mkdir()
    (proj / "tests" / "test_tora.py").write_text("")
    shutil.copy(ROOT / "pyproject.toml", proj / "pyproject.toml")
    shutil.copy(ROOT / "README.md", proj / "README.md")
    packages, package_dir = _setuptools_packages(proj, build_lib=tmp_path / "lib")
    assert packages == ["tora", "tstoolbox"] and package_dir == {"tora": "cases/tora"}
    built = sorted(str(p.relative_to(tmp_path / "lib")) for p in (tmp_path / "lib").rglob("*") if p.is_file())
    assert built == [
        "tora/__init__.py",
        "tora/data/parameters.csv",
        "tora/model.py",
        "tstoolbox/__init__.py",
    ]


def test_cases_are_collected_by_pytest_and_the_api_docs():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "cases" in cfg["tool"]["pytest"]["ini_options"]["testpaths"]  # doctests of every case
    mk = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    assert "paths: [., cases]" in mk  # mkdocstrings resolves `::: <case>.<name>`
    assert "cases.md" in mk and (ROOT / "docs" / "cases.md").is_file()


def test_existing_case_imports_from_the_cases_folder():
    import pendubot

    assert Path(pendubot.__file__).parent == ROOT / "cases" / "pendubot"
