// The render benchmarks' timed loop and counters (render_bench.cpp,
// many_objects_bench.cpp): rays/s counts primary, shadow and reflection rays.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdlib>

#include "volsample/render/render.h"

namespace vs::bench {

// VOLSAMPLE_BENCH_RECONSTRUCTION=trilinear (or cubic, distance, creases)
// renders with that reconstruction instead of the default: builds from
// before the default became `distance` traced trilinear, so comparing their
// render times with this one's needs the same field (docs/BENCHMARKS.md).
inline void applyBenchReconstruction(RenderSettings& settings) {
  if (const char* r = std::getenv("VOLSAMPLE_BENCH_RECONSTRUCTION"))
    settings.reconstruction = parseReconstruction(r);
}

inline void timeRenders(benchmark::State& state, RenderInputs in) {
  applyBenchReconstruction(in.settings);
  RenderStats last;
  for (auto _ : state) {
    const RenderOutput out = render(in);
    benchmark::DoNotOptimize(out.color.data());
    last = out.stats;
  }
  using C = benchmark::Counter;
  const double rays = double(last.primaryRays + last.shadowRays + last.reflectionRays);
  state.counters["rays/s"] = C(rays * double(state.iterations()), C::kIsRate);
  state.counters["samples/s"] = C(double(last.samples) * double(state.iterations()), C::kIsRate);
  state.counters["rays"] = rays;
}

}  // namespace vs::bench
