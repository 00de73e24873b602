"""Build-and-run helpers for the generated C headers: host gcc and Cortex-M3 under QEMU.

Also runnable as a script that prints the cost table of docs/performance.md::

    python tests/codegen/cbuild.py cases/pendubot/firmware/pdc_pendubot.h pdc
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CDIR = HERE / "c"
STARTUP = CDIR / "startup.c"
LDSCRIPT = CDIR / "stm32f100.ld"
HARNESS = CDIR / "harness.c"
BENCH = CDIR / "bench.c"

STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
HOST_CFLAGS = [*STRICT, "-O2"]
# warnings embedded projects often add; the generated headers must stay clean under them too
EXTRA_WARNINGS = ["-Wdouble-promotion", "-Wconversion", "-Wsign-conversion", "-Wshadow",
                  "-Wfloat-equal", "-Wcast-qual", "-Wstrict-prototypes", "-Wmissing-prototypes",
                  "-Wundef"]
ARM_CPU = ["-mcpu=cortex-m3", "-mthumb", "-mfloat-abi=soft"]
ARM_CFLAGS = [*ARM_CPU, *STRICT, "-O2", "-ffunction-sections", "-fdata-sections"]
ARM_LDFLAGS = [
    str(STARTUP),
    "-T",
    str(LDSCRIPT),
    "-nostartfiles",
    "--specs=nano.specs",
    "--specs=rdimon.specs",
    "-Wl,--gc-sections",
]
QEMU = [
    "qemu-system-arm",
    "-machine",
    "stm32vldiscovery",
    "-nographic",
    "-semihosting-config",
    "enable=on,target=native",
]
QEMU_TIMEOUT = 60.0


def missing_tools(*tools: str) -> list[str]:
    """Names of the given executables that are not on PATH."""
    return [t for t in tools if shutil.which(t) is None]


def _run(cmd: Sequence[str], *, timeout: float = 120.0, cwd: Path | None = None) -> str:
    proc = subprocess.run(
        [str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, cwd=cwd
    )
    if proc.returncode != 0:
        raise RuntimeError(
            f"command failed with status {proc.returncode}: {' '.join(map(str, cmd))}\n"
            f"--- stdout ---\n{proc.stdout}\n--- stderr ---\n{proc.stderr}"
        )
    return proc.stdout


def write_vectors(path: Path, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Write ``test_x``/``test_z`` as float32 C arrays; return the float32 values written."""
    x32 = np.asarray(x, dtype=np.float32)
    z32 = np.asarray(z, dtype=np.float32)
    N = x32.shape[0]

    def lit(v: np.float32) -> str:
        return np.format_float_scientific(v, unique=True, trim="-", exp_digits=2) + "f"

    def rows(a: np.ndarray) -> str:
        return ",\n".join("    {" + ", ".join(lit(v) for v in row) + "}" for row in a)

    path.write_text(
        f"#define N_VECTORS {N}\n"
        f"static const float test_x[{N}][{x32.shape[1]}] = {{\n{rows(x32)}\n}};\n"
        f"static const float test_z[{N}][{z32.shape[1]}] = {{\n{rows(z32)}\n}};\n",
        encoding="ascii",
    )
    return x32, z32


def _defines(prefix: str) -> list[str]:
    return [f"-DPFX={prefix}", f"-DPFXU={prefix.upper()}"]


def build_host(header: Path, vectors: Path, prefix: str, out: Path) -> Path:
    """Compile the harness with the host gcc and the strict C99 flags."""
    _run(
        ["gcc", *HOST_CFLAGS, "-include", header, "-include", vectors, *_defines(prefix),
         HARNESS, "-o", out]
    )
    return out


def build_target(
    source: Path, header: Path, vectors: Path, prefix: str, out: Path, extra: Sequence[str] = (),
    libs: Sequence[str] = (),
) -> Path:
    """Cross-compile ``source`` (+ startup, linker script, newlib semihosting) for the M3.

    ``libs`` (e.g. ``["-lm"]``) go after the objects, where the linker needs them.
    """
    _run(
        ["arm-none-eabi-gcc", *ARM_CFLAGS, "-include", header, "-include", vectors,
         *_defines(prefix), *extra, source, *ARM_LDFLAGS, *libs, "-o", out]
    )
    return out


