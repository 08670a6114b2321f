"""A scene built in Python: voxelize with a progress bar, save, render.

    PYTHONPATH=build/python python3 examples/python/scene_in_python.py [-o out/]

Builds a ring of spheres around a torus with a box cut away (a CSG
difference) as a plain dict, voxelizes it with a text progress bar (the
progress callback; tqdm works the same way), saves the volume as NIfTI and
NRRD and ray traces it into a PNG.
"""

import argparse
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import volsample as vs  # noqa: E402


def make_scene(n=128):
    c = n / 2
    spheres = [{"type": "sphere", "radius": n / 14,
                "center": [c + 0.36 * n * math.cos(a), c + 0.36 * n * math.sin(a), c],
                "material": {"color": [0.2 + 0.1 * i, 0.5, 0.9 - 0.1 * i]}}
               for i, a in enumerate(2 * math.pi * t / 8 for t in range(8))]
    ring = {"type": "csg", "op": "difference", "name": "cut torus",
            "material": {"color": [0.9, 0.7, 0.3]},
            "children": [{"type": "torus", "center": [c, c, c], "axis": [0, 0, 1],
                          "major": 0.22 * n, "minor": 0.07 * n},
                         {"type": "box", "min": [c, c, 0], "max": [n, n, n]}]}
    return {
        "grid": {"dims": [n, n, n], "origin": [0, 0, 0], "spacing": 1.0},
        "model": "distance",
        "objects": [ring, *spheres],
        "camera": {"type": "pinhole", "eye": [c, -1.1 * n, 1.2 * n], "look_at": [c, c, c],
                   "up": [0, 0, 1], "fov_deg": 35},
        "lights": [{"type": "point", "position": [-n, -n, 2 * n]}],
        "render": {"width": 384, "height": 288, "antialias": "coverage"},
    }


def progress(fraction, label):
    bar = "#" * int(30 * fraction)
    sys.stderr.write(f"\r{label:28s} [{bar:30s}] {100 * fraction:3.0f}%")
    if fraction >= 1.0:
        sys.stderr.write("\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output-dir", default="out")
    args = ap.parse_args()
    out = pathlib.Path(args.output_dir)
    out.mkdir(parents=True, exist_ok=True)

    scene = make_scene()
    vol = vs.voxelize(scene, progress=progress)
    print(vol, vol.metadata["volsample_objects"], "objects")
    vs.save(vol, out / "python-scene.nii.gz")
    vs.save(vol, out / "python-scene.nrrd")
    image = vs.render(scene, volume=vol)  # (H, W, 3) uint8, row 0 at the top
    plt.imsave(out / "python-scene.png", image)
    print("wrote", out / "python-scene.nii.gz", out / "python-scene.nrrd", out / "python-scene.png")


if __name__ == "__main__":
    main()
