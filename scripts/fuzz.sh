#!/usr/bin/env bash
# Builds one libFuzzer target and runs it from its seed corpus.
#
#   scripts/fuzz.sh TARGET SECONDS [extra libFuzzer flags]
#   TARGET: scene | nrrd | nifti | mesh | xyz | vdb | arrays | mrc   (fuzz/<TARGET>_fuzz.cpp)
#
# The build is clang with -fsanitize=fuzzer,address,undefined in its own
# folder ($FUZZ_BUILD_DIR, default build-fuzz; CI points it at its ASan build,
# which builds these targets too). New inputs go to $FUZZ_BUILD_DIR/corpus/TARGET,
# crashes to $FUZZ_BUILD_DIR/artifacts/TARGET; the seeds in fuzz/corpus/TARGET
# are never written. The exit status is libFuzzer's: non-zero on a finding.
# FUZZ_NO_BUILD=1 skips the build (the binary must exist).
set -euo pipefail
cd "$(dirname "$0")/.."

if (($# < 2)); then
  echo "usage: scripts/fuzz.sh TARGET SECONDS [libFuzzer flags]" >&2
  echo "targets: $(ls fuzz/*_fuzz.cpp | sed 's|fuzz/||; s|_fuzz.cpp||' | tr '\n' ' ')" >&2
  exit 2
fi
target=$1 seconds=$2
shift 2
[[ -f fuzz/${target}_fuzz.cpp ]] || { echo "fuzz.sh: no target fuzz/${target}_fuzz.cpp" >&2; exit 2; }
build=${FUZZ_BUILD_DIR:-build-fuzz}

if [[ -z ${FUZZ_NO_BUILD:-} ]]; then
  if [[ ! -f $build/CMakeCache.txt ]]; then
    CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DVOLSAMPLE_FUZZ=ON -DVOLSAMPLE_SANITIZE=ON -DVOLSAMPLE_BUILD_BENCH=OFF \
      -DVOLSAMPLE_BUILD_TESTS=OFF >/dev/null
  fi
  cmake --build "$build" -j"$(nproc)" --target "${target}_fuzz"
fi

work=$build/corpus/$target artifacts=$build/artifacts/$target
mkdir -p "$work" "$artifacts"
seeds=()
[[ -d fuzz/corpus/$target ]] && seeds=("fuzz/corpus/$target")
dict=()
[[ -f fuzz/$target.dict ]] && dict=("-dict=fuzz/$target.dict")

# Limits: a 10 s input is a hang; above 1 GiB malloc'd or 2 GiB resident is an
# unbounded allocation (the library refuses anything over vs::fuzz::kMemoryLimit
# itself, fuzz/fuzz_support.h).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
exec "$build/${target}_fuzz" "$work" "${seeds[@]}" "${dict[@]}" \
  -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
  -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts/" "$@"
