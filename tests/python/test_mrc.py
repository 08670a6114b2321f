"""MRC2014 maps (.mrc, .map) written by the CLI and vs.save, read by mrcfile (Debian's
python3-mrcfile): valid, data[z, y, x] = voxel (x, y, z), voxel_size = the spacing, voxel
(0, 0, 0) at origin + nxstart * voxel_size; and read back by vs.load exactly."""

import io
import json

import numpy as np
import pytest

import volsample as vs

mrcfile = pytest.importorskip("mrcfile")


def _valid(path):
    out = io.StringIO()
    ok = mrcfile.validate(str(path), print_file=out)
    return ok, out.getvalue()


def _check_map(path, vol, mode):
    ok, report = _valid(path)
    assert ok, report
    with mrcfile.open(str(path)) as m:
        h = m.header
        assert int(h.mode) == mode
        assert (int(h.mapc), int(h.mapr), int(h.maps)) == (1, 2, 3)
        # data[z, y, x] is voxel (x, y, z), with the stored integers (uint8 as mode 6: 0..255).
        assert m.data.shape == tuple(reversed(vol.shape))
        np.testing.assert_array_equal(m.data, vol.data.transpose(2, 1, 0))
        spacing = np.linalg.norm(vol.affine[:3, :3], axis=0)
        size = m.voxel_size
        np.testing.assert_allclose([size.x, size.y, size.z], spacing, rtol=1e-6)
        start = np.array([int(h.nxstart), int(h.nystart), int(h.nzstart)])
        origin = np.array([float(h.origin.x), float(h.origin.y), float(h.origin.z)])
        # One of the two is zero, so readers that add them and ChimeraX (which prefers origin)
        # agree.
        assert not (start.any() and origin.any())
        world0 = origin + start * np.array([size.x, size.y, size.z])
        np.testing.assert_allclose(world0, vol.affine[:3, 3], rtol=1e-6, atol=1e-6)
        note = json.loads(bytes(m.extended_header).decode())
        assert note["dtype"] == str(vol.dtype) and note["volsample"] == 1
        return start, origin


@pytest.mark.parametrize("dtype,mode", [("uint8", 6), ("uint16", 6), ("float32", 2)])
def test_cli_map_is_valid_and_read_by_mrcfile(cli, scene, tmp_path, dtype, mode):
    for origin, whole in (([-2.0, 1.0, 0.5], False), ([-2.0, 2.5, 3.0], True)):
        scene["grid"]["origin"] = origin
        (tmp_path / "s.json").write_text(json.dumps(scene))
        path = tmp_path / "s.mrc"
        r = cli("voxelize", tmp_path / "s.json", "-o", path, "--dtype", dtype, "-q")
        assert r.returncode == 0, r.stderr
        vol = vs.voxelize(scene, dtype=dtype)
        start, field = _check_map(path, vol, mode)
        if whole:  # a whole number of voxels on every axis: nxstart ... hold it
            assert list(start) == [-2, 2, 2] and not field.any()
        else:
            assert not start.any()
        back = vs.load(path)
        assert back.dtype == vol.dtype
        np.testing.assert_array_equal(back.data, vol.data)
        np.testing.assert_array_equal(back.affine, vol.affine)
        assert back.metadata == vol.metadata


def test_save_writes_the_same_map_as_the_cli(cli, scene_file, scene, tmp_path):
    r = cli("voxelize", scene_file, "-o", tmp_path / "cli.map", "-q")
    assert r.returncode == 0, r.stderr
    vol = vs.voxelize(scene)
    vs.save(vol, tmp_path / "py.map")
    _check_map(tmp_path / "py.map", vol, 6)
    assert (tmp_path / "py.map").read_bytes() == (tmp_path / "cli.map").read_bytes()


def test_molecule_writes_a_valid_map(cli, tmp_path):
    (tmp_path / "w.xyz").write_text("3\nwater\nO 0 0 0\nH 0.96 0 0\nH -0.24 0.93 0\n")
    r = cli("molecule", tmp_path / "w.xyz", "-o", tmp_path / "w.mrc", "--spacing", "0.25")
    assert r.returncode == 0, r.stderr
    ok, report = _valid(tmp_path / "w.mrc")
    assert ok, report
    vol = vs.load(tmp_path / "w.mrc")
    with mrcfile.open(str(tmp_path / "w.mrc")) as m:
        np.testing.assert_array_equal(m.data, vol.data.transpose(2, 1, 0))
        assert m.data.max() > 0.1


def test_oriented_volumes_are_refused(tmp_path):
    c, s = np.cos(0.4), np.sin(0.4)
    affine = np.array([[c, -s, 0, 1], [s, c, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]], dtype=float)
    vol = vs.Volume.from_array(np.zeros((4, 5, 6), dtype=np.float32), affine)
    with pytest.raises(vs.Error, match="oriented"):
        vs.save(vol, tmp_path / "o.mrc")
    assert not (tmp_path / "o.mrc").exists()
