"""Shared fixtures of the Python tests: the CLI of the same build, small scenes, meshes.

ctest runs these with PYTHONPATH=<build>/python and VOLSAMPLE_CLI=<build>/volsample.
By hand: PYTHONPATH=build/python VOLSAMPLE_CLI=build/volsample python3 -m pytest tests/python
"""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import volsample as vs

REPO = pathlib.Path(__file__).resolve().parents[2]


def _find_cli():
    env = os.environ.get("VOLSAMPLE_CLI")
    if env:
        return pathlib.Path(env).resolve()
    for build in ("build", "build-python"):
        p = REPO / build / "volsample"
        if p.exists():
            return p.resolve()
    return None


@pytest.fixture(scope="session")
def cli():
    """Runs the volsample CLI; returns the CompletedProcess (no check)."""
    path = _find_cli()
    if path is None or not path.exists():
        pytest.skip("the volsample CLI is not built (set VOLSAMPLE_CLI)")

    def run(*args):
        return subprocess.run([str(path), *map(str, args)], capture_output=True, text=True)

    return run


def cli_error(proc):
    """The one-line message of a failed CLI run, without the 'volsample: error: ' prefix."""
    assert proc.returncode != 0, proc.stderr
    lines = [l for l in proc.stderr.splitlines() if l.startswith("volsample: error: ")]
    assert len(lines) == 1, proc.stderr
    return lines[0][len("volsample: error: "):]


# A small scene with several primitives on an anisotropic, offset grid.
SCENE = {
    "grid": {"dims": [40, 36, 32], "origin": [-2.0, 1.0, 0.5], "spacing": [1.0, 1.25, 1.5]},
    "objects": [
        {"type": "sphere", "center": [16, 22, 22], "radius": 9},
        {"type": "box", "min": [2, 4, 3], "max": [12, 16, 20]},
        {"type": "torus", "center": [22, 26, 28], "axis": [0, 0, 1], "major": 8, "minor": 3},
        {"type": "csg", "op": "difference", "children": [
            {"type": "box", "min": [24, 2, 2], "max": [36, 14, 14]},
            {"type": "sphere", "center": [36, 14, 14], "radius": 6}]},
    ],
}


@pytest.fixture
def scene():
    return json.loads(json.dumps(SCENE))


@pytest.fixture
def scene_file(tmp_path, scene):
    p = tmp_path / "scene.json"
    p.write_text(json.dumps(scene))
    return p


def torus_mesh(major=1.0, minor=0.4, nu=48, nv=24):
    """A closed triangulated torus (vertices (n, 3) float64, faces (m, 3) int64)."""
    u = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    v = np.linspace(0, 2 * np.pi, nv, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    x = (major + minor * np.cos(vv)) * np.cos(uu)
    y = (major + minor * np.cos(vv)) * np.sin(uu)
    z = minor * np.sin(vv)
    verts = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = i * nv + j
    b = ((i + 1) % nu) * nv + j
    c = ((i + 1) % nu) * nv + (j + 1) % nv
    d = i * nv + (j + 1) % nv
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                            np.stack([a, c, d], -1).reshape(-1, 3)])
    return verts, faces.astype(np.int64)


def write_off(path, verts, faces):
    with open(path, "w") as f:
        f.write(f"OFF\n{len(verts)} {len(faces)} 0\n")
        for p in verts:
            f.write("%.17g %.17g %.17g\n" % tuple(p))
        for t in faces:
            f.write("3 %d %d %d\n" % tuple(t))
    return path


@pytest.fixture
def torus():
    return torus_mesh()


@pytest.fixture
def torus_off(tmp_path, torus):
    return write_off(tmp_path / "torus.off", *torus)
