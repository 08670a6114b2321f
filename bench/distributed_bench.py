"""volsample.distributed against the single-process run, in the same run (docs/BENCHMARKS.md,
"Distributed"; docs/DISTRIBUTED.md has the 16384³ simulation these figures feed).

1. Tiles: a print lattice (a cubic lattice of round struts, "segment" objects with a radius) at
   N³ (default 1024³, uint8, 128³ chunks) voxelized
   a. in one process: vs.voxelize(threads=1) alone, and with the Zarr write a single process
      would do (the same chunks, compressor and empty-chunk skipping);
   b. with voxelize_to_zarr on a LocalCluster of 1 and of W worker processes (1 thread each);
   and the result checked byte for byte against (a). Scaling efficiency = T(1 worker) / (W *
   T(W workers)); per-worker throughput = voxels / (T(W workers) * W) against the single
   process's rate with the same work (voxelize + write).
2. Files: the shared meshes (../shared/data/meshes, each listed --copies times) at --res 128
   into .nrrd, one process in a loop (voxelize_mesh + save, threads=1) against voxelize_files on
   the W workers.
3. The simulation on paper: the task plan of the same lattice at 16384³ on 64 workers
   (distributed.plan, no cluster), with the measured per-chunk costs.

Run (takes a few minutes on 2 cores):
    PYTHONPATH=build/python /usr/bin/python3 bench/distributed_bench.py [--n 1024] [--workers 2]
"""

import argparse
import glob
import json
import os
import pathlib
import shutil
import statistics
import tempfile
import time

import numpy as np

import volsample as vs
import zarr  # noqa: F401  (imported before any timing)
from volsample import distributed as vsd

HERE = pathlib.Path(__file__).resolve().parent
MESHES = HERE.parent.parent / "shared" / "data" / "meshes"


def lattice(n, cell=128, radius=6.0):
    """A cubic lattice of struts every `cell` voxels (axis-aligned round struts), n³ voxels."""
    lines = np.arange(0, n + 1, cell, dtype=float)
    lines[-1] = min(lines[-1], n - 1)
    objects = []
    for a in lines:
        for b in lines:
            objects.append({"type": "segment", "a": [0, a, b], "b": [n - 1, a, b], "radius": radius})
            objects.append({"type": "segment", "a": [a, 0, b], "b": [a, n - 1, b], "radius": radius})
            objects.append({"type": "segment", "a": [a, b, 0], "b": [a, b, n - 1], "radius": radius})
    return {"grid": {"dims": [n, n, n]}, "objects": objects}


def write_zarr_single(vol, path, chunks):
    """What one process would do to store the volume: vs.save's Zarr writer."""
    vs.save(vol, path, chunks=chunks)


def du(path):
    return sum(os.path.getsize(f) for f in glob.glob(os.path.join(path, "*")))


def timed(fn, repeat=1):
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t = time.perf_counter() - t0
        best = t if best is None else min(best, t)
    return best, out


def cluster(workers):
    import distributed

    c = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                 dashboard_address=None, silence_logs=40, memory_limit=0)
    return c, distributed.Client(c)


def bench_tiles(args, tmp):
    scene = lattice(args.n, args.cell, args.radius)
    chunks = (args.chunk,) * 3
    voxels = args.n ** 3
    print(f"# tiles: lattice {args.n}^3, {len(scene['objects'])} struts, chunks {chunks}")
    t_vox, ref = timed(lambda: vs.voxelize(scene, threads=1))
    t_write, _ = timed(lambda: write_zarr_single(ref, os.path.join(tmp, "single.zarr"), chunks))
    single = t_vox + t_write
    print(f"single process, 1 thread: voxelize {t_vox:.2f} s + Zarr write {t_write:.2f} s = {single:.2f} s")
    runs = {}
    for w in sorted({1, args.workers}):
        c, client = cluster(w)
        try:
            stats = {}
            path = os.path.join(tmp, f"dist{w}.zarr")
            t, arr = timed(lambda: vsd.voxelize_to_zarr(scene, path, chunks=chunks, client=client,
                                                        stats=stats, progress=False))
            same = np.array_equal(arr[...], ref.data)
            runs[w] = (t, stats, du(path))
            print(f"{w} worker(s): {t:.2f} s, {stats['tasks']} tasks of {stats['group']} chunks, "
                  f"{stats['chunks_written']} chunks written, {stats['chunks_empty']} empty, "
                  f"voxelize {stats['voxelize_seconds']:.2f} s + write {stats['write_seconds']:.2f} s "
                  f"(task seconds summed), equal bytes: {same}")
            assert same
        finally:
            client.close()
            c.close()
    t1, s1, stored = runs[1]
    tw, sw, _ = runs[args.workers]
    w = args.workers
    per_chunk_vox = sw["voxelize_seconds"] / max(1, sw["chunks_in_tasks"])
    per_chunk_write = sw["write_seconds"] / max(1, sw["chunks_in_tasks"])
    figures = {
        "n": args.n, "workers": w, "single_voxelize_s": t_vox, "single_total_s": single,
        "dist1_s": t1, "distw_s": tw,
        "efficiency_vs_1_worker": t1 / (w * tw),
        "per_worker_rate_vs_single": (voxels / (tw * w)) / (voxels / single),
        "per_worker_rate_vs_single_voxelize_only": (voxels / (tw * w)) / (voxels / t_vox),
        "chunks_total": sw["chunks_total"], "chunks_written": sw["chunks_written"],
        "tasks": sw["tasks"], "group": sw["group"],
        "per_chunk_voxelize_s": per_chunk_vox, "per_chunk_write_s": per_chunk_write,
        "stored_bytes": stored, "stored_bytes_per_written_chunk": stored / max(1, sw["chunks_written"]),
        "scene_bytes": sw["scene_bytes"], "task_bytes_shipped_per_task": sw["task_bytes_shipped"] / sw["tasks"],
    }
    print(f"scaling efficiency, 1 -> {w} workers: {figures['efficiency_vs_1_worker']:.2f}")
    print(f"per-worker throughput / single-process rate (voxelize + write): "
          f"{figures['per_worker_rate_vs_single']:.2f}; against voxelize alone: "
          f"{figures['per_worker_rate_vs_single_voxelize_only']:.2f}")
    return figures, scene


