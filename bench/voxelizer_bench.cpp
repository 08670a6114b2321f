// Voxelizer benchmarks (docs/BENCHMARKS.md explains how to run and read them).
//
// Every voxelizer benchmark builds its scene, Eq. 1 tables (cached per filter
// by Eq1Tables::forFilter), ObjectDensity and Volume before the timed loop and
// voxelizes once untimed, so page faults and table construction stay out of the
// numbers; the timed part is voxelizeInto() on the preallocated volume (union
// by maximum, so every iteration does the same work).
//
// Counters (all per second of wall time, since the work runs on TBB threads):
//   band/s      VoxelizeStats::bandVoxels per second (voxels the model evaluates)
//   interior/s  voxels filled as deep inside, per second
//   bytes/s     bytes written per second (memset peers and the interior fill)
//
// The machine this runs on is small and shared, so absolute numbers drift by
// tens of percent between runs; compare a result with the peers measured in the
// same run: the point model (the cheapest model: one sdf per voxel) and memset
// of the same buffer (memory speed).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "volsample/filters/eq1_tables.h"
#include "volsample/models/density_model.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

using namespace vs;

// One object on a cubic grid of `dims` voxels (spacing 1, filter Bartlett R = 3).
struct Case {
  Scene scene;
  std::unique_ptr<ObjectDensity> density;
  Volume volume;
};

std::unique_ptr<Case> makeCase(int dims, const std::string& objectJson, Model model, DType dtype) {
  auto c = std::make_unique<Case>();
  const std::string text = fmt::format(
      R"({{ "grid": {{ "dims": [{0}, {0}, {0}], "origin": [0, 0, 0], "spacing": 1.0 }},
           "filter": {{ "kernel": "bartlett", "radius": 3.0 }}, "objects": [ {1} ] }})",
      dims, objectJson);
  c->scene = parseScene(text, "bench");
  const Filter filter(c->scene.filter);
  c->density = std::make_unique<ObjectDensity>(
      c->scene.objects.front(), model, Eq1Tables::forFilter(filter), c->scene.grid.voxelUnit());
  c->volume = Volume(c->scene.grid, dtype);
  return c;
}

void setCounters(benchmark::State& state, const VoxelizeStats& s, std::size_t valueBytes) {
  using C = benchmark::Counter;
  const double band = double(s.bandVoxels), interior = double(s.interiorVoxels);
  state.counters["band/s"] = C(band, C::kIsIterationInvariantRate, C::kIs1000);
  state.counters["interior/s"] = C(interior, C::kIsIterationInvariantRate, C::kIs1000);
  state.counters["band"] = C(band);
  state.counters["interior"] = C(interior);
  state.SetBytesProcessed(
      static_cast<std::int64_t>(state.iterations()) *
      static_cast<std::int64_t>((s.bandVoxels + s.interiorVoxels) * valueBytes));
}

void runVoxelize(benchmark::State& state, Case& c, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  // Untimed warm-up: touches every page and gives the (per-call constant) stats.
  const VoxelizeStats stats = voxelizeInto(c.volume, *c.density);
  for (auto _ : state) {
    VoxelizeStats s = voxelizeInto(c.volume, *c.density);
    benchmark::DoNotOptimize(s);
    benchmark::ClobberMemory();
  }
  setCounters(state, stats, dtypeSize(c.volume.dtype()));
}

// ---------------------------------------------------------------------------
// 1. Per primitive and model, on a 96^3 grid (exact: 40^3, it integrates Eq. 1
// numerically near edges and corners).

struct Primitive {
  const char* name;
  const char* json;       // on the 96^3 grid
  const char* smallJson;  // on the 40^3 grid (exact model), or nullptr
};

const Primitive kPrimitives[] = {
    {"sphere", R"({"type": "sphere", "center": [48, 48, 48], "radius": 32})",
     R"({"type": "sphere", "center": [20, 20, 20], "radius": 12})"},
    {"box", R"({"type": "box", "min": [16, 16, 16], "max": [80, 80, 80]})",
     R"({"type": "box", "min": [8, 8, 8], "max": [32, 32, 32]})"},
    {"box_rotated",
     R"({"type": "box", "center": [48, 48, 48], "size": [50, 50, 50], "rotate": [20, 30, 15]})",
     nullptr},
    {"cylinder", R"({"type": "cylinder", "base": [48, 48, 16], "top": [48, 48, 80], "radius": 28})",
     nullptr},
    {"cone", R"({"type": "cone", "base": [48, 48, 12], "apex": [48, 48, 84], "radius": 32})",
     nullptr},
    {"torus",
     R"({"type": "torus", "center": [48, 48, 48], "axis": [0, 1, 1], "major": 28, "minor": 9})",
     nullptr},
    {"disk",
     R"({"type": "disk", "center": [48, 48, 48], "normal": [0, 0, 1], "radius": 40, "thickness": 2})",
     nullptr},
    {"polygon",
     R"({"type": "polygon", "vertices": [[8, 88, 48], [88, 88, 48], [88, 48, 48], [48, 48, 48],
                                          [48, 8, 48], [8, 8, 48]], "thickness": 2})",
     nullptr},
    {"segment", R"({"type": "segment", "a": [12, 12, 12], "b": [84, 84, 84], "radius": 8})",
     nullptr},
};

