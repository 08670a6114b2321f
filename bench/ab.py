#!/usr/bin/env python3
"""Before/after comparison of two builds of volsample_bench on a noisy machine.

    bench/ab.py [--per-process] REF_BENCH NEW_BENCH [FILTER] [ROUNDS]

Runs the two binaries alternately, ROUNDS times each (default 5), on the
benchmarks matching FILTER, and prints for each benchmark the best (smallest)
wall time of each build and the speed-up. Interference from other work on the
machine only ever slows a run down, so the best of several alternating runs is
the fairest estimate of what each build can do; alternating keeps slow phases
of the machine from favouring one side.

--per-process runs every benchmark in a process of its own (the two builds
alternating per benchmark, with the suite's own iteration settings), as a
user runs one command per process: in one process, the heap that earlier
benchmarks leave behind changes how fast the next one allocates (a scene of
10^5 objects measured 7-10 % apart after the many-sphere cases, in either
direction between builds). Only benchmarks both builds have are run.
"""
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile


def run(binary, flt, out, *extra):
    subprocess.run([binary, f"--benchmark_filter={flt}", *extra, f"--benchmark_out={out}",
                    "--benchmark_out_format=json"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(out) as f:
        return [b for b in json.load(f)["benchmarks"] if b.get("run_type", "iteration") == "iteration"]


def names(binary):
    out = subprocess.run([binary, "--benchmark_list_tests"], check=True, capture_output=True,
                         text=True).stdout
    return [n.strip() for n in out.splitlines() if n.strip()]


def exact(name):
    """A --benchmark_filter (POSIX extended regex) matching only `name`."""
    return "^" + "".join("\\" + c if c in ".[]()*+?{}|^$\\" else c for c in name) + "$"


def main():
    args = [a for a in sys.argv[1:] if a != "--per-process"]
    per_process = len(args) != len(sys.argv) - 1
    ref, new = args[0], args[1]
    flt = args[2] if len(args) > 2 else "."
    rounds = int(args[3]) if len(args) > 3 else 5
    best = {"ref": {}, "new": {}}
    band = {}

    def record(side, results):
        for b in results:
            name = b["name"].replace("/real_time", "")
            t = b["real_time"]  # all voxelizer benchmarks report ms
            best[side][name] = min(best[side].get(name, float("inf")), t)
            if "band" in b:
                band[name] = b["band"]

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "b.json")
        if per_process:
            both = set(names(ref))
            todo = [n for n in names(new) if n in both and re.search(flt, n)]
            for _ in range(rounds):
                for name in todo:
                    for side, binary in (("ref", ref), ("new", new)):
                        record(side, run(binary, exact(name), out))
        else:
            for _ in range(rounds):
                for side, binary in (("ref", ref), ("new", new)):
                    record(side, run(binary, flt, out, "--benchmark_min_time=0.1"))
    print(f"best of {rounds} alternating runs, wall ms; M/s = band voxels per second\n")
    print("| benchmark | before ms | after ms | speed-up | before M/s | after M/s |")
    print("|---|---|---|---|---|---|")
    ups = []
    for name, t_new in best["new"].items():
        t_ref = best["ref"].get(name)
        if t_ref is None:
            continue
        n = band.get(name, 0)
        rates = [f"{n / (t * 1e-3) / 1e6:.0f}" if n else "-" for t in (t_ref, t_new)]
        print(f"| {name} | {t_ref:.3f} | {t_new:.3f} | {t_ref / t_new:.2f} | {rates[0]} | {rates[1]} |")
        ups.append(t_ref / t_new)
    if ups:
        print(f"\ngeometric mean speed-up over {len(ups)} benchmarks: "
              f"{statistics.geometric_mean(ups):.3f}")


if __name__ == "__main__":
    main()
