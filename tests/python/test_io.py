"""load() / save(): every format by extension; NIfTI read back by nibabel."""

import os

import numpy as np
import pytest

import volsample as vs


@pytest.fixture
def vol(scene):
    return vs.voxelize(scene)


@pytest.mark.parametrize("dtype,slope", [("uint8", 1 / 255), ("uint16", 1 / 65535),
                                         ("float32", 1.0)])
def test_nifti_round_trip_read_by_nibabel(scene, tmp_path, dtype, slope):
    nib = pytest.importorskip("nibabel")
    v = vs.voxelize(scene, dtype=dtype)
    path = tmp_path / "v.nii.gz"
    vs.save(v, path)
    img = nib.load(str(path))
    np.testing.assert_allclose(img.affine, v.affine, rtol=0, atol=1e-6)
    assert img.shape == v.shape
    assert np.asarray(img.dataobj.get_unscaled()).dtype == np.dtype(dtype)
    np.testing.assert_allclose(img.dataobj.slope, slope, rtol=1e-6)  # nibabel moves scl_slope here
    np.testing.assert_allclose(img.get_fdata(), v.density(), rtol=0, atol=1e-6)
    # And back into volsample: same voxels, same dtype.
    back = vs.load(path)
    assert back.dtype == v.dtype
    np.testing.assert_array_equal(back.data, v.data)
    np.testing.assert_allclose(back.affine, v.affine, rtol=0, atol=1e-6)


@pytest.mark.parametrize("encoding", ["gzip", "raw"])
def test_nrrd_round_trip(vol, tmp_path, encoding):
    path = tmp_path / "v.nrrd"
    vs.save(vol, str(path), encoding=encoding)
    back = vs.load(path)
    np.testing.assert_array_equal(back.data, vol.data)
    np.testing.assert_array_equal(back.affine, vol.affine)
    assert back.metadata["volsample_model"] == "distance"
    assert back.stats is None and vol.stats["band_voxels"] > 0
    raw = path.read_bytes()
    assert (b"encoding: raw" in raw) == (encoding == "raw")


def test_vdb_round_trip(vol, tmp_path):
    path = tmp_path / "v.vdb"
    vs.save(vol, path)
    back = vs.load(path)
    np.testing.assert_allclose(back.density(), vol.density(), atol=1e-6)


def test_unknown_extension_is_an_error_and_no_file(vol, tmp_path):
    path = tmp_path / "v.xyz"
    with pytest.raises(vs.Error) as e:
        vs.save(vol, path)
    assert str(path) in str(e.value) and ".nrrd" in str(e.value)
    assert not path.exists()
    assert os.listdir(tmp_path) == []


def test_format_list_is_the_registrys_zarr_included(vol, tmp_path):
    from volsample import _core, distributed, formats

    listed = formats.volume_formats()
    names = [name for name, _, _ in listed]
    assert names.count("Zarr") == 1 and len(listed) == len(_core._formats())
    assert ("NRRD", (".nrrd",), True) in listed
    assert ("Zarr", (".zarr", ".ome.zarr"), True) in listed
    assert ("NIfTI-1 header/image pair", (".hdr", ".hdr.gz"), False) in listed
    assert formats.output_suffixes() == (
        ".nrrd", ".nii", ".nii.gz", ".vdb", ".mrc", ".map", ".zarr", ".ome.zarr"
    )
    assert ("MRC2014", (".mrc", ".map"), True) in listed
    assert ".hdr" in formats.input_suffixes() and ".hdr" not in formats.output_suffixes()
    assert distributed.SUFFIXES == formats.output_suffixes()
    # Every C++ format the list names really saves and loads by its extension.
    for name, exts, writable in listed:
        if writable:
            path = tmp_path / ("v" + exts[-1])
            vs.save(vol, path)
            np.testing.assert_allclose(vs.load(path).density(), vol.density(), atol=1e-6)
    # The format's own option, checked by the C++ registry.
    with pytest.raises(vs.Error, match='encoding must be "gzip" or "raw" \\(got "zip"\\)'):
        vs.save(vol, tmp_path / "w.nrrd", encoding="zip")
    assert not (tmp_path / "w.nrrd").exists()
    assert ".nii.gz" in vs.save.__doc__ and ".zarr" in vs.save.__doc__
    assert ".hdr" in vs.load.__doc__


