#!/usr/bin/env python3
"""OME-Zarr pyramids: every level volume sampled, against downsampling the full level.

The benchmark of docs/FORMATS.md ("OME-Zarr"): the print lattice of
examples/python/distributed_lattice.py at n³ (default 1024³), then

Timing (whole commands at --n, default 1024³, uint8):
  * `volsample voxelize lattice.json -o A.ome.zarr --levels L`: every level voxelized from the
    geometry on its own grid, for the default `distance` model and for `paper`;
  * `volsample voxelize lattice.json -o L0.zarr` (level 0 only), then the usual pyramid made from
    it in Python: each level the 2x2x2 block mean of the level above, or a Gaussian (sigma one
    voxel of the level above, scipy.ndimage) then every other voxel (zarr-python reads and writes;
    time included).

Aliasing (at --aliasing-n, default 256³, float32; the exact reference is slow): each coarse level
against the geometry filtered to that level's band, i.e. the `exact` model on that level's grid
(Eq. 1 itself, the filter radius counted in that level's voxels). RMS and max |D - D_ref| over
voxels where either is non-zero. A picture of one slice per level and method goes to --png.

    PYTHONPATH=build/python /usr/bin/python3 bench/ome_zarr_levels.py [--n 1024] \
        [--aliasing-n 256] [--levels 4] [--png levels.png]
"""

import argparse
import json
import math
import os
import pathlib
import shutil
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
    """RMS and max of |got - ref| where either is non-zero."""
    mask = (got > 0) | (ref > 0)
    d = np.abs(got[mask] - ref[mask])
    return float(np.sqrt(np.mean(d ** 2))), float(d.max())


def pyramid(level0, down, levels, out):
    """The usual pyramid from level 0 (a float array of D): each level down() of the one above,
    written as a zarr group (z, y, x) with zarr-python. Returns the levels."""
    import zarr

    group = zarr.open_group(str(out), mode="w")
    result = [level0]
    for k in range(1, levels):
        result.append(down(result[-1]))
        group.create_dataset(str(k), data=result[-1].transpose(2, 1, 0), chunks=(128, 128, 128),
                             dimension_separator="/")
    return result


def timing(a, d):
    """Whole commands at --n: the pyramid voxelized, against level 0 then downsampling."""
    import zarr

    scene = lattice(a.n)
    scene["dtype"] = "uint8"
    (d / "lattice.json").write_text(json.dumps(scene))
    vox = [a.volsample, "voxelize", str(d / "lattice.json"), "-q"]
    print(f"lattice {a.n}³, {len(scene['objects'])} objects, {a.levels} levels, uint8, "
          "whole commands (wall s, bytes on disk):")
    for model in ("distance", "paper"):
        out = d / f"A-{model}.ome.zarr"
        t = timed(vox + ["--model", model, "-o", str(out), "--levels", str(a.levels)])
        t0 = timed(vox + ["--model", model, "-o", str(d / f"L0-{model}.zarr")])
        print(f"  --model {model:8s} {a.levels} levels voxelized: {t:7.2f} s {du(out):>13,}   "
              f"level 0 alone: {t0:7.2f} s {du(d / f'L0-{model}.zarr'):>13,}")
        shutil.rmtree(out)
    for name, down in (("block mean", block_mean), ("Gaussian, decimate", gauss_decimate)):
        t = time.perf_counter()
        level0 = np.asarray(zarr.open(str(d / "L0-distance.zarr"), mode="r"))
        level0 = level0.astype(np.float32) * np.float32(1 / 255)
        pyramid(level0, down, a.levels, d / "P.zarr")
        del level0
        dt = time.perf_counter() - t
        print(f"  level 0 (distance) + {name:18s} pyramid in Python: {dt:7.2f} s "
              f"(+ the level 0 command), {du(d / 'P.zarr'):>13,} bytes of coarse levels (float32)")
        shutil.rmtree(d / "P.zarr")


def aliasing(a, d):
    """Each coarse level against the exact model on its grid, at --aliasing-n."""
    n = a.aliasing_n
    scene = lattice(n)
    scene["dtype"] = "float32"
    print(f"aliasing at {n}³ (RMS / max |D - D_ref| where either is non-zero; D_ref: the exact "
          "model, float32, on each level's grid):")
    direct = {m: vs.voxelize(scene, model=m, levels=a.levels) for m in ("distance", "paper")}
    level0 = direct["distance"][0].density()
    downs = {name: pyramid(level0, f, a.levels, d / f"{name[0]}.zarr")
             for name, f in (("block mean", block_mean), ("Gaussian, decimate", gauss_decimate))}
    names = ["direct, distance", "direct, paper"] + list(downs)
    print("level  dims            " + "".join(f"{x:22s}" for x in names))
    rows = []
    for k in range(1, a.levels):
        ref_scene = dict(scene, grid=level_grid(scene["grid"], k))
        ref = vs.voxelize(ref_scene, model="exact").density()
        got = [direct["distance"][k].density(), direct["paper"][k].density()]
        got += [downs[x][k][tuple(slice(0, s) for s in ref.shape)] for x in downs]
        print(f"{k:5d}  {str(list(ref.shape)):14s}  " +
              "".join(f"{r:.4f} / {m:.3f}       " for r, m in (errors(g, ref) for g in got)))
        rows.append((k, got))
    if a.png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(len(names), len(rows), figsize=(3.0 * len(rows), 3.0 * len(names)),
                               squeeze=False)
        for c, (k, got) in enumerate(rows):
            for r, (img, title) in enumerate(zip(got, names)):
                z = img.shape[2] // 2
                ax[r][c].imshow(img[:, :, z].T, cmap="gray", vmin=0, vmax=1,
                                interpolation="nearest", origin="lower")
                ax[r][c].set_title(f"level {k}: {title}", fontsize=9)
                ax[r][c].axis("off")
        fig.tight_layout()
        fig.savefig(a.png, dpi=80)
        print(f"wrote {a.png}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024, help="grid of the timing part (0: skip it)")
    ap.add_argument("--aliasing-n", type=int, default=256,
                    help="grid of the aliasing part (0: skip it; the exact reference is slow)")
    ap.add_argument("--levels", type=int, default=4)
    ap.add_argument("--volsample", default=str(ROOT / "build" / "volsample"))
    ap.add_argument("--png", default=None, help="write the aliasing part's picture here")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(dir=os.environ.get("TMPDIR")) as d:
        d = pathlib.Path(d)
        if a.n:
            timing(a, d)
        if a.aliasing_n:
            aliasing(a, d)


if __name__ == "__main__":
    main()
