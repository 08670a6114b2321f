#!/usr/bin/env bash
# The sampled-data benchmarks (bench/sampled_bench.cpp; docs/BENCHMARKS.md
# "Sampled data"): loading the Colin 27 head, intermixing it with a subtracted
# sphere, rendering the cut-away at 512x512 (direct volume rendering and the
# discrete ray tracer), and Figure 7's molecule in mirrors. About 1 minute on
# 2 cores after the build. Needs ../shared/data/volumes/ch2.nii.gz (or
# VOLSAMPLE_HEAD).
#
#   bench/sampled.sh              3 repetitions, the table uses the median
#   QUICK=1 bench/sampled.sh      1 repetition
#
# Environment: BUILD_DIR (default build-bench), OUT_DIR (default
# BUILD_DIR/bench-results), REPS (default 3).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
# shellcheck source=bench/common.sh
source "$root/bench/common.sh"
build=${BUILD_DIR:-$root/build-bench}
out=${OUT_DIR:-$build/bench-results}
reps=${REPS:-3}
[ -n "${QUICK:-}" ] && reps=1
mkdir -p "$out"

echo "== build ($build)"
bench_build "$build" "$out" volsample_bench volsample_cli
bench_machine

cd "$root"
"$build/volsample_bench" --benchmark_filter='^sampled/' --benchmark_repetitions="$reps" \
  --benchmark_report_aggregates_only=true --benchmark_min_time=0.1 \
  --benchmark_out="$out/sampled.json" --benchmark_out_format=json > "$out/sampled.txt"

python3 - "$out/sampled.json" << 'PY'
import json, sys
rows = [b for b in json.load(open(sys.argv[1]))["benchmarks"]
        if b.get("aggregate_name", "median") == "median" or b.get("run_type") == "iteration"]
seen = set()
print("| benchmark | median time | throughput |")
print("|---|---|---|")
for b in rows:
    name = b.get("run_name", b["name"]).removesuffix("/real_time")
    if name in seen:
        continue
    seen.add(name)
    if b.get("error_occurred"):
        print(f"| {name} | skipped: {b.get('error_message', '')} | |")
        continue
    ms = b["real_time"] if b["time_unit"] == "ms" else b["real_time"] / 1e6
    if "rays/s" in b:
        thr = f"{b['rays/s'] / 1e6:.2f} M rays/s ({b['primary/s'] / 1e6:.2f} M primary/s, {b['samples/ray']:.0f} samples/ray)"
    elif "items_per_second" in b:
        thr = f"{b['items_per_second'] / 1e6:.1f} M voxels/s"
    else:
        thr = ""
    print(f"| {name} | {ms:.0f} ms | {thr} |")
PY
