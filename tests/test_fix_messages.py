"""Issue 27 item 3: every TSToolboxError that suggests a fix is tested by applying the fix.

``SITES`` walks the source (ast): every ``raise`` whose message suggests a call or an argument
("use …(", "pass x=", "give …", "build it with …(", …) belongs to a function
``path::qualname``. Each such function has a case in ``FIXES`` — the call that triggers the
message, a piece of the advice it must contain, and the suggested call applied literally, which
must then run — or an entry in ``EXEMPT`` saying why no case can be written. A new
fix-suggesting message without a case fails ``test_every_fix_suggesting_message_has_a_case``.
"""

from __future__ import annotations

import ast
import dataclasses
import re
import warnings
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import TSToolboxError
from tstoolbox.lmi.blocks.relaxations import TanakaIkedaWang

ROOT = Path(__file__).resolve().parents[1]
_ADVICE = re.compile(
    r"\b(use|pass|try|call|build|give|choose|rebuild|discretize|set|add|remove|drop|bound|"
    r"state|widen|shrink|instead|e\.g\.)\b.{0,80}?(\w+=|\w+\()", re.I)

A2 = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
B1 = [[0.0], [1.0]]
AD = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
BD = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
K2 = np.array([[[-3.0, -3.0]], [[-4.0, -3.0]]])


def _sim(*args: Any, **kw: Any) -> Any:
    """simulate on a coarse record (the cases test the advice, not the integration)."""
    return ts.simulate(*args, **{"output_dt": 0.05, **kw})


def _x1(x: np.ndarray, e: Any = None) -> np.ndarray:
    return x[..., 0]


def _h_callable(x: np.ndarray) -> np.ndarray:
    s = 1.0 / (1.0 + np.exp(-x[..., 0]))
    return np.stack([s, 1.0 - s], axis=-1)


def _h_sympy() -> Any:
    import sympy as sp

    x1, x2 = sp.symbols("x1 x2")
    s = 1 / (1 + sp.exp(-x1))
    return ts.Memberships(exprs=[s, 1 - s], states=[x1, x2])


def _h_model(h: Any) -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, [[[0.0], [1.0]], [[0.0], [2.0]]], memberships=h,
                                    validity=[(-2.0, 2.0), (-2.0, 2.0)])


def fix_suggesting_sites() -> dict[str, list[str]]:
    """``path::qualname`` → the fix-suggesting messages raised in that function."""
    out: dict[str, list[str]] = {}

    def visit(node: ast.AST, qual: list[str], rel: str) -> None:
        for ch in ast.iter_child_nodes(node):
            if isinstance(ch, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                visit(ch, [*qual, ch.name], rel)
                continue
            if isinstance(ch, ast.Raise) and ch.exc is not None:
                msg = "".join(
                    x.value if isinstance(x, ast.Constant) else "{}"
                    for x in ast.walk(ch.exc)
                    if (isinstance(x, ast.Constant) and isinstance(x.value, str))
                    or isinstance(x, ast.FormattedValue))
                if _ADVICE.search(msg):
                    out.setdefault(f"{rel}::{'.'.join(qual)}", []).append(msg)
            visit(ch, qual, rel)

    for path in sorted((ROOT / "tstoolbox").rglob("*.py")):
        visit(ast.parse(path.read_text(encoding="utf-8")), [], path.relative_to(ROOT).as_posix())
    return out


# --------------------------------------------------------------------------- models
def _cont() -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, B1)


def _distinct_b() -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, [[[0.0], [1.0]], [[0.0], [0.8]]])


def _disc() -> ts.TSModel:
    return ts.TSModel.from_vertices(AD, BD, dt=0.1, premises=[ts.Premise("z", (-1.0, 1.0), func=_x1)],
                                    validity=[(-1.0, 1.0), (-2.0, 2.0)])


def _premised(validity: Any = ((-1.0, 1.0), (-2.0, 2.0))) -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, B1, premises=[ts.Premise("x1", (-1.0, 1.0), func=_x1)],
                                    validity=validity)


def _quasi() -> ts.QuasiLPV:
    z = ts.Premise("x1", (-1.0, 1.0), func=_x1)
    return ts.QuasiLPV(lambda z: np.array([[0.0, 1.0], [1.0 + z[0], 0.0]]),
                       lambda z: np.array([[0.0], [1.0]]), [z])


def _sym(**kw: Any) -> Any:
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, sp.sin(x1) + u], [x1, x2], [u], {x1: (-1.0, 1.0), x2: (-2.0, 2.0)},
                         **kw)


def _loaded(design: Any) -> Any:
    """The design as after loading a file that could not store its model."""
    return dataclasses.replace(design, model=None)


