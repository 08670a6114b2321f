#!/usr/bin/env bash
# Regenerates every picture in docs/images from the bundled examples (and the
# shared data in ../shared/data where a figure needs it).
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
# The renderer's pictures (Figures 5, 6, 9, 10) and the sampled-data figures (7, 8).
bench/render_images.sh "$PWD/build"
VS=$vs scripts/make-sampled-figures.sh
# The bunny (docs/MESHES.md), when the shared meshes are there.
bunny=../shared/data/meshes/bunny00.off
if [ -f "$bunny" ]; then
  $vs voxelize "$bunny" --res 256 -o "$tmp/bunny.nrrd" --quiet
  $vs slice "$tmp/bunny.nrrd" --axis y --index 22 -o docs/images/bunny-slice-y.png
  $vs render examples/bunny.json --volume "$tmp/bunny.nrrd" -o docs/images/bunny-render.png
else
  echo "no $bunny: bunny pictures left as they are" >&2
fi
echo "wrote docs/images/*.png"
