"""The certified design's firmware step (cases/pendubot/firmware/certified_step.c): the committed
headers are current, the C step equals the Python controller (host and Cortex-M3 under QEMU),
and its recorded instruction count is right."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pendubot
import pytest
from pendubot import export
from pendubot.firmware_cost import COST_FILE

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "codegen"))
import cbuild
from header_equiv import assert_header_current

HERE = Path(__file__).resolve().parent
FW = export.FIRMWARE_DIR
U = 2.0**-24


def test_committed_headers_are_current(certified: pendubot.CertifiedDesign, tmp_path: Path) -> None:
    # same text, tables within solver noise, same compiled law (tests/codegen/header_equiv.py)
    for path in export.write_certified_header(tmp_path / "fresh", design=certified):
        assert_header_current(FW / path.name, path,
                              "pendubot export-header --design certified --out cases/pendubot/firmware",
                              tmp_path)


def test_a_stale_certified_header_is_caught(certified: pendubot.CertifiedDesign, tmp_path: Path) -> None:
    import tstoolbox

    regen = "pendubot export-header --design certified --out cases/pendubot/firmware"
    moved = tstoolbox.export_c_header(certified.model, certified.K * (1 + 1e-4), tmp_path / "c.h",
                                      export.CERT_PREFIX, design_info=certified)
    with pytest.raises(AssertionError, match=re.escape(f"Regenerate it with `{regen}`")):
        assert_header_current(FW / export.CERT_HEADER_NAME, moved, regen, tmp_path)
    geo = (FW / export.CERT_GEOMETRY_NAME).read_text()
    changed = tmp_path / export.CERT_GEOMETRY_NAME
    changed.write_text(geo.replace("CERT_LOOKAHEAD 0.05f", "CERT_LOOKAHEAD 0.06f"))
    with pytest.raises(AssertionError, match=r"0\.05f \(line \d+\) is 0\.06f"):
        assert_header_current(FW / export.CERT_GEOMETRY_NAME, changed, regen, tmp_path)


def _draws(rng: np.random.Generator, N: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """N seeded samples of the step's inputs (float32): state x, heading θ3, reference."""
    x = (rng.normal(size=(N, 8)) * [0.05, 0.05, 0.1, 0.1, 4, 4, 0.5, 0.5]).astype(np.float32)
    theta = rng.uniform(-3, 3, N).astype(np.float32)
    ref = np.zeros((N, 8), dtype=np.float32)
    ref[:, 0:2] = rng.normal(size=(N, 2)) * 0.05
    ref[:, 2] = theta + rng.normal(size=N) * 0.2
    ref[:, 3] = rng.normal(size=N) * 0.3
    ref[:, 4:6] = rng.normal(size=(N, 2)) * 4
    ref[:, 6:8] = rng.normal(size=(N, 2))
    return x, theta, ref


def _vectors(path: Path, seed: int = 5) -> dict[str, np.ndarray]:
    x, theta, ref = _draws(np.random.default_rng(seed), 200)
    ref[:50, [0, 1, 3, 4, 5, 6, 7]] = 0.0  # regulation rows
    x[:10, 4] = x[:10, 5] + 10.0  # outside the validity region: clamped and flagged
    _vectors_text(path, x, theta, ref, "")
    return {"x": x, "theta": theta, "ref": ref}


