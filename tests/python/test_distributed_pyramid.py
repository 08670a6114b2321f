"""voxelize_to_zarr(levels=N): OME-Zarr pyramids on a LocalCluster of 2 worker processes. Every
file of the group (metadata and chunks) equals what `volsample voxelize --levels N` and
vs.save(vs.voxelize(scene, levels=N)) write; zarr-python opens it; a run killed whole resumes to
the same bytes; bad requests are refused before any work. Every call bounded by a timeout."""

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import volsample as vs

distributed = pytest.importorskip("distributed")
zarr = pytest.importorskip("zarr")
numcodecs = pytest.importorskip("numcodecs")

from volsample import distributed as vsd  # noqa: E402

from conftest import SCENE, torus_mesh, write_off  # noqa: E402
from distributed_support import (  # noqa: E402,F401 (client: the module's cluster fixture)
    RUN, TIMEOUT, client, in_progress, markers, store_files)

HERE = pathlib.Path(__file__).resolve().parent


def saved(tmp_path, scene, levels, chunks=None, name="out.ome.zarr", compression=None, **options):
    """The pyramid vs.save writes (the C++ OME-Zarr writer), in a folder of its own."""
    folder = tmp_path / "saved"
    folder.mkdir(exist_ok=True)
    out = folder / name
    vs.save(vs.voxelize(scene, levels=levels, **options), out, chunks=chunks,
            compression=compression)
    return out


def mesh_scene(tmp_path):
    off = write_off(tmp_path / "torus.off", *torus_mesh())
    return {"grid": {"dims": [46, 40, 30], "spacing": [0.08, 0.09, 0.1],
                     "origin": [-1.8, -1.7, -1.4]},
            "objects": [{"type": "mesh", "file": str(off)},
                        {"type": "segment", "a": [-1.5, -1.5, -1.0], "b": [1.5, 1.4, 1.2],
                         "radius": 0.2}]}


def test_the_group_equals_the_clis_file_for_file(client, cli, tmp_path):
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    (tmp_path / "cli").mkdir()
    want = tmp_path / "cli" / "out.ome.zarr"
    r = cli("voxelize", tmp_path / "scene.json", "-q", "--levels", "3", "--dtype", "uint16",
            "-o", want)
    assert r.returncode == 0, r.stderr
    got = tmp_path / "out.ome.zarr"
    stats = {}
    group = vsd.voxelize_to_zarr(SCENE, got, client=client, levels=3, dtype="uint16",
                                 stats=stats, timeout=TIMEOUT)
    files = store_files(got)
    assert files == store_files(want)  # .zgroup, .zattrs, each level's .zarray, .zattrs, chunks
    assert {".zgroup", ".zattrs", "0/.zarray", "2/.zattrs"} <= set(files)
    assert isinstance(group, zarr.hierarchy.Group)
    assert [len(stats["levels"]), stats["tasks"]] == [3, sum(l["tasks"] for l in stats["levels"])]
    assert sorted(os.listdir(tmp_path)) == ["cli", "out.ome.zarr", "scene.json"]


