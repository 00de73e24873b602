"""Smoke test of the ``pendubot`` command (quick mode: short runs, same code paths)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from pendubot.cli import main


def test_all_quick(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "res"
    assert main(["all", "--quick", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "smallest certified radius" in text and "tracking RMS e_x, e_y [mm]" in text
    design = json.loads((out / "design.json").read_text())
    assert len(design["K"]) == 4 and len(design["K"][0]) == 2 and len(design["K"][0][0]) == 8
    assert design["status"] == "feasible" and design["asymptotically_stable"] is False
    sim = json.loads((out / "simulate.json").read_text())
    assert set(sim) >= {"figure3", "montecarlo", "inner_loop_sweep"}
    track = json.loads((out / "tracking.json").read_text())
    assert track["T"] == pytest.approx(5.0) and track["stats_SI"]["rms_ex"] > 0
    pngs = sorted(p.name for p in (out / "img").glob("*.png"))
    assert pngs == sorted([
        "fig3_transient.png", "fig5_tracking_xy.png", "fig6_angles.png", "fig7_errors.png",
        "figA1_velocities.png", "inner_loop.png", "montecarlo.png", "poles.png",
    ])
    assert all((out / "img" / p).stat().st_size > 10_000 for p in pngs)
    assert "| K1 | alpha_R |" in (out / "comparison.md").read_text()


def test_console_script_help() -> None:
    exe = shutil.which("pendubot")
    cmd = [exe] if exe else [sys.executable, "-m", "pendubot.cli"]
    res = subprocess.run([*cmd, "--help"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0
    for sub in ("design", "simulate", "track", "figures", "export-header", "all"):
        assert sub in res.stdout


def test_unknown_subcommand_is_an_error() -> None:
    with pytest.raises(SystemExit) as exc:
        main(["fly"])
    assert exc.value.code == 2
