#!/usr/bin/env bash
# Installs the Debian packages volsample builds with, when any is missing.
# Safe to run repeatedly: it only calls apt-get when something is absent.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libglm-dev libfmt-dev nlohmann-json3-dev libcli11-dev libtbb-dev libboost-dev
  zlib1g-dev libpng-dev libnifti2-dev libassimp-dev libopenvdb-dev
  # .zarr chunks (src/io/zarr.cpp); OpenVDB depends on it too.
  libblosc-dev
  # gzip outputs (.nrrd, .nii.gz) are deflated by ISA-L (src/io/gzip_writer.cpp).
  libisal-dev
  # The CLI's allocator (CMakeLists.txt says why), linked statically.
  libjemalloc-dev
  libgtest-dev libbenchmark-dev
  # .ci/run's sanitizer and fuzz builds (docs/RELIABILITY.md): clang with
  # libFuzzer and the sanitizer runtimes; ccache shares objects between builds.
  clang libclang-rt-14-dev ccache
  # The Python package (python/, docs/PYTHON.md) and its tests and examples.
  pybind11-dev python3-dev python3-numpy python3-pytest python3-setuptools python3-pip
  python3-venv python3-meshio python3-matplotlib python3-pil
  # volsample.distributed (docs/DISTRIBUTED.md): Dask and Zarr.
  python3-distributed python3-zarr
  # Test only: tests/formats_test.cpp reads our .nii.gz and .vdb files with
  # the formats' own Python readers (skipped when they are absent).
  python3-nibabel python3-openvdb
  # Test only: tests/python/test_mrc.py validates and reads our .mrc maps with mrcfile.
  python3-mrcfile
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  exit 0
fi

echo "setup: installing missing Debian packages: ${missing[*]}" >&2
sudo=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