def _of_estimated() -> Any:
    return ts.output_feedback_synthesis(_sym(), [[1.0, 0.0]], premises="estimated",
                                        controller={"decay_rate": 0.2},
                                        observer={"decay_rate": 0.5})


def _no_dt_certificate() -> Any:
    cert = ts.pdc_synthesis(_premised(), max_gain=20.0).certificate
    extra = {k: v for k, v in cert.extra.items() if k != "dt"}
    return dataclasses.replace(cert, extra=MappingProxyType(extra))


def _f3(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """A 3-state plant: the TS model's two states and a stable third one."""
    return np.stack([x[:, 1], x[:, 0] + u[:, 0], -x[:, 2]], axis=1)


def _offset_model(at_equilibrium: bool = False, operating_point: Any = None) -> Any:
    """A pendulum with a constant torque: from_sympy keeps it as model.offset, or builds the
    model around an equilibrium (x1 = 0.5) with operating_point=."""
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    rhs = [x2, -9.81 * sp.sin(x1) - 0.1 * x2 + u + 1.0]
    box = {x1: (-1.0, 2.0), x2: (-2.0, 2.0)}
    if at_equilibrium:
        operating_point = ts.find_equilibrium(rhs, [x1, x2], [u], box, fixed={x1: 0.5})
    return ts.from_sympy(rhs, [x1, x2], [u], box, operating_point=operating_point), rhs


def _equilibrium_of(shift: float, v_box: tuple[float, float]) -> Any:
    """The equilibrium v = shift of v' = shift - v, searched in the box v_box."""
    import sympy as sp

    v = sp.Symbol("v")
    return ts.find_equilibrium([shift - v], [v], [], {v: v_box})


#: an x0 ellipsoid, asymmetric beyond rounding (relative 1e-6) at the scale 1e-8 where np.allclose's
#: absolute tolerance passed it
_X0_ROUNDED = 1e-8 * np.array([[1.0, 1e-6], [0.0, 1.0]])


@dataclasses.dataclass
class Fix:
    trigger: Callable[[], Any]
    advice: str  # a piece of the message: the advice as written
    fix: Callable[[], Any]  # the advice applied literally: must run


def _ctl_of(of: Any, m: ts.TSModel) -> Any:
    return ts.ObserverController(of, m, premise_fn=lambda y: y[..., :1])


FIXES: dict[str, Fix] = {
    "tstoolbox/closed_loop/_wiring.py::observer_model_checks": Fix(
        lambda: _sim(_f3, _ctl_of(_of(), _premised()), [[0.1, 0.0, 0.1]], 0.5),
        "give measurement=",
        lambda: _sim(_f3, _ctl_of(_of(), _premised()), [[0.1, 0.0, 0.1]], 0.5,
                            measurement=[[1.0, 0.0, 0.0]])),
    "tstoolbox/closed_loop/controller.py::PDCController.__post_init__": Fix(
        lambda: ts.PDCController(_cont(), K2),
        "pass premises=[...] to TSModel.from_vertices()",
        lambda: ts.PDCController(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("x1", (-1.0, 1.0), func=_x1)]), K2)),
    "tstoolbox/closed_loop/controller.py::PDCController._premises": Fix(
        lambda: ts.PDCController(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("x1", (-1.0, 1.0))]), K2)([0.1, 0.0]),
        "give Premise(..., func=lambda x, e: ...)",
        lambda: ts.PDCController(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])]),
            K2)([0.1, 0.0])),
    "tstoolbox/closed_loop/plotting.py::plot_memberships": Fix(
        lambda: ts.plot_memberships(_cont()),
        "pass premises=[...]",
        lambda: ts.plot_memberships(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("x1", (-1.0, 1.0), func=_x1)]))),
    "tstoolbox/closed_loop/simulate.py::_require_premise_funcs": Fix(
        lambda: _sim(ts.TSModel.from_vertices(A2, B1, premises=[ts.Premise(
            "x1", (-1.0, 1.0))]), lambda t, x: -3 * x[:, :1] - 3 * x[:, 1:], [[0.1, 0.0]], 0.5),
        "give Premise(..., func=lambda x, e: ...)",
        lambda: _sim(ts.TSModel.from_vertices(A2, B1, premises=[ts.Premise(
            "x1", (-1.0, 1.0), func=lambda x, e: x[..., 0])]),
            lambda t, x: -3 * x[:, :1] - 3 * x[:, 1:], [[0.1, 0.0]], 0.5)),
    "tstoolbox/closed_loop/simulate.py::_design_alone": Fix(
        lambda: _sim(_loaded(_pdc()), [[0.1, 0.0]], 0.5),
        "simulate(model, PDCController(model, design), x0, T)",
        lambda: _sim(_premised(), ts.PDCController(_premised(), _loaded(_pdc())),
                            [[0.1, 0.0]], 0.5)),
    "tstoolbox/closed_loop/simulate.py::_controller_law": Fix(
        lambda: _sim(_f3, ts.PDCController(_premised(), K2), [[0.1, 0.0, 0.1]], 0.5),
        "give the PDCController state_index/n_measured",
        lambda: _sim(_f3, ts.PDCController(_premised(), K2, state_index=[0, 1],
                                                  n_measured=3), [[0.1, 0.0, 0.1]], 0.5)),
    "tstoolbox/closed_loop/simulate.py::_Loop.flag": Fix(
        lambda: _sim(_premised(), ts.PDCController(_premised(), np.zeros((2, 1, 2))),
                            [[0.9, 1.0]], 2.0, on_exit="raise"),
        "Pass on_exit='stop' or 'continue'",
        lambda: _sim(_premised(), ts.PDCController(_premised(), np.zeros((2, 1, 2))),
                            [[0.9, 1.0]], 2.0, on_exit="stop")),
    "tstoolbox/codegen/c_header.py::_check_inputs": Fix(
        lambda: ts.render_c_header(_quasi(), K2),
        "Build one with sector_nonlinearity(quasi_lpv)",
        lambda: ts.render_c_header(ts.sector_nonlinearity(_quasi()), K2)),
    "tstoolbox/codegen/c_header.py::_design_alone": Fix(
        lambda: ts.export_c_header(_loaded(_pdc()), "pdc.h"),
        "export_c_header(model, design, path)",
        lambda: ts.export_c_header(_premised(), _loaded(_pdc()), "pdc.h")),
    "tstoolbox/codegen/nonpdc.py::_check": Fix(
        lambda: ts.render_c_header(ts.TSModel.from_vertices(AD, BD, dt=0.1), _nq()),
        "pass premises=[Premise(...), ...] to TSModel.from_vertices()",
        lambda: ts.render_c_header(ts.TSModel.from_vertices(
            AD, BD, dt=0.1, premises=[ts.Premise("z", (-1.0, 1.0))]), _nq())),
    "tstoolbox/closed_loop/observer_controller.py::ObserverController.__post_init__": Fix(
        lambda: ts.ObserverController(_loaded(_of()), premise_fn=lambda y: y[..., :1]),
        "ObserverController(design, model, ...)",
        lambda: ts.ObserverController(_loaded(_of()), _premised(),
                                      premise_fn=lambda y: y[..., :1])),
    "tstoolbox/lmi/blocks/bounds.py::check_x0": Fix(
        lambda: ts.pdc_synthesis(_disc(), x0=_X0_ROUNDED, input_bound=5.0),
        "give x0=0.5 * (x0 + x0.T)",
        lambda: ts.pdc_synthesis(_disc(), x0=0.5 * (_X0_ROUNDED + _X0_ROUNDED.T), input_bound=5.0)),
    "tstoolbox/lmi/blocks/combine.py::measured_output_stack": Fix(
        lambda: ts.observer_synthesis(_cont()),
        "pass C=...",
        lambda: ts.observer_synthesis(_cont(), C=[[1.0, 0.0]])),
    "tstoolbox/lmi/blocks/premises.py::require_measured_premises": Fix(
        lambda: ts.observer_synthesis(_sym(), [[0.0, 1.0]], decay_rate=0.5),
        'observer_synthesis(model, C, premises="estimated")',
        lambda: ts.observer_synthesis(_sym(), [[0.0, 1.0]], premises="estimated",
                                      decay_rate=0.5)),
    "tstoolbox/lmi/blocks/relaxations.py::TanakaIkedaWang.structure": Fix(
        lambda: ts.pdc_synthesis(_distinct_b(), relaxation=TanakaIkedaWang(
            fire_together=[(0, 1)], s=1)),
        "give s >= 2 or fire_together=[]",
        lambda: ts.pdc_synthesis(_distinct_b(), relaxation=TanakaIkedaWang(
            fire_together=[(0, 1)], s=2))),
    "tstoolbox/lmi/engine/inputs.py::check_gains": Fix(
        lambda: ts.verify_pdc(_cont(), np.array([[-3.0, -3.0]])),
        "use np.broadcast_to(K, (2, 1, 2))",
        lambda: ts.verify_pdc(_cont(), np.broadcast_to(np.array([[-3.0, -3.0]]), (2, 1, 2)))),
    "tstoolbox/lmi/problems/decay.py::min_disk_radius": Fix(
        lambda: ts.min_disk_radius(_cont(), K2),
        "use max_decay_rate(model, ...)",
        lambda: ts.max_decay_rate(_cont(), K2)),
    "tstoolbox/lmi/problems/domain.py::_design_parts": Fix(
        lambda: ts.domain_of_attraction(_of_estimated()),
        "output_feedback_synthesis(model, C)",
        lambda: ts.domain_of_attraction(ts.output_feedback_synthesis(_sym(), [[1.0, 0.0]]))),
    "tstoolbox/lmi/problems/domain.py::_check_decreasing": Fix(
        lambda: ts.domain_of_attraction(_no_dt_certificate(), [(-1.0, 1.0), (-2.0, 2.0)]),
        "pass model=.",
        lambda: ts.domain_of_attraction(_no_dt_certificate(), [(-1.0, 1.0), (-2.0, 2.0)],
                                        model=_premised())),
    "tstoolbox/lmi/problems/domain.py::_joint_domain": Fix(
        lambda: ts.domain_of_attraction(_of(_premised(validity=None))),
        "pass box=[(lo, hi), ...]",
        lambda: ts.domain_of_attraction(_of(_premised(validity=None)),
                                        box=[(-1.0, 1.0), (-2.0, 2.0)])),
    "tstoolbox/lmi/problems/domain.py::domain_of_attraction": Fix(
        lambda: ts.domain_of_attraction(ts.pdc_synthesis(_cont(), max_gain=20.0)),
        "pass box=[(lo, hi), ...]",
        lambda: ts.domain_of_attraction(ts.pdc_synthesis(_cont(), max_gain=20.0),
                                        box=[(-1.0, 1.0), (-2.0, 2.0)])),
    "tstoolbox/lmi/problems/domain.py::domain_synthesis": Fix(
        lambda: ts.domain_synthesis(_cont()),
        "pass box=...",
        lambda: ts.domain_synthesis(_cont(), box=[(-1.0, 1.0), (-2.0, 2.0)], rtol=1e-2)),
    "tstoolbox/lmi/blocks/bounds.py::domain_region": Fix(
        lambda: ts.saturating_domain(_cont(), 4.0),
        "pass box=...",
        lambda: ts.saturating_domain(_cont(), 4.0, box=[(-1.0, 1.0), (-2.0, 2.0)], rtol=1e-2)),
    "tstoolbox/lmi/problems/static_output.py::_output_matrix": Fix(
        lambda: ts.static_output_feedback_synthesis(_cont()),
        "pass C=...",
        lambda: ts.static_output_feedback_synthesis(_cont(), C=[[1.0, 1.0]])),
    "tstoolbox/lmi/problems/fuzzy_lyapunov.py::FuzzyLyapunovProblem.__init__": Fix(
        lambda: ts.fuzzy_lyapunov_synthesis(_cont(), None),
        "hdot_bound=1.0",
        lambda: ts.fuzzy_lyapunov_synthesis(_cont(), hdot_bound=1.0)),
    "tstoolbox/lmi/problems/lqr_verify.py::_check_inputs": Fix(
        lambda: ts.lqr_then_verify(_cont(), np.eye(2), np.eye(1)),
        "tstoolbox.discretize(model, Ts)",
        lambda: ts.lqr_then_verify(ts.discretize(_cont(), 0.1), np.eye(2), np.eye(1),
                                   radius_tol=1e-2)),
    "tstoolbox/lmi/problems/nonquadratic.py::NonQuadraticProblem.__init__": Fix(
        lambda: ts.nonquadratic_synthesis(_cont()),
        "use discretize(model, Ts)",
        lambda: ts.nonquadratic_synthesis(ts.discretize(_cont(), 0.1))),
    "tstoolbox/lmi/problems/robust_pdlf.py::RobustPDLFProblem.__init__": Fix(
        lambda: ts.robust_pdlf_synthesis(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("x1", (-1.0, 1.0))]), []),
        "use discretize(model, Ts)",
        lambda: ts.robust_pdlf_synthesis(ts.discretize(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("x1", (-1.0, 1.0))]), 0.1), [])),
    "tstoolbox/lmi/problems/robust_pdlf.py::_vertex_split": Fix(
        lambda: ts.robust_pdlf_synthesis(ts.TSModel(AD, BD, dt=0.1), []),
        "build it with premises=[Premise(...), ...]",
        lambda: ts.robust_pdlf_synthesis(ts.TSModel(AD, BD, dt=0.1, premises=[
            ts.Premise("z", (-1.0, 1.0))]), [])),
    "tstoolbox/lmi/problems/robust_pdc.py::_scheduled_model": Fix(
        lambda: ts.robust_pdc_synthesis(ts.TSModel.from_vertices(
            A2, [[[0.0], [1.0]], [[0.0], [2.0]]], premises=[ts.Premise("x1", (-1.0, 1.0))]), [],
            relaxation="sala-arino"),
        "use relaxation='tanaka-wang'",
        lambda: ts.robust_pdc_synthesis(ts.TSModel.from_vertices(
            A2, [[[0.0], [1.0]], [[0.0], [2.0]]], premises=[ts.Premise("x1", (-1.0, 1.0))]), [],
            relaxation='tanaka-wang')),
    "tstoolbox/lmi/blocks/schedule.py::schedule_indices": Fix(
        lambda: ts.robust_pdc_synthesis(_cont(), ["x1"]),
        "build it with premises=[Premise(...), ...]",
        lambda: ts.robust_pdc_synthesis(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("x1", (-1.0, 1.0))]), ["x1"])),
    "tstoolbox/model/memberships.py::_what_to_bound": Fix(
        lambda: ts.pdc_synthesis(_h_model(_h_callable), relaxation="sala-arino",
                                 objective="margin"),
        "memberships=ts.Memberships(exprs=[...], states=[x1, ...])",
        lambda: ts.pdc_synthesis(_h_model(_h_sympy()), relaxation="sala-arino",
                                 objective="margin")),
    "tstoolbox/model/discretize.py::_check_continuous": Fix(
        lambda: ts.discretize(_quasi(), 0.1),
        "Build one with sector_nonlinearity(quasi_lpv)",
        lambda: ts.discretize(ts.sector_nonlinearity(_quasi()), 0.1)),
    "tstoolbox/model/premise.py::Premise.__post_init__": Fix(
        lambda: ts.Premise("z", None, func=_x1),
        "use Premise.estimate(name, func, state_box=...)",
        lambda: ts.Premise.estimate("z", _x1, state_box=[(-1.0, 1.0), (-2.0, 2.0)])),
    "tstoolbox/model/premise.py::Premise.evaluate": Fix(
        lambda: ts.Premise("z", (-1.0, 1.0)).evaluate(np.zeros((1, 2))),
        "give Premise(..., func=lambda x, e: ...)",
        lambda: ts.Premise("z", (-1.0, 1.0), func=lambda x, e: x[..., 0]).evaluate(
            np.zeros((1, 2)))),
    "tstoolbox/model/quasilpv.py::QuasiLPV.__post_init__": Fix(
        lambda: ts.QuasiLPV(np.eye(2), np.ones((2, 1)), []),
        "use TSModel.from_vertices([A], [B]) instead",
        lambda: ts.TSModel.from_vertices([np.eye(2)], [np.ones((2, 1))])),
    "tstoolbox/model/regions.py::as_region": Fix(
        lambda: ts.pdc_synthesis(_cont(), ts.Disk(0.0, 0.9)),
        "use HalfPlane(alpha) (or decay_rate=alpha)",
        lambda: ts.pdc_synthesis(_cont(), ts.HalfPlane(0.5))),
    "tstoolbox/model/regions.py::decay_region": Fix(
        lambda: ts.pdc_synthesis(ts.TSModel.from_vertices(AD, BD, dt=0.1), decay_rate=1e4),
        "region=Disk(0, rho)",
        lambda: ts.pdc_synthesis(ts.TSModel.from_vertices(AD, BD, dt=0.1),
                                 region=ts.Disk(0, 0.9))),
    "tstoolbox/model/tsmodel.py::TSModel.from_control": Fix(
        lambda: ts.TSModel.from_control([_ss(True)]),
        "control.ss(A, B, C, D, Ts)",
        lambda: ts.TSModel.from_control([_ss(0.1)])),
    "tstoolbox/model/tsmodel.py::TSModel._premise_array": Fix(
        lambda: _cont().memberships([0.0]),
        "pass premises=[Premise(...), ...] to from_vertices()",
        lambda: ts.TSModel.from_vertices(A2, B1, premises=[ts.Premise(
            "z", (-1.0, 1.0))]).memberships([0.0])),
    "tstoolbox/sweep/methods.py::_check_picklable": Fix(
        lambda: ts.feasibility_map(lambda a: _cont(), {"a": [1.0]}, ["tanaka-wang"], executor=ProcessPoolExecutor(1),
                                   progress=False),
        "pass executor='serial'",
        lambda: ts.feasibility_map(lambda a: _cont(), {"a": [1.0]}, ["tanaka-wang"], executor="serial",
                                   progress=False)),
    "tstoolbox/symbolic/diagnose.py::_of_design": Fix(
        lambda: ts.diagnose(_loaded(_pdc())),
        "diagnose(model, ...)",
        lambda: ts.diagnose(_premised())),
    "tstoolbox/model/premise.py::Premise._check_levels": Fix(
        lambda: ts.Premise("v", (0.0, 2.0), levels=("slow", "mid", "fast")),
        "use Premise.partition(",
        lambda: ts.Premise.partition("v", [0.0, 1.0, 2.0], ["slow", "mid", "fast"])),
    "tstoolbox/symbolic/model.py::_Factorizer._user_premises": Fix(
        lambda: _sym_premises([]),
        "pass premises='auto'",
        lambda: _sym_premises("auto")),
    "tstoolbox/symbolic/model.py::_lambdify": Fix(
        lambda: _sym_term("erf"),
        "Write the term with functions numpy has (sin, exp, tanh",
        lambda: _sym_term("tanh")),
    "tstoolbox/lmi/problems/observer_estimated.py::premise_lipschitz": Fix(
        lambda: ts.estimated_observer_synthesis(_sym_abs(), [[0.0, 1.0]]),
        'Measure the states it depends on (add them to C, premises="measured")',
        lambda: ts.observer_synthesis(_sym_abs(), [[1.0, 0.0]])),
    "tstoolbox/symbolic/model.py::_box": Fix(
        lambda: _sym_box_input(),
        "remove it",
        lambda: _sym()),
    "tstoolbox/symbolic/model.py::_refuse_linear": Fix(
        lambda: _sym_linear(),
        "use TSModel.from_vertices([A], [B]) with A = [[0.0, 1.0], [-1.0, 0.0]]",
        lambda: ts.TSModel.from_vertices([[[0.0, 1.0], [-1.0, 0.0]]], [B1])),
    "tstoolbox/lmi/problems/observer.py::mean_value_case": Fix(
        lambda: ts.observer_synthesis(_jac(), [[1.0, 0.0]]),
        "pass common_gain=True",
        lambda: ts.observer_synthesis(_jac(), [[1.0, 0.0]], common_gain=True)),
    "tstoolbox/lmi/problems/output_feedback.py::_not_a_jacobian_model": Fix(
        lambda: ts.output_feedback_synthesis(_jac(), [[1.0, 0.0]]),
        "Build the plant's TS model with from_sympy(rhs, states, inputs, box)",
        lambda: ts.output_feedback_synthesis(_duffing(), [[1.0, 0.0]],
                                             controller={"decay_rate": 0.2},
                                             observer={"decay_rate": 0.5})),
    "tstoolbox/symbolic/jacobian.py::jacobian_model": Fix(
        lambda: _jac(linear=True),
        "use TSModel.from_vertices([A], [B]) with that A",
        lambda: ts.TSModel.from_vertices([[[0.0, 1.0], [-1.0, 0.0]]], [B1])),
    "tstoolbox/lmi/engine/design.py::_refuse_offset": Fix(
        lambda: ts.pdc_synthesis(_offset_model()[0], decay_rate=0.5),
        "operating_point=ts.find_equilibrium(rhs, states, inputs, box)",
        lambda: ts.pdc_synthesis(_offset_model(at_equilibrium=True)[0], decay_rate=0.5)),
    "tstoolbox/symbolic/equilibrium.py::shift_to": Fix(
        lambda: _offset_model(operating_point={"x1": 0.5, "x2": 0.0, "u": 3.0}),
        "Find one with ts.find_equilibrium(rhs, states, inputs, box)",
        lambda: _offset_model(at_equilibrium=True)),
    "tstoolbox/symbolic/equilibrium.py::find_equilibrium": Fix(
        lambda: _equilibrium_of(0.5, (-1.0, 0.0)),
        "Widen the box",
        lambda: _equilibrium_of(0.5, (-1.0, 1.0))),
    "tstoolbox/symbolic/model.py::_Factorizer.ranked": Fix(
        lambda: _sym_premises(["x2"]),
        "use premises='auto'",
        lambda: _sym_premises("auto")),
}

