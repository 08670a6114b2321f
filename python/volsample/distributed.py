"""volsample.distributed: voxelization beyond one machine, on Dask (docs/DISTRIBUTED.md).

Two jobs, each a Dask task graph on the cluster of a ``dask.distributed.Client``:

* ``voxelize_to_zarr(scene, store, chunks, client)``: one volume too large for one machine,
  written tile by tile into a Zarr array. A voxel depends only on the geometry within the filter
  radius, so tiles need no halo exchange:

  1. the client parses the scene once (``volsample.Scene``) and asks each top-level object which
     block of the grid it can change (``Scene.reach()``, the voxelizer's own bounds: the object's
     bounds dilated by the filter support);
  2. the Zarr chunks are grouped into tasks of about ``task_bytes`` of output (tens of MB, so a
     4096³ grid makes about a thousand tasks, not millions), each task listing the objects whose
     reach meets its block: geometry is culled before anything is shipped, and groups that no
     object reaches get no task at all (their chunks stay Zarr's fill value, 0);
  3. the scene's recipe is scattered to every worker once (``client.scatter(broadcast=True)``)
     and parsed there on first use, not pickled into each task;
  4. each task voxelizes its block with ``Scene.voxelize(region=, objects=)`` (bit-identical to
     that block of the whole grid), then writes its non-empty chunks straight into the array:
     nothing is gathered on the client, and no two tasks write the same chunk;
  5. the client writes the attributes (``affine``, ``volsample``) last, then renames the
     temporary array into place (local and shared file systems).

* ``voxelize_files(paths, out_dir, res=N, client)``: the ``voxelize MESH`` shortcut over a list
  of mesh files, one task each, outputs named after the inputs; a failing mesh does not stop the
  batch, and the call says which failed (``BatchError``).

Threads: a worker runs at most ``nthreads // threads`` voxelizations at once (a per-process
semaphore), each with ``threads`` C++ threads; the default for tiles is one at a time on all the
worker's threads (the worker's other Dask threads encode and write finished chunks meanwhile),
for files one thread per file, ``nthreads`` files at a time. Either way a worker never runs more
voxelizer threads than it has Dask threads.
"""

import os
import pickle
import shutil
import sys
import threading
import time
import uuid
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import formats, zarr_io
from ._core import Error, Scene, ThreadLimit, voxelize_mesh

__all__ = ["BatchError", "Plan", "plan", "voxelize_files", "voxelize_to_zarr"]

DEFAULT_CHUNKS = (128, 128, 128)
DEFAULT_TASK_BYTES = 64 << 20
# Output formats of voxelize_files (vs.save's extensions).
SUFFIXES = formats.output_suffixes()  # the C++ registry's, then .zarr


class BatchError(Error):
    """Some files of a voxelize_files() batch failed; the others were written.

    Attributes:
        paths: one entry per input, in order: the output path, or None where it failed.
        failures: {input path: the one-line error message} for each failed file.
    """

    def __init__(self, message, paths, failures):
        super().__init__(message)
        self.paths = paths
        self.failures = failures


# --------------------------------------------------------------------------------------------
# Arguments


def _dask():
    try:
        import distributed
    except ImportError as e:  # pragma: no cover - Debian's python3-distributed is a dependency
        raise Error("volsample.distributed needs dask.distributed (Debian: python3-distributed)") from e
    return distributed


def _client(client):
    """The given client, else the current one, else a new local cluster's (it becomes current)."""
    if client is not None:
        return client
    distributed = _dask()
    try:
        return distributed.get_client()
    except ValueError:
        return distributed.Client()


def _as_scene(scene):
    return scene if isinstance(scene, Scene) else Scene(scene)


