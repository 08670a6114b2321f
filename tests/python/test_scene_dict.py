"""Scene dicts reach the C++ scene without JSON text (python/src/py_args.cpp): the same voxels,
messages and pickles as the scene's json.dumps text gives, numpy arrays and scalars included."""

import json
import pathlib
import pickle
import re

import numpy as np
import pytest

import volsample as vs


def scene_dict():
    centers = np.array([[4.25, 5.0, 6.5], [10.0, 9.5, 8.0], [7.0, 12.0, 11.0]])
    return {"grid": {"dims": [16, 16, 16], "spacing": np.float32(1.0)},
            "objects": [{"type": "spheres", "centers": centers, "radii": np.array([2.5, 3, 1.5])},
                        {"type": "segment", "a": (2, 2, 2), "b": np.array([13, 13, 3]),
                         "radius": np.int64(1), "name": pathlib.PurePosixPath("strut")},
                        {"type": "box", "min": [1, 1, 10], "max": [5.5, 6, 14],
                         "rotate": np.array([10.0, 0.0, 0.0], dtype=np.float32)}]}


def as_text(scene):
    def default(o):
        return o.tolist() if hasattr(o, "tolist") else str(o)
    return json.dumps(scene, default=default)


def test_dict_gives_the_voxels_of_its_json_text():
    d = scene_dict()
    a = vs.voxelize(d)
    b = vs.voxelize(as_text(d))
    assert np.array_equal(np.asarray(a), np.asarray(b))
    assert vs.Scene(d).object_count == 5


def test_dict_scene_pickles_as_its_json():
    d = scene_dict()
    sc = vs.Scene(d)
    again = pickle.loads(pickle.dumps(sc))
    assert again.object_count == sc.object_count
    assert np.array_equal(np.asarray(again.voxelize()), np.asarray(sc.voxelize()))
    kind, text, name, _ = sc.__getstate__()
    assert kind == "scene" and name == "scene"
    assert json.loads(text)["objects"][0]["centers"][0] == [4.25, 5.0, 6.5]


@pytest.mark.parametrize("scene, needle", [
    ({"grid": {"dims": [4, 4, 4]}, "objects": [{"type": "sphere", "center": [1, 1, 1],
                                                 "radius": np.float64("inf")}]}, "NaN or infinite"),
    ({"grid": {"dims": [4, 4, 4]},
      "objects": [{"type": "sphere", "center": np.array([1, np.nan, 1]), "radius": 1}]},
     "NaN or infinite"),
    ({"grid": {"dims": [4, 4, 4]}, "objects": [], (1, 2): 3}, "keys must be str"),
    ({"grid": {"dims": [4, 4, 4]}, "objects": [], 5: 3}, "5: unknown key"),
    ({"grid": {"dims": [4, 4, 4]}, "objects": [{"type": "sphere", "center": [1, 1, 1],
                                                 "radius": -2}]},
     "scene: objects[0].radius: must be positive (got -2)"),
    ({"grid": {"dims": [4, 4, 4]}, "objects": [], "description": [[[[]]]] * 1}, "description"),
])
def test_dict_errors_name_the_problem(scene, needle):
    with pytest.raises(vs.Error, match=re.escape(needle)):
        vs.voxelize(scene)


def test_deep_and_circular_dicts_are_refused():
    deep = []
    for _ in range(300):
        deep = [deep]
    with pytest.raises(vs.Error, match="nested more than 200 levels deep"):
        vs.voxelize({"grid": {"dims": [4, 4, 4]}, "objects": [], "description": deep})
    loop = {"grid": {"dims": [4, 4, 4]}, "objects": []}
    loop["objects"].append(loop)
    with pytest.raises(vs.Error, match="nested more than 200 levels deep"):
        vs.voxelize(loop)