#: the other messages of functions that raise more than one fix-suggesting message
MORE: dict[str, list[Fix]] = {
    "tstoolbox/lmi/blocks/bounds.py::check_x0": [Fix(
        lambda: ts.robust_pdlf_synthesis(_disc(), [], x0=[0.0, 0.0]),
        "give x0=None",
        lambda: ts.robust_pdlf_synthesis(_disc(), [], x0=None))],
    "tstoolbox/closed_loop/simulate.py::_require_premise_funcs": [Fix(
        lambda: _sim(_cont(), lambda t, x: -3 * x[:, :1] - 3 * x[:, 1:], [[0.1, 0.0]], 0.5),
        "build it with sector_nonlinearity()",
        lambda: _sim(ts.sector_nonlinearity(_quasi()), lambda t, x: -3 * x[:, :1] - 3 * x[:, 1:],
                     [[0.1, 0.0]], 0.5))],
    "tstoolbox/closed_loop/simulate.py::_design_alone": [
        Fix(lambda: _sim(_of(), [[0.1, 0.0]], 0.5),
            "ObserverController(design, premise_fn=...), x0, T)",
            lambda: _sim(_of().model, ts.ObserverController(_of(), premise_fn=lambda y: y[..., :1]),
                         [[0.1, 0.0]], 0.5)),
        Fix(lambda: _sim(_pdc(), [[0.1, 0.0]], 0.5, 1.0),
            "pass simulate(design, x0, T)",
            lambda: _sim(_pdc(), [[0.1, 0.0]], 0.5)),
        Fix(lambda: _sim(_premised(), x0=[[0.1, 0.0]], T=0.5),
            "simulate(plant, controller, x0, T)",
            lambda: _sim(_premised(), ts.PDCController(_premised(), K2), [[0.1, 0.0]], 0.5)),
        Fix(lambda: _sim(_loaded(_desc()), [[0.1, 0.0]], 0.5),
            "simulate(model, PDCController(model.law_model(), design), x0, T)",
            lambda: _sim(_desc_model(), ts.PDCController(_desc_model().law_model(),
                                                         _loaded(_desc())), [[0.1, 0.0]], 0.5))],
    "tstoolbox/closed_loop/controller.py::PDCController.__post_init__": [Fix(
        lambda: ts.PDCController(_desc_model(), _desc()),
        "pass PDCController(model.law_model(), design)",
        lambda: ts.PDCController(_desc_model().law_model(), _desc()))],
    "tstoolbox/codegen/c_header.py::_check_inputs": [Fix(
        lambda: ts.render_c_header(_cont(), K2),
        "pass premises=[Premise(...), ...] to TSModel.from_vertices()",
        lambda: ts.render_c_header(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("z", (-1.0, 1.0))]), K2)), Fix(
        lambda: ts.render_c_header(_h_model(_h_callable), K2),
        "memberships=ts.Memberships(exprs=[h_1, ...], states=[x1, ...])",
        lambda: ts.render_c_header(_h_model(_h_sympy()), K2))],
    "tstoolbox/closed_loop/controller.py::PDCController._premises": [Fix(
        lambda: ts.PDCController(_exogenous(), K2)([0.1, 0.0]),
        "give PDCController(..., premise_fn=lambda y: ...)",
        lambda: ts.PDCController(_exogenous(), K2, premise_fn=lambda y: np.zeros((1,)))(
            [0.1, 0.0]))],
    "tstoolbox/lmi/blocks/premises.py::require_measured_premises": [Fix(
        lambda: ts.observer_synthesis(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("z", (-1.0, 1.0))]), [[1.0, 0.0]], decay_rate=0.5),
        'state premises="measured"',
        lambda: ts.observer_synthesis(ts.TSModel.from_vertices(
            A2, B1, premises=[ts.Premise("z", (-1.0, 1.0))]), [[1.0, 0.0]], decay_rate=0.5,
            premises="measured"))],
    "tstoolbox/model/regions.py::as_region": [Fix(
        lambda: ts.pdc_synthesis(ts.TSModel.from_vertices(AD, BD, dt=0.1), ts.HalfPlane(0.5)),
        "use decay_rate=alpha",
        lambda: ts.pdc_synthesis(ts.TSModel.from_vertices(AD, BD, dt=0.1), decay_rate=0.5))],
}


