"""The refusals of the symbolic front end listed in docs/modelling.md (issue 28): each raises
the class the table names, and its fix, applied, runs (the older ones:
tests/test_symbolic_linear_forms.py::test_every_fix_suggested_by_from_sympy_runs)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import tstoolbox as ts
from tstoolbox import InvalidInputError, Premise, QuasiLPV, sector_nonlinearity
from tstoolbox.symbolic import NotFactorizableError, UnboundedTermError

x1, x2, u, v = sp.symbols("x1 x2 u v")
BOX = {x1: (-1.0, 1.0), x2: (-1.0, 1.0)}
DOC = (Path(__file__).resolve().parents[1] / "docs" / "modelling.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("bad, error, match, fixed", [
    ([x2, -sp.sin(x1) + u**2], NotFactorizableError, r"not affine in the inputs",
     [x2, -sp.sin(x1) + v]),
    # a value at x = 0 that is not a constant (a constant is the model's offset, below)
    ([x2, x2**2 * u - x1 + sp.Symbol("e") + u], NotFactorizableError, r"is not a constant",
     [x2, x2**2 * u - x1 + v + u]),  # the exogenous term made an input
    ([x2, sp.cos(x1) - 1 + u], NotFactorizableError, r"no factor x_j",
     [x2, -2 * sp.sin(x1 / 2) ** 2 + u]),
    ([x2, -x1 - 2 * sp.sign(x2) + u], NotFactorizableError, r"divided difference .* unbounded",
     [x2, -x1 - 2 * sp.tanh(x2 / 0.05) + u]),
    ([x2, -sp.Piecewise((x1, x1 > 0), (2 * x1, x1 < -1)) + u], InvalidInputError,
     r"not defined everywhere", [x2, -sp.Piecewise((x1, x1 > 0), (2 * x1, True)) + u]),
    ([x2 / x1, -x1 + u], UnboundedTermError, r"1/x1 is not finite", None),
], ids=["u**2", "constant of an exogenous signal", "no factor", "sign jump", "piecewise undefined", "1/x1"])
def test_each_refusal_has_its_class_and_its_fix_runs(bad, error, match, fixed) -> None:
    e = sp.Symbol("e")
    exo = [e] if any(t.has(e) for t in bad) else None
    with pytest.raises(error, match=match) as exc:
        ts.from_sympy(bad, [x1, x2], [u], {**BOX, e: (-1.0, 1.0)} if exo else BOX, exogenous=exo)
    assert type(exc.value).__name__ in DOC  # the table names the class
    if fixed is None:  # shrink the box so that it excludes x1 = 0
        model = ts.from_sympy(bad, [x1, x2], [u], {x1: (0.5, 1.0), x2: (-1.0, 1.0)})
    else:
        inputs = [u, v] if fixed[1].has(u) and fixed[1].has(v) else [v] if fixed[1].has(v) else [u]
        model = ts.from_sympy(fixed, [x1, x2], inputs, BOX)
    assert model.symbolic.reconstruction_error <= 1e-9


def test_a_function_without_enclosure_or_numpy_goes_the_manual_path() -> None:
    with pytest.raises(InvalidInputError, match=r"floor.* has no interval enclosure .* "
                       r"Give the premise bounds yourself with a tstoolbox.Premise"):
        ts.from_sympy([x2, -x1 - sp.floor(x1) * x2 + u], [x1, x2], [u], BOX)
    with pytest.raises(InvalidInputError, match=r"cannot be evaluated with numpy .* their "
                       r"functions: erf\. .* tstoolbox.Premise\(name, bounds, func=\.\.\.\)"):
        ts.from_sympy([x2, -x1 - sp.erf(x1) * x2 + u], [x1, x2], [u], BOX)
    # the fix: the premise erf(x1) with bounds proven by hand (erf is increasing: erf(±1))
    import math
    e1 = math.erf(1.0)
    z = Premise("erf_x1", (-e1, e1), func=lambda x, e=None: np.vectorize(math.erf)(x[..., 0]))
    lpv = QuasiLPV(lambda q: np.array([[0.0, 1.0], [-1.0, -q[0]]]),
                   lambda q: np.array([[0.0], [1.0]]), [z])
    model = sector_nonlinearity(lpv)
    X = np.random.default_rng(0).uniform(-1, 1, (200, 2))
    A, _ = model.blend(model.premise_values(X))
    F = np.stack([X[:, 1], -X[:, 0] - np.vectorize(math.erf)(X[:, 0]) * X[:, 1]], axis=1)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", A, X), F, atol=1e-12)


def test_feedthrough_is_refused_and_outputs_of_the_state_work() -> None:
    with pytest.raises(InvalidInputError, match="no feedthrough"):
        ts.from_sympy([x2, -sp.sin(x1) + u], [x1, x2], [u], BOX, outputs=[x1 + u])
    m = ts.from_sympy([x2, -sp.sin(x1) + u], [x1, x2], [u], BOX, outputs=[x1])
    assert m.C is not None


def test_the_docs_table_lists_every_refusal_class() -> None:
    section = DOC.split("### 3. What is refused, and why", 1)[1].split("### 4.", 1)[0]
    rows = [ln for ln in section.splitlines() if ln.startswith("| ") and "---" not in ln][1:]
    assert len(rows) >= 17
    assert all(ln.count("|") >= 4 and ln.rstrip().endswith("|") for ln in rows)
    for name in ("NotFactorizableError", "UnboundedTermError"):
        assert re.search(rf"`{name}`", section)


def test_a_constant_term_is_the_offset_and_the_refusal_of_a_synthesis_has_its_fix() -> None:
    rhs = [x2, 1 - sp.cos(x1) * x2 - x1 + u]   # the origin is not an equilibrium
    model = ts.from_sympy(rhs, [x1, x2], [u], BOX)
    np.testing.assert_array_equal(model.offset, [0.0, 1.0])
    with pytest.raises(InvalidInputError, match="constant term") as exc:
        ts.pdc_synthesis(model, decay_rate=0.5)
    assert "operating_point=" in str(exc.value) and "constant term" in DOC
    op = ts.find_equilibrium(rhs, [x1, x2], [u], BOX, fixed={u: 0.0})   # x1 = 1, x2 = 0
    assert abs(op[x1] - 1.0) <= 1e-12 and abs(op[x2]) <= 1e-12
    shifted = ts.from_sympy(rhs, [x1, x2], [u], {x1: (0.0, 2.0), x2: (-1.0, 1.0)},
                            operating_point=op)
    assert shifted.offset is None and ts.pdc_synthesis(shifted, decay_rate=0.5).status == "feasible"
