"""Smoke test of the ``pendubot`` command (quick mode: short runs, same code paths)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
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
        "beyond_fig3.png", "beyond_tracking.png", "beyond_montecarlo.png", "beyond_realistic.png",
        "beyond_torque.png",
    ])
    # both designs, side by side
    assert "Beyond the paper: the two designs side by side" in text
    for row in ("certified radius (10 ms)", "Fig. 3, position at 1 s [mm]", "lemniscate RMS e_x, e_y [mm]",
                "Monte Carlo success", "instructions per control step",
                "torque plant with the motors' reaction torque (physics): margins"):
        assert row in text, row
    beyond = json.loads((out / "beyond.json").read_text())
    assert beyond["certified"]["status"] == "feasible" and beyond["certified"]["radius"] < 1
    # the certified domain with saturating wheels contains the Figure 3 state (issue 24 item 4)
    dom = beyond["figure3_domain"]
    assert dom["status"] == "feasible" and dom["radius"] <= 0.998 and dom["contains_figure3"]
    assert "Figure 3 state inside the certified domain" in text
    # the five designs side by side (issue 24 item 5); the robust design runs with its delay
    assert "The designs for the robot side by side" in text
    assert "the robust design on the plant with the one sample of computation delay" in text
    robot = {r["quantity"]: r for r in beyond["robot_table"]}
    assert set(next(iter(robot.values()))) == {"quantity", "paper's design", "certified design",
                                               "box design (±15 % robots, no delay)",
                                               "robust design (±15 % robots, 1-sample delay)",
                                               "delay design (1-sample delay, reaction)"}
    for row in ("lemniscate from rest, RMS e_x, e_y / max [mm] (noise 10)", "Monte Carlo success (60 robots, ±15 %)",
                "torque plant, reaction torque, Fig. 3, 2-sample delay (settled: <1°, <10 mm)",
                "instructions per control step (Cortex-M3, QEMU)", "certificate: radius, margin, solve CPU"):
        assert row in robot, row
    rob = "robust design (±15 % robots, 1-sample delay)"
    assert "without the delay" in robot["Monte Carlo success (60 robots, ±15 %)"][rob]
    assert robot["certificate: radius, margin, solve CPU"][rob].startswith("0.998, ")
    assert {p.name for p in out.glob("*.h")} == {"pdc_pendubot.h", "cert_pendubot.h", "cert_pendubot_geometry.h",
                                                "robust_pendubot.h", "robust_delay_pendubot.h",
                                                "robust_delay_pendubot_geometry.h"}
    assert all((out / "img" / p).stat().st_size > 10_000 for p in pngs)
    assert "| K1 | alpha_R |" in (out / "comparison.md").read_text()


def test_console_script_help() -> None:
    exe = shutil.which("pendubot")
    cmd = [exe] if exe else [sys.executable, "-m", "pendubot.cli"]
    res = subprocess.run([*cmd, "--help"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0
    for sub in ("design", "simulate", "track", "beyond", "figures", "export-header", "all"):
        assert sub in res.stdout


def _options(sub: str) -> dict[str, str]:
    """Option -> help text of one subcommand, read from the parser."""
    from pendubot.cli import _parser

    ap = _parser()
    action = next(a for a in ap._actions if a.dest == "command")
    sp = action.choices[sub]
    return {a.option_strings[-1]: a.help or "" for a in sp._actions if a.option_strings and a.dest != "help"}


def test_every_option_has_help_and_only_applicable_ones_are_listed() -> None:
    for sub in ("all", "export-header", "design", "simulate", "track", "beyond", "figures"):
        opts = _options(sub)
        assert all(len(h) > 10 for h in opts.values()), (sub, opts)
    assert set(_options("export-header")) == {"--out", "--design"}
    assert set(_options("design")) == {"--out"}
    assert set(_options("all")) == {"--out", "--noise-std", "--seed", "--tau", "--quick", "--n-mc", "--duration"}


def test_progress_is_plain_lines_in_a_log(capsys: pytest.CaptureFixture[str]) -> None:
    from pendubot.cli import _progress

    cb = _progress("run")
    for k in range(1, 101):
        cb(k, 100)
    err = capsys.readouterr().err  # captured: not a terminal
    assert "\r" not in err
    assert err.splitlines() == ["    run:   1 %", "    run:  25 %", "    run:  50 %", "    run:  75 %", "    run: 100 %"]


def test_unknown_subcommand_is_an_error() -> None:
    with pytest.raises(SystemExit) as exc:
        main(["fly"])
    assert exc.value.code == 2


def test_export_header_robust_delay_writes_the_delayed_pair(tmp_path: Path, robust_delay: object) -> None:
    # `pendubot export-header --design robust-delay`: the robust design with one sample of delay
    # (its gains on xi = (z, u[k-1]) and its own geometry), nothing else; the design is the
    # session's (the CLI solves the same box_delay_design call)
    from pendubot import export
    from pendubot.cli import CaseStudy, _parser

    assert _parser().parse_args(["export-header", "--design", "robust-delay"]).which == "robust-delay"
    cs = CaseStudy(tmp_path / "cli")
    cs.__dict__["robust_delay"] = robust_delay  # the cached property, already solved
    cs.which = "robust-delay"
    cs.cmd_export_header()
    assert sorted(p.name for p in cs.files) == [export.ROBUST_DELAY_HEADER_NAME, export.ROBUST_DELAY_GEOMETRY_NAME]
    gains, geo = (p.read_text() for p in cs.files)
    assert geo == (export.FIRMWARE_DIR / export.ROBUST_DELAY_GEOMETRY_NAME).read_text()  # d = 0.2 m
    table = gains[gains.index("cert_K[CERT_NR][CERT_NU][CERT_NX] ="):]
    table = table[table.index("{"):table.index(";")]
    printed = np.array([float(v.rstrip("f")) for v in re.findall(r"-?\d[\d.]*e[-+]\d+f", table)])
    K = np.asarray(robust_delay.K)  # type: ignore[attr-defined]
    assert K.shape == (2, 2, 10) and np.array_equal(printed.astype(np.float32), K.astype(np.float32).ravel())
    assert "delay 0.01 s: the command computed from sample k is applied" in " ".join(
        ln.lstrip(" *") for ln in gains.splitlines())
