"""volsample.distributed on a LocalCluster of 2 worker processes: byte equality with vs.voxelize,
empty chunks, task grouping and culling, the Zarr array's attributes and vs.load, batches of mesh
files with failures, and bad input. One cluster for the module; every call bounded by a timeout."""

import json
import os
import pathlib
import pickle

import numpy as np
import pytest

import volsample as vs

distributed = pytest.importorskip("distributed")
zarr = pytest.importorskip("zarr")

from volsample import distributed as vsd  # noqa: E402

from conftest import SCENE, torus_mesh, write_off  # noqa: E402

from distributed_support import TIMEOUT, client  # noqa: E402,F401 (client: a fixture)


def reference(scene, **options):
    return vs.voxelize(scene, **options)


def assert_equal_bytes(arr, vol):
    assert arr.shape == vol.shape and arr.dtype == vol.dtype
    got = arr[...]
    assert got.tobytes(order="F") == vol.data.tobytes(order="F")


def chunk_keys(path):
    """The stored chunks as "i.j.k" (volsample nests them: i/j/k)."""
    keys = set()
    for root, _, files in os.walk(path):
        for f in files:
            if not f.startswith("."):
                keys.add(".".join(pathlib.Path(os.path.relpath(os.path.join(root, f), path)).parts))
    return keys


def sparse_scene():
    # Two small spheres in opposite corners of a 64³ grid: most chunks are empty.
    return {"grid": {"dims": [64, 60, 56], "origin": [0.5, -1.0, 2.0], "spacing": 1.0},
            "objects": [{"type": "sphere", "center": [10, 9, 12], "radius": 5.5},
                        {"type": "sphere", "center": [52, 48, 44], "radius": 4.0}]}


def mesh_scene(tmp_path):
    off = write_off(tmp_path / "torus.off", *torus_mesh())
    return {"grid": {"dims": [46, 40, 30], "spacing": [0.08, 0.09, 0.1], "origin": [-1.8, -1.7, -1.4]},
            "objects": [{"type": "mesh", "file": str(off)},
                        {"type": "segment", "a": [-1.5, -1.5, -1.0], "b": [1.5, 1.4, 1.2],
                         "radius": 0.2}]}


@pytest.mark.parametrize("case", [
    # (scene, options, chunks): models, dtypes, chunk shapes that do not divide the grid.
    ("primitives", {}, (16, 13, 11)),
    ("primitives", {"model": "paper", "dtype": "uint16"}, (40, 7, 32)),
    ("primitives", {"model": "point", "dtype": "float32", "filter": "box", "radius": 2.0}, 9),
    ("two", {"model": "exact", "dtype": "float32", "filter": "gaussian"}, (16, 13, 11)),
    ("sparse", {"dtype": "float32"}, (16, 16, 16)),
    ("mesh", {}, (13, 17, 8)),
    ("mesh", {"model": "paper", "dtype": "uint16"}, (23, 20, 30)),
])
def test_zarr_equals_voxelize_byte_for_byte(client, tmp_path, case):
    name, options, chunks = case
    two = dict(SCENE, objects=SCENE["objects"][:2])  # exact: a sphere and a box stay fast
    scenes = {"primitives": SCENE, "sparse": sparse_scene(), "two": two}
    scene = scenes.get(name) or mesh_scene(tmp_path)
    out = tmp_path / "out.zarr"
    stats = {}
    arr = vsd.voxelize_to_zarr(scene, out, chunks=chunks, client=client, timeout=TIMEOUT,
                               stats=stats, **options)
    ref = reference(scene, **options)
    assert_equal_bytes(arr, ref)
    assert np.count_nonzero(ref.data) > 0
    np.testing.assert_array_equal(np.array(arr.attrs["affine"]), ref.affine)
    assert arr.attrs["volsample"] == ref.metadata
    assert stats["tasks"] >= 2 and stats["chunks_written"] >= 1
    # Nothing but the array is left beside it.
    assert sorted(os.listdir(tmp_path)) == sorted(["out.zarr"] + (["torus.off"] if name == "mesh" else []))


