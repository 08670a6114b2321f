"""What resuming costs (docs/DISTRIBUTED.md, "Resuming an interrupted run"): a fresh
voxelize_to_zarr run of N³ spheres (uint8, 64³ chunks) on a LocalCluster of 2 worker processes,
then resume=True from that run's complete state (every task finished, so every task is kept: the
cost is the client's parse and plan plus checking each kept chunk's size and CRC-32 on the
workers), and the result checked byte for byte against the fresh run.

Run (a minute on 2 cores):
    PYTHONPATH=build/python /usr/bin/python3 bench/distributed_resume_bench.py [--n 512]
"""

import argparse
import os
import shutil
import tempfile
import time

from distributed import Client, LocalCluster

from volsample import distributed as vsd
from volsample import distributed_store, zarr_io


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=512)
    args = ap.parse_args()
    n = args.n
    scene = {"grid": {"dims": [n, n, n]}, "objects": [
        {"type": "sphere", "center": [16 + 32 * i, 16 + 32 * j, 16 + 32 * k], "radius": 11}
        for i in range(n // 32) for j in range(n // 32) for k in range(n // 32)]}
    tmp = tempfile.mkdtemp(prefix="vs-resume-bench-")
    try:
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None, silence_logs=40, memory_limit=0) as cl, \
                Client(cl) as client:
            out = os.path.join(tmp, "o.zarr")
            st = {}
            t = time.perf_counter()
            arr = vsd.voxelize_to_zarr(scene, out, chunks=64, client=client, stats=st)
            fresh = time.perf_counter() - t
            want = arr[...]
            # The same run again, its state kept (.o.zarr.in-progress): the client's cleanup and
            # rename skipped.
            saved = distributed_store.LocalDir.remove_run_state, zarr_io.replace_directory
            distributed_store.LocalDir.remove_run_state = lambda self: None
            zarr_io.replace_directory = lambda a, b: None
            try:
                vsd.voxelize_to_zarr(scene, out, chunks=64, client=client)
            finally:
                distributed_store.LocalDir.remove_run_state, zarr_io.replace_directory = saved
            rs = {}
            t = time.perf_counter()
            arr = vsd.voxelize_to_zarr(scene, out, chunks=64, client=client, stats=rs, resume=True)
            resumed = time.perf_counter() - t
            same = arr[...].tobytes() == want.tobytes()
        print(f"{n}^3 uint8, {st['tasks']} tasks, {st['chunks_written']} chunks stored: "
              f"fresh {fresh:.2f} s (task CPU {st['task_cpu_seconds']:.2f} s); resume=True with "
              f"every task kept {resumed:.2f} s (task CPU {rs['task_cpu_seconds']:.2f} s, "
              f"tasks_kept {rs['tasks_kept']}, chunks_kept {rs['chunks_kept']}); equal: {same}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