def run_qemu(elf: Path, extra: Sequence[str] = (), timeout: float = QEMU_TIMEOUT) -> str:
    """Run an ELF on the emulated STM32F100; its semihosting output is QEMU's stdout."""
    return _run([*QEMU, *extra, "-kernel", elf], timeout=timeout)


@dataclass(frozen=True)
class HarnessOutput:
    """Parsed harness output: ``fast`` and ``reference`` controls, (N, m) float32."""

    flt_eval_method: int
    fast: np.ndarray
    reference: np.ndarray


def parse_harness(text: str, m: int) -> HarnessOutput:
    lines = text.strip().splitlines()
    head = re.fullmatch(r"FLT_EVAL_METHOD (-?\d+)", lines[0].strip())
    tail = re.fullmatch(r"DONE (\d+)", lines[-1].strip())
    if head is None or tail is None:
        raise AssertionError(f"unexpected harness output:\n{text[:500]}")
    words = np.array([[int(w, 16) for w in ln.split()] for ln in lines[1:-1]], dtype=np.uint32)
    if words.shape != (int(tail.group(1)), 2 * m):
        raise AssertionError(f"harness printed {words.shape} words, expected ({tail.group(1)}, {2 * m})")
    f = words.view(np.float32)
    return HarnessOutput(int(head.group(1)), f[:, :m], f[:, m:])


def _one_insn_per_tb() -> list[str]:
    """QEMU option for one guest instruction per translation block (renamed in QEMU 8.1)."""
    out = subprocess.run(["qemu-system-arm", "--version"], capture_output=True, text=True).stdout
    m = re.search(r"version (\d+)\.(\d+)", out)
    if m and (int(m.group(1)), int(m.group(2))) >= (8, 1):
        return ["-accel", "tcg,one-insn-per-tb=on"]
    return ["-singlestep"]


def count_instructions(elf: Path, log: Path) -> int:
    """Instructions executed by ``elf`` under QEMU: one TB per instruction, every TB logged."""
    run_qemu(elf, [*_one_insn_per_tb(), "-d", "exec,nochain", "-D", str(log)])
    with open(log, "rb") as fh:
        n = sum(1 for line in fh if line.startswith(b"Trace "))
    log.unlink()
    return n


def one_instruction_per_block(elf: Path, log: Path) -> bool:
    """Check that -singlestep really translates one guest instruction per block."""
    run_qemu(elf, [*_one_insn_per_tb(), "-d", "in_asm,nochain", "-D", str(log)])
    text = log.read_text(errors="replace")
    log.unlink()
    blocks = text.count("\nIN:") + text.startswith("IN:")
    insns = len(re.findall(r"^0x[0-9a-f]+:", text, re.M))
    return blocks > 0 and blocks == insns


@dataclass(frozen=True)
class Cost:
    """Cortex-M3 cost of one call (instructions) and code size (bytes)."""

    fast_instructions: float
    reference_instructions: float
    fast_text_bytes: int
    reference_text_bytes: int
    fast_image_growth_bytes: int
    reference_image_growth_bytes: int


