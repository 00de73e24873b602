"""Gains you can implement (issue 29 item 1): the docs' examples designed with the defaults.

For each example of the docs designed without ``max_gain``, the largest vertex gain norm
``max_i ‖K_i‖₂`` of

* the old default, ``pdc_synthesis(..., objective="margin")`` (the margin phase alone),
* the new default, ``pdc_synthesis(...)`` (``objective="gain"``: the gain bound minimized,
  half the margin kept),
* the vertex LQR gains (``Q = I``, ``R = I``, continuous or discrete Riccati equation) as the
  reference for the size of an implementable gain,

and the new default's design run on the example's nonlinear plant with the input held
(zero-order hold) at the sample time the docs use, from initial states inside the validity
region: "converged" when no run leaves the validity region or the premise box and every final
state is below ``1e-3`` of the initial one.

``python benchmarks/gains.py`` prints the table of docs/design.md, "Gains you can implement"
(``--markdown`` prints it as Markdown); tests/test_gains_default.py checks it.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

import numpy as np

import tstoolbox as ts


@dataclass(frozen=True)
class Example:
    """One docs example: the model designed on, the options, the plant and the run."""

    name: str
    where: str
    model: Any
    options: dict[str, Any]
    plant: Any
    x0: np.ndarray
    Ts: float
    T: float


def _sinc_model() -> Any:
    # docs/index.md, "A taste": x1' = x2, x2' = sin(x1) + u on |x1| <= 1
    z = ts.Premise("sin_x1_over_x1", bounds=(np.sin(1.0), 1.0),
                   func=lambda x, e: np.sinc(x[..., 0] / np.pi))
    lpv = ts.QuasiLPV(A=lambda z: [[0, 1], [z[0], 0]], B=[[0], [1]], premises=[z])
    model = ts.sector_nonlinearity(lpv)
    return model.replace(validity=[(-1.0, 1.0), (-np.inf, np.inf)])


def _sinc_plant(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    return np.stack([x[:, 1], np.sin(x[:, 0]) + u[:, 0]], axis=1)


def _pendulum() -> Any:
    # docs/catalog.md, "Input delay" / the sampled controller: x2' = 10 sin x1 − 0.1 x2 + u
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, 10.0 * sp.sin(x1) - 0.1 * x2 + u], [x1, x2], [u],
                         {x1: (-1.2, 1.2), x2: (-4, 4)})


def _closed_loop_model() -> Any:
    # docs/closed-loop.md: the sinc pendulum with certificates on |x1| <= 0.8, discretized
    z = ts.Premise("sinc_x1", (np.sinc(1 / np.pi), 1.0),
                   func=lambda x, e: np.sinc(x[..., 0] / np.pi))
    A = [[[0.0, 1.0], [np.sinc(1 / np.pi), 0.0]], [[0.0, 1.0], [1.0, 0.0]]]
    model = ts.TSModel(A, [[[0.0], [1.0]]] * 2, premises=[z],
                       validity=[(-0.8, 0.8), (-3.0, 3.0)], state_names=["angle", "rate"])
    return ts.discretize(model, 0.05)


def examples() -> list[Example]:
    """The docs' examples designed with the default objective."""
    sinc = _sinc_model()
    pend = _pendulum()
    return [
        Example("sinc pendulum, HalfPlane(0.5) & Disk(0, 5)", "docs/index.md", sinc,
                {"region": ts.HalfPlane(0.5) & ts.Disk(0.0, 5.0)}, _sinc_plant,
                np.array([[0.8, 0.0], [-0.5, 0.5]]), 0.01, 12.0),
        Example("pendulum, decay_rate=1", "docs/catalog.md", pend, {"decay_rate": 1.0}, pend,
                np.array([[0.5, 0.0], [-0.5, 1.0], [1.0, -2.0]]), 0.02, 10.0),
        Example("discrete sinc pendulum (dt 0.05), decay_rate=1", "docs/closed-loop.md",
                _closed_loop_model(), {"decay_rate": 1.0}, _sinc_plant,
                np.array([[0.5, 0.0], [0.3, 0.5]]), 0.05, 10.0),
    ]


@dataclass(frozen=True)
class Row:
    """One line of the table."""

    example: Example
    old: float          # max ‖K_i‖ of objective="margin"
    new: float          # max ‖K_i‖ of the default
    lqr: float          # max ‖K_lqr,i‖ (Q = I, R = I)
    new_status: str
    old_status: str
    converged: bool
    final: float        # max |x(T)| / max |x0|
    old_converged: bool  # the old default's design in the same runs


#: RK4 steps of the plant per sample (the input held over each)
N_SUB = 2


def _held_run(ex: Example, design: Any) -> tuple[bool, float]:
    ctrl = ts.PDCController(ex.model, design)
    if ex.model.is_discrete:  # a discrete controller is sampled at its model's dt
        run = ts.simulate(ex.plant, ctrl, ex.x0, T=ex.T, n_sub=N_SUB)
    else:
        run = ts.simulate(ex.plant, ctrl, ex.x0, T=ex.T, dt=ex.Ts, n_sub=N_SUB)
    left = bool(np.any(run.left_box)) or bool(np.any(getattr(run, "left_validity", False)))
    final = float(np.abs(run.x[:, -1]).max() / np.abs(ex.x0).max())
    return (not left) and final < 1e-3, final


def row(ex: Example) -> Row:
    """Design ``ex`` with both objectives and run the new default with the input held."""
    old = ts.pdc_synthesis(ex.model, objective="margin", **ex.options)
    new = ts.pdc_synthesis(ex.model, **ex.options)
    lqr = new.lqr_gain_norms
    conv, final = _held_run(ex, new) if new.status == "feasible" else (False, float("nan"))
    old_conv = _held_run(ex, old)[0] if old.status == "feasible" else False
    return Row(ex, float(np.max(old.gain_norms)) if old.gain_norms is not None else np.nan,
               float(np.max(new.gain_norms)) if new.gain_norms is not None else np.nan,
               float(np.max(lqr)) if lqr is not None else np.nan, new.status, old.status,
               conv, final, old_conv)


def table(rows: list[Row]) -> str:
    """The Markdown table of docs/design.md."""
    out = ["| example | max ‖K‖, old default (`objective=\"margin\"`) | max ‖K‖, new default "
           "| max ‖K‖, vertex LQR (Q = I, R = I) | input held at | ZOH runs, new default "
           "| ZOH runs, old default |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        ok = "converge" if r.converged else "**do not converge**"
        out.append(f"| {r.example.name} ({r.example.where}) | {r.old:.3g} | {r.new:.3g} | "
                   f"{r.lqr:.3g} | {r.example.Ts:g} s | {ok} (max ‖x(T)‖∞/‖x0‖∞ "
                   f"{r.final:.0e}) | {'converge' if r.old_converged else 'do not converge'} |")
    return "\n".join(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--markdown", action="store_true", help="print the Markdown table")
    args = parser.parse_args()
    rows = [row(ex) for ex in examples()]
    if args.markdown:
        print(table(rows))
        return
    for r in rows:
        print(f"{r.example.name}: old {r.old:.4g} ({r.old_status}), new {r.new:.4g} "
              f"({r.new_status}), LQR {r.lqr:.4g}, held at {r.example.Ts:g} s: "
              f"{'converged' if r.converged else 'NOT converged'} (final {r.final:.1e}); old "
              f"default {'converged' if r.old_converged else 'NOT converged'}")


if __name__ == "__main__":
    main()
