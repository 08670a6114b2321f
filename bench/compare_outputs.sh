#!/usr/bin/env bash
# Bit-identity check for voxelizer changes: voxelizes a few scenes with two
# builds of the CLI for every model, dtype and thread count and compares the
# NRRD files byte for byte (raw encoding, so header and data are both compared).
#
#   bench/compare_outputs.sh REFERENCE_CLI CANDIDATE_CLI
#
# Typical use: build the code before a change into one folder and after it into
# another (e.g. a copy of the tree with the old src/voxelize/voxelizer.cpp), then run
# this. It also checks that each CLI gives the same bytes on 1 and 2 threads.
# Exit status 0 when everything matches.
set -euo pipefail

ref=${1:?usage: compare_outputs.sh REFERENCE_CLI CANDIDATE_CLI}
new=${2:?usage: compare_outputs.sh REFERENCE_CLI CANDIDATE_CLI}
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

fail=0
total=0
check() {  # scene model dtype
  local scene=$1 model=$2 dtype=$3 name
  name=$(basename "$scene" .json)-$model-$dtype
  "$ref" voxelize "$scene" -o "$tmp/ref.nrrd" --model "$model" --dtype "$dtype" --threads 2 \
    --encoding raw -q
  for t in 1 2; do
    "$new" voxelize "$scene" -o "$tmp/new$t.nrrd" --model "$model" --dtype "$dtype" --threads $t \
      --encoding raw -q
    total=$((total + 1))
    if cmp -s "$tmp/ref.nrrd" "$tmp/new$t.nrrd"; then
      echo "same     $name threads=$t"
    else
      echo "DIFFERS  $name threads=$t ($(cmp -l "$tmp/ref.nrrd" "$tmp/new$t.nrrd" | wc -l) bytes)"
      fail=$((fail + 1))
    fi
  done
}

for model in distance paper point; do
  for dtype in uint8 uint16 float32; do
    check "$root/examples/primitives.json" $model $dtype
    check "$root/bench/scenes/spheres_boxes.json" $model $dtype
    check "$root/bench/scenes/offgrid.json" $model $dtype
  done
done
# The exact model integrates numerically: small scenes only.
for dtype in uint8 float32; do
  check "$root/bench/scenes/offgrid.json" exact $dtype
  check "$root/bench/scenes/spheres_boxes.json" exact $dtype
done

echo "$((total - fail)) passed, $fail failed"
[ "$fail" -eq 0 ]
