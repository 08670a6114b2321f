#!/usr/bin/env python3
"""What voxelizing through Python costs over the C++ library: a 256^3 mesh.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [--cli build/volsample]
                                                                      [--res 256] [--repeat 5]

The mesh is a closed bumpy sphere of ~200k triangles made here (written as OFF). Three figures, medians of
--repeat runs, in one process run:
  * python wall:   time of vs.voxelize_mesh(path, res=N) as Python sees it;
  * library time:  the same call's own C++ timers (vol.stats: mesh setup + voxelize());
  * CLI voxelize:  `volsample voxelize MESH --res N --stats` (voxelize() only, another process),
                   compared with the Python call's voxelize_seconds.
Overhead = python wall / library time - 1 (the binding: argument conversion, the worker
thread, the numpy view; the voxels are never copied). Target: <= 5%.
"""

import argparse
import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import volsample as vs


def blob(nu=512, nv=192):
    """A closed, bumpy sphere-like mesh (a torus-topology sweep with the hole closed up)."""
    # Rings of latitude between the poles (excluded), then the two pole caps.
    theta = np.linspace(0, np.pi, nv + 2)[1:-1]
    phi = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")  # (nv, nu)
    r = 1.0 + 0.08 * np.sin(5 * p) * np.sin(3 * t) ** 2
    ring = np.stack([r * np.sin(t) * np.cos(p), r * np.sin(t) * np.sin(p), np.cos(t)], -1)
    verts = np.vstack([ring.reshape(-1, 3), [[0, 0, 1], [0, 0, -1]]])
    north, south = nv * nu, nv * nu + 1
    i, j = np.meshgrid(np.arange(nv - 1), np.arange(nu), indexing="ij")
    a, b = i * nu + j, i * nu + (j + 1) % nu
    c, d = (i + 1) * nu + (j + 1) % nu, (i + 1) * nu + j
    j0 = np.arange(nu)
    faces = np.concatenate([
        np.stack([a, d, c], -1).reshape(-1, 3), np.stack([a, c, b], -1).reshape(-1, 3),
        np.stack([np.full(nu, north), j0, (j0 + 1) % nu], -1),
        np.stack([np.full(nu, south), (nv - 1) * nu + (j0 + 1) % nu, (nv - 1) * nu + j0], -1)])
    return verts, faces


def write_off(path, verts, faces):
    with open(path, "w") as f:
        f.write(f"OFF\n{len(verts)} {len(faces)} 0\n")
        np.savetxt(f, verts, fmt="%.9g")
        np.savetxt(f, np.hstack([np.full((len(faces), 1), 3), faces]), fmt="%d")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    root = pathlib.Path(__file__).resolve().parents[1]
    ap.add_argument("--cli", default=os.environ.get("VOLSAMPLE_CLI", str(root / "build" / "volsample")))
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        mesh = pathlib.Path(tmp) / "blob.off"
        verts, faces = blob()
        write_off(mesh, verts, faces)
        vs.voxelize_mesh(mesh, res=32)  # warm-up: tables, page cache

        walls, libs, voxs, cli_times, shapes = [], [], [], [], None
        have_cli = pathlib.Path(args.cli).exists()
        out = pathlib.Path(tmp) / "out.nrrd"
        for _ in range(args.repeat):  # interleaved, so drifts in machine load hit both alike
            t0 = time.perf_counter()
            vol = vs.voxelize_mesh(mesh, res=args.res)
            walls.append(time.perf_counter() - t0)
            libs.append(vol.stats["setup_seconds"] + vol.stats["voxelize_seconds"])
            voxs.append(vol.stats["voxelize_seconds"])
            shapes = vol.shape
            view = vol.data
            assert np.shares_memory(view, vol.data) and not view.flags.owndata  # no copy
            del vol, view
            if have_cli:
                p = subprocess.run([args.cli, "voxelize", str(mesh), "--res", str(args.res), "-o",
                                    str(out), "--encoding", "raw", "--stats", "--quiet"],
                                   capture_output=True, text=True, check=True)
                m = re.search(r"voxelized \d+ objects in ([0-9.]+) s", p.stderr)
                cli_times.append(float(m.group(1)))

    med = statistics.median
    wall, lib, vox = med(walls), med(libs), med(voxs)
    print(f"mesh: {len(faces)} triangles, --res {args.res} -> grid {shapes[0]}x{shapes[1]}x{shapes[2]}, "
          f"{os.cpu_count()} cores, medians of {args.repeat}")
    print(f"python wall (vs.voxelize_mesh)      {wall:8.3f} s")
    print(f"library time inside the call        {lib:8.3f} s  (setup {lib - vox:.3f} + voxelize {vox:.3f})")
    print(f"binding overhead                    {wall - lib:8.4f} s  = {100 * (wall / lib - 1):+.2f}%")
    if cli_times:
        cli = med(cli_times)
        print(f"CLI voxelize() (--stats)            {cli:8.3f} s  vs Python's voxelize() "
              f"{vox:.3f} s = {100 * (vox / cli - 1):+.2f}%")
    else:
        print(f"(no CLI at {args.cli}: pass --cli)", file=sys.stderr)


if __name__ == "__main__":
    main()