def _chunks_arg(chunks, shape):
    """3 positive integers (or one for a cube), cut to the grid."""
    if isinstance(chunks, (int, np.integer)) and not isinstance(chunks, bool):
        chunks = (chunks,) * 3
    try:
        c = tuple(chunks)
        ok = len(c) == 3 and all(
            isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v > 0 for v in c
        )
    except TypeError:
        ok = False
    if not ok:
        raise Error(f"chunks must be 3 positive integers (cx, cy, cz) (got {chunks!r})")
    return tuple(int(min(v, n)) for v, n in zip(c, shape))


def _threads_arg(threads, what="threads"):
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 0:
        raise Error(f"{what} must be None or an integer >= 0 (got {threads!r})")
    return int(threads) or None


def _show_progress(progress):
    if progress is None:  # interactive use: a terminal or a notebook
        return sys.stdout.isatty() or "ipykernel" in sys.modules
    return bool(progress)


def _wait(futures, progress, timeout, what):
    """Waits for every future (finished or failed); a volsample.Error after `timeout` seconds."""
    if not futures:
        return
    distributed = _dask()
    if _show_progress(progress) and timeout is None:
        distributed.progress(futures)
    try:
        distributed.wait(futures, timeout=timeout)
    except distributed.TimeoutError as e:
        done = sum(f.done() for f in futures)
        raise Error(f"{what}: {done} of {len(futures)} tasks finished within the timeout of "
                    f"{timeout:g} s; the rest were cancelled") from e


# --------------------------------------------------------------------------------------------
# Worker side: a scene parsed once per worker, and bounded voxelizer threads


# Scenes parsed in this process from a scatter (the tests check that it is once per worker).
parsed_scenes = 0


class _SharedScene:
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
        worker = _dask().get_worker()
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
# Planning: chunk groups and the objects that reach them


@dataclass
class Plan:
    """How voxelize_to_zarr() splits a grid into tasks (plan() makes one without a cluster).

    Attributes:
        shape, chunks: the grid and the Zarr chunk shape.
        group: chunks per task along each axis; a task's block is group * chunks voxels.
        tasks: [(lo, hi, objects)]: each task's block (chunk-aligned, the part of its group that
            some object reaches) and the indices of the objects whose reach meets it.
        chunks_total, chunks_in_tasks: the grid's chunks, and those inside some task's block.
        scene_bytes: the pickled scene recipe (shipped once to each worker).
        task_bytes_shipped: the pickled arguments of each task, summed.
    """

    shape: tuple
    chunks: tuple
    group: tuple
    tasks: list = field(repr=False)
    chunks_total: int = 0
    chunks_in_tasks: int = 0
    scene_bytes: int = 0
    task_bytes_shipped: int = 0

    @property
    def task_count(self):
        return len(self.tasks)


