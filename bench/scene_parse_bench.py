#!/usr/bin/env python3
"""Whole-command cost of scene files with many listed objects (issue 19, item 2).

    /usr/bin/python3 bench/scene_parse_bench.py [--cli build/volsample] [--repeat 3]
                                                [--cases spheres1e4,spheres1e5,...] [--dir DIR]

Each case is one `volsample voxelize SCENE -o OUT.nrrd --encoding raw -q` run under
`/usr/bin/time -v` (process start to file closed); the best wall time of --repeat runs and its peak
resident memory are printed. The scenes are made here, deterministically (seed 1):

  * spheresN:     N spheres of radius 2 listed as N `sphere` objects, at a fixed density (10^3 in
                  100^3, so 10^5 in 464^3 and 10^6 in 1000^3), distance model, uint8;
  * spheresN-npy: the same spheres as one `spheres` object reading an (N, 4) float64 .npy file;
  * spheres1e6 (and -npy) run on a 64^3 `--region` of the 1000^3 grid: the whole scene is read
    and set up, only a corner is voxelized and written (parsing, not 1 GB of output);
  * bcc:          the BCC strut lattice of many/bcc (bench/many_objects_bench.cpp: 20^3 cells of 12
                  voxels, radius 1, 90,460 struts) listed as `segment` objects in 256^3;
    bcc-lattice:  the same struts as one `lattice` object; empty256: no objects in 256^3.

For bcc the object-band voxels (the volume within R = 3 of each strut's surface, summed over the
struts, as docs/BENCHMARKS.md "Many objects" counts them) divided by (bcc - empty256) seconds is
printed as obj_band/s. No numbers are asserted: this is a measurement, not a test.
"""

import argparse
import math
import pathlib
import random
import re
import subprocess
import sys
import tempfile

R = 3.0  # the filter radius (Bartlett, the default)


def sphere_grid(n):
    return int(round(100 * (n / 1000) ** (1 / 3)))


def spheres(n, seed=1):
    rng = random.Random(seed)
    dims = sphere_grid(n)
    r = 2.0
    lo, hi = r, dims - 1 - r
    return dims, [(round(rng.uniform(lo, hi), 3), round(rng.uniform(lo, hi), 3),
                   round(rng.uniform(lo, hi), 3)) for _ in range(n)], r


def header(dims):
    return ('{"grid": {"dims": [%d, %d, %d]}, "model": "distance", "dtype": "uint8",\n'
            ' "objects": [\n' % (dims, dims, dims))


def write_spheres_listed(path, n):
    dims, centers, r = spheres(n)
    with open(path, "w") as f:
        f.write(header(dims))
        f.write(",\n".join('  {"type": "sphere", "center": [%g, %g, %g], "radius": %g}' %
                           (x, y, z, r) for x, y, z in centers))
        f.write("\n]}\n")


def write_spheres_npy(path, n):
    import numpy as np
    dims, centers, r = spheres(n)
    npy = path.with_suffix(".npy")
    a = np.hstack([np.array(centers, dtype=np.float64), np.full((n, 1), r)])
    np.save(npy, a)
    path.write_text(header(dims) + '  {"type": "spheres", "file": "%s"}\n]}\n' % npy.name)


def bcc_struts(cells=20, size=12.0, origin=8.0):
    """many/bcc's struts: the 21^3 node grid's edges and 8 half-diagonals per cell."""
    out = []
    for k in range(cells + 1):
        for j in range(cells + 1):
            for i in range(cells + 1):
                p = (origin + i * size, origin + j * size, origin + k * size)
                if i < cells:
                    out.append((p, (p[0] + size, p[1], p[2])))
                if j < cells:
                    out.append((p, (p[0], p[1] + size, p[2])))
                if k < cells:
                    out.append((p, (p[0], p[1], p[2] + size)))
    h = size / 2
    for k in range(cells):
        for j in range(cells):
            for i in range(cells):
                c = (origin + i * size + h, origin + j * size + h, origin + k * size + h)
                for dx in (-h, h):
                    for dy in (-h, h):
                        for dz in (-h, h):
                            out.append((c, (c[0] + dx, c[1] + dy, c[2] + dz)))
    return out


