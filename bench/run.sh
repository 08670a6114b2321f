#!/usr/bin/env bash
# Builds Release, runs the voxelizer benchmarks and an end-to-end timing of the
# CLI, and prints the summary tables of docs/BENCHMARKS.md. About 3-5 minutes
# on 2 cores (plus the build when the build folder is new).
#
#   bench/run.sh                 everything
#   QUICK=1 bench/run.sh         one repetition each, shorter runs (~1 minute)
#   FILTER='voxelize/sphere' bench/run.sh   only matching benchmarks
#
# Environment: BUILD_DIR (default build-bench), OUT_DIR (default
# BUILD_DIR/bench-results), REPS (default 3: the tables use the median).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
# shellcheck source=bench/common.sh
source "$root/bench/common.sh"
build=${BUILD_DIR:-$root/build-bench}
out=${OUT_DIR:-$build/bench-results}
reps=${REPS:-3}
min_time=0.2
if [ -n "${QUICK:-}" ]; then reps=1; min_time=0.05; fi
filter=${FILTER:-.}
mkdir -p "$out"

echo "== build ($build)"
bench_build "$build" "$out" volsample_bench volsample_cli

echo "== machine"
bench_machine

echo "== benchmarks (repetitions: $reps)"
"$build/volsample_bench" --benchmark_filter="$filter" --benchmark_repetitions="$reps" \
  --benchmark_report_aggregates_only=true --benchmark_min_time="$min_time" \
  --benchmark_out="$out/bench.json" --benchmark_out_format=json > "$out/bench.txt"

echo "== CLI end to end"
scene="$root/examples/primitives.json"
runs=5
[ -n "${QUICK:-}" ] && runs=2
: > "$out/cli.tsv"
for model in distance paper point; do
  if command -v hyperfine > /dev/null; then
    hyperfine -N -w 1 -r "$runs" --export-json "$out/cli-$model.json" \
      "$build/volsample voxelize $scene -o $out/cli.nrrd --model $model -q" > /dev/null
    python3 - "$out/cli-$model.json" "$model" >> "$out/cli.tsv" << 'EOF'
import json, sys
r = json.load(open(sys.argv[1]))["results"][0]["times"]
print(sys.argv[2], *("%.4f" % t for t in r), sep="\t")
EOF
  else
    "$build/volsample" voxelize "$scene" -o "$out/cli.nrrd" --model $model -q  # warm-up
    line=$model
    for _ in $(seq "$runs"); do
      s=$(date +%s%N)
      "$build/volsample" voxelize "$scene" -o "$out/cli.nrrd" --model $model -q
      e=$(date +%s%N)
      line+=$(awk -v d=$((e - s)) 'BEGIN { printf "\t%.4f", d / 1e9 }')
    done
    echo "$line" >> "$out/cli.tsv"
  fi
done
# The voxelizer's own share: --stats times voxelize() (tables included).
for model in distance paper point; do
  printf '%-8s ' "$model"
  "$build/volsample" voxelize "$scene" -o "$out/cli.nrrd" --model $model -q --stats 2>&1
done | tee "$out/cli-stats.txt"

echo "== summary (medians; raw results in $out)"
python3 "$root/bench/summarize.py" "$out/bench.json" "$out/cli.tsv" | tee "$out/summary.md"
