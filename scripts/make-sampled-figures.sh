#!/usr/bin/env bash
# Regenerates the sampled-data pictures (docs/SAMPLED.md): Figure 7 (a
# simulated molecule in volume sampled mirrors) and Figure 8 (a head with a
# sphere subtracted: direct volume rendering, the discrete ray tracer, and a
# slice through the cut, point sampled beside volume sampled). Needs the
# Colin 27 head at ../shared/data/volumes/ch2.nii.gz. About 10 s on 2 cores.
#
#   scripts/make-sampled-figures.sh           builds with scripts/build.sh first
#   VS=/path/to/volsample scripts/make-sampled-figures.sh   uses that binary
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${VS:-}" ]; then
  scripts/build.sh
  VS=build/volsample
fi
mkdir -p out docs/images
# Figure 7 simulates C60's electron-density-like field from its atoms on load.
"$VS" render examples/figure7-molecule-mirrors.json -o docs/images/figure7-molecule-mirrors.png
"$VS" render examples/figure8-head-cutaway.json -o docs/images/figure8-head-cutaway-dvr.png
"$VS" render examples/figure8-head-cutaway-surface.json \
  -o docs/images/figure8-head-cutaway-surface.png
# The slice view of the cut-away: the head's own grid, axial slice z = 55 mm
# (index 126) through the sphere's centre.
"$VS" voxelize examples/figure8-head-cutaway.json -o out/figure8.nrrd -q
"$VS" slice out/figure8.nrrd --axis z --index 126 --scale 2 -o docs/images/figure8-slice.png
# A close-up of the cut's edge, point sampled (binary matte) beside volume sampled.
"$VS" voxelize examples/figure8-cutaway-closeup.json -o out/figure8-closeup-point.nrrd \
  --model point -q
"$VS" voxelize examples/figure8-cutaway-closeup.json -o out/figure8-closeup.nrrd -q
"$VS" slice out/figure8-closeup-point.nrrd out/figure8-closeup.nrrd --scale 6 \
  -o docs/images/figure8-slice-closeup-point-vs-volume.png
echo "wrote docs/images/figure7-*.png docs/images/figure8-*.png"
