"""voxelize_mesh(): files and arrays, equal to `volsample voxelize MESH --res N`."""

import numpy as np
import pytest

import volsample as vs
from conftest import torus_mesh, write_off


def test_file_equals_cli(cli, torus_off, tmp_path):
    out = tmp_path / "cli.nrrd"
    proc = cli("voxelize", torus_off, "--res", 40, "-o", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    ref = vs.load(out)
    v = vs.voxelize_mesh(torus_off, res=40)
    assert v.shape == ref.shape
    assert v.data.tobytes(order="F") == ref.data.tobytes(order="F")
    np.testing.assert_allclose(v.affine, ref.affine, rtol=0, atol=1e-12)
    assert v.data.max() == 255 and v.data[0, 0, 0] == 0


def test_options_equal_cli(cli, torus_off, tmp_path):
    out = tmp_path / "cli.nrrd"
    proc = cli("voxelize", torus_off, "--spacing", 0.07, "--model", "paper", "--dtype", "uint16",
               "--solid", "false", "--thickness", 0.1, "-o", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    ref = vs.load(out)
    v = vs.voxelize_mesh(torus_off, spacing=0.07, model="paper", dtype="uint16", solid=False,
                         thickness=0.1)
    assert v.dtype == np.uint16
    assert v.data.tobytes(order="F") == ref.data.tobytes(order="F")


def test_arrays_equal_the_file(torus, torus_off):
    verts, faces = torus
    from_file = vs.voxelize_mesh(torus_off, res=40)
    from_arrays = vs.voxelize_mesh((verts, faces), res=40)
    assert from_arrays.data.tobytes() == from_file.data.tobytes()
    np.testing.assert_array_equal(from_arrays.affine, from_file.affine)
    # float32 vertices, uint32 faces and lists work too.
    v32 = vs.voxelize_mesh((verts.astype(np.float32), faces.astype(np.uint32)), res=24)
    lists = vs.voxelize_mesh((verts.astype(np.float32).tolist(), faces.tolist()), res=24)
    assert v32.data.tobytes() == lists.data.tobytes()
    assert v32.metadata["volsample_object0_type"] == "mesh"


def test_meshio_mesh(tmp_path, torus):
    meshio = pytest.importorskip("meshio")
    verts, faces = torus
    path = tmp_path / "torus.obj"
    meshio.write_points_cells(str(path), verts, [("triangle", faces)])
    m = meshio.read(str(path))
    ref = vs.voxelize_mesh((verts, faces), res=32)
    from_pair = vs.voxelize_mesh((m.points, m.cells_dict["triangle"]), res=32)
    from_mesh = vs.voxelize_mesh(m, res=32)
    from_file = vs.voxelize_mesh(path, res=32)  # assimp reads meshio's OBJ
    for v in (from_pair, from_mesh, from_file):
        np.testing.assert_array_equal(v.data, ref.data)


def test_region_of_a_mesh(torus):
    whole = vs.voxelize_mesh(torus, res=32)
    part = vs.voxelize_mesh(torus, res=32, region=((5, 6, 2), (30, 20, 12)))
    np.testing.assert_array_equal(part.data, whole.data[5:30, 6:20, 2:12])


def test_open_mesh_warns_about_degenerate_triangles(tmp_path):
    verts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 2, 0]], float)
    faces = np.array([[0, 1, 2], [1, 3, 2], [4, 4, 1]])  # the last one is degenerate
    with pytest.warns(UserWarning, match="degenerate"):
        v = vs.voxelize_mesh((verts, faces), res=16)
    assert v.stats["warnings"] and "degenerate" in v.stats["warnings"][0]
    assert v.data.max() > 0


BAD_ARRAYS = [
    (lambda v, f: (np.where(np.arange(len(v))[:, None] == 3, np.nan, v), f),
     "mesh: vertex 3 has a non-finite coordinate"),
    (lambda v, f: (v, np.where(f == 7, len(v) + 5, f)), "has vertex index 1157 (the mesh has 1152"),
    (lambda v, f: (v, np.where(f == 7, -1, f)), "has vertex index -1"),
    (lambda v, f: (v[:, :2], f), "vertices must be an (n, 3) array"),
    (lambda v, f: (v, f[:, :2]), "faces must be an (m, 3) array"),
    (lambda v, f: (v, f.astype(float)), "faces must be an (m, 3) array of integer"),
    (lambda v, f: (v.astype(str), f), "vertices must be an (n, 3) array of numbers"),
    (lambda v, f: (v, np.zeros((0, 3), int)), "no triangles"),
    (lambda v, f: ([[0, 0], [1, 2, 3]], f), "mesh: vertices: not an array"),
    (lambda v, f: (v,), "mesh must be a file path or a (vertices, faces) pair"),
    (lambda v, f: 42, "mesh must be a file path or a (vertices, faces) pair"),
]


@pytest.mark.parametrize("make,message", BAD_ARRAYS)
def test_bad_arrays_raise_error(torus, make, message):
    with pytest.raises(vs.Error) as e:
        vs.voxelize_mesh(make(*torus), res=16)
    assert message in str(e.value)


def test_bad_options(torus, torus_off, cli, tmp_path):
    with pytest.raises(vs.Error, match="exactly one of --res N or --spacing S"):
        vs.voxelize_mesh(torus, res=16, spacing=0.1)
    with pytest.raises(vs.Error, match="exactly one"):
        vs.voxelize_mesh(torus)
    with pytest.raises(vs.Error, match="res must be an integer"):
        vs.voxelize_mesh(torus, res=16.5)
    with pytest.raises(vs.Error, match="--spacing must be a positive number"):
        vs.voxelize_mesh(torus, spacing=float("nan"))
    with pytest.raises(vs.Error, match="solid must be"):
        vs.voxelize_mesh(torus, res=16, solid="maybe")
    # A missing file: the CLI's message.
    missing = tmp_path / "missing.off"
    proc = cli("voxelize", missing, "--res", 16, "-o", tmp_path / "x.nrrd")
    with pytest.raises(vs.Error) as e:
        vs.voxelize_mesh(missing, res=16)
    assert str(e.value) == __import__("conftest").cli_error(proc)