def capsule_band(r, length):
    shell = 4 / 3 * math.pi * ((r + R) ** 3 - max(0.0, r - R) ** 3)
    return shell + math.pi * length * ((r + R) ** 2 - max(0.0, r - R) ** 2)


def write_bcc(path):
    struts = bcc_struts()
    with open(path, "w") as f:
        f.write(header(256))
        f.write(",\n".join('  {"type": "segment", "a": [%g, %g, %g], "b": [%g, %g, %g], '
                           '"radius": 1}' % (*a, *b) for a, b in struts))
        f.write("\n]}\n")
    return len(struts), sum(capsule_band(1.0, math.dist(a, b)) for a, b in struts)


def write_bcc_lattice(path):
    path.write_text(header(256) + '  {"type": "lattice", "cell": "bcc", "cell_size": 12, '
                    '"cells": [20, 20, 20], "origin": [8, 8, 8], "radius": 1}\n]}\n')


def write_empty(path, dims):
    path.write_text(header(dims) + "]}\n")


def timed(cli, scene, out, extra, repeat):
    """Best wall seconds of `repeat` runs, that run's CPU seconds (user + system) and peak RSS
    (MiB)."""
    best = None
    for _ in range(repeat):
        cmd = ["/usr/bin/time", "-v", cli, "voxelize", str(scene), "-o", str(out), "--encoding",
               "raw", "-q"] + extra
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr}")
        m = re.search(r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+):([\d.]+)", p.stderr)
        wall = (int(m.group(1) or 0) * 3600 + int(m.group(2)) * 60 + float(m.group(3)))
        rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1))
        cpu = sum(float(re.search(rf"{k} time \(seconds\): ([\d.]+)", p.stderr).group(1))
                  for k in ("User", "System"))
        if best is None or wall < best[0]:
            best = (wall, cpu, rss / 1024)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cli", default="build/volsample")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cases", default="spheres1e4,spheres1e4-npy,spheres1e5,spheres1e5-npy,"
                    "spheres1e6,spheres1e6-npy,bcc,bcc-lattice,empty256")
    ap.add_argument("--dir", help="where the scenes are written (default: a temporary folder)")
    args = ap.parse_args()
    cases = args.cases.split(",")
    tmp = tempfile.TemporaryDirectory() if not args.dir else None
    d = pathlib.Path(args.dir or tmp.name)
    d.mkdir(parents=True, exist_ok=True)
    out = d / "out.nrrd"
    results = {}
    band = None
    print(f"{'case':16} {'objects':>9} {'JSON MB':>8} {'wall s':>8} {'CPU s':>7} {'peak MiB':>9}")
    for case in cases:
        scene = d / f"{case}.json"
        extra = []
        m = re.fullmatch(r"spheres(1e\d)(-npy)?", case)
        if m:
            n = int(float(m.group(1)))
            if not scene.exists():
                (write_spheres_npy if m.group(2) else write_spheres_listed)(scene, n)
            if n >= 10 ** 6:
                extra = ["--region", "0", "0", "0", "64", "64", "64"]
        elif case == "bcc":
            n, band = write_bcc(scene)
        elif case == "bcc-lattice":
            n = 90460
            write_bcc_lattice(scene)
        elif case == "empty256":
            n = 0
            write_empty(scene, 256)
        else:
            sys.exit(f"unknown case {case}")
        wall, cpu, rss = timed(args.cli, scene, out, extra, args.repeat)
        results[case] = wall
        mb = scene.stat().st_size / 1e6
        print(f"{case:16} {n:9d} {mb:8.1f} {wall:8.2f} {cpu:7.2f} {rss:9.0f}", flush=True)
    for n in ("1e4", "1e5", "1e6"):
        a, b = results.get(f"spheres{n}"), results.get(f"spheres{n}-npy")
        if a and b:
            print(f"spheres{n} listed / npy: {a / b:.2f}x")
    if band and "bcc" in results and "empty256" in results:
        dt = results["bcc"] - results["empty256"]
        print(f"bcc: {band / 1e6:.1f} M object-band voxels in {dt:.2f} s beyond the empty scene: "
              f"{band / dt / 1e6:.0f} M/s")
    if tmp:
        tmp.cleanup()


if __name__ == "__main__":
    main()
