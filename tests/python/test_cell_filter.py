"""filter="cell" (partial volumes, docs/PARTIAL_VOLUMES.md) from Python: vs.voxelize, the models,
vs.voxelize_mesh, every output format, labels and fractions, and volsample.distributed's byte
equality with the single-process result."""

import math

import numpy as np
import pytest

import volsample as vs

from conftest import torus_mesh, write_off

SPHERE = {"grid": {"dims": [24, 22, 20], "spacing": [1.0, 0.9, 1.1]},
          "objects": [{"type": "sphere", "center": [11.3, 9.8, 10.4], "radius": 6.1}]}


def test_voxelize_cell_is_the_fraction():
    vol = vs.voxelize(SPHERE, filter="cell", dtype="float32")
    assert vol.metadata["volsample_filter"] == "cell"
    assert "volsample_filter_radius" not in vol.metadata
    d = vol.data.astype(np.float64)
    assert d.min() >= 0.0 and d.max() == 1.0
    cell = 1.0 * 0.9 * 1.1
    partial = int(((d > 0) & (d < 1)).sum())
    assert partial > 300
    # Each partial voxel within 1e-7 (+ float32 rounding) of its fraction.
    assert abs(d.sum() * cell - 4.0 / 3.0 * math.pi * 6.1 ** 3) <= partial * 1.6e-7 * cell


def test_models_agree_and_point_stays_point_sampling():
    ref = vs.voxelize(SPHERE, filter="cell", dtype="float32").data
    for model in ("paper", "exact"):
        got = vs.voxelize(SPHERE, filter="cell", dtype="float32", model=model).data
        assert got.tobytes() == ref.tobytes()
    point = vs.voxelize(SPHERE, filter="cell", model="point").data
    assert point.tobytes() == vs.voxelize(SPHERE, model="point").data.tobytes()


def test_uint8_is_the_rounded_fraction():
    f = vs.voxelize(SPHERE, filter="cell", dtype="float32").data.astype(np.float64)
    u8 = vs.voxelize(SPHERE, filter="cell", dtype="uint8").data
    assert np.array_equal(u8, np.floor(255.0 * f + 0.5).astype(np.uint8))


def test_voxelize_mesh_cell(tmp_path):
    off = write_off(tmp_path / "torus.off", *torus_mesh())
    vol = vs.voxelize_mesh(str(off), res=24, filter="cell", dtype="float32")
    d = vol.data.astype(np.float64)
    assert d.max() <= 1.0 and d.min() >= 0.0
    sx, sy, sz = vol.spacing
    # The torus mesh (major 1, minor 0.4, 48 x 24 quads) is a polyhedron a little smaller than the
    # torus 2π² R r²: its volume within 2 %.
    assert abs(d.sum() * sx * sy * sz / (2 * math.pi ** 2 * 0.4 ** 2) - 1.0) < 0.02


def test_labels_and_fractions_add_up():
    scene = {"grid": {"dims": [16, 16, 16]},
             "objects": [{"type": "sphere", "center": [7.6, 8.2, 7.9], "radius": 4.3},
                         {"type": "box", "min": [6.2, 2.1, 3.3], "max": [14.4, 13.6, 9.1]}]}
    vol = vs.voxelize(scene, filter="cell", dtype="float32", labels=True, fractions=True)
    fr = np.asarray(vol.fractions, dtype=np.float64)
    total = fr.reshape(fr.shape[:3] + (-1,)).sum(axis=-1) if fr.ndim == 4 else None
    assert total is not None
    assert total.max() <= 1.0 + 1e-6
    inside = np.asarray(vol.data) == 1.0
    assert np.all(np.abs(total[inside] - 1.0) <= 1e-6)
    labels = np.asarray(vol.labels)
    bg = 1.0 - total
    best = np.maximum(fr[..., 0], fr[..., 1])
    clear = np.abs(best - bg) > 1e-5
    want = np.where(bg >= best, 0, np.where(fr[..., 0] >= fr[..., 1], 1, 2))
    assert np.array_equal(labels[clear & (np.abs(fr[..., 0] - fr[..., 1]) > 1e-5)],
                          want[clear & (np.abs(fr[..., 0] - fr[..., 1]) > 1e-5)])


@pytest.mark.parametrize("suffix", [".nrrd", ".nii", ".nii.gz", ".vdb", ".mrc", ".zarr",
                                    ".ome.zarr"])
def test_every_format(tmp_path, suffix):
    if suffix.endswith("zarr"):
        pytest.importorskip("zarr")
    vol = vs.voxelize(SPHERE, filter="cell", dtype="float32")
    path = tmp_path / ("out" + suffix)
    vs.save(vol, str(path))
    back = vs.load(str(path))
    assert np.array_equal(np.asarray(back.data), np.asarray(vol.data))


def test_sampled_data_is_refused(tmp_path):
    blob = vs.voxelize({"grid": {"dims": [6, 6, 6]},
                        "objects": [{"type": "sphere", "center": [3, 3, 3], "radius": 2}]})
    vs.save(blob, str(tmp_path / "blob.nrrd"))
    scene = {"grid": {"dims": [8, 8, 8]},
             "objects": [{"type": "volume", "file": str(tmp_path / "blob.nrrd")}]}
    with pytest.raises(Exception, match="cell filter does not apply to sampled data"):
        vs.voxelize(scene, filter="cell")


def test_distributed_is_byte_equal(tmp_path):
    pytest.importorskip("zarr")
    pytest.importorskip("distributed")
    from volsample import distributed as vsd
    from distributed_support import new_cluster

    scene = {"grid": {"dims": [40, 36, 30]},
             "objects": [{"type": "sphere", "center": [12.3, 11.8, 14.1], "radius": 7.2},
                         {"type": "torus", "center": [26.2, 22.7, 15.3], "axis": [0, 0.3, 1],
                          "major": 7.0, "minor": 2.1}]}
    ref = vs.voxelize(scene, filter="cell", dtype="float32")
    cluster, client = new_cluster()
    try:
        arr = vsd.voxelize_to_zarr(scene, str(tmp_path / "out.zarr"), chunks=16, client=client,
                                   filter="cell", dtype="float32", task_bytes=16 ** 3 * 4)
    finally:
        client.close()
        cluster.close()
    got = arr[...]
    assert got.tobytes(order="F") == ref.data.tobytes(order="F")
