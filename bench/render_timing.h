// The render benchmarks' timed loop and counters (render_bench.cpp,
// many_objects_bench.cpp): rays/s counts primary, shadow and reflection rays.
#pragma once

#include <benchmark/benchmark.h>

#include "volsample/render/render.h"

namespace vs::bench {

inline void timeRenders(benchmark::State& state, const RenderInputs& in) {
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
