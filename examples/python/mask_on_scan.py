"""A mesh turned into a mask on a scan's own grid, axis-aligned and oblique.

    PYTHONPATH=build/python python3 examples/python/mask_on_scan.py [--scan FILE] [--mesh FILE] [-o out/]

The scan is ../shared/data/volumes/ch2.nii.gz (the Colin 27 head, whose sform
is axis-aligned) and the mesh ../shared/data/meshes/bunny00.off, placed inside
the head as a stand-in for an implant or an organ surface. The script:

  1. makes an oblique copy of the scan, as an oblique MRI acquisition would
     give: the head resampled onto a grid turned by 20 degrees about x and 12
     about z ("directions" in the scene), written as NIfTI;
  2. voxelizes the mesh onto each scan's grid with "grid": {"like": SCAN} (no
     scan data read), with labels, so the mask indexes like the scan;
  3. draws the middle axial slice of each scan with the mask's 0.5 outline.

Both masks lie on the same anatomy although the second grid's slices are
oblique planes. Writes out/oblique_head.nii.gz, out/mask_*.nii.gz and
out/mask-on-scan.png (docs/images/mask-on-scan.png is this picture).
"""

import argparse
import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import volsample as vs  # noqa: E402

SHARED = pathlib.Path(__file__).resolve().parents[3] / "shared" / "data"


def rotation(x_deg, z_deg):
    a, b = math.radians(x_deg), math.radians(z_deg)
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    rz = np.array([[math.cos(b), -math.sin(b), 0], [math.sin(b), math.cos(b), 0], [0, 0, 1]])
    return rz @ rx


def oblique_copy(scan, out):
    """The scan resampled onto a rotated grid of the same dims and spacing, about its centre."""
    head = vs.load(scan)
    a = head.affine
    dims = np.array(head.shape)
    centre = a[:3, :3] @ ((dims - 1) / 2) + a[:3, 3]
    spacing = np.linalg.norm(a[:3, :3], axis=0)
    dirs = rotation(20, 12) @ (a[:3, :3] / spacing)  # columns: the new axes
    origin = centre - dirs @ (spacing * (dims - 1) / 2)
    scene = {"grid": {"dims": [int(d) for d in dims], "origin": origin.tolist(),
                      "spacing": spacing.tolist(), "directions": dirs.T.tolist()},
             "objects": [{"type": "volume", "file": str(scan),
                          "window": [float(head.data.min()), float(head.data.max())]}],
             "dtype": "float32"}
    vol = vs.voxelize(scene)
    vs.save(vol, out)
    return out


def mask_on(scan, mesh, out):
    """The mesh on the scan's grid (header only), placed in world coordinates of the head."""
    scene = {"grid": {"like": str(scan)},
             "objects": [{"type": "mesh", "file": str(mesh), "scale": 60,
                          "translate": [0, -15, 25]}]}
    vol = vs.voxelize(scene, labels=True)
    vs.save(vol, out)
    return vs.load(scan), vol


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--scan", type=pathlib.Path, default=SHARED / "volumes" / "ch2.nii.gz")
    p.add_argument("--mesh", type=pathlib.Path, default=SHARED / "meshes" / "bunny00.off")
    p.add_argument("-o", "--out", type=pathlib.Path, default=pathlib.Path("out"))
    args = p.parse_args()
    for f in (args.scan, args.mesh):
        if not f.exists():
            raise SystemExit(f"{f} not found: get it from the Debian package named in "
                             "../shared/data/README.md (mricron-data, libcgal-demo)")
    args.out.mkdir(parents=True, exist_ok=True)
    oblique = oblique_copy(args.scan, args.out / "oblique_head.nii.gz")
    fig, axes = plt.subplots(1, 2, figsize=(7.2, 4.0), dpi=90)
    for ax, scan, name in zip(axes, (args.scan, oblique), ("axis-aligned", "oblique")):
        head, mask = mask_on(scan, args.mesh, args.out / f"mask_{name}.nii.gz")
        # The axial slice through the middle of the mask (the grid's own k).
        ks = np.nonzero(mask.labels.any(axis=(0, 1)))[0]
        k = int(ks[len(ks) // 2])
        ax.imshow(head.density()[:, :, k].T, cmap="gray", origin="lower")
        ax.contour(mask.density()[:, :, k].T, levels=[0.5], colors="orange", linewidths=1.2)
        ax.set_title(f"{name} grid, slice k = {k}", fontsize=9)
        ax.set_axis_off()
        print(f"{name}: {int((mask.labels > 0).sum())} mask voxels, affine\n{np.round(mask.affine, 3)}")
    fig.tight_layout()
    fig.savefig(args.out / "mask-on-scan.png")
    print(f"wrote {args.out / 'mask-on-scan.png'}")


if __name__ == "__main__":
    main()
