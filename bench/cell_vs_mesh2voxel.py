#!/usr/bin/env python3
"""The cell filter against MRtrix3's mesh2voxel (docs/PARTIAL_VOLUMES.md).

For each mesh and resolution, in the same run:
  cell      `volsample voxelize MESH --res N --filter cell --dtype float32 -o OUT.nrrd`
            (the whole command; where the CLI has no cell filter yet, the
            volsample_cell_fractions tool of bench/cell_tool/, which computes the
            same exact fractions from PolyhedronCells)
  cell raw  the same with `--encoding raw`: uncompressed, as the peer writes its
            NIfTI (the like-for-like pair; the default .nrrd is gzip, whose
            deflate is most of the command's time at 512)
  distance  `volsample voxelize MESH --res N --dtype float32 -o OUT.nrrd` (default model)
  mesh2voxel  MRtrix3's partial-volume image on the same grid: the mesh as a
            legacy .vtk in world coordinates, the template a NIfTI of the grid
            written by volsample (point model)
and the error of mesh2voxel against the exact fractions (a float32 NIfTI
written by the exact path): mean |error| on mixed voxels (either value
strictly inside (0, 1)), p99, max, and how many voxels mesh2voxel calls full
or empty that are neither (more than 1e-6 from 0 and 1).

    bench/cell_vs_mesh2voxel.py                      bunny00 and armadillo at 128 256 512
    bench/cell_vs_mesh2voxel.py --meshes bunny00 --res 64 128 --peer-max-res 128

Needs mesh2voxel (apt-get install mrtrix3), numpy (python3-numpy: run it with
Debian's /usr/bin/python3 where another Python comes first on PATH), the
built targets volsample_cli and volsample_cell_fractions (configure with
-DVOLSAMPLE_BUILD_BENCH=ON) and the meshes of ../shared/data/meshes. Times are
the minimum of --runs runs: wall clock, and CPU time (user + system) in
parentheses, the fairer figure on a loaded machine.
"""
import argparse
import os
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def read_off(path):
    with open(path) as f:
        words = [w for line in f for w in line.split("#", 1)[0].split()]
    if not words[0].upper().endswith("OFF"):
        raise SystemExit(f"{path}: not an OFF file")
    nv, nf = int(words[1]), int(words[2])
    pos = 4
    verts = np.array(words[pos:pos + 3 * nv], dtype=np.float64).reshape(nv, 3)
    pos += 3 * nv
    faces = []
    for _ in range(nf):
        n = int(words[pos])
        idx = [int(w) for w in words[pos + 1:pos + 1 + n]]
        pos += 1 + n
        faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, n - 1)]
    return verts, np.array(faces, dtype=np.int64)


def write_vtk(path, verts, faces):
    with open(path, "w") as f:
        f.write("# vtk DataFile Version 1.0\nmesh\nASCII\nDATASET POLYDATA\n")
        f.write(f"POINTS {len(verts)} float\n")
        np.savetxt(f, verts, fmt="%.9g")
        f.write(f"POLYGONS {len(faces)} {4 * len(faces)}\n")
        np.savetxt(f, np.hstack([np.full((len(faces), 1), 3), faces]), fmt="%d")


def read_nifti(path):
    """A NIfTI-1 .nii volume as a float64 array indexed [k, j, i] (i fastest)."""
    with open(path, "rb") as f:
        data = f.read()
    endian = "<" if struct.unpack("<i", data[:4])[0] == 348 else ">"
    dim = struct.unpack(endian + "8h", data[40:56])
    datatype = struct.unpack(endian + "h", data[70:72])[0]
    offset = int(struct.unpack(endian + "f", data[108:112])[0])
    slope, inter = struct.unpack(endian + "2f", data[112:120])
    types = {2: "u1", 4: "i2", 8: "i4", 16: "f4", 64: "f8", 256: "i1", 512: "u2"}
    shape = tuple(d for d in dim[1:1 + dim[0]])[:3]
    arr = np.frombuffer(data, dtype=endian + types[datatype], offset=offset,
                        count=int(np.prod(shape))).astype(np.float64)
    if slope not in (0.0, 1.0) or inter != 0.0:
        arr = arr * (slope if slope != 0.0 else 1.0) + inter
    return arr.reshape(shape[::-1])


