"""A voxelize_to_zarr run in a process of its own, with its own LocalCluster (scheduler and worker
processes in this process group), for test_distributed_resume.py to kill at once mid-run.

    python3 resume_run.py SCENE.json OUT.zarr CHUNKS [LEVELS]

(LEVELS: an OME-Zarr pyramid of that many levels, OUT then ends in .ome.zarr.)
"""

import json
import sys


def main():
    from distributed import Client, LocalCluster

    from volsample import distributed as vsd

    scene = json.loads(open(sys.argv[1]).read())
    chunks = int(sys.argv[3])
    levels = int(sys.argv[4]) if len(sys.argv) > 4 else None
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=40, memory_limit=0) as cluster, Client(cluster) as client:
        # One chunk per task: many small tasks, so the kill lands mid-run.
        vsd.voxelize_to_zarr(scene, sys.argv[2], chunks=chunks, client=client, task_bytes=1,
                             threads=1, resume=True, timeout=300, levels=levels)
    print("finished")


if __name__ == "__main__":  # the worker processes are spawned: they import this file
    main()