def test_threads_per_task_do_not_change_the_bytes(client, tmp_path):
    a = vsd.voxelize_to_zarr(SCENE, tmp_path / "a.zarr", chunks=12, client=client, threads=1,
                             timeout=TIMEOUT)
    b = vsd.voxelize_to_zarr(SCENE, tmp_path / "b.zarr", chunks=12, client=client, threads=None,
                             task_bytes=4096, timeout=TIMEOUT)
    assert a[...].tobytes() == b[...].tobytes()


def test_empty_chunks_are_not_written(client, tmp_path):
    scene = sparse_scene()
    out = tmp_path / "sparse.zarr"
    stats = {}
    arr = vsd.voxelize_to_zarr(scene, out, chunks=(16, 16, 16), client=client, stats=stats,
                               timeout=TIMEOUT)
    ref = reference(scene).data
    expected = set()
    for k in range(0, 56, 16):
        for j in range(0, 60, 16):
            for i in range(0, 64, 16):
                if ref[i:i + 16, j:j + 16, k:k + 16].any():
                    expected.add(f"{i // 16}.{j // 16}.{k // 16}")
    assert chunk_keys(out) == expected
    assert 2 <= len(expected) < stats["chunks_total"] // 4
    assert stats["chunks_written"] == len(expected)
    # Blocks no object reaches get no task: only the corners are voxelized.
    assert stats["chunks_in_tasks"] < stats["chunks_total"]
    assert arr.fill_value == 0
    assert_equal_bytes(arr, reference(scene))


def test_a_scene_without_objects_writes_no_chunk(client, tmp_path):
    scene = {"grid": {"dims": [20, 20, 20]}, "objects": []}
    arr = vsd.voxelize_to_zarr(scene, tmp_path / "e.zarr", chunks=8, client=client,
                               timeout=TIMEOUT)
    assert chunk_keys(tmp_path / "e.zarr") == set()
    assert not arr[...].any() and arr.attrs["volsample"]["volsample_objects"] == "0"


def test_load_reads_the_array_and_blocks_of_it(client, tmp_path):
    out = tmp_path / "v.zarr"
    vsd.voxelize_to_zarr(SCENE, out, chunks=(16, 16, 16), client=client, dtype="uint16",
                         timeout=TIMEOUT)
    ref = reference(SCENE, dtype="uint16")
    vol = vs.load(out)
    assert vol.dtype == np.uint16 and vol.shape == ref.shape
    assert vol.data.tobytes(order="F") == ref.data.tobytes(order="F")
    np.testing.assert_array_equal(vol.affine, ref.affine)
    assert vol.metadata == ref.metadata
    region = ((3, 20, 5), (30, 36, 9))
    block = vs.load(str(out), region=region)
    want = vs.voxelize(SCENE, dtype="uint16", region=region)
    assert block.data.tobytes(order="F") == want.data.tobytes(order="F")
    np.testing.assert_allclose(block.affine, want.affine)
    with pytest.raises(vs.Error, match="region"):
        vs.load(out, region=((0, 0, 0), (41, 1, 1)))


def test_save_and_load_zarr_round_trip(tmp_path):
    vol = vs.voxelize(SCENE, dtype="float32")
    vs.save(vol, tmp_path / "s.zarr", chunks=(8, 8, 8))
    back = vs.load(tmp_path / "s.zarr")
    assert back.data.tobytes(order="F") == vol.data.tobytes(order="F")
    np.testing.assert_array_equal(back.affine, vol.affine)
    # A Zarr array volsample did not write (no affine) is refused by name.
    zarr.open_array(str(tmp_path / "plain.zarr"), mode="w", shape=(2, 2, 2), dtype="u1")
    with pytest.raises(vs.Error, match="plain.zarr.*affine"):
        vs.load(tmp_path / "plain.zarr")


