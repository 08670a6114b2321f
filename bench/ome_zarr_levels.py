#!/usr/bin/env python3
"""OME-Zarr pyramids: every level volume sampled, against downsampling the full level.

The benchmark of docs/FORMATS.md ("OME-Zarr"): the print lattice of
examples/python/distributed_lattice.py at n³ (default 1024³), then

  A. `volsample voxelize lattice.json -o A.ome.zarr --levels L`: every level voxelized from the
     geometry on its own grid (one whole command);
  B. `volsample voxelize lattice.json -o B0.zarr` (level 0 only, one whole command), then the
     usual pyramid made from it in Python: each level the 2x2x2 block mean of the level above
     (zarr-python reads and writes; time included);
  C. the same level 0, each level a Gaussian (sigma 1 fine voxel, scipy.ndimage) of the level
     above, then every other voxel.

Aliasing: each coarse level against the geometry filtered to that level's band, i.e. the
`exact` model in float32 on that level's grid (Eq. 1 itself, with the filter radius counted in
that level's voxels). Reported as RMS and max |D - D_ref| over voxels where either is non-zero.
A picture of one slice of each level and method goes to --png.

    PYTHONPATH=build/python /usr/bin/python3 bench/ome_zarr_levels.py [--n 1024] [--levels 4]
"""

import argparse
import json
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples" / "python"))

import volsample as vs  # noqa: E402
from distributed_lattice import lattice  # noqa: E402


def level_grid(grid, k):
    """The grid of level k: dims ceil(dims / 2^k), spacing 2^k h, first centre shifted."""
    f = 2 ** k
    h = grid["spacing"]
    dims = [math.ceil(d / f) for d in grid["dims"]]
    origin = [o + (f - 1) * h / 2 for o in grid["origin"]]
    return {"dims": dims, "origin": origin, "spacing": f * h}


def block_mean(a):
    pad = [(0, s % 2) for s in a.shape]
    a = np.pad(a.astype(np.float32), pad)
    return a.reshape(a.shape[0] // 2, 2, a.shape[1] // 2, 2, a.shape[2] // 2, 2).mean(
        axis=(1, 3, 5))


def gauss_decimate(a):
    from scipy import ndimage

    pad = [(0, s % 2) for s in a.shape]
    a = np.pad(a.astype(np.float32), pad)
    return ndimage.gaussian_filter(a, sigma=1.0, mode="constant")[::2, ::2, ::2]


def timed(cmd):
    t = time.perf_counter()
    subprocess.run(cmd, check=True)
    return time.perf_counter() - t


def du(path):
    return sum(f.stat().st_size for f in pathlib.Path(path).rglob("*") if f.is_file())


def errors(got, ref):
    mask = (got > 0) | (ref > 0)
    d = np.abs(got[mask] - ref[mask])
    return float(np.sqrt(np.mean(d ** 2))), float(d.max())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--levels", type=int, default=4)
    ap.add_argument("--volsample", default=str(ROOT / "build" / "volsample"))
    ap.add_argument("--png", default=None, help="write the levels' picture here")
    ap.add_argument("--dtype", default="uint8")
    a = ap.parse_args()
    import zarr

    scene = lattice(a.n)
    scene["dtype"] = a.dtype
    with tempfile.TemporaryDirectory(dir=os.environ.get("TMPDIR")) as d:
        d = pathlib.Path(d)
        (d / "lattice.json").write_text(json.dumps(scene))
        vox = [a.volsample, "voxelize", str(d / "lattice.json"), "-q"]
        t_a = timed(vox + ["-o", str(d / "A.ome.zarr"), "--levels", str(a.levels)])
        t_b0 = timed(vox + ["-o", str(d / "B0.zarr")])
        print(f"lattice {a.n}³, {len(scene['objects'])} objects, {a.levels} levels, {a.dtype}")
        print(f"A  volume sampled levels (one command): {t_a:7.2f} s, {du(d / 'A.ome.zarr'):,} bytes")
        print(f"   level 0 alone (one command):          {t_b0:7.2f} s, {du(d / 'B0.zarr'):,} bytes")

        group = zarr.open(str(d / "A.ome.zarr"), mode="r")
        meta = group.attrs["multiscales"][0]
        assert meta["version"] == "0.4" and [x["name"] for x in meta["axes"]] == ["z", "y", "x"]
        # Stored (z, y, x): transpose to volsample's (x, y, z).
        levels_a = [np.asarray(group[str(k)]).transpose(2, 1, 0) for k in range(a.levels)]
        scale = 1.0 / np.iinfo(a.dtype).max if a.dtype != "float32" else 1.0

        pyramids = {}
        for name, down in (("B block mean", block_mean), ("C Gaussian, decimate", gauss_decimate)):
            t = time.perf_counter()
            level = np.asarray(zarr.open(str(d / "B0.zarr"), mode="r")) * np.float32(scale)
            out = zarr.open_group(str(d / f"{name[0]}.zarr"), mode="w")
            levels = [level]
            for k in range(1, a.levels):
                level = down(level)
                levels.append(level)
                out.create_dataset(str(k), data=level.transpose(2, 1, 0), chunks=(128, 128, 128),
                                   dimension_separator="/")
            dt = time.perf_counter() - t + t_b0
            pyramids[name] = levels
            print(f"{name[0]}  {name[2:]:33s} {dt:7.2f} s (level 0 command + pyramid)")

        print("aliasing against the exact model on each level's grid (RMS / max |D - D_ref|):")
        print("level  dims            A volume sampled   B block mean       C Gaussian")
        rows = []
        for k in range(1, a.levels):
            ref_scene = dict(scene, grid=level_grid(scene["grid"], k), dtype="float32")
            ref = vs.voxelize(ref_scene, model="exact").density()
            got = [levels_a[k].astype(np.float32) * np.float32(scale)]
            got += [pyramids[n][k][tuple(slice(0, s) for s in ref.shape)] for n in pyramids]
            errs = [errors(g, ref) for g in got]
            rows.append((k, ref, got))
            print(f"{k:5d}  {str(list(ref.shape)):14s} " +
                  "  ".join(f"{r:.4f} / {m:.3f}   " for r, m in errs))
        if a.png:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt

            fig, ax = plt.subplots(3, len(rows), figsize=(3.2 * len(rows), 9.6), squeeze=False)
            for c, (k, ref, got) in enumerate(rows):
                z = ref.shape[2] // 2
                for r, (img, title) in enumerate(zip(got, ("volume sampled", "block mean",
                                                           "Gaussian + decimate"))):
                    ax[r][c].imshow(img[:, :, z].T, cmap="gray", vmin=0, vmax=1,
                                    interpolation="nearest", origin="lower")
                    ax[r][c].set_title(f"level {k}: {title}", fontsize=9)
                    ax[r][c].axis("off")
            fig.tight_layout()
            fig.savefig(a.png, dpi=80)
            print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