@pytest.mark.parametrize("case", [
    # (scene, options, chunks, compression): levels whose grids the chunks do not divide.
    ("primitives", {}, 8, None),
    ("primitives", {"model": "paper", "dtype": "float32", "filter": "gaussian"}, 16, "best"),
    ("mesh", {"dtype": "uint16"}, 8, 1),
])
def test_every_level_equals_vs_save_of_voxelize_levels(client, tmp_path, case):
    name, options, chunks, compression = case
    scene = SCENE if name == "primitives" else mesh_scene(tmp_path)
    want = saved(tmp_path, scene, 4, chunks=chunks, compression=compression, **options)
    clevel = {None: 5, "best": 9, 1: 1}[compression]
    compressor = numcodecs.Blosc(cname="lz4", clevel=clevel, shuffle=numcodecs.Blosc.SHUFFLE,
                                 blocksize=0)
    got = tmp_path / "out.ome.zarr"
    stats = {}
    vsd.voxelize_to_zarr(scene, got, chunks=chunks, client=client, levels=4, task_bytes=4096,
                         compressor=compressor, stats=stats, timeout=TIMEOUT, **options)
    assert store_files(got) == store_files(want)
    # Several tasks per level, and the coarse levels in fewer tasks than level 0.
    per = stats["levels"]
    assert per[0]["tasks"] > per[1]["tasks"] >= 1 and per[0]["tasks"] >= 4
    assert stats["chunks_written"] == sum(l["chunks_written"] for l in per) > 0
    assert stats["chunks_total"] == sum(l["chunks_total"] for l in per)
    assert [l["shape"] for l in per] == [tuple(-(-n // 2 ** k) for n in vs.Scene(scene).shape)
                                         for k in range(4)]


def test_zarr_python_opens_the_group_and_each_level_is_voxelize_on_its_grid(client, tmp_path):
    out = tmp_path / "p.ome.zarr"
    stats = {}
    group = vsd.voxelize_to_zarr(SCENE, out, chunks=(16, 8, 12), client=client, levels=3,
                                 task_bytes=4096, timeout=TIMEOUT, stats=stats)
    # plan(levels=) gives the tasks the run ran (2 workers of 1 thread: 2 slots).
    plans = vsd.plan(SCENE, (16, 8, 12), task_bytes=4096, slots=2, levels=3)
    assert [p.level for p in plans] == [0, 1, 2]
    assert [p.task_count for p in plans] == [l["tasks"] for l in stats["levels"]]
    assert [p.shape for p in plans] == [l["shape"] for l in stats["levels"]]
    ms = zarr.open_group(str(out), mode="r").attrs["multiscales"][0]
    assert ms["version"] == "0.4" and [a["name"] for a in ms["axes"]] == ["z", "y", "x"]
    assert [d["path"] for d in ms["datasets"]] == ["0", "1", "2"]
    levels = vs.voxelize(SCENE, levels=3)
    for k, v in enumerate(levels):
        arr = group[str(k)]
        assert arr.shape == v.shape[::-1] and arr.dtype == v.dtype
        assert arr.chunks == tuple(min(c, n) for c, n in zip((16, 8, 12), v.shape))[::-1]
        assert np.asarray(arr).transpose(2, 1, 0).tobytes(order="F") == v.data.tobytes(order="F")
        back = vs.load(out, level=k)
        np.testing.assert_array_equal(back.data, v.data)
        np.testing.assert_allclose(back.affine, v.affine)
        assert arr.attrs["volsample"] == v.metadata


def test_one_level_groups_and_arrays(client, cli, tmp_path):
    # .ome.zarr without levels: the CLI's one-level group; levels=1 with .zarr: one array.
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    (tmp_path / "cli").mkdir()
    r = cli("voxelize", tmp_path / "scene.json", "-q", "-o", tmp_path / "cli" / "one.ome.zarr")
    assert r.returncode == 0, r.stderr
    vsd.voxelize_to_zarr(SCENE, tmp_path / "one.ome.zarr", client=client, timeout=TIMEOUT)
    assert store_files(tmp_path / "one.ome.zarr") == store_files(tmp_path / "cli" / "one.ome.zarr")
    arr = vsd.voxelize_to_zarr(SCENE, tmp_path / "a.zarr", client=client, levels=1,
                               timeout=TIMEOUT)
    assert isinstance(arr, zarr.Array) and arr.shape == vs.Scene(SCENE).shape
    assert "affine" in arr.attrs


def test_bad_pyramids_are_refused_before_any_work(client, tmp_path):
    oriented = json.loads(json.dumps(SCENE))
    oriented["grid"]["directions"] = [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]
    cases = [
        (dict(scene=oriented, store="o.ome.zarr", levels=2), r"o.ome.zarr: OME-Zarr 0.4 cannot "
                                                             r"express an oriented grid"),
        (dict(store="x.zarr", levels=2), r"x.zarr: levels=2 writes an OME-Zarr pyramid: name the "
                                         r"store \*.ome.zarr"),
        (dict(store="p.ome.zarr", levels=0), r"levels must be None or an integer 1 to 30"),
        (dict(store="p.ome.zarr", levels=True), r"levels must be None or an integer 1 to 30"),
        (dict(store="p.ome.zarr", levels=2, compressor=numcodecs.Zstd()),
         r"an OME-Zarr pyramid takes compressor"),
        (dict(store="p.ome.zarr", levels=2, dimension_separator="."),
         r'dimension_separator "/"'),
    ]
    for kwargs, message in cases:
        scene = kwargs.pop("scene", SCENE)
        kwargs["store"] = tmp_path / kwargs["store"]
        with pytest.raises(vs.Error, match=message):
            vsd.voxelize_to_zarr(scene, client=client, timeout=TIMEOUT, **kwargs)
    assert os.listdir(tmp_path) == []
    # The CLI refuses the same oriented grid.
    with pytest.raises(vs.Error, match="oriented grid"):
        vs.voxelize(oriented, levels=2)


def test_zlib_and_raw_pyramids_read_back(client, tmp_path):
    want = vs.voxelize(SCENE, levels=2)
    for compressor in (numcodecs.Zlib(level=3), None):
        out = tmp_path / "z.ome.zarr"
        group = vsd.voxelize_to_zarr(SCENE, out, chunks=8, client=client, levels=2,
                                     compressor=compressor, timeout=TIMEOUT)
        z = json.loads((out / "1" / ".zarray").read_text())
        assert z["compressor"] == (None if compressor is None else {"id": "zlib", "level": 3})
        for k, v in enumerate(want):
            np.testing.assert_array_equal(np.asarray(group[str(k)]).transpose(2, 1, 0), v.data)
            np.testing.assert_array_equal(vs.load(out, level=k).data, v.data)


# --------------------------------------------------------------------------------------------
# Resuming a pyramid


def pyramid_kwargs():
    return dict(chunks=8, task_bytes=1, threads=1, timeout=TIMEOUT, levels=3)


def test_a_pyramid_run_killed_whole_resumes_to_the_same_bytes(client, tmp_path):
    whole = tmp_path / "whole" / "out.ome.zarr"
    whole.parent.mkdir()
    ref_stats = {}
    vsd.voxelize_to_zarr(SCENE, whole, client=client, stats=ref_stats, **pyramid_kwargs())
    assert store_files(whole) == store_files(saved(tmp_path, SCENE, 3, chunks=8))

    # The client, scheduler and workers SIGKILLed together once some tasks finished.
    folder = tmp_path / "killed"
    folder.mkdir()
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(SCENE))
    out = folder / "out.ome.zarr"
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    proc = subprocess.Popen([sys.executable, str(HERE / "resume_run.py"), str(scene), str(out),
                             "8", "3"], start_new_session=True, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + TIMEOUT
    try:
        while len(markers(in_progress(out))) < 4:
            assert proc.poll() is None, proc.stdout.read().decode()
            assert time.monotonic() < deadline, "no task finished in time"
            time.sleep(0.005)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
    done = markers(in_progress(out))
    assert not out.exists() and 4 <= len(done) < ref_stats["tasks"], (len(done), ref_stats["tasks"])

    # Another level count is another job.
    with pytest.raises(vs.Error, match=r"another job: it differs in levels \(3 there, 2 now\)"):
        vsd.voxelize_to_zarr(SCENE, out, client=client, resume=True,
                             **dict(pyramid_kwargs(), levels=2))
    # One finished task's chunk truncated: that task is redone, the others kept.
    bodies = {m: json.loads((in_progress(out) / RUN / "done" / m).read_text()) for m in done}
    with_chunks = [m for m in done if bodies[m]["chunks"]]
    assert with_chunks
    level = with_chunks[0].split("-")[0][1:]
    i, j, k = bodies[with_chunks[0]]["chunks"][0][:3]
    chunk = in_progress(out) / level / str(k) / str(j) / str(i)
    chunk.write_bytes(chunk.read_bytes()[:5])
    stats = {}
    group = vsd.voxelize_to_zarr(SCENE, out, client=client, resume=True, stats=stats,
                                 **pyramid_kwargs())
    assert store_files(out) == store_files(whole)
    assert stats["resumed"] and stats["tasks_redone"] == 1
    assert stats["tasks_kept"] == len(done) - 1 > 0 and stats["chunks_kept"] > 0
    assert stats["chunks_kept"] == sum(l["chunks_kept"] for l in stats["levels"])
    assert stats["chunks_written"] == ref_stats["chunks_written"]
    assert sorted(os.listdir(folder)) == ["out.ome.zarr"]
    assert np.asarray(group["2"]).any()


def test_a_mesh_shortcut_pyramid_equals_the_clis(client, cli, tmp_path):
    off = write_off(tmp_path / "torus.off", *torus_mesh())
    (tmp_path / "cli").mkdir()
    want = tmp_path / "cli" / "t.ome.zarr"
    r = cli("voxelize", off, "--res", "40", "-q", "--levels", "3", "-o", want)
    assert r.returncode == 0, r.stderr
    got = tmp_path / "t.ome.zarr"
    vsd.voxelize_to_zarr(vs.Scene.from_mesh(off, res=40), got, chunks=128, client=client,
                         levels=3, timeout=TIMEOUT)
    assert store_files(got) == store_files(want)


def test_a_store_object_is_written_in_place(client, tmp_path):
    want = saved(tmp_path, SCENE, 3, chunks=8, name="fs.ome.zarr")
    folder = tmp_path / "fs.ome.zarr"
    store = zarr.storage.FSStore("file://" + str(folder))
    group = vsd.voxelize_to_zarr(SCENE, store, chunks=8, client=client, levels=3, task_bytes=4096,
                                 timeout=TIMEOUT)
    assert store_files(folder) == store_files(want)
    assert not (folder / RUN).exists()
    np.testing.assert_array_equal(np.asarray(group["1"]).transpose(2, 1, 0),
                                  vs.voxelize(SCENE, levels=2)[1].data)


# --------------------------------------------------------------------------------------------
# The chunk writer: the C++ encoder (local folders) against numcodecs


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float32"])
def test_the_cpp_chunk_writer_stores_numcodecs_bytes(tmp_path, dtype):
    from volsample import distributed_store as store

    rng = np.random.default_rng(7)
    shape, chunks, lo, hi = (21, 17, 13), (8, 6, 5), (8, 6, 5), (21, 17, 13)
    data = np.zeros(tuple(h - l for l, h in zip(lo, hi)), dtype=dtype, order="F")
    data[:7, 2:9, 1:] = rng.integers(0, 200, size=(7, 7, 7)).astype(dtype)
    data[9:, 0, 0] = 3  # an edge chunk with few values
    if dtype == "float32":
        data[8:, 7:, :4] = -0.0  # counts as 0: not stored, as zarr has it
    for compressor in (numcodecs.Blosc(cname="lz4", clevel=5, shuffle=1, blocksize=0),
                       numcodecs.Blosc(cname="lz4", clevel=9, shuffle=1, blocksize=0),
                       numcodecs.Zlib(level=4), None):
        for level, separator in ((None, "/"), (None, "."), (2, "/")):
            layout = store.Layout(shape, chunks, dtype, compressor, separator, level=level)
            assert layout.cpp_codec is not None
            got = {}
            for cpp in (True, False):
                root = tmp_path / f"{cpp}-{level}-{separator}-{id(compressor)}"
                files = store.LocalDir(str(root))
                files.start()
                stale = root / layout.key((2, 2, 2)).replace("/", os.sep)  # all 0 in data
                stale.parent.mkdir(parents=True, exist_ok=True)
                stale.write_bytes(b"old")
                marks = store.write_chunks(files, layout, data, lo, hi, resumed=True, cpp=cpp)
                assert not stale.exists()  # an all-zero chunk's old file goes
                files.remove_run_state()
                got[cpp] = (marks, store_files(root))
            assert got[True] == got[False]
            assert 0 < len(got[True][0]) < len(layout.chunk_indices(lo, hi))
    assert store.Layout(shape, chunks, dtype, numcodecs.Zstd(), "/").cpp_codec is None


def test_scene_level_is_voxelize_levels(tmp_path):
    sc = vs.Scene(SCENE)
    levels = vs.voxelize(SCENE, levels=3, dtype="float32")
    for k, v in enumerate(levels):
        whole = sc.voxelize(level=k, dtype="float32")
        assert whole.shape == v.shape and whole.data.tobytes() == v.data.tobytes()
        np.testing.assert_array_equal(whole.affine, v.affine)
        assert sc.metadata(level=k, dtype="float32") == v.metadata
        reach = sc.reach(level=k)
        assert np.all(reach[:, 1] <= np.array(v.shape)) and np.all(reach[:, 1] > reach[:, 0])
    block = sc.voxelize(level=1, region=((4, 2, 0), (12, 18, 16)))
    np.testing.assert_array_equal(block.data, vs.voxelize(SCENE, levels=2)[1].data[4:12, 2:18, :])
    with pytest.raises(vs.Error, match="region"):
        sc.voxelize(level=2, region=((0, 0, 0), (40, 36, 32)))  # level 0's extent
    with pytest.raises(vs.Error, match="level must be 0 to 29"):
        sc.voxelize(level=-1)
    oriented = json.loads(json.dumps(SCENE))
    oriented["grid"]["directions"] = [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]
    with pytest.raises(vs.Error, match="oriented grid"):
        vs.Scene(oriented).reach(level=1)
    assert vs.Scene(oriented).reach(level=0).shape[0] == len(SCENE["objects"])