def _exogenous() -> ts.TSModel:
    """A premise of an exogenous signal: its func needs e."""
    z = ts.Premise("w", (-1.0, 1.0), func=lambda x, e: e[..., 0])
    return ts.TSModel.from_vertices(A2, B1, premises=[z])


#: fix-suggesting messages with no case here, and why
EXEMPT = {
    "tstoolbox/lmi/backends/settings.py::require":
        "needs a solver package that is not installed (every backend is installed in CI); "
        "its advice, solver='ipm', is the default solver of every other test",
    "tstoolbox/symbolic/factorize.py::in_span":
        "needs a model with more premises than an LMI design can take (thousands of sample "
        "points); the advice (premises=) is tested by _Factorizer.ranked's case",
}


def _pdc() -> Any:
    return ts.pdc_synthesis(_premised(), max_gain=20.0)


def _desc_model() -> ts.TSDescriptorModel:
    """x1'' = x1 + u with a mass 1 ≤ E₂₂ ≤ 2 scheduled on cos x1."""
    c = ts.Premise("c", (0.5, 1.0), func=lambda x, e: np.cos(x[..., 0]))
    return ts.TSDescriptorModel([np.eye(2), np.diag([1.0, 2.0])], [[[0.0, 1.0], [1.0, 0.0]]],
                                B1, e_premises=[c], validity=[(-1.0, 1.0), (-2.0, 2.0)])


