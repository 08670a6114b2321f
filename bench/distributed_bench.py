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
import ctypes
import resource
import json
import os
import pathlib
import shutil
import tempfile
import time

import numpy as np

import volsample as vs
import numcodecs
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


def du_tree(path):
    return sum(os.path.getsize(os.path.join(r, f)) for r, _, fs in os.walk(path) for f in fs)


def timed(fn, repeat=1):
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t = time.perf_counter() - t0
        best = t if best is None else min(best, t)
    return best, out


def cpu_seconds(client=None):
    """CPU seconds used so far by this process (with LocalCluster, also the scheduler's) and,
    given a client, by its worker processes: contention from other work on the machine slows
    wall times but not these, so they show the work each way costs."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    own = r.ru_utime + r.ru_stime
    if client is None:
        return own
    def usage():
        import resource as res
        u = res.getrusage(res.RUSAGE_SELF)
        return u.ru_utime + u.ru_stime
    return own + sum(client.run(usage).values())


def cluster(workers):
    import distributed

    c = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                 dashboard_address=None, silence_logs=40, memory_limit=0)
    return c, distributed.Client(c)


def best(times):
    return min(times)


def bench_tiles(args, tmp, clusters):
    """Single process and the clusters, interleaved round by round; the best of each."""
    scene = lattice(args.n, args.cell, args.radius)
    chunks = (args.chunk,) * 3
    voxels = args.n ** 3
    print(f"# tiles: lattice {args.n}^3, {len(scene['objects'])} struts, chunks {chunks}, "
          f"{args.repeat} rounds")
    t_vox, t_write, dist = [], [], {w: [] for w in clusters}
    cpu_single, cpu_dist, cpu_single_write = [], {w: [] for w in clusters}, []
    stats_of, stored = {}, 0
    for r in range(args.repeat):
        c0 = cpu_seconds()
        t, ref = timed(lambda: vs.voxelize(scene, threads=1))
        t_vox.append(t)
        c1 = cpu_seconds()
        t, _ = timed(lambda: write_zarr_single(ref, os.path.join(tmp, "single.zarr"), chunks))
        t_write.append(t)
        cpu_single.append(cpu_seconds() - c0)
        cpu_single_write.append(cpu_seconds() - c1)
        for w, client in clusters.items():
            stats = {}
            path = os.path.join(tmp, f"dist{w}.zarr")
            c0 = cpu_seconds(client)
            t, arr = timed(lambda: vsd.voxelize_to_zarr(scene, path, chunks=chunks, client=client,
                                                        stats=stats, progress=False))
            cpu_dist[w].append(cpu_seconds(client) - c0)
            dist[w].append(t)
            assert np.array_equal(arr[...], ref.data), "distributed != single process"
            if t == best(dist[w]):
                stats_of[w] = stats
            stored = du_tree(path)
        del ref
        print(f"round {r + 1}: single {t_vox[-1]:.2f} + {t_write[-1]:.2f} s (CPU "
              f"{cpu_single[-1] - cpu_single_write[-1]:.2f} + {cpu_single_write[-1]:.2f}); "
              + "; ".join(f"{w} worker(s) {dist[w][-1]:.2f} s" for w in clusters))
    w = max(clusters)
    single = best(t_vox) + best(t_write)
    t1, tw, sw = best(dist[1]), best(dist[w]), stats_of[w]
    for n, s in sorted(stats_of.items()):
        print(f"{n} worker(s): best {best(dist[n]):.2f} s, {s['tasks']} tasks of {s['group']} chunks, "
              f"{s['chunks_written']} written, {s['chunks_empty']} empty; task seconds summed: "
              f"voxelize {s['voxelize_seconds']:.2f} (CPU {s['voxelize_cpu_seconds']:.2f}), write "
              f"{s['write_seconds']:.2f} (CPU {s['write_cpu_seconds']:.2f})")
    figures = {
        "n": args.n, "workers": w, "single_voxelize_s": best(t_vox), "single_write_s": best(t_write),
        "single_total_s": single, "dist1_s": t1, "distw_s": tw,
        "efficiency_vs_1_worker": t1 / (w * tw),
        "per_worker_rate_vs_single": single / (w * tw),
        "per_worker_rate_vs_single_voxelize_only": best(t_vox) / (w * tw),
        "one_worker_vs_single": single / t1,
        "chunks_total": sw["chunks_total"], "chunks_written": sw["chunks_written"],
        "chunks_in_tasks": sw["chunks_in_tasks"], "tasks": sw["tasks"], "group": sw["group"],
        "per_chunk_voxelize_s": stats_of[1]["voxelize_seconds"] / stats_of[1]["chunks_in_tasks"],
        "per_chunk_write_s": stats_of[1]["write_seconds"] / stats_of[1]["chunks_in_tasks"],
        "stored_bytes": stored, "stored_bytes_per_written_chunk": stored / max(1, sw["chunks_written"]),
        "scene_bytes": sw["scene_bytes"], "task_bytes_mean": sw["task_bytes_shipped"] / sw["tasks"],
        "voxels_per_s_single": voxels / single, "voxels_per_s_per_worker": voxels / (w * tw),
        "cpu_single_s": best(cpu_single), "cpu_dist1_s": best(cpu_dist[1]), "cpu_distw_s": best(cpu_dist[w]),
        "cpu_efficiency_1": best(cpu_single) / best(cpu_dist[1]),
        "cpu_efficiency_w": best(cpu_single) / best(cpu_dist[w]),
        "task_cpu_1_s": stats_of[1]["task_cpu_seconds"], "task_cpu_w_s": sw["task_cpu_seconds"],
        "cpu_single_write_s": best(cpu_single_write),
        "task_voxelize_cpu_1_s": stats_of[1]["voxelize_cpu_seconds"],
        "task_write_cpu_1_s": stats_of[1]["write_cpu_seconds"],
    }
    print(f"single process (1 thread, voxelize + Zarr write): {single:.2f} s; 1 worker {t1:.2f} s; "
          f"{w} workers {tw:.2f} s")
    print(f"CPU seconds: single {figures['cpu_single_s']:.2f}, 1 worker (workers + client + "
          f"scheduler) {figures['cpu_dist1_s']:.2f}, {w} workers {figures['cpu_distw_s']:.2f}: CPU "
          f"efficiency {figures['cpu_efficiency_1']:.2f} and {figures['cpu_efficiency_w']:.2f}")
    print(f"1 worker / single process: {figures['one_worker_vs_single']:.2f}; "
          f"scaling efficiency 1 -> {w} workers: {figures['efficiency_vs_1_worker']:.2f}; "
          f"per-worker throughput / single-process rate: {figures['per_worker_rate_vs_single']:.2f} "
          f"(against voxelize alone, no write: {figures['per_worker_rate_vs_single_voxelize_only']:.2f})")
    return figures


def bench_files(args, tmp, clusters):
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
    print(f"# files: {len(paths)} meshes ({len(meshes)} shared x {args.copies}) at res {args.res}, "
          f"{args.repeat} rounds")
    out1 = pathlib.Path(tmp) / "single"
    out1.mkdir()

    def single():
        with vs._core.ThreadLimit(1):  # one core, the writer's gzip included
            for p in paths:
                vs.save(vs.voxelize_mesh(p, res=args.res, threads=1), out1 / (p.stem + ".nrrd"))

    t_single, t_dist = [], {w: [] for w in clusters}
    cpu_single, cpu_dist = [], {w: [] for w in clusters}
    for r in range(args.repeat):
        c0 = cpu_seconds()
        t_single.append(timed(single)[0])
        cpu_single.append(cpu_seconds() - c0)
        for w, client in clusters.items():
            c0 = cpu_seconds(client)
            t_dist[w].append(timed(lambda: vsd.voxelize_files(
                paths, pathlib.Path(tmp) / f"dist{w}", res=args.res, client=client,
                progress=False))[0])
            cpu_dist[w].append(cpu_seconds(client) - c0)
        print(f"round {r + 1}: single {t_single[-1]:.2f} s; "
              + "; ".join(f"{w} worker(s) {t_dist[w][-1]:.2f} s" for w in clusters))
    for p in paths:
        a = vs.load(out1 / (p.stem + ".nrrd")).data
        for w in clusters:
            b = vs.load(pathlib.Path(tmp) / f"dist{w}" / (p.stem + ".nrrd")).data
            assert np.array_equal(a, b), p
    w = max(clusters)
    ts, t1, tw = best(t_single), best(t_dist[1]), best(t_dist[w])
    out = {"files": len(paths), "single_s": ts, "dist1_s": t1, "distw_s": tw, "workers": w,
           "one_worker_vs_single": ts / t1, "efficiency_vs_1_worker": t1 / (w * tw),
           "per_worker_rate_vs_single": ts / (w * tw),
           "cpu_single_s": best(cpu_single), "cpu_dist1_s": best(cpu_dist[1]),
           "cpu_distw_s": best(cpu_dist[w]), "cpu_efficiency_1": best(cpu_single) / best(cpu_dist[1]),
           "cpu_efficiency_w": best(cpu_single) / best(cpu_dist[w])}
    print(f"single process: {ts:.2f} s ({len(paths) / ts:.2f} files/s); 1 worker {t1:.2f} s; {w} "
          f"workers {tw:.2f} s ({len(paths) / tw:.2f} files/s); 1 worker / single: "
          f"{out['one_worker_vs_single']:.2f}; scaling efficiency: {out['efficiency_vs_1_worker']:.2f}; "
          f"per-worker throughput / single-process rate: {out['per_worker_rate_vs_single']:.2f}")
    print(f"CPU seconds: single {out['cpu_single_s']:.2f}, 1 worker {out['cpu_dist1_s']:.2f}, {w} "
          f"workers {out['cpu_distw_s']:.2f}: CPU efficiency {out['cpu_efficiency_1']:.2f} and "
          f"{out['cpu_efficiency_w']:.2f}")
    return out


def simulate(args, tiles):
    """The 16384³ lattice on 64 workers: the task plan computed (distributed.plan, no cluster),
    the time from the per-chunk costs measured above. The lattice has the same cell and strut
    radius in voxels at 16384³ as at N³, so a chunk costs the same at both sizes."""
    n, workers = 16384, 64
    t0 = time.perf_counter()
    sc = vs.Scene(lattice(n, args.cell, args.radius))
    t_parse = time.perf_counter() - t0
    t0 = time.perf_counter()
    p = vsd.plan(sc, chunks=(args.chunk,) * 3, slots=workers)
    t_plan = time.perf_counter() - t0
    per_chunk = tiles["per_chunk_voxelize_s"] + tiles["per_chunk_write_s"]
    work = p.chunks_in_tasks * per_chunk           # worker-seconds, one thread per worker
    per_task = work / p.task_count
    eff = min(1.0, tiles["efficiency_vs_1_worker"])
    # Client: parse + plan; each worker parses the scattered scene once; then the tasks, spread
    # evenly, at the measured scaling efficiency; the last task is the tail.
    wall = t_parse + t_plan + t_parse + work / (workers * eff) + per_task
    written = p.chunks_total * tiles["chunks_written"] / tiles["chunks_total"]
    sim = {
        "n": n, "workers": workers, "objects": sc.object_count, "chunks_total": p.chunks_total,
        "tasks": p.task_count, "group": p.group, "chunks_in_tasks": p.chunks_in_tasks,
        "parse_seconds": t_parse, "plan_seconds": t_plan, "scene_bytes": p.scene_bytes,
        "scene_bytes_all_workers": p.scene_bytes * workers, "task_bytes_shipped": p.task_bytes_shipped,
        "task_bytes_mean": p.task_bytes_shipped / p.task_count, "per_chunk_seconds": per_chunk,
        "per_task_seconds": per_task, "worker_seconds": work, "efficiency": eff,
        "tasks_per_second_needed": p.task_count / (work / workers),
        "wall_seconds": wall, "wall_seconds_16_threads_per_worker": t_parse * 2 + t_plan
        + work / (workers * 16 * eff) + per_task / 16,
        "stored_bytes": written * tiles["stored_bytes_per_written_chunk"], "raw_bytes": n ** 3,
    }
    print(f"# 16384^3 on 64 workers: {sc.object_count} struts; {p.task_count} tasks of {p.group} "
          f"chunks ({p.chunks_in_tasks} of {p.chunks_total} chunks voxelized); parse {t_parse:.1f} s, "
          f"plan {t_plan:.1f} s; scene {p.scene_bytes / 1e6:.2f} MB to each worker, tasks "
          f"{p.task_bytes_shipped / 1e6:.1f} MB in all ({sim['task_bytes_mean']:.0f} B each); "
          f"{per_chunk * 1e3:.1f} ms per chunk, {per_task:.1f} s per task, {work / 3600:.1f} "
          f"worker-hours; expected wall {wall / 60:.1f} min at efficiency {eff:.2f} "
          f"({sim['wall_seconds_16_threads_per_worker'] / 60:.1f} min with 16 threads per worker); "
          f"stored {sim['stored_bytes'] / 1e12:.3f} TB of {n ** 3 / 1e12:.2f} TB raw")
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
    ap.add_argument("--repeat", type=int, default=3, help="interleaved rounds (best of each)")
    ap.add_argument("--skip-files", action="store_true")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args()
    # Blosc on one thread in this process too (Dask's task threads never use Blosc's threads),
    # so "single process, 1 thread" is one core throughout.
    numcodecs.blosc.use_threads = False
    # glibc's mmap/trim thresholds as volsample's Dask tasks set them in the workers
    # (distributed_worker._tune_malloc), so both sides reuse their chunk-sized buffers.
    libc = ctypes.CDLL("libc.so.6")
    libc.mallopt(-3, 64 << 20)   # M_MMAP_THRESHOLD
    libc.mallopt(-1, 256 << 20)  # M_TRIM_THRESHOLD
    tmp = tempfile.mkdtemp(prefix="vs-dist-bench-")
    clusters, handles = {}, []
    try:
        for w in sorted({1, args.workers}):
            c, client = cluster(w)
            handles += [client, c]
            clusters[w] = client
        tiles = bench_tiles(args, tmp, clusters)
        files = None if args.skip_files else bench_files(args, tmp, clusters)
        sim = simulate(args, tiles)
    finally:
        for h in handles:
            h.close()
        shutil.rmtree(tmp, ignore_errors=True)
    out = {"tiles": tiles, "files": files, "simulation": sim, "load_average": os.getloadavg()}
    print(json.dumps(out, indent=1, default=str))
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(out, indent=1, default=str))


if __name__ == "__main__":
    main()