def _expected(c: pendubot.CertifiedController, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    x, th, ref = (data[k].astype(float) for k in ("x", "theta", "ref"))
    e = x.copy()
    e[:, 0:2] -= ref[:, 0:2]
    e[:, 4:6] -= ref[:, 4:6]
    z = c.coordinates(e, th, ref[:, 2], ref[:, 4:6])
    zeta = c.heading_rate(e, ref[:, 4:6])
    ff = c.feedforward(th, zeta, ref[:, 2], ref[:, 3], ref[:, 4:6], ref[:, 6:8])
    alpha = c(e, th, ref[:, 2], ref[:, 4:6]) + ff
    return {"z": z, "zeta": zeta, "alpha": alpha, "omega_ref": x[:, 4:6] + c.model.dt * alpha}


def _parse(text: str, n: int) -> np.ndarray:
    lines = text.strip().splitlines()
    assert lines[-1] == f"DONE {n}", text[-300:]
    words = np.array([[int(w, 16) for w in ln.split()] for ln in lines[:-1]], dtype=np.uint32)
    return words.view(np.float32).astype(float)


def _check(out: np.ndarray, exp: dict[str, np.ndarray]) -> None:
    z, zeta, alpha, wref = out[:, :8], out[:, 8], out[:, 9:11], out[:, 11:13]
    zs = np.abs(exp["z"]).max(axis=0) + 1e-3
    assert np.all(np.abs(z - exp["z"]) <= 1e-4 * zs), np.max(np.abs(z - exp["z"]) / zs)
    np.testing.assert_allclose(zeta, exp["zeta"], rtol=1e-5, atol=1e-6)
    scale = np.abs(exp["alpha"]).max()
    # float32 everywhere; position gains ~1e3 on errors of ~0.05 m, so compare to the law's size
    assert np.all(np.abs(alpha - exp["alpha"]) <= 2e-4 * scale), np.max(np.abs(alpha - exp["alpha"])) / scale
    assert np.all(np.abs(wref - exp["omega_ref"]) <= 2e-4 * (np.abs(exp["omega_ref"]) + 1e-2 * scale))


@pytest.fixture(scope="module")
def fw_build(tmp_path_factory: pytest.TempPathFactory, certified: pendubot.CertifiedDesign):
    work = tmp_path_factory.mktemp("certfw")
    for name in ("certified_step.c", "certified_step.h", export.CERT_HEADER_NAME, export.CERT_GEOMETRY_NAME):
        (work / name).write_text((FW / name).read_text())
    data = _vectors(work / "vectors.h")
    return work, data, _expected(certified.controller, data)


def test_certified_step_host(fw_build) -> None:
    work, data, exp = fw_build
    _check(_host_out(work, [], len(data["x"])), exp)


def _arm_missing() -> list[str]:
    return cbuild.missing_tools("arm-none-eabi-gcc", "qemu-system-arm")


def _host_out(work: Path, defs: list[str], n: int) -> np.ndarray:
    """certified_step.c with ``defs`` and the test vectors, run on the host: its outputs."""
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    exe = work / "host"
    cbuild._run(["gcc", *cbuild.HOST_CFLAGS, *defs, "-I", work, "-include", work / "vectors.h",
                 HERE / "c" / "cert_driver.c", work / "certified_step.c", "-lm", "-o", exe])
    return _parse(cbuild._run([exe]), n)


def _m3_out_and_cost(work: Path, defs: list[str], n: int, key: str) -> np.ndarray:
    """The same on the Cortex-M3 under QEMU: its outputs; and its instructions per step
    (16 calls, minus the empty loop) checked against ``cost.json[key]`` (within 10 %)."""
    if _arm_missing():
        pytest.skip(f"missing {_arm_missing()} (see the README's apt-get line)")
    src = [HERE / "c" / "cert_driver.c", work / "certified_step.c"]
    inc = ["-I", work, "-include", work / "vectors.h"]
    elf = work / "m3.elf"
    cbuild._run(["arm-none-eabi-gcc", *cbuild.ARM_CFLAGS, *defs, *inc, *src, *cbuild.ARM_LDFLAGS,
                 "-lm", "-o", elf])
    out = _parse(cbuild.run_qemu(elf), n)
    counts = {}
    for variant in ("EMPTY", "STEP"):
        e = work / f"bench_{variant}.elf"
        cbuild._run(["arm-none-eabi-gcc", *cbuild.ARM_CFLAGS, *defs, *inc, "-DN_CALLS=16",
                     f"-DBENCH_{variant}", *src, *cbuild.ARM_LDFLAGS, "-lm", "-o", e])
        counts[variant] = cbuild.count_instructions(e, work / f"trace_{variant}.log")
    per_step = (counts["STEP"] - counts["EMPTY"]) / 16
    recorded = json.loads(COST_FILE.read_text())["instructions_per_step"]
    assert abs(per_step - recorded[key]) <= 0.1 * recorded[key], (
        f"measured {per_step:.0f} instructions per step; {COST_FILE} records {recorded[key]}")
    return out


def test_certified_step_cortex_m3_and_cost(fw_build) -> None:
    work, data, exp = fw_build
    _check(_m3_out_and_cost(work, [], len(data["x"]), "certified"), exp)
    recorded = json.loads(COST_FILE.read_text())["instructions_per_step"]
    # the paper's step, measured by the C-export tests' own benchmark of control_step.c
    from test_control_step import _step_vectors

    vec, _ = _step_vectors(work)
    paper = cbuild.measure_step(FW, vec, work, n_calls=16)
    assert abs(paper - recorded["paper"]) <= 0.1 * recorded["paper"], (paper, recorded)


ROBUST_DEF = '-DCERT_GAINS_HEADER="robust_pendubot.h"'


def test_committed_robust_header_is_current(box: object, tmp_path: Path) -> None:
    path = export.write_robust_header(tmp_path / "fresh", design=box)
    assert_header_current(FW / path.name, path,
                          "pendubot export-header --design robust --out cases/pendubot/firmware",
                          tmp_path)


@pytest.fixture(scope="module")
def robust_build(tmp_path_factory: pytest.TempPathFactory, box: object):
    work = tmp_path_factory.mktemp("robustfw")
    for name in ("certified_step.c", "certified_step.h", export.ROBUST_HEADER_NAME,
                 export.CERT_GEOMETRY_NAME):
        (work / name).write_text((FW / name).read_text())
    data = _vectors(work / "vectors.h")
    return work, data, _expected(box.controller, data)


def test_robust_step_host(robust_build) -> None:
    work, data, exp = robust_build
    _check(_host_out(work, [ROBUST_DEF], len(data["x"])), exp)


def test_robust_step_cortex_m3_and_cost(robust_build) -> None:
    # the same step with the box design's gains: compared with its Python controller under
    # QEMU, and its instruction count against cost.json ("robust")
    work, data, exp = robust_build
    _check(_m3_out_and_cost(work, [ROBUST_DEF], len(data["x"]), "robust"), exp)


# --------------------------------------------------------------------------------------------
# The robust design with one sample of computation delay: certified_step.c built with its gains
# on xi = (z, u[k-1]) and its own geometry (CERT_DELAYED), the memory in cert_step_memory.

DELAY_DEFS = [f'-DCERT_GAINS_HEADER="{export.ROBUST_DELAY_HEADER_NAME}"',
              f'-DCERT_GEOMETRY_HEADER="{export.ROBUST_DELAY_GEOMETRY_NAME}"']
DELAY_REGEN = "pendubot export-header --design robust-delay --out cases/pendubot/firmware"
N_SEQ, SEQ_LEN, N_REG = 24, 10, 8  # sequences of consecutive samples; the first N_REG regulate


def test_committed_robust_delay_headers_are_current(robust_delay: object, tmp_path: Path) -> None:
    for path in export.write_delay_header(tmp_path / "fresh", design=robust_delay):
        assert_header_current(FW / path.name, path, DELAY_REGEN, tmp_path)


def _delay_vectors(path: Path, seed: int = 11) -> dict[str, np.ndarray]:
    """N_SEQ sequences of SEQ_LEN seeded samples (row k = sequence k // SEQ_LEN, step k % SEQ_LEN);
    the regulation sequences keep one reference heading, the others a moving reference."""
    rng = np.random.default_rng(seed)
    N = N_SEQ * SEQ_LEN
    x, theta, ref = _draws(rng, N)
    reg = slice(0, N_REG * SEQ_LEN)
    ref[reg] = 0.0
    ref[reg, 2] = np.repeat(rng.uniform(-3, 3, N_REG), SEQ_LEN)  # park at theta3_ref
    x[3 * SEQ_LEN + 4: 3 * SEQ_LEN + 6, 4] = x[3 * SEQ_LEN + 4: 3 * SEQ_LEN + 6, 5] + 10.0  # clamped
    x[-SEQ_LEN + 2, 4] = x[-SEQ_LEN + 2, 5] - 10.0
    _vectors_text(path, x, theta, ref, f"#define SEQ_LEN {SEQ_LEN}\n")
    return {"x": x, "theta": theta, "ref": ref}


def _vectors_text(path: Path, x: np.ndarray, theta: np.ndarray, ref: np.ndarray, extra: str) -> None:
    def lit(v: np.float32) -> str:
        return np.format_float_scientific(v, unique=True, trim="-", exp_digits=2) + "f"

    def arr2(name: str, a: np.ndarray) -> str:
        rows = ",\n".join("    {" + ", ".join(lit(v) for v in row) + "}" for row in a)
        return f"static const float {name}[{a.shape[0]}][{a.shape[1]}] = {{\n{rows}\n}};\n"

    path.write_text(f"#define N_STEPS {len(x)}\n" + extra + arr2("step_x", x) + arr2("step_ref", ref)
                    + f"static const float step_theta[{len(x)}] = {{" + ", ".join(lit(v) for v in theta)
                    + "};\n", encoding="ascii")


def _delay_expected(design: object, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """What the delayed step must output, from the Python DelayedController (for_regulation on the
    regulation sequences, the tracker on the others, each law called once per sample in order),
    and the tolerance of every output, derived from float32 rounding (below)."""
    ctrl = design.controller  # type: ignore[attr-defined]
    base = ctrl.base
    L, S = SEQ_LEN, N_SEQ
    x, th, ref = (data[k].astype(float).reshape(S, L, -1) for k in ("x", "theta", "ref"))
    th = th[..., 0]
    e = x.copy()
    e[..., 0:2] -= ref[..., 0:2]
    e[..., 4:6] -= ref[..., 4:6]
    reg = ctrl.for_regulation(ref[:N_REG, 0, 2])
    track = ctrl.for_tracking()
    fb = np.empty((S, L, 2))
    for k in range(L):  # both laws carry their memory from step to step
        fb[:N_REG, k] = reg(e[:N_REG, k], th[:N_REG, k])
        fb[N_REG:, k] = track(e[N_REG:, k], th[N_REG:, k], ref[N_REG:, k, 2], ref[N_REG:, k, 4:6])
    z = base.coordinates(e, th, ref[..., 2], ref[..., 4:6])
    zeta = base.heading_rate(e, ref[..., 4:6])
    ff = base.feedforward(th, zeta, ref[..., 2], ref[..., 3], ref[..., 4:6], ref[..., 6:8])
    ff[:N_REG] = 0.0  # regulation: the reference is at rest (the C step computes exact zeros)
    alpha = fb + ff
    prev = np.concatenate([np.zeros((S, 1, 2)), alpha[:, :-1]], axis=1)  # the command in force
    Ts = base.model.dt
    omega_ref = x[..., 4:6] + Ts * prev

    # Tolerances, u = 2^-24. Each C output is a short chain of float32 operations (at most ~8
    # roundings on any path, each <= u relative to the partial result) on float32 constants
    # (r, w, P, d rounded: u each) and cosf/sinf values (newlib-nano, glibc: within 2 ulp);
    # 16 u times the sum of the magnitudes that enter bounds each (a factor ~2 over the count).
    u = 2.0**-24
    p = base.params
    a, b = p.r / 2, p.r * base.lookahead / p.w
    lever = 1 + a / b + b / a  # |J_d^-1 R J_d| entrywise
    dd = abs(base.lookahead - p.P)
    tz = np.zeros((S, L, 8))
    tz[..., 0] = tz[..., 1] = 16 * u * (np.abs(x[..., :2]).sum(-1) + np.abs(ref[..., :2]).sum(-1) + 4 * dd)
    wr = np.abs(ref[..., 4:6]).sum(-1)
    tz[..., 4:6] = 16 * u * (np.abs(x[..., 4:6]) + lever * wr[..., None])
    kz = p.r / p.w
    tzeta = 4 * u * kz * np.abs(x[..., 4:6]).sum(-1)
    rate = np.abs(ref[..., 3]) + np.abs(zeta)
    tff = 16 * u * lever * (rate * wr + np.abs(ref[..., 6:8]).sum(-1))
    tff[:N_REG] = 0.0
    # The law on xi = (z, m): K(zeta_c) xi_c - K(zeta) xi <= |K| |xi_c - xi| + |dK/dzeta| |xi|
    # |dzeta| + its own rounding, and the memory m carries the previous step's error through
    # |K^u|. Its rounding: cert_control sums 2n products (n = 10) of xi_j with the float32
    # coefficients C_0 = (K_1 + K_2) / 2, t C_1 = t (K_2 - K_1) / 2, |t| <= 1 (its monomial form;
    # pruning drops less than u/2 of a coefficient), so <= (2n + 2) u sum_j (|C_0| + |C_1|)_kj
    # |xi_j| = (2n + 2) u sum_j max_i |K_i,kj| |xi_j| (sum, products, t, coefficients); 2x that.
    K, Om = design.K, base.heading_rate_max  # type: ignore[attr-defined]
    zc = np.clip(zeta, -Om, Om)
    h = base.memberships(zc)
    Kb = np.einsum("slr,rij->slij", h, K)
    dK = np.abs(K[1] - K[0]) / (2 * Om)
    mem = np.concatenate([np.zeros((S, 1, 2)), fb[:, :-1]], axis=1)
    xi = np.concatenate([z, mem], axis=-1)
    n = K.shape[-1]
    law = 2 * (2 * n + 2) * u * np.einsum("ij,slj->sli", np.abs(K).max(axis=0), np.abs(xi))
    tfb = np.zeros((S, L, 2))
    for k in range(L):
        tm = tfb[:, k - 1] if k else np.zeros((S, 2))
        tfb[:, k] = (np.einsum("sij,sj->si", np.abs(Kb[:, k, :, :8]), tz[:, k])
                     + np.einsum("ij,sj->si", dK, np.abs(xi[:, k])) * tzeta[:, k, None]
                     + law[:, k]
                     + np.einsum("sij,sj->si", np.abs(Kb[:, k, :, 8:]), tm))
    talpha = tfb + tff[..., None]
    tprev = np.concatenate([np.zeros((S, 1, 2)), talpha[:, :-1]], axis=1)
    tw = 2 * u * (np.abs(x[..., 4:6]) + Ts * np.abs(prev)) + Ts * (tprev + u * np.abs(prev))

    def flat(v: np.ndarray) -> np.ndarray:
        return v.reshape(S * L, *v.shape[2:])

    return {k: flat(v) for k, v in {"z": z, "zeta": zeta, "alpha": alpha, "omega_ref": omega_ref,
                                    "tz": tz, "tzeta": tzeta, "talpha": talpha, "tw": tw}.items()}


def _delay_check(out: np.ndarray, exp: dict[str, np.ndarray]) -> float:
    """Assert every output within its derived tolerance; return the largest error / tolerance."""
    got = {"z": out[:, :8], "zeta": out[:, 8], "alpha": out[:, 9:11], "omega_ref": out[:, 11:13]}
    tol = {"z": exp["tz"], "zeta": exp["tzeta"], "alpha": exp["talpha"], "omega_ref": exp["tw"]}
    worst = 0.0
    for key in got:
        err = np.abs(got[key] - exp[key])
        t = tol[key]
        assert np.all(err <= t), (key, np.argwhere(err > t)[:5].tolist(), float(np.max(err - t)))
        worst = max(worst, float(np.max(err[t > 0] / t[t > 0], initial=0.0)))
    return worst


@pytest.fixture(scope="module")
def delay_build(tmp_path_factory: pytest.TempPathFactory, robust_delay: object):
    work = tmp_path_factory.mktemp("delayfw")
    for name in ("certified_step.c", "certified_step.h", export.ROBUST_DELAY_HEADER_NAME,
                 export.ROBUST_DELAY_GEOMETRY_NAME):
        (work / name).write_text((FW / name).read_text())
    data = _delay_vectors(work / "vectors.h")
    return work, data, _delay_expected(robust_delay, data)


def test_robust_delay_step_host(delay_build) -> None:
    work, data, exp = delay_build
    _delay_check(_host_out(work, DELAY_DEFS, len(data["x"])), exp)


def test_robust_delay_step_cortex_m3_and_cost(delay_build) -> None:
    # the delayed step on the Cortex-M3 (QEMU) against the Python DelayedController, and its
    # instruction count against cost.json ("robust_delay")
    work, data, exp = delay_build
    _delay_check(_m3_out_and_cost(work, DELAY_DEFS, len(data["x"]), "robust_delay"), exp)


def test_delayed_gains_need_their_own_geometry(tmp_path: Path) -> None:
    # certified_step.h refuses delayed gains with the certified design's geometry (d = 0.05 m
    # instead of the design's 0.2 m) and the delayed geometry with undelayed gains
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    for name in ("certified_step.c", "certified_step.h", export.ROBUST_DELAY_HEADER_NAME,
                 export.ROBUST_DELAY_GEOMETRY_NAME, export.CERT_HEADER_NAME, export.CERT_GEOMETRY_NAME):
        (tmp_path / name).write_text((FW / name).read_text())
    for defs, msg in (([DELAY_DEFS[0]], "delayed gains"), ([DELAY_DEFS[1]], "geometry header needs")):
        with pytest.raises(Exception, match=msg):
            cbuild._run(["gcc", *cbuild.HOST_CFLAGS, *defs, "-I", tmp_path, "-fsyntax-only",
                         tmp_path / "certified_step.c"])


def test_write_delay_header_refuses_what_it_cannot_export(
        robust_delay: object, certified: pendubot.CertifiedDesign, tmp_path: Path) -> None:
    import dataclasses

    import tstoolbox

    with pytest.raises(tstoolbox.InvalidInputError,
                       match=r"design must be a DelayDesign.*received CertifiedDesign"):
        export.write_delay_header(tmp_path, design=certified)
    two = dataclasses.replace(robust_delay, delay=0.02)  # type: ignore[type-var]
    with pytest.raises(tstoolbox.InvalidInputError, match=r"design\.delay must be one sample.*0\.02 s"):
        export.write_delay_header(tmp_path, design=two)
    with pytest.raises(tstoolbox.InvalidInputError, match="stem must be"):
        export.write_delay_header(tmp_path, design=robust_delay, stem="a/b")
