"""Fuzz: random designs → C header → compiled with gcc (``-fsanitize=undefined``) and run on
random states and premise values, against Python (issue 27, item 6).

Each generated header states its worst-case float rounding error (its "Accuracy" paragraph,
relative to ``Σ_i h_i(z) max_j |K_i[k][j]| · Σ_j |x_j|``); the test holds it to that, against the
PDC law in float64 on the header's own float32 tables (bounds rounded outward, gains rounded),
and the memberships to a few float32 units relative to themselves; ``premises_in_bounds`` must
agree exactly with the float32 bounds, also on points outside them. Skipped only when gcc is
missing (CI has it).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fuzz_support import FUZZ, ScaledModel, scaled_models, toolbox_call
from hypothesis import given
from hypothesis import strategies as st

import tstoolbox as ts
from tstoolbox.codegen._ctext import float32_sectors

GCC = shutil.which("gcc")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O1",
         "-fsanitize=undefined", "-fno-sanitize-recover=all"]
U32 = 2.0**-24

HARNESS = r"""
#include <stdint.h>
#include <stdio.h>
#include <string.h>
static unsigned long bits(float f) { uint32_t w; memcpy(&w, &f, sizeof w); return (unsigned long)w; }
int main(void)
{
    int k, i;
    float h[@P@_NR], u[@P@_NU], v[@P@_NU];
    for (k = 0; k < N_VECTORS; ++k) {
        printf("%d", @p@_premises_in_bounds(test_z[k]));
        @p@_memberships(test_z[k], h);
        @p@_control(test_x[k], test_z[k], u);
        @p@_control_reference(test_x[k], test_z[k], v);
        for (i = 0; i < @P@_NR; ++i) printf(" %08lx", bits(h[i]));
        for (i = 0; i < @P@_NU; ++i) printf(" %08lx", bits(u[i]));
        for (i = 0; i < @P@_NU; ++i) printf(" %08lx", bits(v[i]));
        printf("\n");
    }
    return 0;
}
"""


def _lit(v: np.float32) -> str:
    return np.format_float_scientific(v, unique=True, trim="-", exp_digits=2) + "f"


def _vectors(x: np.ndarray, z: np.ndarray) -> str:
    def rows(a: np.ndarray) -> str:
        return ",\n".join("{" + ", ".join(_lit(v) for v in row) + "}" for row in a)

    return (f"#define N_VECTORS {len(x)}\n"
            f"static const float test_x[{len(x)}][{x.shape[1]}] = {{\n{rows(x)}\n}};\n"
            f"static const float test_z[{len(z)}][{z.shape[1]}] = {{\n{rows(z)}\n}};\n")


def _stated_bounds(header: str, prefix: str) -> tuple[float, float, bool]:
    """(reference bound, monomial bound, monomial form used) from the header's comment."""
    text = " ".join(ln.strip().lstrip("*").strip() for ln in header.splitlines())
    m = re.search(rf"vertex form {prefix}_control_reference <= ([0-9.e+-]+); monomial form "
                  r"<= ([0-9.e+-]+|inf)", text)
    assert m is not None, "the header does not state its rounding error"
    return float(m.group(1)), float(m.group(2)), "The monomial form is used" in text


