#!/usr/bin/env bash
# Regenerates the pictures in docs/images from the bundled examples.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
vs=build/volsample
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p docs/images
for m in point distance paper exact; do
  $vs voxelize examples/primitives.json -o "$tmp/prim-$m.nrrd" --model "$m" --quiet
  $vs voxelize examples/closeup.json -o "$tmp/close-$m.nrrd" --model "$m" --quiet
done
$vs slice "$tmp/prim-point.nrrd" "$tmp/prim-distance.nrrd" --axis z --index 48 --scale 2 \
  -o docs/images/primitives-point-vs-volume.png
$vs slice "$tmp/close-point.nrrd" "$tmp/close-distance.nrrd" --axis z --index 4 --scale 8 \
  -o docs/images/closeup-point-vs-volume.png
$vs slice "$tmp/close-paper.nrrd" "$tmp/close-distance.nrrd" "$tmp/close-exact.nrrd" --axis z \
  --index 4 --scale 6 -o docs/images/closeup-paper-distance-exact.png
$vs slice "$tmp/prim-distance.nrrd" --axis y --index 80 --scale 2 --colormap \
  -o docs/images/primitives-y80-colormap.png
echo "wrote docs/images/*.png"
