#!/usr/bin/env bash
# Bit-identity check for voxelizer changes: voxelizes a few scenes with two
# builds of the CLI for every model, dtype and thread count and compares the
# NRRD files byte for byte (raw encoding, so header and data are both compared).
#
#   bench/compare_outputs.sh REFERENCE_CLI CANDIDATE_CLI
#
# With the data folder's meshes (MESH_DIR), it also compares the mesh shortcut's outputs
# (every model but exact, uint8 and float32, at MESH_RES).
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

# Meshes through the narrow band (the `voxelize MESH --res N` shortcut), when the
# data folder's meshes are there (MESH_DIR, default ../shared/data/meshes; MESH_RES,
# default "64 200"): every shared mesh and an open bunny (every 50th face removed).
mesh_dir=${MESH_DIR:-$root/../shared/data/meshes}
if [ -d "$mesh_dir" ]; then
  meshes=("$mesh_dir"/*.off)
  if [ -f "$mesh_dir/bunny00.off" ]; then
    awk 'NR == 1 || !NF { print; next }
         NR == 2 { split($0, c); nv = c[1]; nf = c[2]; print nv, nf - int((nf + 49) / 50), 0; next }
         ++n <= nv { print; next }
         (n - nv - 1) % 50 != 0 { print }' "$mesh_dir/bunny00.off" >"$tmp/bunny_open.off"
    meshes+=("$tmp/bunny_open.off")
  fi
  for mesh in "${meshes[@]}"; do
    for res in ${MESH_RES:-64 200}; do
      for model in distance paper point; do
        for dtype in uint8 float32; do
          name=$(basename "$mesh" .off)-$res-$model-$dtype
          "$ref" voxelize "$mesh" --res "$res" -o "$tmp/ref.nrrd" --model $model --dtype $dtype \
            --encoding raw -q
          "$new" voxelize "$mesh" --res "$res" -o "$tmp/new.nrrd" --model $model --dtype $dtype \
            --encoding raw -q
          total=$((total + 1))
          if cmp -s "$tmp/ref.nrrd" "$tmp/new.nrrd"; then
            echo "same     $name"
          else
            echo "DIFFERS  $name"
            fail=$((fail + 1))
          fi
        done
      done
    done
  done
fi

echo "$((total - fail)) passed, $fail failed"
[ "$fail" -eq 0 ]
