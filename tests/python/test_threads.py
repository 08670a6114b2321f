"""The GIL is released during long calls; progress; threads=."""

import os
import resource
import signal
import threading
import time

import numpy as np
import pytest

import volsample as vs


def scene(n=96, objects=2):
    objs = [{"type": "sphere", "center": [n / 2, n / 2, n / 2], "radius": n / 3},
            {"type": "torus", "center": [n / 2, n / 2, n / 2], "axis": [1, 0, 0],
             "major": n / 3, "minor": n / 10}]
    return {"grid": {"dims": [n, n, n]}, "model": "paper", "dtype": "float32",
            "objects": objs[:objects]}


def test_other_python_threads_run_during_a_call():
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.002)

    vs.voxelize(scene(32))  # the process-wide tables, outside the timed call
    t = threading.Thread(target=ticker)
    t.start()
    time.sleep(0.02)
    # A call long enough to see, whatever the machine's speed: grow the grid.
    for n in (128, 192, 256, 384, 512):
        t0 = time.perf_counter()
        vs.voxelize(scene(n))
        t1 = time.perf_counter()
        if t1 - t0 > 0.2:
            break
    stop.set()
    t.join()
    inside = [x for x in ticks if t0 <= x <= t1]
    assert t1 - t0 > 0.1, "the call is too short to show anything"
    # With the GIL held the ticker would stall for the whole call.
    gaps = np.diff([t0, *inside, t1])
    assert gaps.max() < 0.5 * (t1 - t0), (gaps.max(), t1 - t0)


def many_spheres(n=160, k=4):
    objs = [{"type": "sphere", "center": [n * (i + 0.5) / k, n * (j + 0.5) / k, n / 2],
             "radius": n / (2.5 * k)} for i in range(k) for j in range(k)]
    return {"grid": {"dims": [n, n, n]}, "dtype": "float32", "objects": objs}


def test_two_threads_voxelize_at_the_same_time():
    # Each call's own time in C++ (setup + voxelizer, wall-clock inside the
    # library). Were the GIL held, the two would run one after the other and
    # the total wall time would be at least their sum; overlapping, it is less,
    # even when other processes slow both down.
    seconds = {}
    size = {"n": 160}

    def work(name):
        v = vs.voxelize(many_spheres(size["n"]), threads=1)
        seconds[name] = v.stats["setup_seconds"] + v.stats["voxelize_seconds"]

    # Calls long enough to overlap measurably, whatever the machine's speed.
    work("warm-up")
    while seconds["warm-up"] < 0.2 and size["n"] < 640:
        size["n"] *= 2
        work("warm-up")
    threads = [threading.Thread(target=work, args=(n,)) for n in "ab"]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - t0
    assert seconds["a"] > 0.05 and seconds["b"] > 0.05, seconds
    assert wall < 0.9 * (seconds["a"] + seconds["b"]), (seconds, wall)


def test_progress_fractions_increase_per_label():
    calls = []
    v = vs.voxelize(scene(64), progress=lambda f, label: calls.append((f, label)))
    assert v.shape == (64, 64, 64)
    labels = list(dict.fromkeys(label for _, label in calls))
    # The primitives go through the object index in one pass, under one label.
    assert labels == ["2 objects"]
    for label in labels:
        fs = [f for f, l in calls if l == label]
        assert all(0.0 <= f <= 1.0 for f in fs)
        assert fs == sorted(fs) and len(set(fs)) == len(fs)
        assert fs[-1] == 1.0
    assert len(calls) > 4
    # The callback runs on the calling thread.
    ids = set()
    vs.voxelize(scene(48), progress=lambda f, l: ids.add(threading.get_ident()))
    assert ids == {threading.get_ident()}


def test_exception_in_progress_aborts_cleanly():
    calls = []

    def stop(f, label):
        calls.append(f)
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        vs.voxelize(scene(128), progress=stop)
    assert len(calls) == 1  # no call after the exception
    # The module still works afterwards.
    assert vs.voxelize(scene(32)).data.max() > 0


def test_keyboard_interrupt_stops_a_call():
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    vs.voxelize(scene(32))  # the process-wide tables, before the timer starts
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    start = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt):
            # Calls of a few tenths of a second each, until the signal arrives
            # (at most 20 s, so a lost signal fails instead of hanging).
            while time.perf_counter() - start < 20:
                vs.voxelize(scene(256), progress=lambda f, l: None)
    finally:
        timer.cancel()
    assert time.perf_counter() - start < 5, "the interrupt did not stop the call"


def test_threads_bound_the_work_and_keep_the_bytes():
    s = scene(80, objects=1)
    ref = vs.voxelize(s)
    before = resource.getrusage(resource.RUSAGE_SELF)
    t0 = time.perf_counter()
    one = vs.voxelize(s, threads=1)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_SELF)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    assert one.data.tobytes() == ref.data.tobytes()
    assert cpu < 1.3 * wall + 0.05, (cpu, wall)  # one worker thread at a time
    assert vs.voxelize(s, threads=2).data.tobytes() == ref.data.tobytes()