def _group_shape(shape, chunks, itemsize, task_bytes, min_tasks):
    """Chunks per task: grown axis by axis (the shortest block side first, so blocks stay near
    cubes and meet few objects) while a task stays within task_bytes of output and the grid still
    makes min_tasks tasks (enough for every worker)."""
    nchunks = [-(-n // c) for n, c in zip(shape, chunks)]
    group = [1, 1, 1]

    def block_bytes(g):
        return int(np.prod([min(g[a] * chunks[a], shape[a]) for a in range(3)])) * itemsize

    def tasks(g):
        return int(np.prod([-(-nchunks[a] // g[a]) for a in range(3)]))

    while True:
        growable = [a for a in range(3) if group[a] < nchunks[a]]
        if not growable:
            break
        a = min(growable, key=lambda a: (min(group[a] * chunks[a], shape[a]), a))
        trial = list(group)
        trial[a] = min(nchunks[a], 2 * group[a])
        if block_bytes(trial) > task_bytes or tasks(trial) < min_tasks:
            break
        group = trial
    return tuple(group)


def _assign(reach, shape, chunks, group):
    """[(lo, hi, objects)] per chunk group that some object reaches, vectorized over objects."""
    block = np.array([g * c for g, c in zip(group, chunks)], dtype=np.int64)
    ngroups = -(-np.asarray(shape, dtype=np.int64) // block)
    lo, hi = reach[:, 0, :], reach[:, 1, :]
    live = np.nonzero(np.all(hi > lo, axis=1))[0]
    if live.size == 0:
        return []
    glo = lo[live] // block
    ghi = (hi[live] - 1) // block
    ext = ghi - glo + 1
    count = ext.prod(axis=1)
    # One (group, object) pair per group each object's reach meets.
    obj = np.repeat(live, count)
    local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    e = np.repeat(ext, count, axis=0)
    g = np.repeat(glo, count, axis=0)
    gi = g[:, 0] + local % e[:, 0]
    gj = g[:, 1] + (local // e[:, 0]) % e[:, 1]
    gk = g[:, 2] + local // (e[:, 0] * e[:, 1])
    gid = gi + ngroups[0] * (gj + ngroups[1] * gk)
    order = np.lexsort((obj, gid))
    gid, obj = gid[order], obj[order]
    starts = np.flatnonzero(np.r_[True, gid[1:] != gid[:-1]])
    ends = np.r_[starts[1:], gid.size]
    chunk = np.asarray(chunks, dtype=np.int64)
    dims = np.asarray(shape, dtype=np.int64)
    tasks = []
    for s, t in zip(starts, ends):
        q = int(gid[s])
        gidx = np.array([q % ngroups[0], (q // ngroups[0]) % ngroups[1], q // (ngroups[0] * ngroups[1])])
        g0 = gidx * block
        g1 = np.minimum(g0 + block, dims)
        objects = obj[s:t]
        # Only the chunks of the group that the objects reach: the rest stay fill value.
        r0 = np.maximum(lo[objects].min(axis=0), g0)
        r1 = np.minimum(hi[objects].max(axis=0), g1)
        b0 = (r0 // chunk) * chunk
        b1 = np.minimum(-(-r1 // chunk) * chunk, dims)
        tasks.append((tuple(int(v) for v in b0), tuple(int(v) for v in b1), objects.astype(np.int32)))
    return tasks


def _options(model, dtype, filter, radius, sigma):
    return {k: v for k, v in dict(model=model, dtype=dtype, filter=filter, radius=radius,
                                  sigma=sigma).items() if v is not None}


def plan(scene, chunks=DEFAULT_CHUNKS, *, model=None, dtype=None, filter=None, radius=None,
         sigma=None, task_bytes=DEFAULT_TASK_BYTES, slots=1):
    """The tasks voxelize_to_zarr() would run, computed on this machine without a cluster.

    Args:
        scene, chunks, model, dtype, filter, radius, sigma, task_bytes: as for voxelize_to_zarr().
        slots: voxelizations the cluster runs at once (voxelize_to_zarr uses its workers' count);
            groups shrink, down to one chunk, so the grid makes at least 4 tasks per slot.

    Returns:
        Plan: the task blocks, their objects, and what would be shipped.
    """
    sc = _as_scene(scene)
    return _plan(sc, _chunks_arg(chunks, sc.shape), _options(model, dtype, filter, radius, sigma),
                 task_bytes, slots)


def _task_bytes_arg(task_bytes):
    if isinstance(task_bytes, bool) or not isinstance(task_bytes, (int, np.integer)) or task_bytes <= 0:
        raise Error(f"task_bytes must be a positive integer (got {task_bytes!r})")
    return int(task_bytes)


def _plan(sc, chunks, options, task_bytes, slots):
    task_bytes = _task_bytes_arg(task_bytes)
    itemsize = np.dtype(options.get("dtype", sc.dtype)).itemsize
    group = _group_shape(sc.shape, chunks, itemsize, int(task_bytes), 4 * max(1, slots))
    reach_options = {k: v for k, v in options.items() if k != "dtype"}
    tasks = _assign(sc.reach(**reach_options), sc.shape, chunks, group)
    p = Plan(tuple(sc.shape), chunks, group, tasks)
    p.chunks_total = int(np.prod([-(-n // c) for n, c in zip(sc.shape, chunks)]))
    p.chunks_in_tasks = sum(
        int(np.prod([-(-(h - l) // c) for l, h, c in zip(lo, hi, chunks)])) for lo, hi, _ in tasks
    )
    p.scene_bytes = len(pickle.dumps(_SharedScene(sc)))
    p.task_bytes_shipped = sum(len(pickle.dumps((lo, hi, objs))) for lo, hi, objs in tasks)
    return p


# --------------------------------------------------------------------------------------------
# voxelize_to_zarr


class _Target:
    """Where the tasks write: a path or URL every worker reaches, or a shared zarr store."""

    def __init__(self, store, storage_options=None):
        self.store = store
        self.storage_options = storage_options

    def open(self, mode="r+", **kwargs):
        import zarr

        if isinstance(self.store, str) and self.storage_options:
            kwargs["storage_options"] = self.storage_options
        return zarr.open_array(self.store, mode=mode, **kwargs)


def _check_store(store, storage_options=None):
    """(final path or None, target): a local path is written beside itself and renamed."""
    import zarr.storage as zs

    if isinstance(store, (str, bytes, os.PathLike)):
        path = os.fsdecode(store)
        if path.startswith("memory://"):
            raise Error(f"store {path}: an in-memory store is private to each worker process; "
                        "give a path or URL that every worker reaches")
        if "://" in path and not path.startswith("file://"):
            return None, _Target(path, storage_options)  # an object store: written in place
        path = path[len("file://"):] if path.startswith("file://") else path
        path = os.path.abspath(path)
        parent = os.path.dirname(path)
        if not os.path.isdir(parent):
            raise Error(f"store {path}: the folder {parent} does not exist")
        zarr_io.check_replaceable(path)
        return path, None
    if isinstance(store, (zs.DirectoryStore, zs.FSStore)):
        return None, _Target(store)
    raise Error(
        f"store must be a path, a URL (fsspec: s3://, gs://, ...) or a zarr DirectoryStore / "
        f"FSStore that every worker reaches (got {type(store).__name__}: an in-memory store "
        "cannot be shared by worker processes)"
    )


def _stored_chunks(arr):
    """Chunks stored in the array (zarr 2.13's nchunks_initialized misses nested chunk keys)."""
    return sum(1 for k in arr.store.keys() if not k.rsplit("/", 1)[-1].startswith("."))


def _write_block(shared, lo, hi, objects, target, options, threads):
    """A task: voxelize one block from its objects, write its non-empty chunks. Returns its
    times (wall seconds, and the worker process's CPU seconds meanwhile)."""
    t0, c0 = time.perf_counter(), time.process_time()
    _tune_malloc()
    scene = shared.get()
    t1 = time.perf_counter()
    slot, per_call = _voxelizer_slot(threads)
    with slot:
        t2, c2 = time.perf_counter(), time.process_time()
        vol = scene.voxelize(region=(lo, hi), objects=objects, threads=per_call, **options)
        t3, c3 = time.perf_counter(), time.process_time()
    # Zarr skips the chunks that are all 0 (write_empty_chunks=False): they stay fill value.
    # Opening fails if the array was removed meanwhile (the call failed).
    arr = target.open(write_empty_chunks=False)
    arr[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = vol.data
    t4, c4 = time.perf_counter(), time.process_time()
    return {"voxels": int(np.prod(vol.shape)), "parse_seconds": t1 - t0, "wait_seconds": t2 - t1,
            "voxelize_seconds": t3 - t2, "write_seconds": t4 - t3,
            "voxelize_cpu_seconds": c3 - c2, "write_cpu_seconds": c4 - c3,
            "task_cpu_seconds": c4 - c0}


def voxelize_to_zarr(scene, store, chunks=DEFAULT_CHUNKS, client=None, *, model=None, dtype=None,
                     filter=None, radius=None, sigma=None, threads=None,
                     task_bytes=DEFAULT_TASK_BYTES, compressor="default", dimension_separator="/",
                     storage_options=None, progress=None, timeout=None, stats=None):
    """Voxelize a scene into a Zarr array on a Dask cluster, tile by tile.

    Equal byte for byte to ``vs.voxelize(scene, model=, dtype=, ...).data``; chunks that hold only
    zeros are not written (Zarr's fill value stands for them), so sparse scenes stay small.

    Args:
        scene: what vs.voxelize takes (a dict, a .json path, JSON text) or a volsample.Scene
            (e.g. Scene.from_mesh(path, res=4096) for the voxelize_mesh shortcut). Files it names
            must be readable by every worker at the same path.
        store: where the array goes: a path (a local or shared file system; written under a
            temporary name beside it and renamed when complete, replacing an older Zarr array
            there), a URL that fsspec knows (s3://, gs://, ...; written in place, attributes
            last), or a zarr DirectoryStore / FSStore.
        chunks: Zarr chunk shape (cx, cy, cz), or one integer for cubes; cut to the grid.
        client: a dask.distributed Client; None uses the current one, or starts a local cluster.
        model, dtype, filter, radius, sigma: as for vs.voxelize (None: the scene's, else the
            default).
        threads: C++ threads per task; None (default) gives each task all of its worker's
            threads, one task voxelizing at a time per worker; k runs nthreads // k at a time.
        task_bytes: output bytes per task (default 64 MiB): chunks are grouped into tasks of at
            most this size, and smaller while the grid would make fewer than 4 tasks per worker.
        compressor: a numcodecs compressor, None for raw chunks, "default" for Zarr's (Blosc lz4).
        dimension_separator: "/" (default) stores chunk (i, j, k) as i/j/k, so no folder holds
            more than one axis's chunk count (a 16384³ grid of 128³ chunks is 2 million chunks);
            "." stores them flat as i.j.k, as Zarr does by default.
        storage_options: fsspec options for a URL store (credentials, endpoint).
        progress: show dask.distributed.progress; None: when interactive (a terminal, a notebook).
        timeout: seconds to wait for the tasks (default: no limit); then the rest are cancelled
            and volsample.Error is raised.
        stats: optional dict, filled with the run's figures (tasks, chunks written and empty,
            task seconds voxelizing and writing, wall and CPU, summed over tasks; bytes shipped).

    Returns:
        zarr.Array (read-only) of shape (nx, ny, nz): arr[i, j, k] is voxel (i, j, k);
        arr.attrs["affine"] the 4x4 affine as nested lists, arr.attrs["volsample"] the metadata.

    Raises:
        volsample.Error: a bad scene, option, chunk shape or store (before any work); a task's
        failure (naming its block). Nothing is left under the store's name then.
    """
    start = time.perf_counter()
    sc = _as_scene(scene)
    chunks = _chunks_arg(chunks, sc.shape)
    threads = _threads_arg(threads)
    task_bytes = _task_bytes_arg(task_bytes)
    options = _options(model, dtype, filter, radius, sigma)
    if dimension_separator not in ("/", "."):
        raise Error(f'dimension_separator must be "/" or "." (got {dimension_separator!r})')
    final, target = _check_store(store, storage_options)
    metadata = sc.metadata(**options)  # also checks the options before the cluster is touched
    client = _client(client)

    nthreads = client.nthreads()
    if not nthreads:  # an adaptive cluster may still be starting its first worker
        try:
            client.wait_for_workers(1, timeout=timeout or 60)
        except Exception:
            pass
        nthreads = client.nthreads()
        if not nthreads:
            raise Error(f"the Dask cluster at {client.scheduler.address} has no workers")
    slots = sum(max(1, n // min(threads or n, n)) for n in nthreads.values())
    p = _plan(sc, chunks, options, task_bytes, slots)
    out_dtype = np.dtype(options.get("dtype", sc.dtype))
    temporary = None
    if final is not None:
        temporary = zarr_io._temporary_beside(final)
        target = _Target(temporary)

    futures = []
    try:
        target.open(mode="w", shape=sc.shape, chunks=chunks, dtype=out_dtype, fill_value=0,
                    order="F", compressor=compressor, dimension_separator=dimension_separator)
        if p.tasks:
            shared = client.scatter(_SharedScene(sc), broadcast=True, hash=False)
            token = uuid.uuid4().hex[:8]
            futures = [
                client.submit(_write_block, shared, lo, hi, objs, target, options, threads,
                              key=f"volsample-block-{token}-{n}", pure=False)
                for n, (lo, hi, objs) in enumerate(p.tasks)
            ]
        _wait(futures, progress, timeout, final or str(store))
        results = []
        for f, (lo, hi, _) in zip(futures, p.tasks):
            if f.status == "error":
                e = f.exception()
                raise Error(f"{final or store}: block {list(lo)} to {list(hi)}: {e}") from e
            results.append(f.result())
        arr = target.open()
        arr.attrs.put({"affine": sc.affine.tolist(), "volsample": metadata})
        if temporary is not None:
            zarr_io.replace_directory(temporary, final)
            target = _Target(final)
    except BaseException:
        if futures:
            client.cancel(futures)
        if temporary is not None:
            shutil.rmtree(temporary, ignore_errors=True)
        raise

    if stats is not None:
        total = lambda key: sum(r[key] for r in results)  # noqa: E731
        written = _stored_chunks(target.open(mode="r"))
        stats.update(
            tasks=p.task_count, group=p.group, chunks=chunks, chunks_total=p.chunks_total,
            chunks_in_tasks=p.chunks_in_tasks, chunks_written=written,
            chunks_empty=p.chunks_in_tasks - written, voxels_voxelized=total("voxels"),
            scene_bytes=p.scene_bytes,
            task_bytes_shipped=p.task_bytes_shipped, workers=len(nthreads),
            voxelize_seconds=total("voxelize_seconds"), write_seconds=total("write_seconds"),
            voxelize_cpu_seconds=total("voxelize_cpu_seconds"),
            write_cpu_seconds=total("write_cpu_seconds"), task_cpu_seconds=total("task_cpu_seconds"),
            parse_seconds=total("parse_seconds"), wait_seconds=total("wait_seconds"),
            wall_seconds=time.perf_counter() - start,
        )
    return target.open(mode="r")


# --------------------------------------------------------------------------------------------
# voxelize_files


def _output_name(path, suffix):
    name = os.path.basename(os.fsdecode(path))
    stem = name.rsplit(".", 1)[0] if "." in name[1:] else name
    return stem + suffix


def _voxelize_file(path, out, mesh_options, threads, skip_existing):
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


def voxelize_files(paths, out_dir, *, res=None, spacing=None, client=None, suffix=".nrrd",
                   model=None, dtype=None, filter=None, radius=None, sigma=None, solid="auto",
                   thickness=None, threads=1, skip_existing=False, errors="raise", progress=None,
                   timeout=None, stats=None):
    """Voxelize each mesh file into its own volume, one Dask task per file.

    Each file goes through vs.voxelize_mesh (the `volsample voxelize MESH` shortcut: the grid
    fits the mesh) and vs.save; the output is out_dir/<name without extension><suffix>.

    Args:
        paths: the mesh files (a list of paths; each must be readable by the workers at the same
            path: relative ones are made absolute here).
        out_dir: folder for the outputs (created if missing).
        res, spacing, model, dtype, filter, radius, sigma, solid, thickness: as voxelize_mesh().
        client: a dask.distributed Client; None uses the current one, or starts a local cluster.
        suffix: the output format, an extension vs.save writes (volsample.formats.output_suffixes():
            ".nrrd", the default, NIfTI, OpenVDB, ".zarr", ...).
        threads: C++ threads per file (default 1: a worker voxelizes nthreads files at once).
        skip_existing: leave outputs that exist alone (resume a batch) instead of redoing them.
        errors: "raise" (default): after the whole batch, raise BatchError listing the failed
            files if any failed; "warn": issue a warning per failed file instead.
        progress: show dask.distributed.progress; None: when interactive.
        timeout: seconds to wait for the batch (default: no limit); then the rest are cancelled
            and volsample.Error is raised.
        stats: optional dict, filled with per-file seconds and the batch's wall time.

    Returns:
        list: the output paths, in the order of `paths` (with errors="warn", None where a file
        failed).

    Raises:
        volsample.Error: bad arguments, before any work (a suffix that is no format, two inputs
        with the same output name, an output folder that is a file).
        BatchError: errors="raise" and some files failed; every other file was written.
    """
    start = time.perf_counter()
    if isinstance(paths, (str, bytes, os.PathLike)) or not hasattr(paths, "__iter__"):
        raise Error(f"paths must be a list of mesh file paths (got {type(paths).__name__})")
    paths = list(paths)
    for p in paths:
        if not isinstance(p, (str, bytes, os.PathLike)):
            raise Error(f"paths must be a list of mesh file paths (got an element {p!r})")
    if suffix not in SUFFIXES:
        raise Error(f"suffix {suffix!r} is not an output format; use one of {', '.join(SUFFIXES)}")
    if errors not in ("raise", "warn"):
        raise Error(f"errors must be \"raise\" or \"warn\" (got {errors!r})")
    if (res is None) == (spacing is None):
        raise Error("give exactly one of res and spacing")
    threads = _threads_arg(threads)
    out_dir = os.path.abspath(os.fsdecode(out_dir))
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise Error(f"out_dir {out_dir} exists and is not a folder")
    inputs = [os.path.abspath(os.fsdecode(p)) for p in paths]
    outputs = [os.path.join(out_dir, _output_name(p, suffix)) for p in inputs]
    seen = {}
    for i, o in zip(inputs, outputs):
        if o in seen:
            raise Error(f"{seen[o]} and {i} would both be written to {o}; rename one")
        seen[o] = i
    os.makedirs(out_dir, exist_ok=True)
    mesh_options = dict(res=res, spacing=spacing, solid=solid, thickness=thickness,
                        **_options(model, dtype, filter, radius, sigma))

    client = _client(client)
    token = uuid.uuid4().hex[:8]
    futures = [
        client.submit(_voxelize_file, i, o, mesh_options, threads, skip_existing,
                      key=f"volsample-file-{token}-{n}", pure=False)
        for n, (i, o) in enumerate(zip(inputs, outputs))
    ]
    try:
        _wait(futures, progress, timeout, "voxelize_files")
        results = []
        for f, i in zip(futures, inputs):
            try:
                results.append(f.result())
            except Exception as e:  # the task itself died (a worker lost, a crash)
                results.append({"ok": False, "error": f"{i}: {type(e).__name__}: {e}"})
    except BaseException:
        client.cancel(futures)
        raise

    written = [o if r["ok"] else None for o, r in zip(outputs, results)]
    failures = {i: r["error"] for i, r in zip(inputs, results) if not r["ok"]}
    if stats is not None:
        stats.update(files=len(inputs), failed=len(failures),
                     skipped=sum(1 for r in results if r.get("skipped")),
                     seconds=[r.get("seconds") for r in results],
                     voxels=[r.get("voxels") for r in results],
                     wall_seconds=time.perf_counter() - start)
    if failures:
        lines = "\n".join(f"  {i}: {msg}" for i, msg in failures.items())
        message = f"{len(failures)} of {len(inputs)} mesh files failed (the others were written):\n{lines}"
        if errors == "raise":
            raise BatchError(message, written, failures)
        for i, msg in failures.items():
            warnings.warn(f"voxelize_files: {msg}", stacklevel=2)
    return written
