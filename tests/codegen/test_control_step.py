"""The example 10 ms control step (cases/pendubot/firmware/control_step.c) on host and M3.

Checks each stage against Python: odometry θ3 = (r/w)(θ_R − θ_L) wrapped to [−π, π), the premises
(cos θ3, sin θ3), the PDC law on the state error, and the Figure 4 integration
ω_ref[k+1] = ω[k] + Ts α[k]. Bounds are in units of the float32 unit roundoff u = 2**-24.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import cbuild
import numpy as np
import pytest
from cg_cases import FIRMWARE, Design, exact_law

U = 2.0**-24
R_WHEEL, TRACK = 0.0335, 0.178  # Table 2, as in control_step.c


def _step_vectors(work: Path, seed: int = 11) -> tuple[Path, dict[str, np.ndarray]]:
    rng = np.random.default_rng(seed)
    N = 300
    scale = np.array([0.5, 0.5, 0.17, 0.17, 5.0, 5.0, 2.0, 2.0], dtype=np.float32)
    x = (rng.normal(size=(N, 8)) * scale).astype(np.float32)
    xref = (rng.normal(size=(N, 8)) * scale * 0.5).astype(np.float32)
    wheels = rng.uniform(-60.0, 60.0, size=(N, 2)).astype(np.float32)
    wheels[:8] = [[0, 0], [1, -1], [-1, 1], [30, -30], [0.5, 0.5], [12, 3], [-3, -40], [59, -59]]

    def lit(v: np.float32) -> str:
        return np.format_float_scientific(v, unique=True, trim="-", exp_digits=2) + "f"

    def arr(name: str, a: np.ndarray) -> str:
        rows = ",\n".join("    {" + ", ".join(lit(v) for v in row) + "}" for row in a)
        return f"static const float {name}[{a.shape[0]}][{a.shape[1]}] = {{\n{rows}\n}};\n"

    path = work / "step_vectors.h"
    path.write_text(f"#define N_STEPS {N}\n" + arr("step_x", x) + arr("step_xref", xref)
                    + arr("step_wheels", wheels), encoding="ascii")
    return path, {"x": x, "xref": xref, "wheels": wheels}


@pytest.fixture(scope="session")
def step_setup(work_dir: Path, cases) -> tuple[Path, Path, dict[str, np.ndarray]]:
    """Firmware sources with the freshly generated header, and the step test vectors."""
    fw = work_dir / "firmware"
    fw.mkdir(exist_ok=True)
    for name in ("control_step.c", "control_step.h"):
        shutil.copy(FIRMWARE / name, fw / name)
    shutil.copy(cases["pendubot"].header, fw / "pdc_pendubot.h")
    vec, data = _step_vectors(work_dir)
    return fw, vec, data


def _parse(text: str, n: int) -> np.ndarray:
    lines = text.strip().splitlines()
    assert lines[-1] == f"DONE {n}", text[-300:]
    words = np.array([[int(w, 16) for w in ln.split()] for ln in lines[:-1]], dtype=np.uint32)
    assert words.shape == (n, 7)
    return words.view(np.float32).astype(float)


def _check(out: np.ndarray, data: dict[str, np.ndarray], design: Design) -> None:
    x, wheels = data["x"].astype(float), data["wheels"].astype(float)
    theta3, z, alpha, omega_ref = out[:, 0], out[:, 1:3], out[:, 3:5], out[:, 5:7]
    # 1. odometry, wrapped to [-pi, pi)
    raw = (R_WHEEL / TRACK) * (wheels[:, 0] - wheels[:, 1])
    wraps = np.floor((raw + np.pi) / (2 * np.pi))
    expect = raw - 2 * np.pi * wraps
    bound = 16 * U * (np.abs(raw) + 2 * np.pi * np.abs(wraps) + np.pi)
    assert np.all(np.abs(theta3 - expect) <= bound), np.max(np.abs(theta3 - expect) / bound)
    assert np.all((theta3 >= -np.pi - 1e-6) & (theta3 <= np.pi + 1e-6))
    # 2. premises: newlib's cosf/sinf are accurate to a few ulp
    np.testing.assert_allclose(z, np.stack([np.cos(theta3), np.sin(theta3)], 1), rtol=0, atol=4 * U)
    # 3. PDC law on the float32 state error the C code computed
    e = (data["x"] - data["xref"]).astype(float)
    u, scale = exact_law(design, e, z)
    assert np.all(np.abs(alpha - u) <= 1e-6 * scale), np.max(np.abs(alpha - u) / scale)
    # 4. Figure 4 integration, Ts = 10 ms
    ts = design.model.dt
    assert ts == pytest.approx(0.01)
    integ = x[:, 4:6] + ts * alpha
    assert np.all(np.abs(omega_ref - integ) <= 3 * U * (np.abs(x[:, 4:6]) + ts * np.abs(alpha)))
    # the law really moves the references (not a trivial pass)
    assert np.median(np.abs(omega_ref - x[:, 4:6])) > 1e-3


def test_control_step_host(step_setup, pendubot_design: Design, work_dir: Path) -> None:
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    fw, vec, data = step_setup
    exe = work_dir / "step_host"
    cbuild._run(["gcc", *cbuild.HOST_CFLAGS, "-I", fw, "-include", vec,
                 cbuild.CDIR / "step_driver.c", fw / "control_step.c", "-lm", "-o", exe])
    _check(_parse(cbuild._run([exe]), len(data["x"])), data, pendubot_design)


def test_control_step_cortex_m3(step_setup, pendubot_design: Design, work_dir: Path,
                                arm_tools) -> None:
    fw, vec, data = step_setup
    elf = work_dir / "step_m3.elf"
    cbuild._run(["arm-none-eabi-gcc", *cbuild.ARM_CFLAGS, "-I", fw, "-include", vec,
                 cbuild.CDIR / "step_driver.c", fw / "control_step.c", *cbuild.ARM_LDFLAGS,
                 "-lm", "-o", elf])
    _check(_parse(cbuild.run_qemu(elf), len(data["x"])), data, pendubot_design)
