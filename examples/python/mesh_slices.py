"""Mesh -> volume -> slice plot: point sampling versus volume sampling.

    PYTHONPATH=build/python python3 examples/python/mesh_slices.py [MESH_FILE] [-o out.png]

Without a mesh file it voxelizes a torus made here with numpy (vertices and
faces arrays); with one (OBJ, STL, PLY, OFF, glTF, ...) it reads the file.
Writes a PNG of the middle z slice of both models (matplotlib, Agg backend).
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import volsample as vs  # noqa: E402


def torus(major=1.0, minor=0.35, nu=96, nv=48):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, nu, endpoint=False),
                       np.linspace(0, 2 * np.pi, nv, endpoint=False), indexing="ij")
    verts = np.stack([(major + minor * np.cos(v)) * np.cos(u),
                      (major + minor * np.cos(v)) * np.sin(u),
                      minor * np.sin(v)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a, b = i * nv + j, ((i + 1) % nu) * nv + j
    c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                            np.stack([a, c, d], -1).reshape(-1, 3)])
    return verts, faces


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh", nargs="?", help="mesh file (default: a torus made here)")
    ap.add_argument("--res", type=int, default=64, help="voxels along the longest side")
    ap.add_argument("-o", "--output", default="out/python-mesh-slices.png")
    args = ap.parse_args()

    mesh = args.mesh if args.mesh else torus()
    volume = vs.voxelize_mesh(mesh, res=args.res)               # distance model, uint8
    point = vs.voxelize_mesh(mesh, res=args.res, model="point")  # the 0/1 baseline
    print(volume, f"{volume.stats['voxelize_seconds']:.3f} s")

    k = volume.shape[2] // 2
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.6))
    for ax, vol, title in ((axes[0], point, "point sampled"), (axes[1], volume, "volume sampled")):
        # data[i, j, k]: transpose so x runs to the right and y upwards.
        ax.imshow(vol.density()[:, :, k].T, origin="lower", cmap="gray", vmin=0, vmax=1,
                  interpolation="nearest")
        ax.set_title(f"{title}, slice k = {k}")
        ax.set_xlabel("i")
        ax.set_ylabel("j")
    fig.tight_layout()
    out = pathlib.Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    print("wrote", out)


if __name__ == "__main__":
    main()
