"""The Python side of the registries: the stub's Literal types and the
docstrings name what the library's registries hold (volsample._core._registry()),
so a new filter, model or format cannot be left out of them."""

import ast

import volsample as vs
from volsample import _core

from conftest import REPO


def _literals(pyi_text):
    """{name: [strings]} of every `_Name = Literal[...]` in the stub."""
    out = {}
    for node in ast.parse(pyi_text).body:
        if (
            isinstance(node, ast.Assign)
            and len(node.targets) == 1
            and isinstance(node.targets[0], ast.Name)
            and isinstance(node.value, ast.Subscript)
            and getattr(node.value.value, "id", None) == "Literal"
        ):
            items = node.value.slice
            items = items.elts if isinstance(items, ast.Tuple) else [items]
            out[node.targets[0].id] = [ast.literal_eval(i) for i in items]
    return out


def test_registry_lists_every_name_once():
    r = _core._registry()
    for key in ("models", "kernels", "dtypes", "reconstructions", "read_extensions",
                "write_extensions"):
        assert r[key], key
        assert len(set(r[key])) == len(r[key]), key
    assert set(r["write_extensions"]) <= set(r["read_extensions"])
    assert "bartlett" in r["kernels"] and "paper" in r["models"]


def test_stub_literals_are_the_registrys_names():
    literals = _literals((REPO / "python/volsample/__init__.pyi").read_text())
    r = _core._registry()
    assert sorted(literals["_Model"]) == sorted(r["models"])
    assert sorted(literals["_Kernel"]) == sorted(r["kernels"])
    assert sorted(literals["_DType"]) == sorted(r["dtypes"])
    assert sorted(literals["_Reconstruction"]) == sorted(r["reconstructions"])


def test_docstrings_name_every_registry_entry():
    r = _core._registry()
    for name in r["models"] + r["kernels"] + r["dtypes"]:
        assert f'"{name}"' in vs.voxelize.__doc__, name
    for ext in r["read_extensions"]:
        assert ext in _core.load.__doc__, ext
    for ext in r["write_extensions"]:
        assert ext in _core.save.__doc__, ext


def test_every_registry_name_is_accepted(tmp_path):
    scene = {
        "grid": {"dims": [8, 8, 8]},
        "objects": [{"type": "sphere", "center": [4, 4, 4], "radius": 2}],
    }
    r = _core._registry()
    for model in r["models"]:
        assert vs.voxelize(scene, model=model).metadata["volsample_model"] == model
    for kernel in r["kernels"]:
        assert vs.voxelize(scene, filter=kernel).metadata["volsample_filter"] == kernel
    for dtype in r["dtypes"]:
        assert str(vs.voxelize(scene, dtype=dtype).data.dtype) == dtype
