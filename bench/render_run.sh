#!/usr/bin/env bash
# Renderer benchmarks: builds Release, runs the render/* benchmarks of
# bench/render_bench.cpp and an end-to-end timing of `volsample render`
# (voxelization included) on the Figure 5 and 6 examples, and prints the
# tables of docs/BENCHMARKS.md ("Rendering"). About 2 minutes on 2 cores.
#
#   bench/render_run.sh            everything
#   QUICK=1 bench/render_run.sh    128^3 scenes only, one repetition
#
# Environment: BUILD_DIR (default build-bench), OUT_DIR (default
# BUILD_DIR/render-results), THREADS (default 0 = all cores).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
# shellcheck source=bench/common.sh
source "$root/bench/common.sh"
build=${BUILD_DIR:-$root/build-bench}
out=${OUT_DIR:-$build/render-results}
threads=${THREADS:-0}
filter='^render/'
[ -n "${QUICK:-}" ] && filter='^render/.*/128/'
mkdir -p "$out"

echo "== build ($build)"
bench_build "$build" "$out" volsample_bench volsample_cli

echo "== machine"
bench_machine

echo "== benchmarks"
"$build/volsample_bench" --benchmark_filter="$filter" --benchmark_out="$out/render.json" \
  --benchmark_out_format=json > "$out/render.txt"

echo "== CLI end to end (voxelize + render, 512x512, max_depth 1)"
: > "$out/cli.txt"
for scene in figure5-sphere-disk-cone figure6-soft-shadows; do
  for dims in 128 256; do
    [ -n "${QUICK:-}" ] && [ "$dims" = 256 ] && continue
    python3 - "$root/examples/$scene.json" "$dims" "$out/$scene-$dims.json" << 'PY'
import json, sys
s = json.load(open(sys.argv[1]))
d = int(sys.argv[2])
s["grid"]["dims"] = [d, d, d]
s["grid"]["spacing"] = 128.0 / d
s["render"]["max_depth"] = 1
json.dump(s, open(sys.argv[3], "w"))
PY
    s=$(date +%s%N)
    "$build/volsample" render "$out/$scene-$dims.json" -o "$out/$scene-$dims.png" \
      --threads "$threads" --stats 2> "$out/stats.txt"
    e=$(date +%s%N)
    printf '%s %s^3: %.3f s end to end; %s\n' "$scene" "$dims" \
      "$(awk -v d=$((e - s)) 'BEGIN { print d / 1e9 }')" "$(cat "$out/stats.txt")" | tee -a "$out/cli.txt"
  done
done

echo "== summary"
python3 - "$out/render.json" << 'PY' | tee "$out/summary.md"
import json, sys
runs = {b["name"].replace("/iterations:2", "").replace("/iterations:5", "").replace("/real_time", ""): b
        for b in json.load(open(sys.argv[1]))["benchmarks"]}
print("| scene | grid | tracer | ms / image | M rays/s | speed vs skipping |")
print("|---|---|---|---|---|---|")
for name, b in sorted(runs.items()):
    _, scene, dims, variant = name.split("/")
    base = runs.get(f"render/{scene}/{dims}/skip")
    ratio = base["real_time"] / b["real_time"] if base else float("nan")
    label = {"skip": "discrete, DDA skipping", "plain": "discrete, plain stepping",
             "analytic": "analytic, 1 spp", "coverage": "discrete, coverage AA"}[variant]
    print(f"| {scene} | {dims}^3 | {label} | {b['real_time']:.0f} | {b['rays/s'] / 1e6:.2f} | "
          f"{ratio:.2f}x |")
PY
