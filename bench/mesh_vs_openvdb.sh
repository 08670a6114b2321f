#!/usr/bin/env bash
# The mesh benchmark of docs/BENCHMARKS.md: the whole `volsample voxelize MESH
# --res N -o OUT.EXT` command (distance model, uint8: reading the mesh,
# voxelizing, filling, converting, compressing and writing the file) against
# OpenVDB's meshToLevelSet with a half width of 3 voxels on the same mesh and
# voxel size, the mesh already in memory (bench/openvdb_peer/, built when
# libopenvdb-dev is installed), run alternately in the same run. EXT is nrrd
# (dense, gzip), vdb (the sparse path: the dense grid is never allocated) or
# nii.gz. Wall time is the minimum of RUNS runs, CPU time (user + system) too;
# peak memory (max RSS) from /usr/bin/time. CPU time is the fairer comparison
# when other work loads the machine. Needs the meshes of ../shared/data/meshes.
#
#   bench/mesh_vs_openvdb.sh                       bunny00 and armadillo at 128 256 512
#   RES="256 512 1024" bench/mesh_vs_openvdb.sh
#   EXT=vdb MESHES=bunny00 RES="512 1024 2048 4096" RUNS=1 bench/mesh_vs_openvdb.sh
#
# Environment: BUILD_DIR (default build-bench), MESH_DIR, MESHES, RES, RUNS
# (default 3), THREADS (default 2), EXT (default nrrd), PEER_MAX_RES (skip the
# peer above this resolution; default 4096), OUT_DIR.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
# shellcheck source=bench/common.sh
source "$root/bench/common.sh"
build=${BUILD_DIR:-$root/build-bench}
out=${OUT_DIR:-$build/mesh-bench}
mesh_dir=${MESH_DIR:-$root/../shared/data/meshes}
meshes=${MESHES:-bunny00 armadillo}
resolutions=${RES:-128 256 512}
runs=${RUNS:-3}
threads=${THREADS:-2}
ext=${EXT:-nrrd}
peer_max=${PEER_MAX_RES:-4096}
mkdir -p "$out"

echo "== build ($build)" >&2
bench_build "$build" "$out" volsample_cli
peer=""
if cmake --build "$build" -j"$(nproc)" --target volsample_openvdb_peer >> "$out/build.log" 2>&1; then
  peer="$build/volsample_openvdb_peer"
else
  echo "OpenVDB not found: volsample only (install libopenvdb-dev for the peer)" >&2
fi
bench_machine >&2

tsv="$out/results.tsv"
: > "$tsv"
for m in $meshes; do
  file="$mesh_dir/$m.off"
  for n in $resolutions; do
    for r in $(seq "$runs"); do
      # volsample: wall and max RSS of the whole command; its own voxelize and write times.
      /usr/bin/time -f "%e %M %U %S" -o "$out/time.txt" "$build/volsample" voxelize "$file" --res "$n" \
        -o "$out/out.$ext" --threads "$threads" -q --stats 2> "$out/stats.txt"
      read -r wall rss usr sys < "$out/time.txt"
      vox=$(sed -n 's/.* in \([0-9.]*\) s: \([0-9]*\) band.*/\1 \2/p' "$out/stats.txt")
      sizes=$(sed -n 's/^wrote .* (\([0-9]*\) x \([0-9]*\) x \([0-9]*\) .*/\1 \2 \3/p' "$out/stats.txt")
      written=$(sed -n 's/^wrote .*) in \([0-9.]*\) s/\1/p' "$out/stats.txt")
      echo -e "volsample\t$m\t$n\t$r\t$wall\t$rss\t$vox\t$sizes\t$usr $sys\t$written" >> "$tsv"
      rm -f "$out/out.$ext"
      if [ -n "$peer" ] && [ "$n" -le "$peer_max" ]; then
        /usr/bin/time -f "%e %M %U %S" -o "$out/time.txt" "$peer" "$file" "$n" "$threads" > "$out/peer.txt"
        read -r wall rss usr sys < "$out/time.txt"
        read -r psecs pactive ph pload < "$out/peer.txt"
        echo -e "openvdb\t$m\t$n\t$r\t$psecs\t$rss\t$pactive $ph $pload\t-\t$usr $sys\t-" >> "$tsv"
      fi
    done
  done
done
echo "output: .$ext; $(bench_machine)"
python3 - "$tsv" << 'PY'
import sys, collections
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1]) if l.strip()]
vs, vdb = collections.defaultdict(list), collections.defaultdict(list)
for r in rows:
    (vs if r[0] == "volsample" else vdb)[(r[1], int(r[2]))].append(r)
print("| mesh | --res | grid | band voxels | volsample s (whole command) | of it voxelize s "
      "| of it writing s | OpenVDB meshToLevelSet s | volsample / OpenVDB "
      "| CPU s volsample / OpenVDB process | peak MiB | dense uint8 MiB | OpenVDB peak MiB |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
def cpu(r):
    u, s = r[8].split()
    return float(u) + float(s)
for key in vs:
    a = min(vs[key], key=lambda r: float(r[4]))
    wall = float(a[4])
    voxs = min(float(r[6].split()[0]) for r in vs[key])
    band = int(a[6].split()[1])
    dims = [int(x) for x in a[7].split()]
    dense = dims[0] * dims[1] * dims[2] / 2**20
    peakmax = max(int(r[5]) for r in vs[key]) / 1024
    wrote = min(float(r[9]) for r in vs[key])
    if vdb.get(key):
        b = min(vdb[key], key=lambda r: float(r[4]))
        pw, prss = float(b[4]), max(int(r[5]) for r in vdb[key]) / 1024
        ratio, pws, prs = f"{wall / pw:.2f}", f"{pw:.3f}", f"{prss:.0f}"
        c1, c2 = min(cpu(r) for r in vs[key]), min(cpu(r) for r in vdb[key])
        cpus = f"{c1:.2f} / {c2:.2f}"
    else:
        ratio = pws = prs = cpus = "-"
    print(f"| {key[0]} | {key[1]} | {'x'.join(map(str, dims))} | {band} | {wall:.3f} | "
          f"{voxs:.3f} | {wrote:.3f} | {pws} | {ratio} | {cpus} | {peakmax:.0f} | "
          f"{dense:.0f} | {prs} |")
PY