def measure(
    header: Path, prefix: str, vectors: Path, work: Path, n_calls: int = 64,
    flags: Sequence[str] = (),
) -> Cost:
    """Instructions per call (difference against an empty call) and code sizes.

    ``flags`` are appended to :data:`ARM_CFLAGS` (e.g. ``["-Os"]``; the last ``-O`` wins).
    """
    counts = {}
    for variant in ("EMPTY", "FAST", "REFERENCE"):
        elf = build_target(BENCH, header, vectors, prefix, work / f"bench_{variant}.elf",
                           [f"-DN_CALLS={n_calls}", f"-DBENCH_{variant}", *flags])
        counts[variant] = count_instructions(elf, work / f"trace_{variant}.log")
    sizes = {}
    for variant, fn in (("FAST", "control"), ("REFERENCE", "control_reference")):
        src = work / f"size_{variant}.c"
        src.write_text(
            f"void size_probe(const float *x, const float *z, float *u);\n"
            f"void size_probe(const float *x, const float *z, float *u)\n"
            f"{{\n    {prefix}_{fn}(x, z, u);\n}}\n",
            encoding="ascii",
        )
        obj = work / f"size_{variant}.o"
        _run(["arm-none-eabi-gcc", *ARM_CFLAGS, *flags, "-include", header, "-c", src, "-o", obj])
        out = _run(["arm-none-eabi-size", obj]).splitlines()[1].split()
        sizes[variant] = int(out[0]) + int(out[1])  # text (code + literals + const data) + data
    # whole-image growth over the empty benchmark: the law plus the libgcc soft-float routines
    image = {}
    for variant in ("EMPTY", "FAST", "REFERENCE"):
        out = _run(["arm-none-eabi-size", work / f"bench_{variant}.elf"]).splitlines()[1].split()
        image[variant] = int(out[0]) + int(out[1])
    return Cost(
        fast_instructions=(counts["FAST"] - counts["EMPTY"]) / n_calls,
        reference_instructions=(counts["REFERENCE"] - counts["EMPTY"]) / n_calls,
        fast_text_bytes=sizes["FAST"],
        reference_text_bytes=sizes["REFERENCE"],
        fast_image_growth_bytes=image["FAST"] - image["EMPTY"],
        reference_image_growth_bytes=image["REFERENCE"] - image["EMPTY"],
    )


def measure_step(firmware: Path, vectors: Path, work: Path, n_calls: int = 32) -> float:
    """Instructions per call of the example control step (odometry, sinf/cosf, law, Figure 4)."""
    counts = {}
    for variant in ("EMPTY", "STEP"):
        elf = work / f"step_bench_{variant}.elf"
        _run(["arm-none-eabi-gcc", *ARM_CFLAGS, "-I", firmware, "-include", vectors,
              f"-DN_CALLS={n_calls}", f"-DBENCH_{variant}", CDIR / "step_driver.c",
              firmware / "control_step.c", *ARM_LDFLAGS, "-lm", "-o", elf])
        counts[variant] = count_instructions(elf, work / f"step_trace_{variant}.log")
    return (counts["STEP"] - counts["EMPTY"]) / n_calls


def _main(argv: Sequence[str]) -> None:  # pragma: no cover - documentation helper
    """Print the Cortex-M3 cost of a header (and of control_step.c next to it, if present)."""
    import tempfile

    header, prefix = Path(argv[0]).resolve(), argv[1]
    text = header.read_text()
    nx = int(re.search(rf"#define {prefix.upper()}_NX (\d+)", text).group(1))
    nz = int(re.search(rf"#define {prefix.upper()}_NZ (\d+)", text).group(1))
    rng = np.random.default_rng(0)
    n = 16
    theta = rng.uniform(-np.pi, np.pi, n)
    x = rng.normal(size=(n, nx))
    z = np.stack([np.cos(theta), np.sin(theta)], 1) if nz == 2 else rng.uniform(-1, 1, (n, nz))
    with tempfile.TemporaryDirectory() as d:
        work = Path(d)
        write_vectors(work / "vectors.h", x, z)
        for flags in ([], ["-Os"]):
            cost = measure(header, prefix, work / "vectors.h", work, flags=flags)
            print(" ".join(flags) or "-O2", cost)
        if (header.parent / "control_step.c").is_file():
            def lit(v: float) -> str:
                return np.format_float_scientific(np.float32(v), unique=True, trim="-") + "f"

            def arr(name: str, a: np.ndarray) -> str:
                rows = ",".join("{" + ",".join(lit(v) for v in row) + "}" for row in a)
                return f"static const float {name}[{a.shape[0]}][{a.shape[1]}] = {{{rows}}};\n"

            wheels = rng.uniform(-60, 60, (n, 2))
            (work / "step_vectors.h").write_text(
                f"#define N_STEPS {n}\n" + arr("step_x", x) + arr("step_xref", 0 * x)
                + arr("step_wheels", wheels))
            step = measure_step(header.parent, work / "step_vectors.h", work)
            print(f"control step (odometry + cosf + sinf + law + integration): {step:.1f}")


if __name__ == "__main__":  # pragma: no cover
    _main(sys.argv[1:])