void registerPrimitives() {
  struct M {
    const char* name;
    Model model;
  };
  const M models[] = {
      {"distance", Model::Distance}, {"paper", Model::Paper}, {"point", Model::Point}};
  for (const Primitive& p : kPrimitives) {
    for (const M& m : models) {
      for (int threads : {1, 2}) {
        const std::string name =
            fmt::format("voxelize/{}/{}/uint8/threads:{}", p.name, m.name, threads);
        benchmark::RegisterBenchmark(name.c_str(),
                                     [p, m, threads](benchmark::State& state) {
                                       auto c = makeCase(96, p.json, m.model, DType::UInt8);
                                       c->scene.model = m.model;
                                       runVoxelize(state, *c, threads);
                                     })
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
      }
    }
    if (p.smallJson) {
      const std::string name = fmt::format("voxelize/{}/exact/uint8/threads:2", p.name);
      benchmark::RegisterBenchmark(name.c_str(),
                                   [p](benchmark::State& state) {
                                     auto c = makeCase(40, p.smallJson, Model::Exact, DType::UInt8);
                                     c->scene.model = Model::Exact;
                                     runVoxelize(state, *c, 2);
                                   })
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
  // Output types: the quantization path of each dtype.
  for (const char* prim : {"sphere", "box"}) {
    const Primitive& p = std::string(prim) == "sphere" ? kPrimitives[0] : kPrimitives[1];
    for (DType d : {DType::UInt16, DType::Float32}) {
      const std::string name =
          fmt::format("voxelize/{}/distance/{}/threads:2", p.name, dtypeName(d));
      benchmark::RegisterBenchmark(name.c_str(),
                                   [p, d](benchmark::State& state) {
                                     auto c = makeCase(96, p.json, Model::Distance, d);
                                     c->scene.model = Model::Distance;
                                     runVoxelize(state, *c, 2);
                                   })
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
}

// ---------------------------------------------------------------------------
// 2. Scaling: sphere of radius r on a (2r + 16)^3 uint8 grid. ns/band should
// stay flat in r (work linear in the voxels generated).

void registerScaling() {
  for (const char* model : {"distance", "paper"}) {
    for (int r : {16, 32, 64, 128, 256}) {
      // One thread too for the large spheres: thread scaling on work that
      // dwarfs the task overhead.
      for (int threads : {1, 2}) {
        if (threads == 1 && (r < 64 || std::string(model) != "distance")) continue;
        const std::string name =
            fmt::format("scaling/sphere/{}/r:{}/threads:{}", model, r, threads);
        const Model m = parseModel(model);
        benchmark::RegisterBenchmark(
            name.c_str(),
            [m, r, threads](benchmark::State& state) {
              const int n = 2 * r + 16;
              auto c = makeCase(
                  n,
                  fmt::format(R"({{"type": "sphere", "center": [{0}, {0}, {0}], "radius": {1}}})",
                              0.5 * (n - 1), r),
                  m, DType::UInt8);
              c->scene.model = m;
              runVoxelize(state, *c, threads);
            })
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
}

// ---------------------------------------------------------------------------
// 3. Interior fill vs. memory speed. A sphere much larger than the grid makes
// every brick deep inside, so voxelizeInto() is brick culling plus the
// interior fill alone; its bytes/s is compared with memset of the same buffer
// on the same number of threads, once as one memset per slab (large memsets
// use non-temporal stores, the machine's peak) and once per voxel row of n
// bytes, the granularity the voxelizer fills at.

void registerInterior() {
  for (int r : {64, 128, 256}) {
    const int n = 2 * r + 16;
    for (int threads : {1, 2}) {
      const std::string name = fmt::format("interior/grid:{}/uint8/threads:{}", n, threads);
      benchmark::RegisterBenchmark(
          name.c_str(),
          [n, threads](benchmark::State& state) {
            auto c = makeCase(
                n,
                fmt::format(R"({{"type": "sphere", "center": [{0}, {0}, {0}], "radius": 1e5}})",
                            0.5 * (n - 1)),
                Model::Distance, DType::UInt8);
            runVoxelize(state, *c, threads);
          })
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);

      for (bool perRow : {false, true}) {
        const std::string peer = fmt::format("{}/grid:{}/uint8/threads:{}",
                                             perRow ? "memset_lines" : "memset", n, threads);
        benchmark::RegisterBenchmark(
            peer.c_str(),
            [n, threads, perRow](benchmark::State& state) {
              tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                        static_cast<std::size_t>(threads));
              const std::size_t bytes = std::size_t(n) * n * n;
              std::vector<std::uint8_t> buf(bytes);
              std::memset(buf.data(), 1, bytes);  // fault the pages in
              // Split like the voxelizer does (a slab per task), so thread counts compare.
              const std::size_t slab = std::size_t(n) * n;
              for (auto _ : state) {
                tbb::parallel_for(tbb::blocked_range<std::size_t>(0, std::size_t(n)),
                                  [&](const auto& part) {
                                    std::uint8_t* p = buf.data() + part.begin() * slab;
                                    const std::size_t len = (part.end() - part.begin()) * slab;
                                    if (!perRow) {
                                      std::memset(p, 255, len);
                                    } else {
                                      for (std::size_t o = 0; o < len; o += std::size_t(n))
                                        std::memset(p + o, 255, n);
                                    }
                                  });
                benchmark::ClobberMemory();
              }
              state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
            })
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
}

const bool kRegistered = [] {
  registerPrimitives();
  registerScaling();
  registerInterior();
  return true;
}();

}  // namespace