def _desc() -> Any:
    return ts.descriptor_pdc_synthesis(_desc_model(), decay_rate=0.2)


def _of(model: ts.TSModel | None = None) -> Any:
    return ts.output_feedback_synthesis(model or _premised(), [[1.0, 0.0]],
                                        controller={"decay_rate": 0.5},
                                        observer={"decay_rate": 1.0})


def _nq() -> Any:
    m = ts.TSModel.from_vertices(AD, BD, dt=0.1, premises=[ts.Premise("z", (-1.0, 1.0))])
    return ts.nonquadratic_synthesis(m)


def _ss(dt: Any) -> Any:
    import control

    return control.ss(np.asarray(A2[0]), np.asarray(B1), np.eye(2), np.zeros((2, 1)), dt)


def _sym_box_input() -> Any:
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, sp.sin(x1) + u], [x1, x2], [u],
                         {x1: (-1.0, 1.0), x2: (-2.0, 2.0), u: (-1.0, 1.0)})


def _sym_term(fn: str) -> Any:
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, getattr(sp, fn)(x1) + u], [x1, x2], [u],
                         {x1: (-1.0, 1.0), x2: (-2.0, 2.0)})


def _sym_abs() -> Any:
    """A piecewise premise, |x1| (x1' = x2, x2' = |x1| x1 + u)."""
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, sp.Abs(x1) * x1 + u], [x1, x2], [u],
                         {x1: (-1.0, 1.0), x2: (-2.0, 2.0)})


