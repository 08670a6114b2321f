"""volsample.distributed's worker side (docs/DISTRIBUTED.md, steps 4 and 5, and "Threads"): the
scene parsed once per worker process, bounded voxelizer threads, and the two kinds of task.

Guarantees: a worker never runs more voxelizer threads than it has Dask threads; a block task
writes only its own chunks, then its marker (so a marker means every chunk of the task is
stored); a file task returns its error instead of raising, so a batch goes on.
"""

import os
import sys
import threading
import time

import numpy as np

from ._core import Error, Scene, ThreadLimit, voxelize_mesh
from . import distributed_store as store


def dask():
    try:
        import distributed
    except ImportError as e:  # pragma: no cover - Debian's python3-distributed is a dependency
        raise Error("volsample.distributed needs dask.distributed (Debian: python3-distributed)") from e
    return distributed



# Scenes parsed in this process from a scatter (the tests check that it is once per worker).
parsed_scenes = 0


class SharedScene:
    """A Scene's recipe, parsed on the worker at first use (in a task thread, not in the worker's
    event loop while the scatter arrives) and then shared by every task of the worker."""

    def __init__(self, scene):
        self._state = scene.__getstate__()
        self._scene = scene
        self._lock = threading.Lock()

    def __getstate__(self):
        return self._state

    def __setstate__(self, state):
        self._state, self._scene, self._lock = state, None, threading.Lock()

    def get(self):
        global parsed_scenes
        with self._lock:
            if self._scene is None:
                scene = Scene.__new__(Scene)
                scene.__setstate__(self._state)
                self._scene = scene
                parsed_scenes += 1
        return self._scene


_slots_lock = threading.Lock()
_slots = {}
_malloc_tuned = False


def _tune_malloc():
    """Once per worker process: raise glibc's mmap and trim thresholds (mallopt).

    Dask starts workers with MALLOC_TRIM_THRESHOLD_=65536 so that freed memory goes back to the
    OS; setting it also pins glibc's mmap threshold at 128 KiB, so every chunk-sized buffer
    (Blosc's, Zarr's chunk copies: 2 MiB for a 128³ uint8 chunk) is mapped and page-faulted
    afresh. That made writing a block cost several times the CPU it costs in a plain process
    (bench/distributed_bench.py). With the mmap threshold at 64 MiB those buffers are reused from
    the heap; freed memory still goes back once more than 256 MiB is free at the heap's top.
    """
    global _malloc_tuned
    with _slots_lock:
        if _malloc_tuned:
            return
        _malloc_tuned = True
        if "MALLOC_TRIM_THRESHOLD_" not in os.environ or not sys.platform.startswith("linux"):
            return
        try:
            import ctypes

            libc = ctypes.CDLL("libc.so.6")
            M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
            libc.mallopt(M_MMAP_THRESHOLD, 64 << 20)
            libc.mallopt(M_TRIM_THRESHOLD, 256 << 20)
        except (OSError, AttributeError):  # not glibc
            pass


def _worker_nthreads():
    try:
        worker = dask().get_worker()
    except ValueError:  # not in a worker (a task function called directly)
        return os.cpu_count() or 1
    state = getattr(worker, "state", None)  # Worker.state.nthreads since distributed 2022.11
    return max(1, int(state.nthreads if state is not None else worker.nthreads))


def _voxelizer_slot(threads):
    """(semaphore, threads per call): at most nthreads // threads calls at once in this process."""
    nthreads = _worker_nthreads()
    per_call = min(threads or nthreads, nthreads)
    concurrent = max(1, nthreads // per_call)
    with _slots_lock:
        slot = _slots.get((per_call, concurrent))
        if slot is None:
            slot = _slots[(per_call, concurrent)] = threading.BoundedSemaphore(concurrent)
    return slot, per_call




# --------------------------------------------------------------------------------------------
# Tasks


def write_block(shared, lo, hi, objects, files, layout, options, threads, resumed, finished):
    """A task: voxelize one block from its objects, store its non-empty chunks, then its marker.

    On a resumed run a task the earlier run finished (`finished`: its marker was listed) first
    checks its chunks against the marker: when all are intact it keeps them and voxelizes
    nothing. Returns the task's figures (chunks stored or kept, wall seconds and the worker
    process's CPU seconds)."""
    t0, c0 = time.perf_counter(), time.process_time()
    _tune_malloc()
    if finished:
        kept = store.kept_chunks(files, layout, lo, hi)
        if kept is not None:
            return {"kept": True, "redone": False, "chunks": kept, "voxels": 0,
                    "parse_seconds": 0.0, "wait_seconds": 0.0, "voxelize_seconds": 0.0,
                    "write_seconds": 0.0, "voxelize_cpu_seconds": 0.0, "write_cpu_seconds": 0.0,
                    "task_cpu_seconds": time.process_time() - c0}
    scene = shared.get()
    t1 = time.perf_counter()
    slot, per_call = _voxelizer_slot(threads)
    with slot:
        t2, c2 = time.perf_counter(), time.process_time()
        level = {} if layout.level is None else {"level": layout.level}  # a pyramid level's grid
        vol = scene.voxelize(region=(lo, hi), objects=objects, threads=per_call, **options,
                             **level)
        t3, c3 = time.perf_counter(), time.process_time()
    # All-zero chunks are not stored: the fill value stands for them.
    stored = store.write_chunks(files, layout, vol.data, lo, hi, resumed)
    store.write_marker(files, layout, lo, hi, stored)
    t4, c4 = time.perf_counter(), time.process_time()
    return {"kept": False, "redone": bool(finished), "chunks": len(stored),
            "voxels": int(np.prod(vol.shape)), "parse_seconds": t1 - t0,
            "wait_seconds": t2 - t1, "voxelize_seconds": t3 - t2, "write_seconds": t4 - t3,
            "voxelize_cpu_seconds": c3 - c2, "write_cpu_seconds": c4 - c3,
            "task_cpu_seconds": c4 - c0}


def voxelize_file(path, out, mesh_options, threads, skip_existing):
    """A task: one mesh file to one volume file. Errors are returned, not raised, so the batch
    goes on and the client can say which file failed and why."""
    from . import save

    t0 = time.perf_counter()
    _tune_malloc()
    if skip_existing and os.path.exists(out):
        return {"ok": True, "skipped": True, "seconds": 0.0}
    try:
        slot, per_call = _voxelizer_slot(threads)
        with slot, ThreadLimit(per_call):  # the writer's parallel gzip too
            vol = voxelize_mesh(path, threads=per_call, **mesh_options)
            save(vol, out)
        return {"ok": True, "skipped": False, "seconds": time.perf_counter() - t0,
                "voxels": int(np.prod(vol.shape))}
    except Error as e:
        return {"ok": False, "error": str(e)}
    except (OSError, MemoryError) as e:
        return {"ok": False, "error": f"{path}: {type(e).__name__}: {e}"}
