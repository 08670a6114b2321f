"""Bad input raises volsample.Error (a ValueError) with the CLI's one-line message."""

import json

import numpy as np
import pytest

import volsample as vs
from conftest import cli_error


def test_error_is_a_value_error():
    assert issubclass(vs.Error, ValueError)
    assert "one-line" in vs.Error.__doc__


BAD_OBJECTS = [
    {"type": "sphere", "center": [1, 2, 3], "radius": -1},
    {"type": "sphere", "center": [1, 2], "radius": 1},
    {"type": "cube", "size": 3},
    {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "colour": "red"},
    {"type": "mesh", "file": "does-not-exist.off"},
]


@pytest.mark.parametrize("obj", BAD_OBJECTS)
def test_scene_errors_are_the_cli_messages(cli, tmp_path, monkeypatch, obj):
    monkeypatch.chdir(tmp_path)  # relative paths: the scene's folder = the cwd
    scene = {"grid": {"dims": [8, 8, 8]}, "objects": [obj]}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(scene))
    expected = cli_error(cli("voxelize", path, "-o", tmp_path / "x.nrrd"))
    with pytest.raises(vs.Error) as from_path:
        vs.voxelize(path)
    assert str(from_path.value) == expected
    # A dict is named "scene" where the file is named by its path.
    with pytest.raises(vs.Error) as from_dict:
        vs.voxelize(scene)
    assert str(from_dict.value) == expected.replace(str(path), "scene")
    assert not (tmp_path / "x.nrrd").exists()


@pytest.mark.parametrize("kwargs,message", [
    ({"model": "fancy"}, "fancy"),
    ({"dtype": "int8"}, "int8"),
    ({"filter": "lanczos"}, "lanczos"),
    ({"radius": -2.0}, "radius"),
    ({"radius": float("nan")}, "radius"),
    ({"radius": "3"}, "radius must be a number"),
    ({"threads": -1}, "threads must be >= 0"),
    ({"threads": 1.5}, "threads must be an integer"),
    ({"model": 3}, "model must be a string"),
    ({"progress": 5}, "progress must be callable"),
    ({"region": ((0, 0, 0), (9, 4, 4))}, "region [0, 0, 0] to [9, 4, 4] must be a non-empty block"),
    ({"region": ((2, 2, 2), (2, 4, 4))}, "must be a non-empty block"),
    ({"region": ((-1, 0, 0), (4, 4, 4))}, "must be a non-empty block"),
    ({"region": ((0, 0, 0), (4.5, 4, 4))}, "region must be ((i0, j0, k0), (i1, j1, k1))"),
    ({"region": ((0, 0), (4, 4))}, "region must be"),
    ({"region": "all"}, "region must be"),
    ({"region": ((0, 0, 0), (4, 4))}, "region must be"),
])
def test_bad_options(kwargs, message):
    scene = {"grid": {"dims": [8, 8, 8]},
             "objects": [{"type": "sphere", "center": [4, 4, 4], "radius": 2}]}
    with pytest.raises(vs.Error) as e:
        vs.voxelize(scene, **kwargs)
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_cli_region_message_matches(cli, tmp_path):
    scene = {"grid": {"dims": [8, 8, 8]},
             "objects": [{"type": "sphere", "center": [4, 4, 4], "radius": 2}]}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(scene))
    proc = cli("voxelize", path, "-o", tmp_path / "x.nrrd", "--region", 0, 0, 0, 9, 4, 4)
    with pytest.raises(vs.Error) as e:
        vs.voxelize(path, region=((0, 0, 0), (9, 4, 4)))
    # The CLI names its option --region; the rest of the line is the same.
    assert cli_error(proc).replace("--region", "region").endswith(str(e.value))


@pytest.mark.parametrize("scene,message", [
    (42, "scene must be a dict, a path to a scene file or JSON text"),
    ({"grid": {"dims": [4, 4, 4]}, "objects": [{"type": "sphere", "center": [1, 1, 1],
                                                "radius": float("nan")}]}, "NaN or infinite"),
    ({"grid": {"dims": [4, 4, 4]}, "objects": [], "x": object()}, "not JSON serializable"),
    ("{not json", "scene: invalid JSON"),
    ("bunny.obj", "use voxelize_mesh"),
    ("missing.json", "missing.json: cannot open scene file"),
])
def test_bad_scene_values(scene, message):
    with pytest.raises(vs.Error) as e:
        vs.voxelize(scene)
    assert message in str(e.value)


@pytest.mark.parametrize("dims,message", [([65536, 65536, 65536], "over the limit"),
                                          ([20000, 20000, 2000], "GiB")])
def test_too_large_grid_is_an_error_not_a_crash(dims, message):
    scene = {"grid": {"dims": dims},
             "objects": [{"type": "sphere", "center": [4, 4, 4], "radius": 2}]}
    with pytest.raises(vs.Error, match=message):
        vs.voxelize(scene)


def test_render_errors():
    scene = {"grid": {"dims": [8, 8, 8]},
             "objects": [{"type": "sphere", "center": [4, 4, 4], "radius": 2}]}
    with pytest.raises(vs.Error, match="camera"):
        vs.render(scene, width=8, height=8)
    scene["camera"] = {"type": "pinhole", "eye": [4, -20, 4], "look_at": [4, 4, 4]}
    with pytest.raises(vs.Error, match=r"width: must be in \[1, 16384\] \(got 0\)"):
        vs.render(scene, width=0, height=8)
    with pytest.raises(vs.Error, match="step"):
        vs.render(scene, width=8, height=8, step=100.0)
    with pytest.raises(vs.Error, match="volume must be a volsample.Volume"):
        vs.render(scene, width=8, height=8, volume=np.zeros((8, 8, 8)))
    other = vs.Volume.from_array(np.zeros((9, 8, 8), np.uint8))
    with pytest.raises(vs.Error, match="grid differs"):
        vs.render(scene, width=8, height=8, volume=other)
