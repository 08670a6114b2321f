"""volsample.distributed's OME-Zarr pyramids: voxelize_to_zarr(levels=N) (docs/DISTRIBUTED.md,
"OME-Zarr pyramids").

Every level is voxelized from the geometry on its own grid (Scene.voxelize(level=k): dims
ceil(dims / 2^k), spacing 2^k h, first centre origin + (2^k - 1) h / 2, the filter in level-k
voxels), as `volsample voxelize -o OUT.ome.zarr --levels N` does. All levels' tasks are planned
and submitted together (level 0's as for one array; the coarse levels, 8^-k of the voxels, split
only by task_bytes), each writing its chunks under "k/" as the C++ writer stores them ((z, y, x),
chunk (i, j, k) at "k/j/i"). The metadata files (.zgroup, .zattrs, each level's .zarray and
.zattrs) are made by the C++ OME-Zarr writer itself (_core._ome_zarr_metadata) and stored last,
so the group equals the CLI's byte for byte.

Resuming works as for one array (distributed_store): the run record's fingerprint holds the
level count, its "groups" each level's task grouping, and a level's markers are named Lk-t-I-J-K.
"""

import os
import shutil
import time

import numpy as np

from . import distributed_plan as _plan
from . import distributed_store as _store
from . import zarr_io
from ._core import Error
from .distributed_plan import plan_tasks


def _store_name(store):
    if isinstance(store, (str, bytes, os.PathLike)):
        return os.fsdecode(store)
    return getattr(store, "path", None)


def levels_arg(levels, store):
    """None: one Zarr array; N: an OME-Zarr group of N levels (by `levels`, or 1 when the store's
    name ends in .ome.zarr), as the CLI decides for -o."""
    if levels is not None and (isinstance(levels, bool) or not isinstance(levels, (int, np.integer))
                               or not 1 <= levels <= 30):
        raise Error(f"levels must be None or an integer 1 to 30 (got {levels!r})")
    name = _store_name(store)
    ome = isinstance(name, str) and name.rstrip("/").lower().endswith(".ome.zarr")
    named = isinstance(store, (str, bytes, os.PathLike))
    if levels is not None and levels > 1 and named and not ome:
        raise Error(f"{name}: levels={int(levels)} writes an OME-Zarr pyramid: name the store "
                    "*.ome.zarr")
    if ome or (levels is not None and levels > 1):
        return int(levels or 1)
    return None


def _fine_grid(sc, where):
    """(spacing, origin) of an axis-aligned grid, exactly as the C++ grid holds them."""
    a = np.asarray(sc.affine, dtype=np.float64)
    m = a[:3, :3]
    if np.any(m != np.diag(np.diag(m))) or np.any(np.diag(m) <= 0):
        raise Error(f"{where}: OME-Zarr 0.4 cannot express an oriented grid (its axes are not the "
                    "world's); write .zarr instead (levels=None)")
    return [float(v) for v in np.diag(m)], [float(v) for v in a[:3, 3]]


def _write_group_metadata(files, name, sc, nlevels, out_dtype, level_metadata, chunks, codec,
                          clevel, spacing, origin, where):
    """The group's and each level's metadata files, made by the C++ OME-Zarr writer (so they are
    the CLI's bytes) in a scratch folder, then stored as keys: .zattrs last."""
    import tempfile

    from ._core import _ome_zarr_metadata

    scratch = tempfile.mkdtemp(prefix=".volsample-ome-")
    try:
        group = os.path.join(scratch, name)
        _ome_zarr_metadata(group, list(sc.shape), spacing, origin, nlevels, out_dtype.name,
                           level_metadata, list(chunks), codec, clevel)
        keys = [".zgroup"] + [f"{k}/{f}" for k in range(nlevels) for f in (".zarray", ".zattrs")]
        found = sorted(os.path.relpath(os.path.join(d, f), group).replace(os.sep, "/")
                       for d, _, fs in os.walk(group) for f in fs)
        if sorted(keys + [".zattrs"]) != found:  # pragma: no cover - the writer's contract
            raise Error(f"{where}: the OME-Zarr metadata writer made {found}")
        for key in keys + [".zattrs"]:
            with open(os.path.join(group, *key.split("/")), "rb") as f:
                files.write(key, f.read())
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _pyramid_record(files, fp, nlevels, where):
    """The run record of an interrupted run of the same pyramid job, or None (as
    _resumable_state for one array)."""
    record = _store.matching_record(files, fp, where)
    if record is None:
        return None
    groups = record.get("groups")
    if not (isinstance(groups, list) and len(groups) == nlevels and all(
            isinstance(g, list) and len(g) == 3 and all(isinstance(v, int) and v > 0 for v in g)
            for g in groups)):
        raise Error(f"{where}: the interrupted run's record has no valid task grouping "
                    f"(got {groups!r}); resume=False replaces it")
    return record


