#!/usr/bin/env bash
# The main job on the bundled example: installs what is missing, builds, and
# voxelizes examples/primitives.json into out/primitives.nrrd, with a PNG slice
# of it (out/primitives-slice.png) and the point-sampled baseline beside it,
# then ray traces the paper's Figure 5 (out/figure5.png, coverage antialiasing;
# out/figure5-closeness.png with the paper's closeness ratio).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
mkdir -p out
vs=build/volsample
$vs voxelize examples/primitives.json -o out/primitives.nrrd --stats
$vs voxelize examples/primitives.json -o out/primitives-point.nrrd --model point --quiet
$vs slice out/primitives.nrrd --axis z --index 48 --scale 3 -o out/primitives-slice.png
$vs slice out/primitives-point.nrrd --axis z --index 48 --scale 3 -o out/primitives-point-slice.png
$vs info out/primitives.nrrd
# The paper's Figure 5, ray traced through its volume sampled voxels.
$vs render examples/figure5-sphere-disk-cone.json -o out/figure5.png --stats
# The same with the paper's own antialiasing (closeness ratio), for comparison.
$vs render examples/figure5-sphere-disk-cone-closeness.json -o out/figure5-closeness.png
echo
echo "wrote out/primitives.nrrd (volume sampled, distance model) and out/primitives-point.nrrd (point sampled)"
echo "look at out/primitives-slice.png beside out/primitives-point-slice.png, and at out/figure5.png"
echo "(out/figure5-closeness.png: the paper's closeness-ratio antialiasing, silhouettes one voxel too large)"
