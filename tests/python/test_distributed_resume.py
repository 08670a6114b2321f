"""Resumable voxelize_to_zarr runs (docs/DISTRIBUTED.md, "Resuming an interrupted run"): a run
whose client, scheduler and workers are killed at once, then resume=True in this process; a worker
killed mid-run; damaged chunks and markers redone; another scene or option refused; the state a
failed resume=True run keeps; a store written in place (FSStore). Every call bounded by a
timeout."""

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import volsample as vs

distributed = pytest.importorskip("distributed")
zarr = pytest.importorskip("zarr")

from volsample import distributed as vsd  # noqa: E402

from conftest import SCENE, torus_mesh, write_off  # noqa: E402
from distributed_support import (  # noqa: E402,F401 (client: the module's cluster fixture)
    RUN, TIMEOUT, client, in_progress, markers, new_cluster, store_files)

HERE = pathlib.Path(__file__).resolve().parent
CHUNK = 8


def run_kwargs():
    return dict(chunks=CHUNK, task_bytes=1, threads=1, timeout=TIMEOUT)


@pytest.fixture(scope="module")
def uninterrupted(client, tmp_path_factory):
    """An uninterrupted run of SCENE, as the killed run makes it (one chunk per task)."""
    out = tmp_path_factory.mktemp("whole") / "out.zarr"
    stats = {}
    vsd.voxelize_to_zarr(SCENE, out, client=client, stats=stats, **run_kwargs())
    return out, stats