def bench_files(args, tmp):
    meshes = sorted(MESHES.glob("*.off"))
    if not meshes:
        print(f"# files: no meshes in {MESHES} (see ../shared/data/README.md); skipped")
        return None
    src = pathlib.Path(tmp) / "meshes"
    src.mkdir()
    paths = []
    for c in range(args.copies):  # distinct names, the same files
        for m in meshes:
            p = src / f"{m.stem}-{c}.off"
            os.symlink(m, p)
            paths.append(p)
    print(f"# files: {len(paths)} meshes ({len(meshes)} shared x {args.copies}) at res {args.res}")
    out1 = pathlib.Path(tmp) / "single"
    out1.mkdir()

    def single():
        for p in paths:
            vs.save(vs.voxelize_mesh(p, res=args.res, threads=1), out1 / (p.stem + ".nrrd"))

    t_single, _ = timed(single)
    c, client = cluster(args.workers)
    try:
        stats = {}
        t_dist, _ = timed(lambda: vsd.voxelize_files(paths, pathlib.Path(tmp) / "dist", res=args.res,
                                                     client=client, stats=stats, progress=False))
    finally:
        client.close()
        c.close()
    for p in paths:
        a = vs.load(out1 / (p.stem + ".nrrd")).data
        b = vs.load(pathlib.Path(tmp) / "dist" / (p.stem + ".nrrd")).data
        assert np.array_equal(a, b), p
    w = args.workers
    ratio = (len(paths) / (t_dist * w)) / (len(paths) / t_single)
    print(f"single process: {t_single:.2f} s ({len(paths) / t_single:.2f} files/s); {w} workers: "
          f"{t_dist:.2f} s; per-worker throughput / single-process rate: {ratio:.2f}")
    return {"files": len(paths), "single_s": t_single, "dist_s": t_dist, "workers": w,
            "per_worker_rate_vs_single": ratio,
            "median_file_s": statistics.median(s for s in stats["seconds"] if s)}


def simulate(args, tiles):
    """The task plan at 16384³ (computed) and the time (from the measured per-chunk costs)."""
    n, workers = 16384, 64
    t0 = time.perf_counter()
    p = vsd.plan(lattice(n, args.cell, args.radius), chunks=(args.chunk,) * 3, slots=workers)
    t_plan = time.perf_counter() - t0
    per_chunk = tiles["per_chunk_voxelize_s"] + tiles["per_chunk_write_s"]
    work = p.chunks_in_tasks * per_chunk  # worker-seconds (one thread per worker, as measured)
    scheduler = p.task_count * 1e-3       # ~1 ms of scheduler time per task (Dask's docs)
    wall = work / workers + p.scene_bytes * workers / 1e9 + scheduler * 0 + t_plan
    written = p.chunks_total * tiles["chunks_written"] / tiles["chunks_total"]
    sim = {
        "n": n, "workers": workers, "chunks_total": p.chunks_total, "tasks": p.task_count,
        "group": p.group, "chunks_in_tasks": p.chunks_in_tasks, "plan_seconds": t_plan,
        "scene_bytes": p.scene_bytes, "scene_bytes_all_workers": p.scene_bytes * workers,
        "task_bytes_shipped": p.task_bytes_shipped,
        "task_bytes_mean": p.task_bytes_shipped / p.task_count,
        "worker_seconds": work, "scheduler_seconds": scheduler, "wall_seconds": wall,
        "stored_bytes": written * tiles["stored_bytes_per_written_chunk"],
        "raw_bytes": n ** 3,
    }
    print(f"# 16384^3 on 64 workers: {p.task_count} tasks of {p.group} chunks "
          f"({p.chunks_in_tasks} of {p.chunks_total} chunks voxelized), plan {t_plan:.1f} s; "
          f"scene {p.scene_bytes / 1e6:.2f} MB to each worker, tasks {p.task_bytes_shipped / 1e6:.1f} MB "
          f"in all ({sim['task_bytes_mean']:.0f} B each); {work / 3600:.1f} worker-hours, "
          f"expected wall {wall / 60:.1f} min; stored {sim['stored_bytes'] / 1e12:.2f} TB of "
          f"{n ** 3 / 1e12:.2f} TB raw")
    return sim


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--cell", type=int, default=128)
    ap.add_argument("--radius", type=float, default=6.0)
    ap.add_argument("--chunk", type=int, default=128)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--copies", type=int, default=4)
    ap.add_argument("--skip-files", action="store_true")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="vs-dist-bench-")
    try:
        tiles, _ = bench_tiles(args, tmp)
        files = None if args.skip_files else bench_files(args, tmp)
        sim = simulate(args, tiles)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    out = {"tiles": tiles, "files": files, "simulation": sim, "load_average": os.getloadavg()}
    print(json.dumps(out, indent=1, default=str))
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(out, indent=1, default=str))


if __name__ == "__main__":
    main()
