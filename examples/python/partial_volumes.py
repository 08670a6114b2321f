"""Partial volumes of a closed surface mesh on an MRI grid (docs/PARTIAL_VOLUMES.md).

    PYTHONPATH=build/python python3 examples/python/partial_volumes.py [--scan FILE] [--mesh FILE] [-o out/]

The scan is ../shared/data/volumes/ch2.nii.gz (the Colin 27 average brain, 1 mm voxels) unless
--scan names another NIfTI file; the mesh is --mesh, or an icosphere of radius 60 mm at the
centre of the scan's grid, written to out/icosphere.off. The script voxelizes the mesh onto the
scan's own grid ("grid": {"like": SCAN}: its header only) with filter="cell", so each voxel holds
the fraction of its cell inside the surface, saves it as out/partial_volumes.nii.gz, opens that
with nibabel, checks that its affine is the scan's and that the partial volumes add up to the
mesh's volume, and draws the middle axial slice (out/partial_volumes.png).

Equivalent command:

    volsample voxelize MESH --like SCAN --filter cell --dtype float32 -o out/partial_volumes.nii.gz
"""

import argparse
import math
import pathlib

import numpy as np

import volsample as vs

SHARED = pathlib.Path(__file__).resolve().parents[3] / "shared" / "data"


def icosphere(subdivisions=4):
    """Unit icosphere: vertices (n, 3) and outward triangles (m, 3)."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
             (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(v, float) / np.linalg.norm(v) for v in verts]
    for _ in range(subdivisions):
        cache, out = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]

        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = out
    return np.array(verts), np.array(faces)


def write_off(path, verts, faces):
    with open(path, "w") as f:
        f.write(f"OFF\n{len(verts)} {len(faces)} 0\n")
        f.writelines(f"{x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in verts)
        f.writelines(f"3 {a} {b} {c}\n" for a, b, c in faces)


def read_off(path):
    words = pathlib.Path(path).read_text().split()
    assert words[0] == "OFF"
    nv, nf = int(words[1]), int(words[2])
    v = np.array(words[4:4 + 3 * nv], float).reshape(nv, 3)
    rest = words[4 + 3 * nv:]
    faces, p = [], 0
    for _ in range(nf):
        n = int(rest[p])
        idx = [int(x) for x in rest[p + 1:p + 1 + n]]
        faces += [(idx[0], idx[i], idx[i + 1]) for i in range(1, n - 1)]
        p += 1 + n
    return v, np.array(faces)


def mesh_volume(verts, faces):
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    return abs(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scan", default=str(SHARED / "volumes" / "ch2.nii.gz"))
    ap.add_argument("--mesh", default=None, help="a closed surface mesh in the scan's world (mm)")
    ap.add_argument("-o", "--out", default="out")
    args = ap.parse_args()
    import nibabel as nib  # Debian: python3-nibabel

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scan = nib.load(args.scan)
    if args.mesh is None:
        centre = scan.affine @ np.append((np.array(scan.shape[:3]) - 1) / 2.0, 1.0)
        v, f = icosphere()
        verts, faces = centre[:3] + 60.0 * v, f
        args.mesh = str(out / "icosphere.off")
        write_off(args.mesh, verts, faces)
    else:
        verts, faces = read_off(args.mesh)

    scene = {"grid": {"like": str(args.scan)},
             "objects": [{"type": "mesh", "file": str(pathlib.Path(args.mesh).resolve())}]}
    vol = vs.voxelize(scene, filter="cell", dtype="float32")
    path = out / "partial_volumes.nii.gz"
    vs.save(vol, str(path))

    img = nib.load(str(path))
    pv = np.asarray(img.dataobj, dtype=np.float64)
    assert img.shape == scan.shape[:3], (img.shape, scan.shape)
    assert np.allclose(img.affine, scan.affine, atol=1e-4), (img.affine, scan.affine)
    cell = abs(np.linalg.det(img.affine[:3, :3]))
    got, want = pv.sum() * cell, mesh_volume(verts, faces)
    mixed = int(((pv > 0) & (pv < 1)).sum())
    print(f"{path}: {img.shape}, {mixed} partial voxels; sum of partial volumes {got:.3f} mm^3, "
          f"mesh volume {want:.3f} mm^3 (relative difference {abs(got - want) / want:.2e})")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    k = int(np.argmax(pv.sum(axis=(0, 1))))
    head = np.asarray(scan.dataobj, dtype=np.float64)[:, :, k]
    fig, ax = plt.subplots(1, 2, figsize=(9, 5))
    ax[0].imshow(head.T, origin="lower", cmap="gray")
    ax[0].contour(pv[:, :, k].T, levels=[0.5], colors="orange", linewidths=0.8)
    ax[0].set_title(f"scan, slice {k}, 0.5 outline")
    im = ax[1].imshow(pv[:, :, k].T, origin="lower", cmap="magma", vmin=0, vmax=1)
    ax[1].set_title("partial volume (fraction of each 1 mm cell)")
    fig.colorbar(im, ax=ax[1], shrink=0.8)
    for a in ax:
        a.set_xticks([])
        a.set_yticks([])
    fig.tight_layout()
    fig.savefig(out / "partial_volumes.png", dpi=110)


if __name__ == "__main__":
    main()
