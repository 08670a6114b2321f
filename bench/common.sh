# Shared by the bench scripts (source it): Release build of the named targets
# and a one-line description of the machine, so every result file says where
# it was measured.
#
#   bench_build BUILD_DIR LOG_DIR TARGET...   configure + build, logs in LOG_DIR
#   bench_machine                             "nproc: N; CPU: ...; load average: a b c"

bench_build() {
  local build=$1 logs=$2
  shift 2
  cmake -S "$(dirname "${BASH_SOURCE[0]}")/.." -B "$build" -DCMAKE_BUILD_TYPE=Release \
    > "$logs/cmake.log"
  cmake --build "$build" -j"$(nproc)" --target "$@" > "$logs/build.log"
}

bench_machine() {
  echo "nproc: $(nproc); CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'); load average: $(cut -d' ' -f1-3 /proc/loadavg)"
}