def test_tasks_are_grouped_and_geometry_is_culled():
    # 4096³ with 128³ chunks is 32768 chunks; 64 MiB tasks make hundreds of tasks, not millions.
    spheres = [{"type": "sphere", "center": [256 + 512 * i, 300 + 500 * j, 2048], "radius": 60}
               for i in range(8) for j in range(8)]
    big = {"grid": {"dims": [4096, 4096, 4096]}, "objects": spheres}
    p = vsd.plan(big, chunks=(128, 128, 128), slots=128)
    assert p.chunks_total == 32768
    assert 0 < p.task_count <= 1024
    assert np.prod(p.group) * 128 ** 3 <= 64 << 20
    # Each task ships only the spheres that reach it (a handful of 64), and the blocks that no
    # sphere reaches (most of the volume) get no task.
    assert max(len(objs) for _, _, objs in p.tasks) <= 4
    assert p.chunks_in_tasks < p.chunks_total // 4
    assert p.task_bytes_shipped / p.task_count < 600
    # The scene itself is shipped once per worker, not in the tasks.
    assert p.scene_bytes > 4000


def test_the_scene_is_scattered_once_and_tasks_stay_small(client, tmp_path):
    # Many objects make a large scene; each task still names only the few near its block.
    objects = [{"type": "sphere", "center": [4 + 8 * (n % 8), 4 + 8 * ((n // 8) % 8), 4 + 8 * (n // 64)],
                "radius": 2.5} for n in range(8 * 8 * 6)]
    scene = {"grid": {"dims": [64, 64, 48]}, "objects": objects}
    parses = lambda: sum(client.run(lambda: __import__("volsample.distributed_worker").distributed_worker.parsed_scenes).values())  # noqa: E731
    before = parses()
    stats = {}
    arr = vsd.voxelize_to_zarr(scene, tmp_path / "many.zarr", chunks=16, client=client,
                               stats=stats, timeout=TIMEOUT)
    assert_equal_bytes(arr, reference(scene))
    assert stats["tasks"] >= 8
    # The scene was parsed once on each worker (2), not once per task.
    assert 1 <= parses() - before <= 2
    assert stats["scene_bytes"] > 20000
    assert stats["task_bytes_shipped"] / stats["tasks"] < stats["scene_bytes"] / 20


def test_scene_objects_and_from_mesh(client, tmp_path, torus_off):
    sc = vs.Scene(SCENE)
    assert sc.shape == (40, 36, 32) and sc.object_count == 4
    again = pickle.loads(pickle.dumps(sc))
    assert again.shape == sc.shape
    np.testing.assert_array_equal(again.affine, vs.voxelize(SCENE).affine)
    reach = sc.reach()
    assert reach.shape == (4, 2, 3) and np.all(reach[:, 1] > reach[:, 0])

    mesh = vs.Scene.from_mesh(torus_off, res=40)
    arr = vsd.voxelize_to_zarr(mesh, tmp_path / "torus.zarr", chunks=(16, 16, 8), client=client,
                               timeout=TIMEOUT)
    assert_equal_bytes(arr, vs.voxelize_mesh(torus_off, res=40))


def test_client_none_uses_the_current_client(client, tmp_path):
    with client.as_current():
        arr = vsd.voxelize_to_zarr(SCENE, tmp_path / "c.zarr", chunks=20, timeout=TIMEOUT)
    assert_equal_bytes(arr, reference(SCENE))


def test_bad_arguments_are_named_before_any_work(client, tmp_path):
    out = tmp_path / "x.zarr"
    for chunks in [0, (8, 8), (8, 8, -1), "big", (8.5, 8, 8), True]:
        with pytest.raises(vs.Error, match="chunks must be 3 positive integers"):
            vsd.voxelize_to_zarr(SCENE, out, chunks=chunks, client=client)
    with pytest.raises(vs.Error, match="in-memory"):
        vsd.voxelize_to_zarr(SCENE, zarr.MemoryStore(), client=client)
    with pytest.raises(vs.Error, match="in-memory"):
        vsd.voxelize_to_zarr(SCENE, "memory://x.zarr", client=client)
    with pytest.raises(vs.Error, match="does not exist"):
        vsd.voxelize_to_zarr(SCENE, tmp_path / "no" / "x.zarr", client=client)
    (tmp_path / "notes.txt").write_text("keep me")
    with pytest.raises(vs.Error, match="refusing to replace"):
        vsd.voxelize_to_zarr(SCENE, tmp_path / "notes.txt", client=client)
    assert (tmp_path / "notes.txt").read_text() == "keep me"
    bad = json.loads(json.dumps(SCENE))
    bad["objects"][0]["radius"] = -1
    with pytest.raises(vs.Error, match=r"scene: objects\[0\].radius"):
        vsd.voxelize_to_zarr(bad, out, client=client)
    with pytest.raises(vs.Error, match="model"):
        vsd.voxelize_to_zarr(SCENE, out, client=client, model="nope")
    with pytest.raises(vs.Error, match="cannot open"):
        vsd.voxelize_to_zarr(tmp_path / "missing.json", out, client=client)
    with pytest.raises(vs.Error, match="task_bytes"):
        vsd.voxelize_to_zarr(SCENE, out, client=client, task_bytes=0)
    with pytest.raises(vs.Error, match="threads"):
        vsd.voxelize_to_zarr(SCENE, out, client=client, threads=-2)
    with pytest.raises(vs.Error, match="dimension_separator"):
        vsd.voxelize_to_zarr(SCENE, out, client=client, dimension_separator="-")
    assert sorted(os.listdir(tmp_path)) == ["notes.txt"]


def test_a_failing_task_leaves_no_array(client, tmp_path):
    # The client parses the scene, then the mesh file vanishes before the workers read it.
    off = write_off(tmp_path / "gone.off", *torus_mesh())
    scene = {"grid": {"dims": [30, 30, 20], "spacing": 0.1, "origin": [-1.5, -1.5, -1]},
             "objects": [{"type": "mesh", "file": str(off)}]}
    sc = vs.Scene(scene)
    off.unlink()
    (tmp_path / "old.zarr").mkdir()
    zarr.open_array(str(tmp_path / "old.zarr"), mode="w", shape=(1, 1, 1), dtype="u1")
    with pytest.raises(vs.Error, match=r"old.zarr: block .*gone.off"):
        vsd.voxelize_to_zarr(sc, tmp_path / "old.zarr", chunks=10, client=client,
                             timeout=TIMEOUT)
    # The older array is untouched and no temporary is left.
    assert sorted(os.listdir(tmp_path)) == ["old.zarr"]
    assert zarr.open_array(str(tmp_path / "old.zarr"), mode="r").shape == (1, 1, 1)


# --- voxelize_files ------------------------------------------------------------------------


@pytest.fixture
def meshes(tmp_path):
    src = tmp_path / "meshes"
    src.mkdir()
    good = [write_off(src / "torus.off", *torus_mesh()),
            write_off(src / "thin.off", *torus_mesh(1.0, 0.25, 40, 16))]
    broken = src / "broken.off"
    broken.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")  # truncated
    missing = src / "missing.stl"
    return good, broken, missing


def test_a_batch_of_files_reports_the_failures_and_writes_the_rest(client, tmp_path, meshes):
    good, broken, missing = meshes
    out = tmp_path / "out"
    with pytest.raises(vsd.BatchError) as info:
        vsd.voxelize_files([good[0], broken, good[1], missing], out, res=32, client=client,
                           timeout=TIMEOUT)
    e = info.value
    assert isinstance(e, vs.Error)
    assert set(e.failures) == {str(broken), str(missing)}
    assert "2 of 4 mesh files failed" in str(e)
    assert "broken.off" in e.failures[str(broken)] and "missing.stl" in e.failures[str(missing)]
    assert e.paths == [str(out / "torus.nrrd"), None, str(out / "thin.nrrd"), None]
    assert sorted(os.listdir(out)) == ["thin.nrrd", "torus.nrrd"]
    for mesh in good:
        got = vs.load(out / (mesh.stem + ".nrrd"))
        ref = vs.voxelize_mesh(mesh, res=32)
        assert got.data.tobytes(order="F") == ref.data.tobytes(order="F")
        np.testing.assert_allclose(got.affine, ref.affine)


@pytest.mark.parametrize("suffix", [".nii.gz", ".zarr", ".vdb"])
def test_batch_outputs_in_other_formats(client, tmp_path, meshes, suffix):
    good, _, _ = meshes
    stats = {}
    paths = vsd.voxelize_files(good, tmp_path / "o", res=24, client=client, suffix=suffix,
                               model="paper", dtype="uint16", timeout=TIMEOUT, stats=stats)
    assert paths == [str(tmp_path / "o" / (m.stem + suffix)) for m in good]
    assert stats["files"] == 2 and stats["failed"] == 0
    ref = vs.voxelize_mesh(good[0], res=24, model="paper", dtype="uint16")
    got = vs.load(paths[0])
    if suffix == ".vdb":  # D as float, sparse
        np.testing.assert_allclose(got.density(), ref.density(), atol=1e-6)
    else:
        assert got.data.tobytes(order="F") == ref.data.tobytes(order="F")


def test_batch_warn_mode_and_skip_existing(client, tmp_path, meshes):
    good, broken, _ = meshes
    with pytest.warns(UserWarning, match="broken.off"):
        paths = vsd.voxelize_files([broken, good[0]], tmp_path / "w", res=20, client=client,
                                   errors="warn", timeout=TIMEOUT)
    assert paths[0] is None and os.path.exists(paths[1])
    before = os.path.getmtime(paths[1])
    stats = {}
    vsd.voxelize_files([good[0]], tmp_path / "w", res=20, client=client, skip_existing=True,
                       timeout=TIMEOUT, stats=stats)
    assert stats["skipped"] == 1 and os.path.getmtime(paths[1]) == before


def test_batch_arguments_are_checked_first(client, tmp_path, meshes):
    good, _, _ = meshes
    with pytest.raises(vs.Error, match="suffix '.png' is not an output format"):
        vsd.voxelize_files(good, tmp_path / "o", res=16, client=client, suffix=".png")
    with pytest.raises(vs.Error, match="paths must be a list"):
        vsd.voxelize_files(str(good[0]), tmp_path / "o", res=16, client=client)
    with pytest.raises(vs.Error, match="exactly one of res and spacing"):
        vsd.voxelize_files(good, tmp_path / "o", client=client)
    other = tmp_path / "other"
    other.mkdir()
    twin = write_off(other / "torus.off", *torus_mesh())
    with pytest.raises(vs.Error, match="both be written to .*torus.nrrd"):
        vsd.voxelize_files([good[0], twin], tmp_path / "o", res=16, client=client)
    (tmp_path / "file").write_text("")
    with pytest.raises(vs.Error, match="not a folder"):
        vsd.voxelize_files(good, tmp_path / "file", res=16, client=client)
    assert not (tmp_path / "o").exists()


def test_progress_bar_when_asked(client, tmp_path, capsys):
    vsd.voxelize_to_zarr(SCENE, tmp_path / "p.zarr", chunks=16, client=client, progress=True)
    assert "100% Completed" in capsys.readouterr().out
    vsd.voxelize_to_zarr(SCENE, tmp_path / "q.zarr", chunks=16, client=client, progress=False)
    assert "Completed" not in capsys.readouterr().out
