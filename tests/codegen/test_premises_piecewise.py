"""C premise functions of piecewise premises (issue 28): the generated float32 branch tests
give the model's value at and near every branch boundary (gcc, strict warnings)."""

from __future__ import annotations

import sys
from pathlib import Path

import cbuild
import numpy as np
import pytest

import tstoolbox as ts

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: the shared models
from _piecewise_models import MODELS, points, u


@pytest.mark.parametrize("name", ["chua", "dead zone", "sign premise", "saturating spring"])
def test_c_premises_equal_python_at_and_near_every_boundary(name, tmp_path) -> None:
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler")
    rhs, states, box, boundaries = MODELS[name]
    model = ts.from_sympy(rhs, states, [u], box)
    K = -np.ones((model.n_vertices, 1, len(states)))
    header = ts.export_c_header(model, K, tmp_path / "pw.h", "pw")
    X = points(box, states, boundaries, seed=7)[2900:]  # a few random, all the boundary ones
    for c in boundaries:  # and the float32 neighbours of every boundary
        c32 = np.float32(c)
        for v in (np.nextafter(c32, np.float32(-np.inf)), c32, np.nextafter(c32, np.float32(np.inf))):
            P = np.tile(np.mean([box[s] for s in states], axis=1), (2, 1))
            P[0, 0] = v
            P[1, 1] = v if box[states[1]][0] <= v <= box[states[1]][1] else P[1, 1]
            X = np.vstack([X, P])
    X32 = X.astype(np.float32)
    n = len(states)
    rows = ",".join("{" + ", ".join(f"{float(a)!r}F" for a in r) + "}" for r in X32)
    src = tmp_path / "pw.c"
    src.write_text(
        "#include <stdio.h>\n"
        f"static const float v[{len(X32)}][{n}] = {{{rows}}};\n"
        "int main(void)\n{\n    int k, j;\n    float z[PW_NZ];\n"
        f"    for (k = 0; k < {len(X32)}; ++k) {{\n"
        "        pw_premises(v[k], z);\n"
        "        for (j = 0; j < PW_NZ; ++j) printf(\"%.9g \", (double)z[j]);\n"
        "        printf(\"\\n\");\n    }\n    return 0;\n}\n")
    exe = tmp_path / "pw"
    cbuild._run(["gcc", *cbuild.STRICT, *cbuild.EXTRA_WARNINGS, "-include", header, src,
                 "-lm", "-o", exe])
    zc = np.array([[float(w) for w in ln.split()] for ln in cbuild._run([exe]).splitlines()])
    z = model.premise_values(X32.astype(float))  # the model at the very same (float32) states
    width = np.array([q.hi - q.lo for q in model.premises])
    assert np.max(np.abs(zc - z) / width) <= 1e-6