def timed(cmd, runs, env=None):
    """(wall s, CPU s: user + system), each the minimum over the runs; CPU time
    is the fairer figure on a loaded machine."""
    best = None
    for _ in range(runs):
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True, env=env)
        dt = time.perf_counter() - t
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
        if r.returncode != 0:
            return None, r.stderr.strip()
        best = (dt, cpu) if best is None else (min(best[0], dt), min(best[1], cpu))
    return best, ""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", nargs="+", default=["bunny00", "armadillo"])
    ap.add_argument("--res", nargs="+", type=int, default=[128, 256, 512])
    ap.add_argument("--mesh-dir", default=os.path.join(ROOT, "..", "shared", "data", "meshes"))
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--peer-max-res", type=int, default=512,
                    help="skip mesh2voxel above this resolution (it takes minutes)")
    ap.add_argument("--out", default=None, help="keep the files here")
    a = ap.parse_args()

    cli = os.path.join(a.build, "volsample")
    tool = os.path.join(a.build, "volsample_cell_fractions")
    m2v = shutil.which("mesh2voxel")
    if not m2v and os.geteuid() == 0 and shutil.which("apt-get"):
        # The peer is Debian's: installed here, not by scripts/setup-debian.sh (it is large).
        print("installing mrtrix3 for mesh2voxel", file=sys.stderr)
        subprocess.run(["apt-get", "install", "-y", "--no-install-recommends", "mrtrix3"],
                       capture_output=True)
        m2v = shutil.which("mesh2voxel")
    for exe in (cli, tool):
        if not os.path.exists(exe):
            raise SystemExit(f"{exe} missing: cmake --build {a.build} --target "
                             "volsample_cli volsample_cell_fractions")
    if not m2v:
        print("mesh2voxel not found (apt-get install -y --no-install-recommends mrtrix3): "
              "the peer is skipped", file=sys.stderr)
    out = a.out or tempfile.mkdtemp(prefix="cell-bench-")
    os.makedirs(out, exist_ok=True)
    env = dict(os.environ, OMP_NUM_THREADS=str(a.threads))
    threads = ["--threads", str(a.threads)]
    # The contract's command; whether this build has it.
    probe = subprocess.run([cli, "voxelize", "--help"], capture_output=True, text=True).stdout
    has_cell = "cell" in probe
    with open("/proc/loadavg") as f:
        load = " ".join(f.read().split()[:3])
    print(f"# nproc {os.cpu_count()}, threads {a.threads}, load average {load}; "
          f"cell via {'the CLI' if has_cell else 'volsample_cell_fractions (no --filter cell in the CLI)'}")
    print("mesh res | cell s (CPU s) | cell raw s (CPU s) | distance s (CPU s) | "
          "cell/distance wall (CPU) | mesh2voxel s (CPU s) | m2v/cell wall (CPU) | "
          "m2v/cell raw wall (CPU) | mean mixed | p99 | max | misclassified")
    for name in a.meshes:
        mesh = os.path.join(a.mesh_dir, name + ".off")
        verts, faces = read_off(mesh)
        vtk = os.path.join(out, name + ".vtk")
        write_vtk(vtk, verts, faces)
        for n in a.res:
            base = os.path.join(out, f"{name}-{n}")
            exact = base + "-exact.nii"
            if has_cell:
                t_cell, err = timed([cli, "voxelize", mesh, "--res", str(n), "--filter", "cell",
                                     "--dtype", "float32", *threads, "-o", base + "-cell.nrrd"], a.runs)
                subprocess.run([cli, "voxelize", mesh, "--res", str(n), "--filter", "cell",
                                "--dtype", "float32", *threads, "-o", exact], check=True,
                               capture_output=True)
            else:
                t_cell, err = timed([tool, mesh, str(n), base + "-cell.nrrd"], a.runs, env=env)
                subprocess.run([tool, mesh, str(n), exact], check=True, capture_output=True)
            if t_cell is None:
                raise SystemExit(f"cell failed: {err}")
            t_raw = None
            if has_cell:
                t_raw, err = timed([cli, "voxelize", mesh, "--res", str(n), "--filter", "cell",
                                    "--dtype", "float32", "--encoding", "raw", *threads, "-o",
                                    base + "-cell-raw.nrrd"], a.runs)
                if t_raw is None:
                    raise SystemExit(f"cell (raw) failed: {err}")
            raw = f"{t_raw[0]:.2f} ({t_raw[1]:.2f})" if t_raw else "-"

            t_dist, err = timed([cli, "voxelize", mesh, "--res", str(n), "--dtype", "float32",
                                 *threads, "-o", base + "-distance.nrrd"], a.runs)
            if t_dist is None:
                raise SystemExit(f"distance failed: {err}")
            row = (f"{name} {n} | {t_cell[0]:.2f} ({t_cell[1]:.2f}) | {raw} | {t_dist[0]:.2f} "
                   f"({t_dist[1]:.2f}) | {t_cell[0] / t_dist[0]:.2f} ({t_cell[1] / t_dist[1]:.2f})")
            if m2v and n <= a.peer_max_res:
                tmpl = base + "-template.nii"
                subprocess.run([cli, "voxelize", mesh, "--res", str(n), "--model", "point",
                                "-o", tmpl], check=True, capture_output=True)
                res = base + "-mesh2voxel.nii"
                t_m2v, err = timed([m2v, vtk, tmpl, res, "-force", "-quiet", "-nthreads",
                                    str(a.threads)], a.runs)
                if t_m2v is None:
                    row += f" | mesh2voxel failed: {err}"
                else:
                    ref, got = read_nifti(exact), read_nifti(res)
                    if ref.shape != got.shape:
                        row += f" | shapes differ {ref.shape} {got.shape}"
                    else:
                        eps = 1e-6
                        mixed = ((ref > eps) & (ref < 1 - eps)) | ((got > eps) & (got < 1 - eps))
                        e = np.abs(got - ref)[mixed]
                        wrong = int(np.sum(((got <= eps) | (got >= 1 - eps)) &
                                           (ref > eps) & (ref < 1 - eps)))
                        vs_raw = (f"{t_m2v[0] / t_raw[0]:.0f}x ({t_m2v[1] / t_raw[1]:.0f}x)"
                                  if t_raw else "-")
                        row += (f" | {t_m2v[0]:.2f} ({t_m2v[1]:.2f}) | {t_m2v[0] / t_cell[0]:.0f}x "
                                f"({t_m2v[1] / t_cell[1]:.0f}x) | {vs_raw} | {e.mean():.4f} | "
                                f"{np.percentile(e, 99):.4f} | {e.max():.4f} | {wrong} "
                                f"({100.0 * wrong / max(1, int(np.sum(mixed))):.2f} % of mixed)")
            else:
                row += " | - | - | - | - | - | - | -"
            print(row, flush=True)
    if not a.out:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
