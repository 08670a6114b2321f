#!/usr/bin/env bash
# Builds oneTBB with -fsanitize=thread into DIR (default build-tsan/tbb), so
# that the TSan stage of .ci/run sees the synchronisation with which oneTBB
# hands a task to a worker and joins it (docs/RELIABILITY.md, "Sanitizers").
# Debian ships oneTBB uninstrumented, and TSan then reports every write before
# a parallel_for against the reads inside it. The source is Debian's own
# (the same 2021.8.0 as libtbb-dev), checked against the sha256 of its .dsc.
# Prints the install prefix on success; exits non-zero (and says why) if the
# source cannot be fetched or built.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-tsan/tbb}
version=2021.8.0
sha256=7e9111b8bb59c8800bf6d0b06afe7b0891937443d2dae1ee1101c8e2ede6a7ef
url=http://deb.debian.org/debian/pool/main/o/onetbb/onetbb_${version}.orig.tar.xz
prefix=$PWD/$dir/install
if [[ -f $prefix/.complete ]]; then
  echo "$prefix"
  exit 0
fi
mkdir -p "$dir"
tarball=$dir/onetbb_${version}.orig.tar.xz
if [[ ! -f $tarball ]] || ! echo "$sha256  $tarball" | sha256sum -c --status; then
  curl -fsS --retry 3 -o "$tarball.part" "$url" >&2
  echo "$sha256  $tarball.part" | sha256sum -c --status ||
    { echo "build-tbb-tsan: $url does not match sha256 $sha256" >&2; exit 1; }
  mv "$tarball.part" "$tarball"
fi
rm -rf "$dir/src" "$dir/build" "$prefix"
mkdir -p "$dir/src"
tar -xJf "$tarball" -C "$dir/src" --strip-components=1
# TBB_SANITIZE adds -fsanitize=thread to oneTBB's own flags; tbbmalloc and
# tbbbind are not used by volsample (it links TBB::tbb only).
CC=clang CXX=clang++ cmake -S "$dir/src" -B "$dir/build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" -DTBB_SANITIZE=thread \
  -DTBB_TEST=OFF -DTBB_EXAMPLES=OFF -DTBB_STRICT=OFF -DTBBMALLOC_BUILD=OFF \
  -DTBB_DISABLE_HWLOC_AUTOMATIC_SEARCH=ON "-DCMAKE_INSTALL_PREFIX=$prefix" >&2
cmake --build "$dir/build" -j"$(nproc)" >&2
cmake --install "$dir/build" >&2
touch "$prefix/.complete"
echo "$prefix"
