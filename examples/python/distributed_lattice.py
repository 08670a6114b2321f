"""On a Dask cluster: a print lattice tiled into Zarr, and a batch of mesh files.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/distributed_lattice.py \
        [--scheduler tcp://HOST:8786] [--n 512] [-o out/]

Without --scheduler it starts a LocalCluster of 2 worker processes on this machine; with it, it
connects to a running `dask scheduler` (docs/DISTRIBUTED.md), whose workers must see the output
folder at the same path (a shared file system). It

1. voxelizes a print lattice (a cubic lattice of round struts with a spherical node at each
   crossing) at n³ into out/lattice.zarr, one Dask task per group of
   128³ chunks, each task with only the struts that reach its block;
2. reads back one z slice and a small block with vs.load(..., region=), which reads only the
   chunks they meet, and plots the slice;
3. voxelizes the shared meshes (../shared/data/meshes, when present) at 128³ into
   out/meshes/*.nii.gz with voxelize_files, reporting any file that fails.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import volsample as vs  # noqa: E402
from volsample import distributed  # noqa: E402

MESHES = pathlib.Path(__file__).resolve().parents[3] / "shared" / "data" / "meshes"


def lattice(n, cells=6, strut=0.012, node=0.03):
    """A cubic lattice of `cells`³ cells filling the unit cube, on an n³ grid of [0, 1]³."""
    h = 1.0 / (n - 1)
    at = np.linspace(0.08, 0.92, cells + 1)
    objects = []
    for a in at:
        for b in at:
            objects += [{"type": "segment", "a": [at[0], a, b], "b": [at[-1], a, b], "radius": strut},
                        {"type": "segment", "a": [a, at[0], b], "b": [a, at[-1], b], "radius": strut},
                        {"type": "segment", "a": [a, b, at[0]], "b": [a, b, at[-1]], "radius": strut}]
            objects += [{"type": "sphere", "center": [c, a, b], "radius": node} for c in at]
    return {"grid": {"dims": [n, n, n], "origin": [0, 0, 0], "spacing": h}, "objects": objects}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scheduler", help="address of a running dask scheduler")
    ap.add_argument("--n", type=int, default=512)
    ap.add_argument("-o", "--output-dir", default="out")
    args = ap.parse_args()
    out = pathlib.Path(args.output_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)

    from dask.distributed import Client, LocalCluster

    if args.scheduler:
        client = Client(args.scheduler)
    else:
        client = Client(LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None))
    print(f"cluster: {len(client.nthreads())} workers, {sum(client.nthreads().values())} threads")

    # 1. The lattice, tile by tile into Zarr.
    scene = lattice(args.n)
    stats = {}
    arr = distributed.voxelize_to_zarr(scene, out / "lattice.zarr", chunks=(128, 128, 128),
                                       client=client, stats=stats)
    print(f"{out / 'lattice.zarr'}: {arr.shape} {arr.dtype}, {stats['tasks']} tasks, "
          f"{stats['chunks_written']} of {stats['chunks_total']} chunks written "
          f"({stats['chunks_empty']} empty ones left to the fill value), "
          f"{stats['wall_seconds']:.1f} s")

    # 2. Read back a slice and a block without loading the whole array.
    k = args.n // 2
    mid = vs.load(out / "lattice.zarr", region=((0, 0, k), (args.n, args.n, k + 1)))
    block = vs.load(out / "lattice.zarr", region=((100, 100, 100), (164, 164, 164)))
    print(f"slice z={k}: {mid.shape}, affine origin {mid.affine[:3, 3]}; block mean D "
          f"{block.density().mean():.3f}")
    plt.figure(figsize=(6, 6))
    plt.imshow(mid.density()[:, :, 0].T, origin="lower", cmap="gray")
    plt.title(f"lattice {args.n}³, slice z = {k} (from Zarr)")
    plt.savefig(out / "lattice-slice.png", dpi=100)
    print(f"wrote {out / 'lattice-slice.png'}")

    # 3. A batch of mesh files, one task each.
    meshes = sorted(MESHES.glob("*.off"))
    if not meshes:
        print(f"no meshes in {MESHES}: batch skipped (see ../shared/data/README.md)")
    else:
        try:
            paths = distributed.voxelize_files(meshes, out / "meshes", res=128, client=client,
                                               suffix=".nii.gz")
        except distributed.BatchError as e:
            print(e)
            paths = [p for p in e.paths if p]
        for p in paths:
            print(f"  {p}")
    client.close()


if __name__ == "__main__":  # worker processes re-import this file: keep the work in main()
    main()
