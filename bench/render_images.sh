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
    --normals central --reconstruction trilinear
  # The point-sampled baseline, traced the same way.
  "$v" render "$root/examples/$fig-point.json" -o "$img/$n-point.png" $size --antialias closeness \
    --normals central --reconstruction trilinear
  # Better than the paper: profile coverage, the distance reconstruction (the defaults).
  "$v" render "$root/examples/$fig.json" -o "$img/$n-coverage.png" $size --antialias coverage \
    --reconstruction distance
  # The same with the crease model (sharp edges within 0.1 voxel).
  "$v" render "$root/examples/$fig.json" -o "$img/$n-creases.png" $size --antialias coverage \
    --reconstruction creases
  # Before issue 21: the same with the trilinear reconstruction and B-spline normals.
  "$v" render "$root/examples/$fig.json" -o "$img/$n-trilinear.png" $size \
    --antialias coverage --normals bspline --reconstruction trilinear
  # The conventional ray tracer: exact intersections, one ray per pixel (jagged).
  "$v" render "$root/examples/$fig.json" -o "$img/$n-analytic.png" $size --tracer analytic
done
# Figs. 9 and 10 and issue 21: error images of the accuracy study (sphere, cube, cylinder, notch),
# trilinear against distance and creases.
tmp=$(mktemp -d)
"$v" accuracy --reconstruction trilinear distance creases --normals central bspline --image-dir "$tmp" \
  > /dev/null
for f in sphere-surface-uint8-trilinear-trilinear-central sphere-normal-uint8-trilinear-trilinear-central \
  sphere-normal-uint8-trilinear-trilinear-bspline sphere-surface-uint8-distance sphere-normal-uint8-distance \
  sphere-surface-float32-trilinear-trilinear-bspline sphere-surface-float32-distance \
  sphere-normal-float32-distance cube-surface-float32-trilinear-trilinear-bspline \
  cube-surface-float32-distance cube-surface-uint8-distance cube-surface-float32-creases \
  cube-surface-uint8-creases cylinder-surface-float32-distance cylinder-surface-uint8-distance \
  cylinder-surface-float32-creases cylinder-surface-uint8-creases notch-surface-float32-distance \
  notch-surface-float32-creases notch-surface-uint8-creases; do
  cp "$tmp/$f.png" "$img/accuracy-${f/-trilinear-trilinear/-trilinear}.png"
done
rm -rf "$tmp"
