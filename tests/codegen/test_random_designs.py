"""Generated code for many random design structures, compiled on the host, against Python.

Exercises what fixed designs may miss: 1 to 3 premises, sectors far from zero, entries that are
zero or constant across vertices, coefficients of magnitude exactly 1, shared products with
opposite signs, rows without any term.
"""

from __future__ import annotations

from pathlib import Path

import cbuild
import numpy as np
import pytest
from cg_cases import Design, exact_law, make_case

from tstoolbox import Premise, TSModel, export_c_header, vertex_bits
from tstoolbox.codegen._ctext import float32_sectors

N_DESIGNS = 10


def _random_design(k: int, rng: np.random.Generator) -> Design:
    p = int(rng.integers(1, 4))
    m, n = int(rng.integers(1, 4)), int(rng.integers(1, 7))
    r = 2**p
    premises = []
    for j in range(p):
        lo = float(rng.choice([-1.0, 0.0, 100.0, rng.uniform(-5, 5)]))
        premises.append(Premise(f"q{j}", (lo, lo + float(rng.choice([2.0, 0.5, rng.uniform(0.1, 9)])))))
    K = rng.normal(size=(r, m, n)) * 10.0 ** rng.integers(-2, 4, size=(1, m, n))
    mask = rng.random((m, n))
    K[:, mask < 0.2] = 0.0  # zero entries
    const = (mask >= 0.2) & (mask < 0.45)
    K[:, const] = K[0, const]  # entries independent of z
    if n > 1:
        K[:, 0, 1] = np.where(vertex_bits(p)[:, 0] == 1, 1.0, -1.0)  # |coefficient| = 1
    if m > 1:
        K[:, 1, :] = -K[:, 0, :]  # shared products with opposite signs
    if m > 2:
        K[:, 2, :] = 0.0  # an input without any term
    model = TSModel(np.zeros((r, n, n)), np.zeros((r, n, m)), dt=0.01, premises=premises)
    return Design(f"rand{k}", model, K, f"rnd{k}")


def test_random_designs_on_host(tmp_path: Path) -> None:
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    rng = np.random.default_rng(424242)
    for k in range(N_DESIGNS):
        d = _random_design(k, rng)
        lo = np.array([q.lo for q in d.model.premises])
        hi = np.array([q.hi for q in d.model.premises])
        corners = np.where(vertex_bits(len(lo)) == 1, hi, lo)
        z = np.vstack([rng.uniform(lo, hi, (60, len(lo))), corners])
        x = rng.normal(size=(len(z), d.model.n_states))
        header = export_c_header(d.model, d.K, tmp_path / f"{d.name}.h", d.prefix)
        case = make_case(d, header, tmp_path, x, z)
        exe = cbuild.build_host(header, case.vectors, d.prefix, tmp_path / d.name)
        out = cbuild.parse_harness(cbuild._run([exe]), d.model.n_inputs)
        u, scale = exact_law(d, case.x, case.z)
        tiny = scale == 0  # rows that are identically zero must come out exactly zero
        assert np.all(out.fast[tiny] == 0) and np.all(out.reference[tiny] == 0), d.name
        s = np.where(tiny, 1.0, scale)
        # both forms implement the law on the header's float32 sectors and gains (every table
        # from the same float32 values): against that law, both to float rounding; pdc_control
        # expands about a float32 centre, so z - c carries no rounded constant
        u32 = _float32_law(d, case.x, case.z)
        for form, got in (("fast", out.fast), ("reference", out.reference)):
            err = np.abs(got - u32) / s
            assert err.max() <= 1e-6, f"{d.name} {form} vs the float32-sector law: {err.max():.3g}"
        # against the law on the exact bounds: for a sector far from zero (e.g. [100, 100.5])
        # their rounding, u |hi|, is amplified by |hi| / width relative to the weights
        amp = max(1.0, float(np.max(np.maximum(np.abs(lo), np.abs(hi)) / (0.5 * (hi - lo)))))
        for form, got in (("fast", out.fast), ("reference", out.reference)):
            err = np.abs(got - u) / s
            assert err.max() <= 1e-6 * amp, f"{d.name} {form}: {err.max():.3g} (amp {amp:.3g})"


def _float32_law(d: Design, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The PDC law in float64 on the float32 sectors and gains the header stores."""
    lo32, hi32 = float32_sectors([q.lo for q in d.model.premises], [q.hi for q in d.model.premises])
    prem = [Premise(q.name, (a, b)) for q, a, b in zip(d.model.premises, lo32, hi32, strict=True)]
    r, n, m = d.model.n_vertices, d.model.n_states, d.model.n_inputs
    h = TSModel(np.zeros((r, n, n)), np.zeros((r, n, m)), premises=prem).memberships(z, tol=1e-6)
    return np.einsum("nv,vkj,nj->nk", h, d.K.astype(np.float32).astype(float), x)
