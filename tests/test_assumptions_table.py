"""Issue 27 item 2: the assumptions table of docs/assumptions.md is the contract.

For each row (id, front end, assumption, "Checked by" ``path::qualname``, message text) a case
below violates the assumption; the test asserts that the call is refused with a
``TSToolboxError``, that the refusal passes through the named function (its file and
``co_qualname`` are in the traceback) and that the message contains the table's text. A row
without a case fails, and so does a case without a row.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.errors import TSToolboxError

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "assumptions.md"

A2 = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]
B1 = [[0.0], [1.0]]
AD = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
BD = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])


def _x1(x: np.ndarray, e: Any = None) -> np.ndarray:
    return x[..., 0]


def _x2(x: np.ndarray, e: Any = None) -> np.ndarray:
    return x[..., 1]


def _cont() -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, B1)


def _boxed() -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, B1, validity=[(-1.0, 1.0), (-2.0, 2.0)])


def _premised(func: Any = _x1, name: str = "x1", bounds: Any = (-1.0, 1.0)) -> ts.TSModel:
    return ts.TSModel(np.asarray(A2), np.array([B1] * 2), premises=[ts.Premise(name, bounds,
                                                                             func=func)],
                      validity=[(-1.0, 1.0), (-2.0, 2.0)])


def _disc(**kw: Any) -> ts.TSModel:
    return ts.TSModel.from_vertices(AD, BD, dt=0.1, **kw)


def _disc_premised() -> ts.TSModel:
    return ts.TSModel(AD, BD, dt=0.1, premises=[ts.Premise("x1", (-1.0, 1.0), func=_x1)],
                      validity=[(-1.0, 1.0), (-1.0, 1.0)])


def _sympy_model() -> Any:
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, sp.sin(x1) + u], [x1, x2], [u], {x1: (-1.0, 1.0),
                                                                 x2: (-2.0, 2.0)})


def _unstable_disk_design() -> Any:
    m = ts.TSModel.from_vertices([[[1.5]]], [[0.0]], dt=0.1, validity=[(-1.0, 1.0)])
    return ts.min_disk_radius(m, np.zeros((1, 1, 1)))


def _estimated_of() -> Any:
    return ts.output_feedback_synthesis(_sympy_model(), [[1.0, 0.0]], premises="estimated",
                                        controller={"decay_rate": 0.2},
                                        observer={"decay_rate": 0.5})


def _fhn(outputs: Any = "v", current_in_jacobian: bool = False) -> Any:
    """The FitzHugh–Nagumo neuron's Jacobian model (current I; v measured)."""
    import sympy as sp

    v, w, cur = sp.symbols("v w I")
    f1 = v - v**3 / 3 - w + cur
    if current_in_jacobian:
        f1 = f1 * (1 + cur**2)
    outs = [v] if outputs == "v" else outputs(v, w)
    return ts.jacobian_model([f1, 0.08 * (v + 0.7 - 0.8 * w)], [v, w], [cur],
                             {v: (-2.5, 2.5), w: (-1.5, 2.5)}, outputs=outs)


def _offset_model() -> ts.TSModel:
    """A pendulum with a constant torque: x = 0 is not an equilibrium (model.offset)."""
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    return ts.from_sympy([x2, -9.81 * sp.sin(x1) - 0.1 * x2 + u + 1.0], [x1, x2], [u],
                         {x1: (-1.0, 2.0), x2: (-2.0, 2.0)})


#: id -> the violating call
def _descriptor(E: Any = None) -> Any:
    """A descriptor model (E = diag(1, c), c ∈ [0.5, 1]) or one with a singular hull."""
    E = [np.eye(2), np.diag([1.0, 0.5])] if E is None else E
    return ts.TSDescriptorModel(E, [A2[0]], B1, e_premises=[ts.Premise("c", (0.5, 1.0))],
                                validity=[(-1.0, 1.0), (-1.0, 1.0)])


