"""Units for theorem authors (issue 21 item 5): a theorem declares the *roles* of its data and
decision variables and writes no scale law; the engine derives every law — the variables' from
their roles, the slack matrices of a relaxation from the blocks that create them (the region
LMI: ``region_law``; the bounded real lemma: ``bounded_real_law``).

A toy theorem defined here (an H∞-type synthesis with a decay region, Liu–Zhang slack over both
kinds of block, input- and time-scalable) is checked two ways:

* the derived laws are the right ones: every LMI of the program built on scaled data is the
  congruent image ``F = c^p · diag(l) · F̃ · diag(r)`` of the one built on the original data at
  the decision values mapped by the declared and derived laws (the slack included), for a
  state, input and time scaling at once;
* the verdict (feasible at a large γ, infeasible below ‖Dzw‖) is the same for the model in
  other units: states, inputs and time each by 1e±6.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.blocks.combine import add_relaxed, combos_for
from tstoolbox.lmi.blocks.conditions import add_combination_lmis
from tstoolbox.lmi.blocks.lemmas import bounded_real_lmi
from tstoolbox.lmi.engine.options import SolveOptions
from tstoolbox.lmi.engine.pipeline import solve_problem
from tstoolbox.lmi.engine.problem import Problem, StateData
from tstoolbox.lmi.engine.program import LMIProgram, law_power, side_diagonal
from tstoolbox.lmi.engine.scaling import StateScaling

A = 0.5 * np.array([[[0.0, 1.0], [1.0, -0.3]], [[0.0, 1.0], [4.0, 0.2]]])
B = np.array([[[0.0], [1.0]], [[0.0], [0.7]]])
BW = np.array([[[0.0], [1.0]], [[0.0], [0.8]]])
CZ = np.array([[[1.0, 0.0]], [[1.0, 0.5]]])
DZU = np.array([[[0.1]], [[0.2]]])
DZW = np.array([[[0.5]], [[0.5]]])
ALPHA = 0.1


class ToyHinf(Problem):
    """A toy theorem: ‖z‖₂ < γ‖w‖₂ and decay α under PDC, Liu–Zhang, no law written."""

    name = "toy_hinf"
    input_scalable = True
    time_scalable = True

    def __init__(self, model: ts.TSModel, Bw: Any, Cz: Any, Dzu: Any, Dzw: Any, gamma: float,
                 alpha: float) -> None:
        # the roles of the data (tstoolbox.lmi.engine.problem): the only units it declares
        self._data = StateData(model, Bw=(Bw, "Bw"), Cz=(Cz, "C"), Dzu=(Dzu, "Du"),
                               Dzw=(Dzw, None))
        self.gamma, self.region = gamma, ts.HalfPlane(alpha)
        self.combos, self.conditions = combos_for(ts.lmi.LiuZhang(), model.n_vertices,
                                                  [model.B, np.asarray(Dzu)])

    def data(self) -> StateData:
        return self._data

    def build(self, prog: LMIProgram, d: StateData) -> None:
        n, m, r = d.n, d.m, d.r
        X = prog.symmetric("X", n, role="state")
        tau = prog.symmetric("tau", 1, role="scalar", time=1)
        Ms = [prog.full(f"M{j}", m, n, role="input_state") for j in range(r)]
        prog.add("X > 0", -X, "strict")
        prog.add("tau > 0", -tau, "strict")
        prog.add("X <= I", X - np.eye(n), "normalization")

        def ups(i: int, j: int) -> Any:
            return bounded_real_lmi(d.A[i] @ X + d.B[i] @ Ms[j], d["Bw"][i],
                                    d["Cz"][i] @ X + d["Dzu"][i] @ Ms[j], d["Dzw"][i], X,
                                    self.gamma, False, tau=tau)

        add_relaxed(prog, "toy", self.combos, ups, "bounded real lemma")
        add_combination_lmis(prog, self.region, X, self.combos, d.A, d.B, Ms=Ms,
                             region_scale=d.region_scale)


def _toy(A_: np.ndarray, B_: np.ndarray, Bw: np.ndarray, Cz: np.ndarray, Dzu: np.ndarray,
         gamma: float, alpha: float = ALPHA) -> ToyHinf:
    return ToyHinf(ts.TSModel.from_vertices(A_, B_), Bw, Cz, Dzu, DZW, gamma, alpha)


def test_the_engine_derives_the_laws_of_variables_and_slack() -> None:
    toy = _toy(A, B, BW, CZ, DZU, 5.0)
    prog = LMIProgram()
    toy.build(prog, toy.data())
    laws = {v.name: v.scale for v in prog.variables}
    assert laws["X"] == ("T", "T") and laws["tau"] == (None, None, 1)
    assert laws["M0"] == laws["M1"] == ("S", "T")
    slack = {law for name, law in laws.items() if "[" in name}
    # the region LMI's slack (T, T, c⁻¹) and the bounded real lemma's, block by block
    assert slack == {("T", "T", -1), ((("T", -1), 1, 1), ("T", (1, 1), (1, 1)))}

    # every LMI maps by congruence between the original and a scaled build (slack included)
    t, s, c = np.array([1e3, 1e-2]), np.array([1e2]), 1e-3
    sc = StateScaling(t, s, c)
    prog_s = LMIProgram()
    toy.build(prog_s, sc.apply(toy.data()))
    rng = np.random.default_rng(0)
    y = rng.standard_normal(prog.n_vars)
    values = {v.name: v.value(y) for v in prog.variables}
    fwd = sc.forward(values, prog_s)
    y_s = np.zeros(prog_s.n_vars)
    for v in prog_s.variables:
        val = fwd[v.name]
        y_s[v.offset:v.offset + v.size] = (val.ravel() if v.kind == "full"
                                           else val[np.tril_indices(v.shape[0])])
    assert len(prog.lmis) == len(prog_s.lmis) > 10
    n_slack = 0
    for F, Fs in zip(prog.lmis, prog_s.lmis, strict=True):
        slack_vars = [v for v in Fs.expr.terms if "[" in v.name]
        if not slack_vars:
            continue
        n_slack += 1
        law, size = slack_vars[0].scale, slack_vars[0].shape[0]
        k = Fs.expr.shape[0] // size  # Liu–Zhang's [X_ij] ≺ 0: the law blockwise, I_k ⊗ ·
        dl = np.tile(side_diagonal(law[0], t, size, s, c), k)
        dr = np.tile(side_diagonal(law[1], t, size, s, c), k)
        want = c ** law_power(law) * dl[:, None] * Fs.expr.value(y_s) * dr[None, :]
        got = F.expr.value(y)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(got).max()), F.name
    assert n_slack >= 4


def _variants() -> list[tuple[str, ToyHinf, ToyHinf]]:
    out = []
    for f in (1e-6, 1e6):
        D = np.array([f, 1.0 / f])  # states x' = D x
        Ad, Bd, Bwd, Czd = (D[:, None] * A / D[None, :], D[:, None] * B, D[:, None] * BW,
                            CZ / D[None, :])
        out.append((f"states×{f:g}", _toy(Ad, Bd, Bwd, Czd, DZU, 5.0),
                    _toy(Ad, Bd, Bwd, Czd, DZU, 0.4)))
        out.append((f"inputs×{f:g}", _toy(A, B * f, BW, CZ, DZU * f, 5.0),
                    _toy(A, B * f, BW, CZ, DZU * f, 0.4)))
        out.append((f"time×{f:g}", _toy(A * f, B * f, BW * f, CZ, DZU, 5.0, ALPHA * f),
                    _toy(A * f, B * f, BW * f, CZ, DZU, 0.4, ALPHA * f)))
    return out


@pytest.mark.parametrize("label,feasible,infeasible", _variants(), ids=lambda v: v
                         if isinstance(v, str) else "")
def test_a_toy_theorem_with_declared_roles_keeps_its_verdict_in_other_units(
        label: str, feasible: ToyHinf, infeasible: ToyHinf) -> None:
    base = solve_problem(_toy(A, B, BW, CZ, DZU, 5.0), SolveOptions()).certificate
    assert base.status == "feasible", base
    sol = solve_problem(feasible, SolveOptions()).certificate
    assert sol.status == "feasible", (label, sol)
    # γ = 0.4 < ‖Dzw‖ = 0.5: no X, M, τ can satisfy the lemma (the (w, z) block alone)
    bad = solve_problem(infeasible, SolveOptions()).certificate
    assert bad.status == "infeasible", (label, bad)
