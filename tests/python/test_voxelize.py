"""voxelize(): equal to the CLI byte for byte, the affine, regions, overrides."""

import json

import numpy as np
import pytest

import volsample as vs


def test_dict_path_and_cli_give_the_same_bytes(cli, scene, scene_file, tmp_path):
    out = tmp_path / "cli.nrrd"
    proc = cli("voxelize", scene_file, "-o", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    ref = vs.load(out)
    from_dict = vs.voxelize(scene)
    from_path = vs.voxelize(scene_file)
    from_text = vs.voxelize(json.dumps(scene))
    for v in (from_dict, from_path, from_text):
        assert v.dtype == np.uint8 and v.shape == (40, 36, 32)
        assert v.data.tobytes(order="F") == ref.data.tobytes(order="F")
        np.testing.assert_array_equal(v.affine, ref.affine)
    # Not trivially empty or full.
    assert 0 < np.count_nonzero(from_dict.data) < from_dict.data.size
    assert from_dict.data.max() == 255
    assert from_dict.metadata["volsample_objects"] == "4"
    assert from_dict.metadata == {k: v for k, v in ref.metadata.items() if k in from_dict.metadata}


@pytest.mark.parametrize("model,dtype,filt", [("exact", "float32", "box"),
                                              ("paper", "uint16", "gaussian"),
                                              ("point", "uint8", "bartlett")])
def test_options_override_the_scene_as_on_the_command_line(cli, scene, scene_file, tmp_path,
                                                           model, dtype, filt):
    scene["objects"] = scene["objects"][:2]  # keep exact/paper fast
    scene_file.write_text(json.dumps(scene))
    out = tmp_path / "cli.nrrd"
    proc = cli("voxelize", scene_file, "-o", out, "--quiet", "--model", model, "--dtype", dtype,
               "--filter", filt, "--radius", "2.5", "--threads", "2")
    assert proc.returncode == 0, proc.stderr
    ref = vs.load(out)
    v = vs.voxelize(scene, model=model, dtype=dtype, filter=filt, radius=2.5, threads=2)
    assert v.dtype == np.dtype(dtype) == ref.dtype
    assert v.data.tobytes(order="F") == ref.data.tobytes(order="F")
    assert v.metadata["volsample_model"] == model
    assert v.metadata["volsample_filter"] == filt


def test_scene_keys_are_used_when_no_option_is_given(scene):
    scene["model"] = "point"
    scene["dtype"] = "float32"
    v = vs.voxelize(scene)
    assert v.dtype == np.float32
    assert set(np.unique(v.data)) <= {0.0, 1.0}
    assert vs.voxelize(scene, model="distance").metadata["volsample_model"] == "distance"


def test_affine_maps_indices_to_voxel_centres(scene):
    v = vs.voxelize(scene)
    a = v.affine
    assert a.shape == (4, 4) and a.dtype == np.float64
    expected = np.diag([1.0, 1.25, 1.5, 1.0])
    expected[:3, 3] = [-2.0, 1.0, 0.5]
    np.testing.assert_array_equal(a, expected)
    # World = affine @ [i, j, k, 1]: the sphere's centre voxel is full.
    centre = np.array([16, 22, 22, 1.0])
    ijk = np.linalg.solve(a, centre)[:3]
    i, j, k = np.round(ijk).astype(int)
    assert v.data[i, j, k] == 255
    assert v.origin == (-2.0, 1.0, 0.5) and v.spacing == (1.0, 1.25, 1.5)


def test_data_is_indexed_i_j_k(scene):
    # One small sphere off-centre in x only: the data's first axis is x.
    scene["grid"] = {"dims": [30, 12, 10], "spacing": 1.0}
    scene["objects"] = [{"type": "sphere", "center": [22, 6, 5], "radius": 3}]
    v = vs.voxelize(scene)
    d = v.data
    assert d.shape == (30, 12, 10)
    assert d[22, 6, 5] == 255 and d[8, 6, 5] == 0
    assert d.flags.f_contiguous and d.strides == (1, 30, 360)


def test_density_is_the_value_mapping(scene):
    for dtype, scale in (("uint8", 255.0), ("uint16", 65535.0)):
        v = vs.voxelize(scene, dtype=dtype)
        dens = v.density()
        assert dens.dtype == np.float32 and dens.shape == v.shape
        np.testing.assert_allclose(dens, v.data.astype(np.float64) / scale, rtol=0, atol=1e-7)
    f = vs.voxelize(scene, dtype="float32")
    np.testing.assert_array_equal(f.density(), f.data)
    assert not np.shares_memory(f.density(), f.data)  # density() is a copy
    # uint8 is round(255 D) of the float32 result.
    u8 = vs.voxelize(scene, dtype="uint8")
    np.testing.assert_array_equal(u8.data, np.floor(f.data.astype(np.float64) * 255 + 0.5))


REGIONS = [((0, 0, 0), (40, 36, 32)), ((3, 5, 7), (29, 30, 21)), ((10, 0, 31), (11, 36, 32)),
           ((0, 17, 0), (40, 18, 32))]


@pytest.mark.parametrize("region", REGIONS)
def test_region_is_the_block_of_the_whole(scene, region):
    whole = vs.voxelize(scene)
    (i0, j0, k0), (i1, j1, k1) = region
    part = vs.voxelize(scene, region=region)
    assert part.shape == (i1 - i0, j1 - j0, k1 - k0)
    block = whole.data[i0:i1, j0:j1, k0:k1]
    assert part.data.tobytes(order="F") == np.asfortranarray(block).tobytes(order="F")
    # Voxel (0, 0, 0) of the region is the grid's (i0, j0, k0).
    np.testing.assert_allclose(part.affine[:, 3], whole.affine @ [i0, j0, k0, 1])
    np.testing.assert_array_equal(part.affine[:3, :3], whole.affine[:3, :3])


def test_region_forms_and_float32(scene):
    whole = vs.voxelize(scene, dtype="float32", model="exact", region=((0, 0, 0), (20, 20, 20)))
    flat = vs.voxelize(scene, dtype="float32", model="exact", region=[4, 5, 6, 16, 18, 19])
    np.testing.assert_array_equal(flat.data, whole.data[4:16, 5:18, 6:19])
    arr = vs.voxelize(scene, dtype="float32", model="exact", region=np.array([[4, 5, 6], [16, 18, 19]]))
    np.testing.assert_array_equal(arr.data, flat.data)


def test_region_matches_cli_region(cli, scene_file, tmp_path):
    out = tmp_path / "r.nrrd"
    proc = cli("voxelize", scene_file, "-o", out, "--quiet", "--region", 3, 5, 7, 29, 30, 21)
    if proc.returncode != 0 and "region" in proc.stderr and "extra" in proc.stderr.lower():
        pytest.skip("this CLI has no --region yet")
    assert proc.returncode == 0, proc.stderr
    ref = vs.load(out)
    part = vs.voxelize(scene_file, region=((3, 5, 7), (29, 30, 21)))
    assert part.data.tobytes(order="F") == ref.data.tobytes(order="F")
    np.testing.assert_array_equal(part.affine, ref.affine)


def test_numpy_values_in_the_scene_dict(scene):
    scene["objects"][0]["center"] = np.array([16.0, 22.0, 22.0])
    scene["objects"][0]["radius"] = np.float32(9.0)
    scene["grid"]["dims"] = [np.int64(40), np.int32(36), 32]
    ref = vs.voxelize(json.loads(json.dumps(SCENE_COPY)))
    assert vs.voxelize(scene).data.tobytes() == ref.data.tobytes()


from conftest import SCENE as SCENE_COPY  # noqa: E402