CASES: dict[str, Callable[[], Any]] = {
    "desc-invertible-e": lambda: _descriptor([np.eye(2), np.diag([1.0, -1.0])]),
    "desc-model": lambda: ts.descriptor_pdc_synthesis(ts.TSModel.from_vertices(A2, B1)),
    "desc-model-nonpdc": lambda: ts.descriptor_nonpdc_synthesis(
        ts.TSModel.from_vertices(A2, B1)),
    "desc-gains": lambda: ts.verify_descriptor_pdc(_descriptor(), np.zeros((1, 1, 2))),
    "of-plant-model": lambda: ts.output_feedback_synthesis(_fhn(), [[1.0, 0.0]],
                                                           observer={"common_gain": True}),
    "mv-common-gain": lambda: ts.observer_synthesis(_fhn(), [[1.0, 0.0]]),
    "mv-linear-output": lambda: _fhn(lambda v, w: [v**2]),
    "mv-input-bounds": lambda: _fhn(current_in_jacobian=True),
    "vo-gain-shape": lambda: ts.verify_observer(_fhn(), [[1.0, 0.0]], np.zeros((3, 1))),
    "vo-measured": lambda: ts.verify_observer(_premised(_x2, "x2", (-2.0, 2.0)), [[1.0, 0.0]],
                                              [[2.0], [3.0]]),
    "offset-equilibrium": lambda: ts.pdc_synthesis(_offset_model(), decay_rate=0.5),
    "model-premise-bounds": lambda: _premised(bounds=(-0.5, 0.5)),
    "stab-region": lambda: ts.pdc_synthesis(_cont(), ts.Disk(0.0, 0.9)),
    "verify-gains": lambda: ts.verify_pdc(_cont(), np.zeros((3, 1, 2))),
    "pdc-x0-validity": lambda: ts.pdc_synthesis(_boxed(), x0=[5.0, 0.0]),
    "pdc-bounds-x0": lambda: ts.pdc_synthesis(_boxed(), input_bound=5.0),
    "robust-schedule": lambda: ts.robust_pdc_synthesis(_premised(), ["nope"]),
    "hinf-disturbance": lambda: ts.hinf_synthesis(_cont(), Bw=[[1.0]], Cz=[[1.0, 0.0]]),
    "observer-C": lambda: ts.observer_synthesis(_cont()),
    "observer-measured": lambda: ts.observer_synthesis(_premised(_x2, "x2", (-2.0, 2.0)),
                                                       [[1.0, 0.0]]),
    "of-measured": lambda: ts.output_feedback_synthesis(_premised(_x2, "x2", (-2.0, 2.0)),
                                                        [[1.0, 0.0]]),
    "of-estimated-region": lambda: ts.output_feedback_synthesis(
        _sympy_model(), [[1.0, 0.0]], premises="estimated", joint_region=ts.HalfPlane(0.1)),
    "estimated-expressions": lambda: ts.estimated_observer_synthesis(
        _premised(_x2, "x2", (-2.0, 2.0)), [[1.0, 0.0]]),
    "decay-disk-continuous": lambda: ts.min_disk_radius(_cont(), np.zeros((2, 1, 2))),
    "doa-validity": lambda: ts.domain_of_attraction(ts.pdc_synthesis(_cont(), max_gain=20.0)),
    "doa-box-premises": lambda: ts.domain_of_attraction(
        ts.pdc_synthesis(_premised(), max_gain=20.0), [(-3.0, 3.0), (-2.0, 2.0)]),
    "doa-plant-lyapunov": lambda: ts.domain_of_attraction(
        ts.observer_synthesis(_boxed(), [[1.0, 0.0]], decay_rate=1.0)),
    "doa-estimated": lambda: ts.domain_of_attraction(_estimated_of()),
    "doa-decreasing": lambda: ts.domain_of_attraction(_unstable_disk_design()),
    "doa-time-domain": lambda: ts.domain_of_attraction(
        ts.pdc_synthesis(_boxed(), max_gain=20.0),
        model=_disc(validity=[(-1.0, 1.0), (-2.0, 2.0)])),
    "ds-validity": lambda: ts.domain_synthesis(_cont()),
    "ds-box-premises": lambda: ts.domain_synthesis(_premised(), box=[(-3.0, 3.0), (-2.0, 2.0)]),
    "fl-continuous": lambda: ts.fuzzy_lyapunov_synthesis(_disc(), hdot_bound=1.0),
    "fl-region": lambda: ts.fuzzy_lyapunov_synthesis(_cont(), 1.0, ts.Disk(-2.0, 1.0)),
    "fl-rates": lambda: ts.fuzzy_lyapunov_synthesis(_cont(), None),
    "nq-discrete": lambda: ts.nonquadratic_synthesis(_cont()),
    "pdlf-discrete": lambda: ts.robust_pdlf_synthesis(_premised(), []),
    "pdlf-schedule": lambda: ts.robust_pdlf_synthesis(_disc_premised(), ["x1"]),
    "pdlf-premises": lambda: ts.robust_pdlf_synthesis(ts.discretize(_cont(), 0.1), []),
    "lqr-discrete": lambda: ts.lqr_then_verify(_cont(), np.eye(2), np.eye(1)),
    "lqr-stabilizable": lambda: ts.lqr_then_verify(
        ts.TSModel.from_vertices([[[1.5]], [[1.2]]], [[[0.0]], [[1.0]]], dt=0.1), np.eye(1),
        np.eye(1)),
    "gc-x0-validity": lambda: ts.guaranteed_cost_synthesis(_boxed(), np.eye(2), np.eye(1),
                                                           x0=[5.0, 0.0]),
    "gc-weights": lambda: ts.guaranteed_cost_synthesis(_cont(), np.eye(2), -np.eye(1)),
    "discretize-continuous": lambda: ts.discretize(_disc(), 0.1),
    "discretize-sample-time": lambda: ts.discretize(_cont(), 1000.0),
    "sim-premise-funcs": lambda: ts.simulate(
        ts.TSModel(np.asarray(A2), np.array([B1] * 2), premises=[ts.Premise("z", (-1.0, 1.0))]),
        lambda t, x: 0 * x[:, :1], [[0.1, 0.0]], 1.0),
    "sim-sample-time": lambda: ts.simulate(
        _disc_premised(), ts.PDCController(_disc_premised(), np.zeros((2, 1, 2))), [[0.1, 0.0]],
        1.0, dt=0.05),
    "sim-measured-premises": lambda: ts.ObserverController(
        ts.output_feedback_synthesis(_premised(), [[1.0, 0.0]], controller={"decay_rate": 0.5},
                                     observer={"decay_rate": 1.0}), _premised()),
    "header-premises": lambda: ts.export_c_header(_cont(), np.zeros((2, 1, 2)), "unused.h"),
    "sof-C-rank": lambda: ts.static_output_feedback_synthesis(_cont(), [[1.0, 0.0], [2.0, 0.0]]),
    "sof-measured": lambda: ts.static_output_feedback_synthesis(
        _premised(_x2, "x2", (-2.0, 2.0)), [[1.0, 0.0]]),
    "nb-relaxation": lambda: ts.norm_bounded_pdc_synthesis(
        ts.TSModel.from_vertices(A2, [[[0.0], [1.0]], [[0.0], [2.0]]]),
        ts.NormBounded([[0.0], [1.0]], [[[1.0, 0.0]], [[1.0, 0.0]]]), relaxation="liu-zhang"),
    "sat-exclusive": lambda: ts.domain_synthesis(_cont(), [(-1.0, 1.0), (-2.0, 2.0)],
                                                 input_bound=4.0, saturation=4.0),
    "sat-validity": lambda: ts.saturating_domain(_cont(), 4.0),
}


