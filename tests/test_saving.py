"""save/load: one .npz with a JSON header; round trip equal for every front end's result."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest
from test_pickle_results import FRONT_ENDS, _assert_same

import tstoolbox as ts
from tstoolbox.errors import InvalidInputError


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
    if name != "domain_of_attraction":  # every other result also saves itself
        again = ts.load(result.save(tmp_path / f"{name}-method"))
        assert repr(again) == repr(result)
        _assert_same(result, again, name)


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
