#!/usr/bin/env bash
# Regenerates the renderer's pictures in docs/images (figure5*, figure6*,
# accuracy*) from the examples and the accuracy study. About a minute.
#
#   bench/render_images.sh [BUILD_DIR]     (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
v="$build/volsample"
img="$root/docs/images"
size="--width 400 --height 400"
mkdir -p "$img"
for fig in figure5-sphere-disk-cone figure6-soft-shadows; do
  n=${fig%%-*}
  # The paper's method: closeness-ratio antialiasing, central-difference normals.
  "$v" render "$root/examples/$fig.json" -o "$img/$n-volume.png" $size --antialias closeness \
    --normals central
  # The point-sampled baseline, traced the same way.
  "$v" render "$root/examples/$fig-point.json" -o "$img/$n-point.png" $size --antialias closeness \
    --normals central
  # Better than the paper: profile coverage and B-spline gradient normals.
  "$v" render "$root/examples/$fig.json" -o "$img/$n-coverage.png" $size \
    --antialias coverage --normals bspline
  # The conventional ray tracer: exact intersections, one ray per pixel (jagged).
  "$v" render "$root/examples/$fig.json" -o "$img/$n-analytic.png" $size --tracer analytic
done
# Figs. 9 and 10: error images of the accuracy study (uint8, both estimators).
tmp=$(mktemp -d)
"$v" accuracy --dtype uint8 --normals central bspline --image-dir "$tmp" > /dev/null
cp "$tmp/accuracy-intersection-uint8-trilinear-central.png" "$img/accuracy-intersection-uint8.png"
cp "$tmp/accuracy-normal-uint8-trilinear-central.png" "$img/accuracy-normal-uint8-central.png"
cp "$tmp/accuracy-normal-uint8-trilinear-bspline.png" "$img/accuracy-normal-uint8-bspline.png"
rm -rf "$tmp"