def table_rows() -> list[dict[str, str]]:
    """The rows of the table under "# Assumptions of each theorem" in docs/assumptions.md."""
    rows = []
    lines = DOC.read_text(encoding="utf-8").splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("| Id |"))
    for ln in lines[head + 2:]:
        if not ln.startswith("|"):
            break
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", ln.strip())[1:-1]]
        assert len(cells) == 5, f"a row of docs/assumptions.md has {len(cells)} cells: {ln}"
        rid, front, assumption, checked, says = cells
        m = re.fullmatch(r"`([^`]+)::([^`]+)`", checked)
        assert m, f"row {rid}: 'Checked by' must be `path::qualname`; received {checked!r}"
        rows.append({"id": rid, "front": front, "assumption": assumption, "path": m.group(1),
                     "qualname": m.group(2), "says": says.replace("\\|", "|")})
    return rows


ROWS = table_rows()


def test_the_table_and_the_cases_match() -> None:
    ids = [r["id"] for r in ROWS]
    assert len(ids) == len(set(ids)), "duplicate ids in docs/assumptions.md"
    assert len(ROWS) >= 30
    missing = sorted(set(ids) - set(CASES))
    assert not missing, f"rows of docs/assumptions.md without a test case: {missing}"
    orphan = sorted(set(CASES) - set(ids))
    assert not orphan, f"test cases without a row in docs/assumptions.md: {orphan}"


@pytest.mark.parametrize("row", ROWS, ids=[r["id"] for r in ROWS])
def test_each_assumption_is_refused_where_the_table_says(row: dict[str, str], tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    assert (ROOT / row["path"]).is_file(), f"{row['path']} does not exist"
    monkeypatch.chdir(tmp_path)  # a header that were written lands here
    case = CASES.get(row["id"])
    assert case is not None, f"row {row['id']} has no test case"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a violating call may warn before it is refused
        with pytest.raises(TSToolboxError) as info:
            case()
    message = str(info.value)
    assert row["says"] in message, (row["id"], message)
    frames = [(Path(e.frame.code.raw.co_filename), e.frame.code.raw.co_qualname)
              for e in info.traceback]
    where = ROOT / row["path"]
    assert any(f == where and q == row["qualname"] for f, q in frames), (
        f"row {row['id']}: the refusal does not pass through {row['path']}::{row['qualname']}; "
        f"it went through {[(str(f.relative_to(ROOT)) if f.is_relative_to(ROOT) else f.name, q) for f, q in frames]}")