def test_load_errors_name_the_file(cli, tmp_path):
    missing = tmp_path / "missing.nrrd"
    with pytest.raises(vs.Error) as e:
        vs.load(missing)
    assert str(missing) in str(e.value)
    assert str(e.value) == __import__("conftest").cli_error(cli("info", missing))
    junk = tmp_path / "junk.nii"
    junk.write_bytes(b"not a nifti file at all" * 3)
    with pytest.raises(vs.Error, match="junk.nii"):
        vs.load(junk)
    with pytest.raises(vs.Error, match="path must be a path"):
        vs.load(3)


def test_from_array(tmp_path):
    a = np.zeros((5, 6, 7), np.uint16)
    a[1, 2, 3] = 65535
    aff = np.diag([0.5, 2.0, 3.0, 1.0])
    aff[:3, 3] = [10, 20, 30]
    v = vs.Volume.from_array(a, aff, metadata={"source": "test", "n": 3})
    assert v.dtype == np.uint16 and v.shape == (5, 6, 7)
    np.testing.assert_array_equal(v.data, a)
    assert not np.shares_memory(v.data, a)  # from_array copies
    np.testing.assert_array_equal(v.affine, aff)
    assert v.metadata == {"source": "test", "n": "3"}
    assert v.density()[1, 2, 3] == 1.0
    vs.save(v, tmp_path / "a.nrrd")
    back = vs.load(tmp_path / "a.nrrd")
    np.testing.assert_array_equal(back.data, a)
    np.testing.assert_array_equal(back.affine, aff)
    # C-ordered float64 input: float32, same values and indexing.
    b = np.arange(60, dtype=np.float64).reshape(3, 4, 5)
    vb = vs.Volume.from_array(b, origin=(1, 2, 3), spacing=0.25)
    assert vb.dtype == np.float32
    np.testing.assert_array_equal(vb.data, b)
    assert vb.origin == (1.0, 2.0, 3.0) and vb.spacing == (0.25, 0.25, 0.25)


@pytest.mark.parametrize("args,message", [
    ((np.zeros((4, 4)),), "expected a 3D array"),
    ((np.zeros((2, 2, 2), complex),), "unsupported dtype"),
    ((np.zeros((2, 2, 2)), np.eye(3)), "affine must be 4x4"),
    ((np.zeros((2, 2, 2)), [[1, 0.5, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
     "not perpendicular"),
    ((np.zeros((2, 2, 2)), np.diag([1, 0, 1, 1])), "zero length"),
    ((np.zeros((2, 2, 2)), np.diag([1, 1, 1, 2])), "last row"),
])
def test_from_array_errors(args, message):
    with pytest.raises(vs.Error, match=message):
        vs.Volume.from_array(*args)


def test_metadata_can_be_replaced(vol, tmp_path):
    md = vol.metadata
    md["extra"] = "1"
    assert "extra" not in vol.metadata  # a copy
    vol.metadata = {**md, "note": 2.5}
    assert vol.metadata["note"] == "2.5"
    vs.save(vol, tmp_path / "m.nrrd")
    assert vs.load(tmp_path / "m.nrrd").metadata["note"] == "2.5"


@pytest.mark.parametrize("suffix", [".nrrd", ".nii.gz", ".vdb"])
def test_compression_changes_bytes_not_voxels(vol, tmp_path, suffix):
    sizes = {}
    for setting in ["fast", "default", "best", 1, 9]:
        path = tmp_path / f"v_{setting}{suffix}"
        vs.save(vol, path, compression=setting)
        sizes[setting] = path.stat().st_size
        back = vs.load(path)
        np.testing.assert_allclose(back.density(), vol.density(), rtol=0, atol=1e-6)
    if suffix != ".vdb":
        assert sizes["best"] <= sizes["fast"]
    with pytest.raises(vs.Error, match="compression must be"):
        vs.save(vol, tmp_path / ("w" + suffix), compression="zstd")
    assert not (tmp_path / ("w" + suffix)).exists()