def run(sc, final, target, chunks, client, nlevels, options, metadata, out_dtype, threads,
        task_bytes, compressor, dimension_separator, resume, progress, timeout, stats, start):
    """voxelize_to_zarr(levels=N): every level's tasks planned and run together, each level's
    chunks under "k/" (z, y, x), the metadata from the C++ writer, then the rename."""
    # (That module imports this one.)
    from .distributed import _client, _cluster_slots, _run_blocks, task_totals

    in_progress = None
    if final is not None:
        in_progress = _store.in_progress_path(final)
        target = _store.Target(in_progress)
    files = target.files()
    where = final or files.describe()
    spacing, origin = _fine_grid(sc, where)
    if dimension_separator != "/":
        raise Error(f"{where}: an OME-Zarr pyramid stores its chunks nested "
                    f'(dimension_separator "/", got {dimension_separator!r})')
    codec, clevel, comp = _store.ome_codec(compressor)
    level_metadata = [metadata] + [sc.metadata(level=k, **options) for k in range(1, nlevels)]
    level_chunks = [_plan.level_chunks(chunks, sc.shape, k) for k in range(nlevels)]
    fp = _store.fingerprint(sc, out_dtype, metadata, chunks, comp, "/", levels=nlevels)
    record = _pyramid_record(files, fp, nlevels, where) if resume else None
    client = _client(client)
    nthreads, slots = _cluster_slots(client, threads, timeout)
    plans = [plan_tasks(sc, level_chunks[k], options, task_bytes, slots,
                        record["groups"][k] if record else None, level=k)
             for k in range(nlevels)]
    finished = _store.finished_markers(files) if record else set()
    note = (f"; the finished tasks are kept in {in_progress or where}: call again with "
            "resume=True to go on") if resume else ""
    name = _store_name(final or target.store) or "volsample.ome.zarr"
    name = os.path.basename(name.rstrip("/"))

    try:
        if record is None:  # a fresh run: any earlier state under this name goes
            files.clear()
            files.start()
            _store.write_record(files, fp, plans[0].group, [p.group for p in plans])
        else:
            files.start()
        layouts = [_store.Layout(p.shape, p.chunks, out_dtype, comp, "/", level=k)
                   for k, p in enumerate(plans)]
        jobs = [(k, lo, hi, objs) for k, p in enumerate(plans) for lo, hi, objs in p.tasks]
        results = _run_blocks(client, sc, [
            (f"level{k}", f"level {k} block {list(lo)} to {list(hi)}",
             (lo, hi, objs, files, layouts[k], options, threads, record is not None,
              layouts[k].marker_key(lo).rsplit("/", 1)[-1] in finished))
            for k, lo, hi, objs in jobs], progress, timeout, where, note)
        _write_group_metadata(files, name, sc, nlevels, out_dtype, level_metadata, chunks, codec,
                              clevel, spacing, origin, where)
        files.remove_run_state()
        if in_progress is not None:
            zarr_io.replace_directory(in_progress, final)
            target = _store.Target(final)
    except BaseException:
        if in_progress is not None and not resume:
            shutil.rmtree(in_progress, ignore_errors=True)
        raise

    if stats is not None:
        per_level = []
        for k, p in enumerate(plans):
            sums = task_totals([r for (lk, *_), r in zip(jobs, results) if lk == k])
            per_level.append(dict(
                level=k, shape=p.shape, chunks=p.chunks, group=p.group, tasks=p.task_count,
                chunks_total=p.chunks_total, chunks_in_tasks=p.chunks_in_tasks,
                chunks_written=sums["chunks_written"],
                chunks_empty=p.chunks_in_tasks - sums["chunks_written"],
                **{key: sums[key] for key in ("chunks_kept", "tasks_kept", "voxels_voxelized")}))
        chunks_in_tasks = sum(p.chunks_in_tasks for p in plans)
        stats.update(
            tasks=len(jobs), group=plans[0].group, chunks=plans[0].chunks,
            chunks_total=sum(p.chunks_total for p in plans), chunks_in_tasks=chunks_in_tasks,
            resumed=record is not None, scene_bytes=plans[0].scene_bytes,
            task_bytes_shipped=sum(p.task_bytes_shipped for p in plans), workers=len(nthreads),
            wall_seconds=time.perf_counter() - start, levels=per_level, **task_totals(results))
        stats["chunks_empty"] = chunks_in_tasks - stats["chunks_written"]
    return target.open_group(mode="r")
