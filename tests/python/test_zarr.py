"""Zarr and OME-Zarr from the C++ registry: zarr-python reads what the CLI and vs.save write,
vs.load reads it back through C++, and each OME-Zarr level is `volsample voxelize` on its grid."""

import json
import os

import numpy as np
import pytest

import volsample as vs

zarr = pytest.importorskip("zarr")


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float32"])
def test_cli_zarr_is_read_by_zarr_python_as_vs_load_reads_it(cli, scene, scene_file, tmp_path,
                                                           dtype):
    out = tmp_path / "out.zarr"
    r = cli("voxelize", scene_file, "-q", "--dtype", dtype, "-o", out)
    assert r.returncode == 0, r.stderr
    arr = zarr.open(str(out), mode="r")
    vol = vs.load(out)
    assert arr.shape == vol.shape == tuple(scene["grid"]["dims"])
    assert arr.dtype == np.dtype(dtype) == vol.dtype
    assert arr.order == "F" and arr.fill_value == 0
    np.testing.assert_array_equal(arr[...], vol.data)
    np.testing.assert_array_equal(np.asarray(arr.attrs["affine"]), vol.affine)
    assert arr.attrs["volsample"] == vol.metadata
    # The same voxels as the library gives, and as NRRD stores them.
    np.testing.assert_array_equal(vol.data, vs.voxelize(scene, dtype=dtype).data)
    # A block reads only its chunks and is the block of the whole.
    part = vs.load(out, region=((3, 4, 5), (30, 20, 31)))
    np.testing.assert_array_equal(part.data, vol.data[3:30, 4:20, 5:31])
    assert part.metadata["volsample_region"] == "3 4 5 30 20 31"
    with pytest.raises(vs.Error, match="region"):
        vs.load(out, region=((0, 0, 0), (41, 1, 1)))


def test_vs_save_goes_through_cpp_and_zarr_python_reads_it(scene, tmp_path):
    vol = vs.voxelize(scene, dtype="uint16")
    vs.save(vol, tmp_path / "c.zarr", chunks=16)
    z = json.loads((tmp_path / "c.zarr" / ".zarray").read_text())
    assert z["chunks"] == [16, 16, 16] and z["dimension_separator"] == "/"
    np.testing.assert_array_equal(zarr.open(str(tmp_path / "c.zarr"), mode="r")[...], vol.data)
    # Non-cubic chunks: zarr-python writes the same layout.
    vs.save(vol, tmp_path / "p.zarr", chunks=(8, 16, 32))
    back = vs.load(tmp_path / "p.zarr")
    np.testing.assert_array_equal(back.data, vol.data)
    np.testing.assert_array_equal(back.affine, vol.affine)
    # An array zarr-python made (C order, "." separator, its own codec) reads through C++.
    zarr.open_array(str(tmp_path / "z.zarr"), mode="w", shape=vol.shape, chunks=(7, 9, 11),
                    dtype="u2", fill_value=0)[...] = vol.data
    a = zarr.open_array(str(tmp_path / "z.zarr"), mode="r+")
    a.attrs["affine"] = vol.affine.tolist()
    np.testing.assert_array_equal(vs.load(tmp_path / "z.zarr").data, vol.data)


