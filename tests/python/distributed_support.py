"""What the volsample.distributed tests share: one LocalCluster of 2 worker processes per test
module, the run-state names of a resumable run, and a Zarr folder's files."""

import os
import pathlib

import pytest

TIMEOUT = 120  # seconds per call; a call takes a few seconds
RUN = ".volsample-run"  # the run state inside an interrupted run's folder


def new_cluster():
    """(LocalCluster, Client): 2 worker processes of 1 thread each."""
    import distributed

    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40, memory_limit=0)
    return cluster, distributed.Client(cluster, timeout=TIMEOUT)


@pytest.fixture(scope="module")
def client():
    """One cluster for the test module (a module imports this fixture by name)."""
    cluster, c = new_cluster()
    yield c
    c.close()
    cluster.close()


def in_progress(final):
    """Where a run into `final` keeps its state until it is complete."""
    final = pathlib.Path(final)
    return final.parent / f".{final.name}.in-progress"


def markers(folder):
    """The names of the finished-task markers of the run in `folder`."""
    done = pathlib.Path(folder) / RUN / "done"
    return sorted(os.listdir(done)) if done.is_dir() else []


def store_files(path):
    """{relative path: bytes} of every file of a Zarr folder."""
    out = {}
    for root, _, names in os.walk(path):
        for n in names:
            p = os.path.join(root, n)
            out[os.path.relpath(p, path)] = pathlib.Path(p).read_bytes()
    return out
