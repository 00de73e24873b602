"""Every recommendation row of the tables of docs/design.md runs (issue 29, item 4): the
region table (continuous and discrete columns), the relaxation table and the performance
options. A row the code refuses, or whose region certifies no stability, fails here."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import tstoolbox as ts

DESIGN = Path(__file__).resolve().parents[1] / "docs" / "design.md"
#: values of the placeholders the rows use
VALUES = {"alpha": 0.5, "rho": 0.6, "theta": np.pi / 4, "omega": 20.0, "a": -10.0, "b": -0.5,
          "c": 0.3, "d": 1}
OPTION_VALUES = {"decay_rate": 0.5, "x0": 0.1, "input_bound": 50.0, "output_bound": 10.0,
                 "max_gain": 100.0}


def _table(heading: str) -> list[list[str]]:
    """The body rows (cells) of the first table after ``heading``."""
    text = DESIGN.read_text(encoding="utf-8")
    start = text.index(heading)
    rows = []
    for line in text[start:].splitlines()[1:]:
        if line.startswith("## "):
            break
        if line.startswith("|") and not line.startswith("|---"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif rows and not line.startswith("|"):
            break
    return rows[1:]  # without the header


def _code(cell: str) -> str | None:
    m = re.match(r"`([^`]+)`", cell)
    return None if m is None else m.group(1)


def _models() -> dict[str, ts.TSModel]:
    A = np.array([[[0.0, 1.0], [1.0, -1.0]], [[0.0, 1.0], [2.0, -1.0]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.5]]])
    C = np.array([[1.0, 0.0]])
    return {"continuous": ts.TSModel.from_vertices(A, B, C),
            "discrete": ts.TSModel.from_vertices(np.eye(2) + 0.05 * A, 0.05 * B, C, dt=0.05)}


REGION_ROWS = [(row[0], kind, _code(cell)) for row in _table("## Regions")
               for kind, cell in zip(("continuous", "discrete"), row[1:3], strict=True)
               if _code(cell) is not None]


def test_the_tables_are_found():
    assert len(REGION_ROWS) >= 8
    assert len(_table("## Relaxations")) >= 5 and len(_table("## Performance options")) >= 5


@pytest.mark.parametrize(("want", "kind", "code"), REGION_ROWS)
def test_every_region_row_runs(want, kind, code):
    region = eval(code, {**vars(ts), **VALUES})
    assert region.within_stability_region(kind == "discrete"), (want, kind, code)
    design = ts.pdc_synthesis(_models()[kind], region=region)
    assert design.status == "feasible", (want, kind, code, design.summary())


@pytest.mark.parametrize("row", _table("## Relaxations"), ids=lambda r: r[0])
def test_every_relaxation_row_runs(row):
    code = _code(row[0])
    assert code is not None
    relaxation = eval(code, {"tstoolbox": ts, **VALUES})
    for model in _models().values():
        design = ts.pdc_synthesis(model, relaxation=relaxation)
        assert design.status == "feasible", (row, design.summary())
        assert not model.common_B and design.conditions != "diagonal"


@pytest.mark.parametrize("row", _table("## Performance options"), ids=lambda r: r[0])
def test_every_option_row_runs(row):
    code = _code(row[0])
    assert code is not None
    name = code.split("=")[0]
    kwargs = {name: OPTION_VALUES[name]}
    for need in re.findall(r"needs `(\w+)`", row[0]):
        if need != "C":
            kwargs[need] = OPTION_VALUES[need]
    for model in _models().values():
        design = ts.pdc_synthesis(model, **kwargs)
        assert design.status == "feasible", (row, kwargs, design.summary())
