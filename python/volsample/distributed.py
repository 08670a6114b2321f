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
     object reaches get no task at all (their chunks stay Zarr's fill value, 0)
     (``distributed_plan``);
  3. the scene's recipe is scattered to every worker once (``client.scatter(broadcast=True)``)
     and parsed there on first use, not pickled into each task (``distributed_worker``);
  4. each task voxelizes its block with ``Scene.voxelize(region=, objects=)`` (bit-identical to
     that block of the whole grid), then writes its non-empty chunks straight into the array, each
     one atomically, and then a marker saying the task is finished: nothing is gathered on the
     client, and no two tasks write the same chunk (``distributed_store``);
  5. the client writes the attributes (``affine``, ``volsample``) last, removes the run's state,
     then renames the in-progress array into place (local and shared file systems).

  ``resume=True`` continues an interrupted run from its markers (``distributed_store`` describes
  the state on disk and what is checked).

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
import shutil
import sys
import time
import uuid
import warnings

import numpy as np

from . import distributed_pyramid as _pyramid
from . import distributed_store as _store
from . import formats, zarr_io
from ._core import Error
from .distributed_plan import (DEFAULT_CHUNKS, DEFAULT_TASK_BYTES, Plan, as_scene, chunks_arg,
                               options_of, plan_tasks, task_bytes_arg, threads_arg)
from .distributed_plan import level_chunks as _plan_level_chunks
from .distributed_worker import SharedScene, dask as _dask, voxelize_file, write_block

__all__ = ["BatchError", "Plan", "plan", "voxelize_files", "voxelize_to_zarr"]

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
# The cluster


def _client(client):
    """The given client, else the current one, else a new local cluster's (it becomes current)."""
    if client is not None:
        return client
    distributed = _dask()
    try:
        return distributed.get_client()
    except ValueError:
        return distributed.Client()




def _show_progress(progress):
    if progress is None:  # interactive use: a terminal or a notebook
        return sys.stdout.isatty() or "ipykernel" in sys.modules
    return bool(progress)


def _run_blocks(client, sc, calls, progress, timeout, where, note):
    """Runs write_block(the scene, *args) on the cluster for each (name, label, args) of `calls`,
    the scene shipped once to every worker, and returns the results in order. A failed task is a
    volsample.Error naming its label, with `note` (how to resume) added; on any exception the
    tasks still running are cancelled."""
    futures = []
    try:
        if calls:
            shared = client.scatter(SharedScene(sc), broadcast=True, hash=False)
            token = uuid.uuid4().hex[:8]
            futures = [client.submit(write_block, shared, *args,
                                     key=f"volsample-{name}-{token}-{n}", pure=False)
                       for n, (name, _, args) in enumerate(calls)]
        try:
            _wait(futures, progress, timeout, where)
        except Error as e:
            if not note:
                raise
            raise Error(f"{e}{note}") from e
        results = []
        for f, (_, label, _) in zip(futures, calls):
            if f.status == "error":
                e = f.exception()
                raise Error(f"{where}: {label}: {e}{note}") from e
            results.append(f.result())
        return results
    except BaseException:
        if futures:
            client.cancel(futures)
        raise


def task_totals(results):
    """The stats that sum over write_block's results (voxelize_to_zarr's `stats`)."""
    def total(key):
        return sum(r[key] for r in results)

    return dict(
        chunks_written=total("chunks"),
        chunks_kept=sum(r["chunks"] for r in results if r["kept"]),
        tasks_kept=sum(1 for r in results if r["kept"]),
        tasks_redone=sum(1 for r in results if r["redone"]),
        voxels_voxelized=total("voxels"),
        **{k: total(k) for k in ("voxelize_seconds", "write_seconds", "voxelize_cpu_seconds",
                                 "write_cpu_seconds", "task_cpu_seconds", "parse_seconds",
                                 "wait_seconds")})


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




def _cluster_slots(client, threads, timeout):
    """(nthreads per worker, voxelizations the cluster runs at once)."""
    nthreads = client.nthreads()
    if not nthreads:  # an adaptive cluster may still be starting its first worker
        try:
            client.wait_for_workers(1, timeout=timeout or 60)
        except Exception:
            pass
        nthreads = client.nthreads()
        if not nthreads:
            raise Error(f"the Dask cluster at {client.scheduler.address} has no workers")
    return nthreads, sum(max(1, n // min(threads or n, n)) for n in nthreads.values())


def plan(scene, chunks=DEFAULT_CHUNKS, *, model=None, dtype=None, filter=None, radius=None,
         sigma=None, task_bytes=DEFAULT_TASK_BYTES, slots=1, levels=None):
    """The tasks voxelize_to_zarr() would run, computed on this machine without a cluster.

    Args:
        scene, chunks, model, dtype, filter, radius, sigma, task_bytes: as for voxelize_to_zarr().
        slots: voxelizations the cluster runs at once (voxelize_to_zarr uses its workers' count);
            groups shrink, down to one chunk, so the grid makes at least 4 tasks per slot.
        levels: N: the plans of an OME-Zarr pyramid's N levels (voxelize_to_zarr(levels=N)).

    Returns:
        Plan: the task blocks, their objects, and what would be shipped; with levels, a list of
        one Plan per level (Plan.level k).
    """
    sc = as_scene(scene)
    chunks = chunks_arg(chunks, sc.shape)
    options = options_of(model, dtype, filter, radius, sigma)
    if levels is None:
        return plan_tasks(sc, chunks, options, task_bytes, slots)
    n = _pyramid.levels_arg(levels, None)
    return [plan_tasks(sc, _plan_level_chunks(chunks, sc.shape, k), options, task_bytes, slots,
                       level=k) for k in range(n)]




# --------------------------------------------------------------------------------------------
# voxelize_to_zarr


def _resumable_state(files, target, fp, shape, chunks, out_dtype, where):
    """(run record, opened array) of an interrupted run of the same job in the store, or
    (None, None) when there is none; volsample.Error when it is another job's."""
    record = _store.matching_record(files, fp, where)
    if record is None:
        return None, None
    group = record.get("group")
    if not (isinstance(group, list) and len(group) == 3
            and all(isinstance(g, int) and g > 0 for g in group)):
        raise Error(f"{where}: the interrupted run's record has no valid task grouping "
                    f"(got {group!r}); resume=False replaces it")
    try:
        arr = target.open(mode="r+")
    except (ValueError, KeyError, OSError):
        return None, None  # a record without its array: start afresh
    if arr.shape != tuple(shape) or arr.chunks != tuple(chunks) or arr.dtype != out_dtype:
        raise Error(f"{where}: the interrupted run's array (shape {list(arr.shape)}, chunks "
                    f"{list(arr.chunks)}, {arr.dtype}) is not the one its run record describes; "
                    "resume=False replaces it")
    return record, arr


def voxelize_to_zarr(scene, store, chunks=DEFAULT_CHUNKS, client=None, *, model=None, dtype=None,
                     filter=None, radius=None, sigma=None, threads=None,
                     task_bytes=DEFAULT_TASK_BYTES, compressor="default", dimension_separator="/",
                     storage_options=None, resume=False, progress=None, timeout=None, stats=None,
                     levels=None):
    """Voxelize a scene into a Zarr array (or an OME-Zarr pyramid) on a Dask cluster, tile by tile.

    Equal byte for byte to ``vs.voxelize(scene, model=, dtype=, ...).data``; chunks that hold only
    zeros are not written (Zarr's fill value stands for them), so sparse scenes stay small.

    Args:
        scene: what vs.voxelize takes (a dict, a .json path, JSON text) or a volsample.Scene
            (e.g. Scene.from_mesh(path, res=4096) for the voxelize_mesh shortcut). Files it names
            must be readable by every worker at the same path.
        store: where the array goes: a path (a local or shared file system; written under the
            name .NAME.in-progress beside it and renamed when complete, replacing an older Zarr
            array there), a URL that fsspec knows (s3://, gs://, ...; written in place,
            attributes last), or a zarr DirectoryStore / FSStore (written in place).
        chunks: Zarr chunk shape (cx, cy, cz), or one integer for cubes; cut to the grid.
        client: a dask.distributed Client; None uses the current one, or starts a local cluster.
        model, dtype, filter, radius, sigma: as for vs.voxelize (None: the scene's, else the
            default).
        threads: C++ threads per task; None (default) gives each task all of its worker's
            threads, one task voxelizing at a time per worker; k runs nthreads // k at a time.
        task_bytes: output bytes per task (default 64 MiB): chunks are grouped into tasks of at
            most this size, and smaller while the grid would make fewer than 4 tasks per worker.
            A resumed run keeps the grouping of the run it continues.
        compressor: a numcodecs compressor, None for raw chunks, "default" for Zarr's (Blosc lz4).
        dimension_separator: "/" (default) stores chunk (i, j, k) as i/j/k, so no folder holds
            more than one axis's chunk count (a 16384³ grid of 128³ chunks is 2 million chunks);
            "." stores them flat as i.j.k, as Zarr does by default.
        storage_options: fsspec options for a URL store (credentials, endpoint).
        resume: False (default): start afresh, replacing an interrupted run's state. True:
            continue an interrupted run of the same job in this store (the scene, the files it
            names and every option that changes a byte must be the same, else volsample.Error
            says what differs): its finished tasks' chunks are kept when intact, the rest are
            computed; with nothing to continue, a fresh run. A resume=True run that fails keeps
            its state for the next resume=True call.
        progress: show dask.distributed.progress; None: when interactive (a terminal, a notebook).
        timeout: seconds to wait for the tasks (default: no limit); then the rest are cancelled
            and volsample.Error is raised.
        stats: optional dict, filled with the run's figures (tasks, chunks written and empty,
            chunks and tasks kept from an interrupted run, task seconds voxelizing and writing,
            wall and CPU, summed over tasks; bytes shipped). For a pyramid the counts are totals
            over the levels, and stats["levels"] lists each level's (shape, chunks, tasks,
            chunks_total, chunks_written, chunks_kept, ...).
        levels: N (1 to 30) writes an OME-Zarr 0.4 pyramid of N levels, as `volsample voxelize
            -o OUT.ome.zarr --levels N` does (the same files, byte for byte): level k on the
            grid of dims ceil(dims / 2^k), spacing 2^k h, first voxel centre origin +
            (2^k - 1) h / 2, voxelized there from the geometry (the filter in level-k voxels),
            stored (z, y, x) as group["k"]. A path or URL store must then end in .ome.zarr; one
            ending in .ome.zarr without levels is a one-level group (as the CLI writes it).
            None (default), or 1 with a .zarr name: one Zarr array as above. A pyramid takes
            compressor "default", None, numcodecs.Blosc(cname="lz4", shuffle=SHUFFLE,
            blocksize=0) or numcodecs.Zlib, dimension_separator "/", and an axis-aligned grid
            (NGFF 0.4 cannot express an oriented one: volsample.Error).

    Returns:
        zarr.Array (read-only) of shape (nx, ny, nz): arr[i, j, k] is voxel (i, j, k);
        arr.attrs["affine"] the 4x4 affine as nested lists, arr.attrs["volsample"] the metadata.
        A pyramid: the zarr.Group (read-only), group[str(k)] level k's array (z, y, x).

    Raises:
        volsample.Error: a bad scene, option, chunk shape or store (before any work); resume=True
        and the store holds an interrupted run of another job (before any work); a task's
        failure (naming its block). With resume=False nothing is left under the store's name
        then; with resume=True the finished tasks stay for the next call.
    """
    start = time.perf_counter()
    sc = as_scene(scene)
    chunks = chunks_arg(chunks, sc.shape)
    threads = threads_arg(threads)
    task_bytes = task_bytes_arg(task_bytes)
    options = options_of(model, dtype, filter, radius, sigma)
    if dimension_separator not in ("/", "."):
        raise Error(f'dimension_separator must be "/" or "." (got {dimension_separator!r})')
    if not isinstance(resume, bool):
        raise Error(f"resume must be True or False (got {resume!r})")
    final, target = _store.check_store(store, storage_options)
    metadata = sc.metadata(**options)  # also checks the options before the cluster is touched
    out_dtype = np.dtype(options.get("dtype", sc.dtype))
    nlevels = _pyramid.levels_arg(levels, final or store)
    if nlevels is not None:
        return _pyramid.run(sc, final, target, chunks, client, nlevels, options, metadata,
                            out_dtype, threads, task_bytes, compressor, dimension_separator,
                            resume, progress, timeout, stats, start)
    in_progress = None
    if final is not None:
        in_progress = _store.in_progress_path(final)
        target = _store.Target(in_progress)
    files = target.files()
    where = final or files.describe()
    fp = _store.fingerprint(sc, out_dtype, metadata, chunks, compressor, dimension_separator)
    record, arr = (None, None)
    if resume:
        record, arr = _resumable_state(files, target, fp, sc.shape, chunks, out_dtype, where)
    client = _client(client)
    nthreads, slots = _cluster_slots(client, threads, timeout)
    p = plan_tasks(sc, chunks, options, task_bytes, slots, record["group"] if record else None)
    finished = _store.finished_markers(files) if record else set()
    note = (f"; the finished tasks are kept in {in_progress or where}: call again with "
            "resume=True to go on") if resume else ""

    try:
        if record is None:  # a fresh run: any earlier state under the in-progress name goes
            if in_progress is not None:
                shutil.rmtree(in_progress, ignore_errors=True)
            arr = target.open(mode="w", shape=sc.shape, chunks=chunks, dtype=out_dtype,
                              fill_value=0, order="F", compressor=compressor,
                              dimension_separator=dimension_separator)
            files.start()
            _store.write_record(files, fp, p.group)
        else:
            files.start()
        layout = _store.Layout(sc.shape, chunks, out_dtype, arr.compressor, dimension_separator)
        results = _run_blocks(client, sc, [
            ("block", f"block {list(lo)} to {list(hi)}",
             (lo, hi, objs, files, layout, options, threads, record is not None,
              _store.marker_key(lo, chunks).rsplit("/", 1)[-1] in finished))
            for lo, hi, objs in p.tasks], progress, timeout, where, note)
        arr = target.open()
        arr.attrs.put({"affine": sc.affine.tolist(), "volsample": metadata})
        files.remove_run_state()
        if in_progress is not None:
            zarr_io.replace_directory(in_progress, final)
            target = _store.Target(final)
    except BaseException:
        if in_progress is not None and not resume:
            shutil.rmtree(in_progress, ignore_errors=True)
        raise

    if stats is not None:
        stats.update(
            tasks=p.task_count, group=p.group, chunks=chunks, chunks_total=p.chunks_total,
            chunks_in_tasks=p.chunks_in_tasks, resumed=record is not None,
            scene_bytes=p.scene_bytes, task_bytes_shipped=p.task_bytes_shipped,
            workers=len(nthreads), wall_seconds=time.perf_counter() - start,
            **task_totals(results))
        stats["chunks_empty"] = p.chunks_in_tasks - stats["chunks_written"]
    return target.open(mode="r")


# --------------------------------------------------------------------------------------------
# voxelize_files


def _output_name(path, suffix):
    name = os.path.basename(os.fsdecode(path))
    stem = name.rsplit(".", 1)[0] if "." in name[1:] else name
    return stem + suffix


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
    threads = threads_arg(threads)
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
                        **options_of(model, dtype, filter, radius, sigma))

    client = _client(client)
    token = uuid.uuid4().hex[:8]
    futures = [
        client.submit(voxelize_file, i, o, mesh_options, threads, skip_existing,
                      key=f"volsample-file-{token}-{n}", pure=False)
        for n, (i, o) in enumerate(zip(inputs, outputs))
    ]
    try:
        _wait(futures, progress, timeout, "voxelize_files")
        try:  # all results in one round trip (one per future took 0.25 s for 200 files)
            results = client.gather(futures)
        except Exception:  # some task itself died (a worker lost, a crash): file by file
            results = []
            for f, i in zip(futures, inputs):
                try:
                    results.append(f.result())
                except Exception as e:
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
