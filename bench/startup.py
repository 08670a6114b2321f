#!/usr/bin/env python3
"""Start-up: whole `volsample` commands on a tiny scene, from process start to
file closed, per model and filter (docs/BENCHMARKS.md, "Start-up").

usage: bench/startup.py [-n RUNS] [--cache warm|cold|both] VOLSAMPLE [VOLSAMPLE ...]

Each binary runs every case RUNS times, interleaved (binaries and cases in
turn, so load drifts hit all alike); prints the median wall time and the median
CPU time (user + sys of the child, from wait4) per case and binary. The scenes
are written to a temporary folder.

The Eq. 1 tables that take long to build are kept on disk across processes
(src/filters/table_cache.h): "warm" runs with a cache folder of its own that an
untimed first run of each case has filled (what every run after a user's first
sees), "cold" with the cache off (VOLSAMPLE_TABLE_CACHE=off: every table built,
as a first run). Binaries without the cache ignore the variable. Report CPU
time on a shared machine: wall time waits for other work."""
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


def run(binary, args, env):
    t = time.perf_counter()
    p = subprocess.Popen([binary] + args, stdout=subprocess.DEVNULL, env=env)
    _, status, ru = os.wait4(p.pid, 0)
    if status != 0:
        raise SystemExit(f"{binary} {' '.join(args)} failed ({status})")
    return time.perf_counter() - t, ru.ru_utime + ru.ru_stime


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("-n", type=int, default=20)
    ap.add_argument("--cache", choices=["warm", "cold", "both"], default="both")
    ap.add_argument("binaries", nargs="+")
    a = ap.parse_args()
    states = ["warm", "cold"] if a.cache == "both" else [a.cache]
    with tempfile.TemporaryDirectory() as folder:
        for name, obj in SCENES.items():
            with open(f"{folder}/{name}.json", "w") as f:
                json.dump({"grid": GRID, "objects": [obj]}, f)
        env = {"warm": dict(os.environ, VOLSAMPLE_TABLE_CACHE=f"{folder}/cache"),
               "cold": dict(os.environ, VOLSAMPLE_TABLE_CACHE="off")}
        todo = [(f"{k} ({state})" if len(states) > 1 else k, args, env[state])
                for state in states for k, args in cases(folder)
                if not (state == "cold" and k == "--help")]
        if "warm" in states:  # fill the cache
            for _, args, e in todo:
                for b in a.binaries:
                    if e is env["warm"]:
                        run(b, args, e)
        wall = {(b, k): [] for b in a.binaries for k, _, _ in todo}
        cpu = {(b, k): [] for b in a.binaries for k, _, _ in todo}
        for _ in range(a.n):
            for k, args, e in todo:
                for b in a.binaries:
                    w, c = run(b, args, e)
                    wall[(b, k)].append(w)
                    cpu[(b, k)].append(c)
    # With two or more binaries: the last one's median CPU time over the first's.
    ratio = len(a.binaries) > 1
    print("| case | " + " | ".join(f"{os.path.basename(b)} wall ms | cpu ms" for b in a.binaries) +
          (" | cpu last/first |" if ratio else " |"))
    print("|---|" + "---|---|" * len(a.binaries) + ("---|" if ratio else ""))
    for k, _, _ in todo:
        med = [statistics.median(cpu[(b, k)]) for b in a.binaries]
        cells = [f"{statistics.median(wall[(b, k)]) * 1e3:.0f} | {m * 1e3:.0f}"
                 for b, m in zip(a.binaries, med)]
        if ratio:
            cells.append(f"{med[-1] / med[0]:.2f}" if med[0] > 0 else "-")
        print(f"| {k} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