def test_cli_ome_zarr_levels_are_voxelize_on_each_levels_grid(cli, scene, scene_file, tmp_path):
    out = tmp_path / "p.ome.zarr"
    r = cli("voxelize", scene_file, "-q", "--levels", "3", "-o", out)
    assert r.returncode == 0, r.stderr
    group = zarr.open_group(str(out), mode="r")
    ms = group.attrs["multiscales"][0]
    assert ms["version"] == "0.4"
    assert [(a["name"], a["type"]) for a in ms["axes"]] == [("z", "space"), ("y", "space"),
                                                            ("x", "space")]
    assert [d["path"] for d in ms["datasets"]] == ["0", "1", "2"]
    g = scene["grid"]
    dims, origin, h = np.array(g["dims"]), np.array(g["origin"]), np.array(g["spacing"])
    for k, d in enumerate(ms["datasets"]):
        f = 2 ** k
        scale, translation = (t[t["type"]] for t in d["coordinateTransformations"])
        np.testing.assert_allclose(scale, (f * h)[::-1])
        np.testing.assert_allclose(translation, (origin + (f - 1) * h / 2)[::-1])
        level = group[d["path"]]
        assert level.shape == tuple(-(-dims // f))[::-1]  # (z, y, x)
        sk = json.loads(json.dumps(scene))
        sk["grid"] = {"dims": [int(n) for n in -(-dims // f)],
                      "origin": list(origin + (f - 1) * h / 2), "spacing": list(f * h)}
        want = vs.voxelize(sk)
        np.testing.assert_array_equal(np.asarray(level).transpose(2, 1, 0), want.data)
        got = vs.load(out, level=k)
        np.testing.assert_array_equal(got.data, want.data)
        np.testing.assert_allclose(got.affine, want.affine)
    np.testing.assert_array_equal(vs.load(out).data, vs.voxelize(scene).data)  # level 0
    # --levels needs an .ome.zarr output.
    r = cli("voxelize", scene_file, "-q", "--levels", "2", "-o", tmp_path / "x.zarr")
    assert r.returncode != 0 and "OME-Zarr" in r.stderr
    assert not (tmp_path / "x.zarr").exists()
    assert sorted(os.listdir(tmp_path)) == ["p.ome.zarr", "scene.json"]


def test_python_levels_equal_the_clis_pyramid(cli, scene, scene_file, tmp_path):
    r = cli("voxelize", scene_file, "-q", "--levels", "3", "--dtype", "uint16", "-o",
            tmp_path / "cli.ome.zarr")
    assert r.returncode == 0, r.stderr
    levels = vs.voxelize(scene, levels=3, dtype="uint16")
    assert [v.shape for v in levels] == [(40, 36, 32), (20, 18, 16), (10, 9, 8)]
    vs.save(levels, tmp_path / "py.ome.zarr", chunks=16)
    a = zarr.open_group(str(tmp_path / "cli.ome.zarr"), mode="r")
    b = zarr.open_group(str(tmp_path / "py.ome.zarr"), mode="r")
    assert a.attrs["multiscales"][0]["datasets"] == b.attrs["multiscales"][0]["datasets"]
    for k, v in enumerate(levels):
        np.testing.assert_array_equal(np.asarray(a[str(k)]), np.asarray(b[str(k)]))
        np.testing.assert_array_equal(np.asarray(b[str(k)]).transpose(2, 1, 0), v.data)
    with pytest.raises(vs.Error, match="not on level 1's grid"):
        vs.save([levels[0], levels[2]], tmp_path / "bad.ome.zarr")
    with pytest.raises(vs.Error, match="levels= does not combine"):
        vs.voxelize(scene, levels=2, region=((0, 0, 0), (8, 8, 8)))
    assert not (tmp_path / "bad.ome.zarr").exists()


def test_zarr_errors_name_the_store(cli, tmp_path):
    with pytest.raises(vs.Error, match="missing.zarr: cannot open"):
        vs.load(tmp_path / "missing.zarr")
    r = cli("info", tmp_path / "missing.zarr")
    assert r.returncode != 0 and "missing.zarr: cannot open" in r.stderr
    # An array in a folder not named .zarr still loads (through zarr-python).
    vol = vs.voxelize({"grid": {"dims": [8, 8, 8]},
                       "objects": [{"type": "sphere", "center": [4, 4, 4], "radius": 2}]})
    vs.save(vol, tmp_path / "a.zarr")
    os.rename(tmp_path / "a.zarr", tmp_path / "plain_dir")
    np.testing.assert_array_equal(vs.load(tmp_path / "plain_dir").data, vol.data)