def _jac(linear: bool = False) -> Any:
    import sympy as sp

    x1, x2 = sp.symbols("x1 x2")
    f1 = -x1 if linear else -x1 - x1**3
    return ts.jacobian_model([x2, f1], [x1, x2], [], {x1: (-1.0, 1.0), x2: (-2.0, 2.0)},
                             outputs=[x1])


def _duffing() -> Any:
    """The plant of `_jac` with an input, from_sympy: its premise x1² is measured by y = x1."""
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, -x1 - x1**3 + u], [x1, x2], [u],
                         {x1: (-1.0, 1.0), x2: (-2.0, 2.0)})


def _sym_linear() -> Any:
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, -x1 + u], [x1, x2], [u], {x1: (-1.0, 1.0), x2: (-2.0, 2.0)})


def _sym_premises(premises: Any) -> Any:
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    if premises != "auto":
        premises = [sp.Symbol(p) for p in premises]
    return ts.from_sympy([x2, sp.sin(x1) + u], [x1, x2], [u], {x1: (-1.0, 1.0), x2: (-2.0, 2.0)},
                         premises=premises)


SITES = fix_suggesting_sites()


def test_every_fix_suggesting_message_has_a_case() -> None:
    assert len(SITES) >= 35
    missing = sorted(set(SITES) - set(FIXES) - set(EXEMPT))
    assert not missing, f"fix-suggesting messages without a case in FIXES: {missing}"
    stale = sorted((set(FIXES) | set(EXEMPT) | set(MORE)) - set(SITES))
    assert not stale, f"cases for functions with no fix-suggesting message: {stale}"


