"""save/load: one .npz with a JSON header; round trip equal for every front end's result."""

from __future__ import annotations

import dataclasses
import json
import pickle
from pathlib import Path

import numpy as np
import pytest
from test_pickle_results import FRONT_ENDS, ON_SYMBOLIC_MODELS, _assert_same

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError
from tstoolbox.lmi.engine.design import Design


@pytest.mark.parametrize("name", sorted(FRONT_ENDS))
def test_save_load_round_trip(name: str, tmp_path: Path) -> None:
    result = FRONT_ENDS[name]()
    path = ts.save(result, tmp_path / name)
    assert path.suffix == ".npz" and path.is_file()
    back = ts.load(path)
    assert repr(back) == repr(result)
    if hasattr(result, "summary"):
        assert back.summary() == result.summary()
    _assert_same(result, back, name)
    with np.load(path, allow_pickle=False) as f:  # no pickled code in the file
        header = json.loads(str(f["__header__"]))
    assert header["format"] == "tstoolbox-result" and header["version"] == 1
    assert header["class"].endswith(":" + type(result).__qualname__)
    if hasattr(result, "save"):  # every result also saves itself
        again = ts.load(result.save(tmp_path / f"{name}-method"))
        assert repr(again) == repr(result)
        _assert_same(result, again, name)


@pytest.mark.parametrize("name", sorted(ON_SYMBOLIC_MODELS))
def test_save_load_drops_a_symbolic_model_and_keeps_the_rest(name: str, tmp_path: Path) -> None:
    result = ON_SYMBOLIC_MODELS[name]()
    assert result.model is not None and result.model.is_jacobian_model
    back = ts.load(ts.save(result, tmp_path / "r"))
    assert back.model is None  # no file format for sympy expressions (Design.model)
    assert repr(back) == repr(result) and back.summary() == result.summary()
    _assert_same(dataclasses.replace(result, model=None), back, name)


DESIGNS = sorted(n for n in FRONT_ENDS if n not in ("feasibility_map", "simulate"))


@pytest.mark.parametrize("name", DESIGNS)
def test_every_front_end_returns_a_design(name: str) -> None:
    """One result type (issue 21 item 3): a frozen dataclass deriving from Design."""
    result = FRONT_ENDS[name]()
    assert isinstance(result, Design) and dataclasses.is_dataclass(result)
    assert isinstance(result.warnings, tuple)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.warnings = ("x",)  # type: ignore[misc]
    assert repr(result).startswith(type(result).__name__ + "(")
    assert type(result).summary is Design.summary  # the summary is the base's (own lines differ)


@pytest.mark.parametrize("name", DESIGNS)
def test_to_dict_from_dict_round_trip(name: str, tmp_path: Path) -> None:
    result = FRONT_ENDS[name]()
    tree = result.to_dict()
    assert list(tree) == [f.name for f in dataclasses.fields(result)]
    back = type(result).from_dict(tree)
    assert type(back) is type(result) and repr(back) == repr(result)
    assert back.summary() == result.summary()
    _assert_same(result, back, name)
    # the tree is the file format's with the arrays in place: only JSON types and arrays
    arrays: list[np.ndarray] = []

    def plain(node: object) -> object:
        if isinstance(node, np.ndarray):
            arrays.append(node)
            return None
        if isinstance(node, dict):
            return {k: plain(v) for k, v in node.items()}
        if isinstance(node, list):
            return [plain(v) for v in node]
        return node

    json.dumps(plain(tree), allow_nan=False)
    # saved and loaded, then to_dict again: the same tree
    again = ts.load(result.save(tmp_path / name)).to_dict()
    assert json.dumps(plain(again), allow_nan=False) == json.dumps(plain(tree), allow_nan=False)


def test_from_dict_refusals() -> None:
    d = FRONT_ENDS["pdc_synthesis"]()
    with pytest.raises(InvalidInputError, match="must be a dict"):
        ts.PDCDesign.from_dict([1])  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="no field of PDCDesign: \\['bogus'\\]"):
        ts.PDCDesign.from_dict({**d.to_dict(), "bogus": 1})
    tree = d.to_dict()
    del tree["K"]
    with pytest.raises(InvalidInputError, match="misses the field 'K'"):
        ts.PDCDesign.from_dict(tree)
    del tree["warnings"]  # a field with a default may be left out
    tree["K"] = d.to_dict()["K"]
    assert ts.PDCDesign.from_dict(tree).warnings == ()


def test_a_file_without_a_newer_field_loads_with_its_default(tmp_path: Path) -> None:
    """Files written before ``warnings`` existed load with ``warnings=()``."""
    d = FRONT_ENDS["quadratic_stability"]()
    path = d.save(tmp_path / "old")
    with np.load(path, allow_pickle=False) as f:
        entries = {k: f[k] for k in f.files}
    header = json.loads(str(entries["__header__"]))
    del header["data"]["fields"]["warnings"]
    entries["__header__"] = np.array(json.dumps(header))
    np.savez(tmp_path / "older.npz", **entries)
    back = ts.load(tmp_path / "older.npz")
    assert back.warnings == () and back.summary() == d.summary()


def test_refusals(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="result must be"):
        ts.save({"K": 1}, tmp_path / "x")
    z = ts.Premise("z", (-1.0, 1.0), func=lambda x, e: x[..., 0])
    model = ts.TSModel.from_vertices([[[1.0]], [[2.0]]], [[1.0]], premises=[z])
    with pytest.raises(InvalidInputError, match=r"premises\[0\]\.func"):
        ts.save(model, tmp_path / "m")
    path = ts.save(ts.quadratic_stability(ts.TSModel.from_vertices([[[-1.0]]], [[1.0]])),
                   tmp_path / "q")
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    header = json.loads(str(arrays["__header__"]))
    header["version"] = 2
    arrays["__header__"] = np.array(json.dumps(header))
    np.savez(tmp_path / "v2.npz", **arrays)
    with pytest.raises(InvalidInputError, match="version 2"):
        ts.load(tmp_path / "v2.npz")
    header["version"] = 1
    for where in ("class", "data"):  # a class outside tstoolbox, named anywhere, is refused
        bad = json.loads(json.dumps(header))
        if where == "class":
            bad["class"] = "pickle:loads"
        else:
            bad["data"]["fields"]["dual"] = {"__class__": "subprocess:Popen", "fields": {}}
        arrays["__header__"] = np.array(json.dumps(bad))
        np.savez(tmp_path / "bad.npz", **arrays)
        with pytest.raises(InvalidInputError, match="not a tstoolbox class"):
            ts.load(tmp_path / "bad.npz")
    np.savez(tmp_path / "plain.npz", a=np.zeros(2))
    with pytest.raises(InvalidInputError, match="no header"):
        ts.load(tmp_path / "plain.npz")
    assert pickle.loads(pickle.dumps(ts.load(path))).status == "feasible"


def test_the_saving_page_code_runs() -> None:
    from test_docs import DOCS, _python_blocks

    blocks = _python_blocks((DOCS / "saving.md").read_text(encoding="utf-8"))
    assert blocks
    namespace: dict[str, object] = {"__name__": "docs_saving"}
    for k, block in enumerate(blocks):
        exec(compile(block, f"docs/saving.md [python block {k + 1}]", "exec"), namespace)