@pytest.fixture(scope="module")
def killed(tmp_path_factory, uninterrupted):
    """The state of a run whose client, scheduler and workers were SIGKILLed together once some
    tasks had finished: a folder holding out.zarr's in-progress array, and no out.zarr."""
    folder = tmp_path_factory.mktemp("killed")
    scene = folder.parent / "scene.json"
    scene.write_text(json.dumps(SCENE))
    out = folder / "out.zarr"
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    proc = subprocess.Popen([sys.executable, str(HERE / "resume_run.py"), str(scene), str(out),
                             str(CHUNK)], start_new_session=True, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    total = uninterrupted[1]["tasks"]
    deadline = time.monotonic() + TIMEOUT
    try:
        while len(markers(in_progress(out))) < 3:
            assert proc.poll() is None, proc.stdout.read().decode()
            assert time.monotonic() < deadline, "no task finished in time"
            time.sleep(0.005)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the client, the scheduler and both workers
        proc.wait()
        proc.stdout.close()
    done = markers(in_progress(out))
    assert not out.exists() and 3 <= len(done) < total, (len(done), total)
    return folder


def copy_of(killed, tmp_path):
    shutil.copytree(killed, tmp_path / "k")
    return tmp_path / "k" / "out.zarr"


def assert_equals_uninterrupted(out, uninterrupted):
    assert store_files(out) == store_files(uninterrupted[0])  # every chunk, .zarray, .zattrs
    arr = zarr.open_array(str(out), mode="r")
    ref = vs.voxelize(SCENE)
    assert arr[...].tobytes(order="F") == ref.data.tobytes(order="F")
    assert arr.attrs["volsample"] == ref.metadata


def test_a_run_killed_whole_resumes_and_equals_an_uninterrupted_run(client, killed, tmp_path,
                                                                    uninterrupted):
    out = copy_of(killed, tmp_path)
    done = markers(in_progress(out))
    kept_file = None
    for m in done:
        body = json.loads((in_progress(out) / RUN / "done" / m).read_text())
        if body["chunks"]:
            kept_file = in_progress(out).joinpath(*map(str, body["chunks"][0][:3]))
            break
    assert kept_file is not None
    inode = kept_file.stat().st_ino
    stats = {}
    vsd.voxelize_to_zarr(SCENE, out, client=client, resume=True, stats=stats, **run_kwargs())
    assert_equals_uninterrupted(out, uninterrupted)
    assert stats["resumed"] and stats["tasks_kept"] == len(done) and stats["tasks_redone"] == 0
    assert stats["chunks_kept"] > 0
    assert stats["chunks_written"] == uninterrupted[1]["chunks_written"]
    for key in uninterrupted[1]:  # the other figures are all there
        assert key in stats
    # A kept chunk is the file the killed run wrote (not rewritten); no state is left.
    assert (out / kept_file.relative_to(in_progress(out))).stat().st_ino == inode
    assert sorted(os.listdir(out.parent)) == ["out.zarr"]


def test_damaged_chunks_and_markers_are_redone(client, killed, tmp_path, uninterrupted):
    out = copy_of(killed, tmp_path)
    folder = in_progress(out)
    done = markers(folder)
    bodies = {m: json.loads((folder / RUN / "done" / m).read_text()) for m in done}
    with_chunks = [m for m in done if bodies[m]["chunks"]]
    assert len(with_chunks) >= 2
    # One task's chunk truncated, another task's marker cut short.
    chunk = folder.joinpath(*map(str, bodies[with_chunks[0]]["chunks"][0][:3]))
    chunk.write_bytes(chunk.read_bytes()[: chunk.stat().st_size // 2])
    marker = folder / RUN / "done" / with_chunks[1]
    marker.write_bytes(marker.read_bytes()[:10])
    kept = sum(len(bodies[m]["chunks"]) for m in done) - sum(
        len(bodies[m]["chunks"]) for m in with_chunks[:2])
    stats = {}
    vsd.voxelize_to_zarr(SCENE, out, client=client, resume=True, stats=stats, **run_kwargs())
    assert_equals_uninterrupted(out, uninterrupted)
    assert stats["tasks_redone"] == 2 and stats["tasks_kept"] == len(done) - 2
    assert stats["chunks_kept"] == kept


def test_another_scene_or_option_is_refused(client, killed, tmp_path, uninterrupted):
    out = copy_of(killed, tmp_path)
    before = store_files(in_progress(out))
    other = json.loads(json.dumps(SCENE))
    other["objects"][0]["radius"] = 8.5
    cases = [
        (dict(scene=other), r"differs in the scene; resume=False replaces it"),
        (dict(dtype="float32"), r'dtype \("uint8" there, "float32" now\)'),
        (dict(model="paper"), r'model \("distance" there, "paper" now\)'),
        (dict(radius=2.0), r"radius"),
        (dict(chunks=16), r"chunks \(\[8, 8, 8\] there, \[16, 16, 16\] now\)"),
        (dict(compressor=None), r"compressor"),
        (dict(dimension_separator="."), r"dimension_separator"),
    ]
    for change, message in cases:
        kwargs = dict(run_kwargs(), **change)
        scene = kwargs.pop("scene", SCENE)
        with pytest.raises(vs.Error, match=r"out.zarr: resume=True found an interrupted run of "
                                           r"another job: .*" + message):
            vsd.voxelize_to_zarr(scene, out, client=client, resume=True, **kwargs)
    assert store_files(in_progress(out)) == before  # refused before any work
    # resume=False replaces the interrupted run: nothing kept.
    stats = {}
    vsd.voxelize_to_zarr(SCENE, out, client=client, resume=False, stats=stats, **run_kwargs())
    assert_equals_uninterrupted(out, uninterrupted)
    assert stats["chunks_kept"] == 0 and not stats["resumed"]
    assert sorted(os.listdir(out.parent)) == ["out.zarr"]


def test_resume_with_nothing_there_is_a_fresh_run(client, tmp_path, uninterrupted):
    stats = {}
    out = tmp_path / "out.zarr"
    vsd.voxelize_to_zarr(SCENE, out, client=client, resume=True, stats=stats, **run_kwargs())
    assert_equals_uninterrupted(out, uninterrupted)
    assert not stats["resumed"] and stats["chunks_kept"] == 0 and stats["tasks_kept"] == 0
    with pytest.raises(vs.Error, match="resume must be True or False"):
        vsd.voxelize_to_zarr(SCENE, out, client=client, resume="yes")


def test_a_store_written_in_place_resumes(client, killed, tmp_path, uninterrupted):
    # An fsspec store (in place, no rename; its local files are not written atomically: the
    # markers' sizes and CRC-32 stand in).
    out = copy_of(killed, tmp_path)
    folder = in_progress(out)
    done = markers(folder)
    store = zarr.storage.FSStore("file://" + str(folder))
    stats = {}
    vsd.voxelize_to_zarr(SCENE, store, client=client, resume=True, stats=stats, **run_kwargs())
    assert stats["tasks_kept"] == len(done) and stats["chunks_kept"] > 0
    assert store_files(folder) == store_files(uninterrupted[0])
    assert not (folder / RUN).exists()


def test_a_failed_resumable_run_keeps_its_state_and_a_changed_file_is_refused(client, tmp_path):
    # A mesh the client parsed vanishes before the workers read it: every task fails; with
    # resume=True the run's state stays for the next call (the finished tasks' markers would).
    off = write_off(tmp_path / "gone.off", *torus_mesh())
    scene = {"grid": {"dims": [30, 30, 20], "spacing": 0.1, "origin": [-1.5, -1.5, -1]},
             "objects": [{"type": "mesh", "file": str(off)}]}
    sc = vs.Scene(scene)
    data = off.read_bytes()
    off.unlink()
    out = tmp_path / "out.zarr"
    with pytest.raises(vs.Error, match=r"out.zarr: block .*gone.off.*resume=True to go on"):
        vsd.voxelize_to_zarr(sc, out, client=client, resume=True, **run_kwargs())
    assert not out.exists() and (in_progress(out) / RUN / "run").is_file()
    # The file is back, but not the one the run started from (another modification time).
    off.write_bytes(data)
    with pytest.raises(vs.Error, match=r"differs in the files the scene names \(.*gone.off\)"):
        vsd.voxelize_to_zarr(scene, out, client=client, resume=True, **run_kwargs())
    arr = vsd.voxelize_to_zarr(scene, out, client=client, **run_kwargs())
    assert arr[...].tobytes(order="F") == vs.voxelize(scene).data.tobytes(order="F")


def test_a_worker_killed_mid_run_is_survived_byte_for_byte(tmp_path, uninterrupted):
    cluster, c = new_cluster()
    try:
        pids = c.run(os.getpid)
        victim = sorted(pids.values())[0]
        out = tmp_path / "out.zarr"
        killed = threading.Event()

        def kill_when_tasks_finish():
            deadline = time.monotonic() + TIMEOUT
            while len(markers(in_progress(out))) < 3:
                if out.exists() or time.monotonic() > deadline:
                    return  # the run is over: the test fails below
                time.sleep(0.005)
            os.kill(victim, signal.SIGKILL)
            killed.set()

        t = threading.Thread(target=kill_when_tasks_finish, daemon=True)
        t.start()
        stats = {}
        vsd.voxelize_to_zarr(SCENE, out, client=c, stats=stats, **run_kwargs())
        t.join()
        assert killed.is_set()
        assert_equals_uninterrupted(out, uninterrupted)
        assert stats["tasks"] == uninterrupted[1]["tasks"] and not stats["resumed"]
        assert sorted(os.listdir(tmp_path)) == ["out.zarr"]
    finally:
        c.close()
        cluster.close()
