#!/usr/bin/env python3
"""Start-up: whole `volsample` commands on a tiny scene, from process start to
file closed, per model and filter (docs/BENCHMARKS.md, "Start-up").

usage: bench/startup.py [-n RUNS] VOLSAMPLE [VOLSAMPLE ...]

Each binary runs every case RUNS times, interleaved (binaries and cases in
turn, so load drifts hit all alike); prints the median wall time and the median
CPU time (user + sys of the child, from wait4) per case and binary. The scenes
are written to a temporary folder."""
import argparse, json, os, statistics, subprocess, tempfile, time

GRID = {"dims": [8, 8, 8], "origin": [0, 0, 0], "spacing": 1.0}
SCENES = {
    "sphere": {"type": "sphere", "center": [4, 4, 4], "radius": 2.5},
    "box": {"type": "box", "min": [2, 2, 2], "max": [6, 6, 6]},
    "polygon": {"type": "polygon", "vertices": [[1, 1, 4], [7, 1, 4], [7, 7, 4], [1, 7, 4]],
                "thickness": 1.5},
}
MODELS = ["paper", "distance", "exact", "point"]


def cases(folder):
    yield "--help", ["--help"]
    for scene in SCENES:
        for model in MODELS:
            yield f"{scene} {model}", ["voxelize", f"{folder}/{scene}.json", "-o",
                                       f"{folder}/out.nrrd", "--quiet", "--model", model]
    for filt in ["box", "gaussian"]:
        for model in MODELS[:3]:
            yield f"sphere {model} {filt}", ["voxelize", f"{folder}/sphere.json", "-o",
                                             f"{folder}/out.nrrd", "--quiet", "--model", model,
                                             "--filter", filt]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("-n", type=int, default=20)
    ap.add_argument("binaries", nargs="+")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        for name, obj in SCENES.items():
            with open(f"{folder}/{name}.json", "w") as f:
                json.dump({"grid": GRID, "objects": [obj]}, f)
        todo = list(cases(folder))
        wall = {(b, k): [] for b in a.binaries for k, _ in todo}
        cpu = {(b, k): [] for b in a.binaries for k, _ in todo}
        for _ in range(a.n):
            for k, args in todo:
                for b in a.binaries:
                    t = time.perf_counter()
                    p = subprocess.Popen([b] + args, stdout=subprocess.DEVNULL)
                    _, status, ru = os.wait4(p.pid, 0)
                    wall[(b, k)].append(time.perf_counter() - t)
                    cpu[(b, k)].append(ru.ru_utime + ru.ru_stime)
                    if status != 0:
                        raise SystemExit(f"{b} {' '.join(args)} failed ({status})")
    print("| case | " + " | ".join(f"{os.path.basename(b)} wall ms | cpu ms" for b in a.binaries) + " |")
    print("|---|" + "---|---|" * len(a.binaries))
    for k, _ in todo:
        cells = [f"{statistics.median(wall[(b, k)]) * 1e3:.0f} | {statistics.median(cpu[(b, k)]) * 1e3:.0f}"
                 for b in a.binaries]
        print(f"| {k} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
