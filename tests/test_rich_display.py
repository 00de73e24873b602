"""Rich display in notebooks (issue 26 item 6): ``_repr_html_`` of TSModel, every design and
SimulationResult is valid, well-formed HTML with the key fields, and escapes names."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from html.parser import HTMLParser

import numpy as np
import pytest
from test_pickle_results import FRONT_ENDS

import tstoolbox as ts

VOID = {"br", "hr", "img", "input", "meta", "link", "col", "wbr"}
NASTY = 'a<b>&"c"'  # a name that is markup if not escaped


class _Balance(HTMLParser):
    """Every start tag closed by its own end tag, in order; the text collected."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.tags: list[str] = []
        self.text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append(tag)
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag: str) -> None:
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1:] or 'nothing'}")
        else:
            self.stack.pop()

    def handle_data(self, data: str) -> None:
        self.text.append(data)


def _check(page: str) -> tuple[str, list[str]]:
    """Valid HTML (balanced, one root element) that is also well-formed XML; its text and tags."""
    assert isinstance(page, str) and page.startswith("<div") and page.endswith("</div>")
    p = _Balance()
    p.feed(page)
    p.close()
    assert not p.errors and not p.stack, (p.errors, p.stack)
    root = ET.fromstring(page)  # raises on anything not well-formed (an unescaped <, &)
    assert root.tag == "div"
    return "".join(p.text), p.tags


def _model() -> ts.TSModel:
    z = ts.Premise(NASTY, (-1.0, 2.0), func=lambda x, e: x[..., 0])
    A = np.array([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [1.0, -1.0]]])
    return ts.TSModel(A, np.array([[[0.0], [1.0]]] * 2), premises=[z],
                      state_names=(NASTY + "_x", "v"), input_names=("<u>",),
                      validity=[(-1.0, 1.0), (-3.0, 3.0)])


def test_tsmodel_html_has_the_fields_and_escapes_names() -> None:
    text, tags = _check(_model()._repr_html_())
    assert "table" in tags and "script" not in tags and "b" not in tags
    for field in ("vertices", "states", "inputs", "continuous", "premise " + NASTY,
                  NASTY + "_x", "<u>", "[-1, 2]", "validity region", "common B"):
        assert field in text, field
    disc = ts.discretize(_model(), 0.1)
    assert "discrete, dt = 0.1" in _check(disc._repr_html_())[0]


DESIGNS = sorted(n for n in FRONT_ENDS if n not in ("feasibility_map", "simulate"))


@pytest.mark.parametrize("name", DESIGNS)
def test_every_design_has_an_html_display(name: str) -> None:
    result = FRONT_ENDS[name]()
    text, tags = _check(result._repr_html_())
    assert type(result).__name__ in text
    status = getattr(result, "status", None)
    if status is not None:
        assert str(status) in text
    assert "pre" in tags  # the summary
    for line in result.summary().splitlines():
        if not line.startswith(("Warnings", "  - ")):
            assert line.strip() in text, line
    # the warnings are listed one by one, escaped
    warned = dataclasses.replace(result, warnings=(NASTY, "<script>alert(1)</script>"))
    text, tags = _check(warned._repr_html_())
    assert NASTY in text and "<script>alert(1)</script>" in text and "script" not in tags
    assert tags.count("li") == 2


def test_simulation_result_html_has_the_fields_and_escapes_names() -> None:
    model = _model()
    pdc = ts.PDCController(ts.discretize(model, 0.05), [[[-1.0, -2.0]], [[-3.0, -2.0]]])
    res = ts.simulate(model, pdc, [[0.5, 0.0], [0.95, 2.5]], T=2.0)
    text, tags = _check(res._repr_html_())
    assert "script" not in tags
    for field in ("SimulationResult", "ts", "runs", "T = 2 s", "sampled, dt = 0.05 s",
                  NASTY + "_x", "<u>", "left the validity region", f"{int(res.left_validity.sum())}/2",
                  "left the premise box", "diverged"):
        assert field in text, field
    assert res.summary().splitlines()[1] in text
