#!/usr/bin/env python3
"""Before/after comparison of two builds of volsample_bench on a noisy machine.

    bench/ab.py REF_BENCH NEW_BENCH [FILTER] [ROUNDS]

Runs the two binaries alternately, ROUNDS times each (default 5), on the
benchmarks matching FILTER, and prints for each benchmark the best (smallest)
wall time of each build and the speed-up. Interference from other work on the
machine only ever slows a run down, so the best of several alternating runs is
the fairest estimate of what each build can do; alternating keeps slow phases
of the machine from favouring one side.
"""
import json
import os
import subprocess
import sys
import tempfile


def run(binary, flt, out):
    subprocess.run([binary, f"--benchmark_filter={flt}", "--benchmark_min_time=0.1",
                    f"--benchmark_out={out}", "--benchmark_out_format=json"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(out) as f:
        return json.load(f)["benchmarks"]


def main():
    ref, new = sys.argv[1], sys.argv[2]
    flt = sys.argv[3] if len(sys.argv) > 3 else "."
    rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 5
    best = {"ref": {}, "new": {}}
    band = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "b.json")
        for _ in range(rounds):
            for side, binary in (("ref", ref), ("new", new)):
                for b in run(binary, flt, out):
                    name = b["name"].replace("/real_time", "")
                    t = b["real_time"]  # all voxelizer benchmarks report ms
                    best[side][name] = min(best[side].get(name, float("inf")), t)
                    if "band" in b:
                        band[name] = b["band"]
    print(f"best of {rounds} alternating runs, wall ms; M/s = band voxels per second\n")
    print("| benchmark | before ms | after ms | speed-up | before M/s | after M/s |")
    print("|---|---|---|---|---|---|")
    for name, t_new in best["new"].items():
        t_ref = best["ref"].get(name)
        if t_ref is None:
            continue
        n = band.get(name, 0)
        rates = [f"{n / (t * 1e-3) / 1e6:.0f}" if n else "-" for t in (t_ref, t_new)]
        print(f"| {name} | {t_ref:.3f} | {t_new:.3f} | {t_ref / t_new:.2f} | {rates[0]} | {rates[1]} |")


if __name__ == "__main__":
    main()
