"""A scan and an implant in one volume (sampled data intermixed with geometry).

    PYTHONPATH=build/python python3 examples/python/scan_implant.py [--scan FILE] [-o out/]

The scan is ../shared/data/volumes/ch2.nii.gz (the Colin 27 head) when it is
there and no --scan is given, else a synthetic "bone" made here with numpy
(a noisy ellipsoidal shell, saved as NIfTI). A volume sampled screw (a
cylinder with a cone tip, the union of a CSG node) is voxelized straight onto
the scan's own lattice ("grid": {"from": "scan"}), so the scan is not
resampled. Writes the mixed volume and a slice plot of scan, implant and mix.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import volsample as vs  # noqa: E402

HEAD = pathlib.Path(__file__).resolve().parents[3] / "shared" / "data" / "volumes" / "ch2.nii.gz"


def synthetic_scan(path, n=96):
    """A noisy ellipsoidal shell of 'bone' (raw values 0..1000), 1 mm voxels, as NIfTI."""
    rng = np.random.default_rng(1)
    i, j, k = np.meshgrid(*(np.arange(n),) * 3, indexing="ij")
    r = np.sqrt(((i - n / 2) / 0.42) ** 2 + ((j - n / 2) / 0.36) ** 2 + ((k - n / 2) / 0.4) ** 2) / n
    bone = np.clip(1 - np.abs(r - 0.9) / 0.08, 0, 1) * 900 + 60 * (r < 0.9)
    scan = (bone + rng.normal(0, 25, bone.shape)).astype(np.float32)
    vs.save(vs.Volume.from_array(scan, origin=(-n / 2, -n / 2, -n / 2), spacing=1.0), path)
    return path, [0, 900]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scan", help="NIfTI or NRRD scan (default: ch2.nii.gz if present, "
                                   "else a synthetic one)")
    ap.add_argument("-o", "--output-dir", default="out")
    args = ap.parse_args()
    out = pathlib.Path(args.output_dir)
    out.mkdir(parents=True, exist_ok=True)

    if args.scan:
        scan_path, window = pathlib.Path(args.scan), "auto"
    elif HEAD.exists():
        scan_path, window = HEAD, [0, 100]  # the skin at density 0.5 (docs/SAMPLED.md)
    else:
        scan_path, window = synthetic_scan(out / "synthetic-scan.nii.gz")
    scan = vs.load(scan_path)
    a = scan.affine
    centre = (a @ [*(np.array(scan.shape) / 2), 1])[:3]
    extent = np.abs(a[:3, :3] @ np.array(scan.shape))
    # The screw: along x through the scan's centre, from outside to a third of the way in.
    x0, x1 = centre[0] - 0.55 * extent[0], centre[0] - 0.15 * extent[0]
    radius = 0.025 * extent.min()
    screw = {"type": "csg", "op": "union", "name": "screw", "children": [
        {"type": "cylinder", "base": [x0, centre[1], centre[2]], "top": [x1, centre[1], centre[2]],
         "radius": radius},
        {"type": "cone", "base": [x1, centre[1], centre[2]],
         "apex": [x1 + 4 * radius, centre[1], centre[2]], "radius": radius}]}
    scan_obj = {"type": "volume", "name": "scan", "file": str(scan_path), "window": window}
    grid = {"from": "scan"}

    # The scan alone (windowed to [0, 1]) and scan + screw, both on the scan's lattice.
    windowed = vs.voxelize({"grid": grid, "objects": [scan_obj]})
    mixed = vs.voxelize({"grid": grid, "objects": [scan_obj, screw]}, dtype="float32")
    vs.save(mixed, out / "scan-implant.nii.gz")

    # Slices through the screw's axis (world z = centre[2]).
    k = int(round(np.linalg.solve(a, [*centre, 1])[2]))
    fig, axes = plt.subplots(1, 2, figsize=(10, 5))
    for ax, (title, vol) in zip(axes, (("scan", windowed), ("scan + volume sampled screw", mixed))):
        ax.imshow(vol.density()[:, :, k].T, origin="lower", cmap="gray", vmin=0, vmax=1,
                  interpolation="nearest")
        ax.set_title(f"{title}, k = {k}")
    fig.tight_layout()
    fig.savefig(out / "scan-implant.png", dpi=100)
    print(mixed, "->", out / "scan-implant.nii.gz", out / "scan-implant.png")


if __name__ == "__main__":
    main()
