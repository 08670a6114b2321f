"""volsample.distributed's task planning (docs/DISTRIBUTED.md, steps 2 and 3): the arguments
voxelize_to_zarr and plan() share, the chunk groups a grid is split into, and the objects whose
reach meets each group. Pure computation on the client: no cluster, no store.

Guarantees: the same scene, options, chunks and group give the same tasks in the same order
(a resumed run relies on it), and every task's block is whole chunks (no two tasks write one
chunk).
"""

import pickle
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ._core import Error, Scene
from .distributed_worker import SharedScene

DEFAULT_CHUNKS = (128, 128, 128)
DEFAULT_TASK_BYTES = 64 << 20


def as_scene(scene):
    return scene if isinstance(scene, Scene) else Scene(scene)


def chunks_arg(chunks, shape):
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


def threads_arg(threads, what="threads"):
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 0:
        raise Error(f"{what} must be None or an integer >= 0 (got {threads!r})")
    return int(threads) or None


def options_of(model, dtype, filter, radius, sigma):
    return {k: v for k, v in dict(model=model, dtype=dtype, filter=filter, radius=radius,
                                  sigma=sigma).items() if v is not None}


def task_bytes_arg(task_bytes):
    if isinstance(task_bytes, bool) or not isinstance(task_bytes, (int, np.integer)) or task_bytes <= 0:
        raise Error(f"task_bytes must be a positive integer (got {task_bytes!r})")
    return int(task_bytes)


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
        level: the OME-Zarr pyramid level planned (None: a single array).
    """

    shape: tuple
    chunks: tuple
    group: tuple
    tasks: list = field(repr=False)
    chunks_total: int = 0
    chunks_in_tasks: int = 0
    scene_bytes: int = 0
    task_bytes_shipped: int = 0
    level: Optional[int] = None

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


def level_shape(shape, level):
    """The dims of OME-Zarr level `level`: ceil(dims / 2^level) (io/ome_zarr.h)."""
    return tuple(-(-int(n) // (1 << level)) for n in shape)


def level_chunks(chunks, shape, level):
    """The chunk shape of level `level`: `chunks` cut to that level's dims."""
    return tuple(min(c, n) for c, n in zip(chunks, level_shape(shape, level)))


def plan_tasks(sc, chunks, options, task_bytes, slots, group=None, level=None):
    """The Plan of a parsed scene; `group` (chunks per task) when a resumed run fixes it.

    `level` k of an OME-Zarr pyramid: the tasks of that level's grid (`chunks` already cut to it).
    Levels above 0 are the cheap ones (8^-k of the voxels): they are split only as task_bytes
    says, not into 4 tasks per slot, since level 0 already keeps every worker busy."""
    task_bytes = task_bytes_arg(task_bytes)
    itemsize = np.dtype(options.get("dtype", sc.dtype)).itemsize
    shape = tuple(sc.shape) if level is None else level_shape(sc.shape, level)
    if group is None:
        min_tasks = 1 if level else 4 * max(1, slots)
        group = _group_shape(shape, chunks, itemsize, int(task_bytes), min_tasks)
    group = tuple(int(g) for g in group)
    reach_options = {k: v for k, v in options.items() if k != "dtype"}
    if level:
        reach_options["level"] = level
    tasks = _assign(sc.reach(**reach_options), shape, chunks, group)
    p = Plan(shape, chunks, group, tasks, level=level)
    p.chunks_total = int(np.prod([-(-n // c) for n, c in zip(shape, chunks)]))
    p.chunks_in_tasks = sum(
        int(np.prod([-(-(h - l) // c) for l, h, c in zip(lo, hi, chunks)])) for lo, hi, _ in tasks
    )
    p.scene_bytes = len(pickle.dumps(SharedScene(sc)))
    p.task_bytes_shipped = sum(len(pickle.dumps((lo, hi, objs))) for lo, hi, objs in tasks)
    return p