def _run(header: str, prefix: str, x32: np.ndarray, z32: np.ndarray, work: Path,
         r: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    (work / "law.h").write_text(header, encoding="ascii")
    (work / "vectors.h").write_text(_vectors(x32, z32), encoding="ascii")
    src = HARNESS.replace("@P@", prefix.upper()).replace("@p@", prefix)
    (work / "main.c").write_text(src, encoding="ascii")
    exe = work / "main"
    cmd = [GCC, *FLAGS, "-include", str(work / "law.h"), "-include", str(work / "vectors.h"),
           str(work / "main.c"), "-o", str(exe)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"gcc failed:\n{done.stderr[:3000]}"
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and not out.stderr, f"run failed:\n{out.stderr[:3000]}"
    rows = [ln.split() for ln in out.stdout.strip().splitlines()]
    inb = np.array([int(w[0]) for w in rows])
    words = np.array([[int(v, 16) for v in w[1:]] for w in rows], dtype=np.uint32)
    f = words.view(np.float32).astype(float)
    return inb, f[:, :r], f[:, r:r + m], f[:, r + m:]


def _points(model: ts.TSModel, case: ScaledModel, rng: np.random.Generator,
            n_in: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """float32 states of the model's own scale and premise values: inside the box, at its
    corners and faces, and outside it."""
    p = model.n_premises
    lo = np.array([q.lo for q in model.premises])
    hi = np.array([q.hi for q in model.premises])
    corners = np.where(ts.vertex_bits(p) == 1, hi, lo)
    inside = rng.uniform(lo, hi, size=(n_in, p))
    outside = inside.copy()
    j = rng.integers(0, p, size=8)
    w = hi - lo
    outside[np.arange(8), j] = np.where(rng.random(8) < 0.5, lo[j] - 0.1 * w[j],
                                        hi[j] + 0.1 * w[j])
    z = np.vstack([inside, corners, outside[:8]])
    x = rng.normal(size=(len(z), model.n_states)) * case.tx
    return x.astype(np.float32), z.astype(np.float32)


@pytest.mark.skipif(GCC is None, reason="no host C compiler: gcc not found on PATH")
@FUZZ(max_examples=10)
@given(scaled_models(max_states=4, max_inputs=2, max_premises=3, decades=3.0),
       st.integers(0, 2**32 - 1), st.sampled_from(["pdc", "law", "ctl_x"]),
       st.sampled_from([0, 0, 0, 10, -10, 30, -30, 37, -37]))
def test_generated_c_equals_python(tmp_path_factory: Any, case: ScaledModel, seed: int,
                                   prefix: str, premise_decade: int) -> None:
    model = case.scaled
    design = toolbox_call(ts.pdc_synthesis, model)
    # premise values in other units (the design depends on the vertices only): sectors near
    # the ends of the float32 range
    z_scale = 10.0**premise_decade
    model = ts.TSModel(model.A, model.B, dt=model.dt, premises=[
        ts.Premise(q.name, (q.lo * z_scale, q.hi * z_scale)) for q in model.premises])
    if isinstance(design, ts.TSToolboxError) or design.K is None:
        return
    header = toolbox_call(ts.render_c_header, model, design, prefix)
    if isinstance(header, ts.TSToolboxError):  # refused with its reason (e.g. a float32 limit)
        return
    rng = np.random.default_rng(seed)
    x32, z32 = _points(model, case, rng)
    r, m = model.n_vertices, model.n_inputs
    inb, h_c, u_fast, u_ref = _run(header, prefix, x32, z32, tmp_path_factory.mktemp("c"), r, m)

    lo32, hi32 = float32_sectors([q.lo for q in model.premises], [q.hi for q in model.premises])
    z, x = z32.astype(float), x32.astype(float)
    want_in = np.all((z >= lo32) & (z <= hi32), axis=1).astype(int)
    np.testing.assert_array_equal(inb, want_in)
    ok = want_in == 1
    sect = [ts.Premise(q.name, (a, b)) for q, a, b in zip(model.premises, lo32, hi32,
                                                          strict=True)]
    n = model.n_states
    h = ts.TSModel(np.zeros((r, n, n)), np.zeros((r, n, m)), premises=sect).memberships(
        z[ok], tol=1e-6)
    p = model.n_premises
    assert np.all(np.abs(h_c[ok] - h) <= 8 * (p + 1) * U32 * h + 1e-37), "memberships"
    K32 = design.K.astype(np.float32).astype(float)
    u = np.einsum("nv,vkj,nj->nk", h, K32, x[ok])
    scale = np.einsum("nv,vk->nk", h, np.abs(K32).max(axis=2)) * np.abs(x[ok]).sum(axis=1)[:, None]
    e_ref, e_fast, fast_used = _stated_bounds(header, prefix)
    e_law = e_fast if fast_used else e_ref
    for form, got, bound in (("control", u_fast, e_law), ("control_reference", u_ref, e_ref)):
        err = np.abs(got[ok] - u)
        assert np.all(err <= bound * scale + 1e-37), (
            f"{prefix}_{form}: error {np.max(err / np.maximum(scale, 1e-300)):.3g} relative "
            f"above the header's stated bound {bound:.3g}")


SYM_HARNESS = r"""
#include <stdint.h>
#include <stdio.h>
#include <string.h>
static unsigned long bits(float f) { uint32_t w; memcpy(&w, &f, sizeof w); return (unsigned long)w; }
int main(void)
{
    int k, i;
    float z[@P@_NZ], u[@P@_NU], v[@P@_NU];
    for (k = 0; k < N_VECTORS; ++k) {
        @p@_premises(test_x[k], z);
        @p@_control_state(test_x[k], u);
        @p@_control(test_x[k], z, v);
        for (i = 0; i < @P@_NZ; ++i) printf(" %08lx", bits(z[i]));
        for (i = 0; i < @P@_NU; ++i) printf(" %08lx", bits(u[i]));
        for (i = 0; i < @P@_NU; ++i) printf(" %08lx", bits(v[i]));
        printf("\n");
    }
    return 0;
}
"""


def _terms() -> Any:
    import sympy as sp

    x1, x2 = sp.symbols("x1 x2")
    a = st.sampled_from([0.5, 1.0, 2.0, 3.0])
    return st.one_of(
        a.map(lambda c: -sp.sin(c * x1)), a.map(lambda c: sp.cos(c * x2) * x1),
        a.map(lambda c: sp.tanh(c * x1)), a.map(lambda c: sp.atan(c * x2)),
        a.map(lambda c: sp.exp(c * x1) * x2), st.just(x1**2 * x2), st.just(x1 * x2),
        st.just(sp.sin(x2 + x1 / 2)), st.just(-x2), st.just(sp.exp(x1) - 1))


@pytest.mark.skipif(GCC is None, reason="no host C compiler: gcc not found on PATH")
@FUZZ(max_examples=5)
@given(st.lists(_terms(), min_size=1, max_size=2), st.floats(0.3, 2.0), st.floats(0.3, 2.0),
       st.integers(0, 2**32 - 1))
def test_generated_premise_functions_equal_python(tmp_path_factory: Any, terms: Any, b1: float,
                                                  b2: float, seed: int) -> None:
    """from_sympy models: the C premise functions against Python, and the state-feedback chain
    ``control_state(x)`` against ``control(x, premises(x))`` bit for bit."""
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    model = toolbox_call(ts.from_sympy, [x2, sum(terms) + (1 + x1**2 / 4) * u], [x1, x2], [u],
                         {x1: (-b1, b1), x2: (-b2, b2)}, n_checks=200)
    if isinstance(model, ts.TSToolboxError):
        return
    design = toolbox_call(ts.pdc_synthesis, model)
    if isinstance(design, ts.TSToolboxError) or design.K is None:
        return
    header = toolbox_call(ts.render_c_header, model, design, "sy")
    if isinstance(header, ts.TSToolboxError):
        return
    rng = np.random.default_rng(seed)
    x32 = rng.uniform([-b1, -b2], [b1, b2], size=(40, 2)).astype(np.float32)
    work = tmp_path_factory.mktemp("sym")
    (work / "law.h").write_text(header, encoding="ascii")
    (work / "vectors.h").write_text(_vectors(x32, np.zeros((40, 1), np.float32)),
                                    encoding="ascii")
    (work / "main.c").write_text(SYM_HARNESS.replace("@P@", "SY").replace("@p@", "sy"),
                                 encoding="ascii")
    exe = work / "main"
    cmd = [GCC, *FLAGS, "-include", str(work / "law.h"), "-include", str(work / "vectors.h"),
           str(work / "main.c"), "-o", str(exe), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"gcc failed:\n{done.stderr[:3000]}"
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and not out.stderr, f"run failed:\n{out.stderr[:3000]}"
    words = np.array([[int(v, 16) for v in ln.split()] for ln in out.stdout.strip().splitlines()],
                     dtype=np.uint32)
    p, m = model.n_premises, model.n_inputs
    f = words.view(np.float32)
    z_c, u_state, u_law = f[:, :p].astype(float), f[:, p:p + m], f[:, p + m:]
    z = model.premise_values(x32.astype(float))
    width = np.array([q.hi - q.lo for q in model.premises])
    err = np.abs(z_c - z) / (np.abs(z) + width)
    assert err.max() <= 1e-5, f"premise functions: {err.max():.3g} ({model.premises})"
    np.testing.assert_array_equal(u_state.view(np.uint32), u_law.view(np.uint32))