CASES = [(site, 0, case) for site, case in sorted(FIXES.items())] + [
    (site, k + 1, case) for site, cases in sorted(MORE.items()) for k, case in enumerate(cases)]


@pytest.mark.parametrize(("site", "k", "case"), CASES,
                         ids=[f"{s.split('::')[1]}-{k}" for s, k, _ in CASES])
def test_the_suggested_fix_runs(site: str, k: int, case: Fix, tmp_path: Path,
                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # headers written by a case land here
    path, qualname = site.split("::")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(TSToolboxError) as info:
            case.trigger()
        frames = {(Path(e.frame.code.raw.co_filename), e.frame.code.raw.co_qualname)
                  for e in info.traceback}
        assert (ROOT / path, qualname) in frames, (
            f"the trigger of {site} raised elsewhere: {info.value}")
        assert case.advice in str(info.value), str(info.value)
        case.fix()  # the advice, applied literally, runs


@pytest.mark.parametrize("dt", [0.2, 0.1, 0.013, 7.0, 1e-3])
def test_the_suggested_decay_rate_limit_is_accepted(dt: float) -> None:
    """``decay_region``'s advice "Use decay_rate <= L" with L as printed (4 digits): it was
    rounded to nearest, so for dt = 0.2 the advice 138.2 > 27.631/0.2 = 138.155 was refused
    again."""
    from tstoolbox.model.regions import decay_region

    with pytest.raises(TSToolboxError) as info:
        decay_region(1e9, dt)
    m = re.search(r"Use decay_rate <= ([0-9.e+-]+) ", str(info.value))
    assert m, str(info.value)
    region = decay_region(float(m.group(1)), dt)
    assert 0 < region.radius < 1
