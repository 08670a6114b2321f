// Scenes of many objects (docs/BENCHMARKS.md, "Many objects"; issue 12).
//
// Voxelizer: the whole voxelizeToSink() call (object set-up, the object index,
// the one indexed pass) into a dense buffer that is reused and cleared per
// call, uint8, distance model, Bartlett R = 3. The peer is the empty scene on
// the same grid (the buffer's clearing): "object-band voxels" are the analytic
// volume within R of each object's surface, summed over the objects, and
// obj-band/s divides them by the time beyond the empty scene's.
//   many/spheres/N      N random spheres of radius 8 in 256^3 (N = 2000: the target)
//   many/bcc            the BCC strut lattice: 20^3 cells of 12 voxels, capsules r = 1
//   many/scaling/N      N spheres of radius 2 at a fixed number density
//                       (10^3 in 100^3 ... 10^6 in 1000^3): time per object-band voxel
// Renderer: 2000 spheres of radius 8 in 256^3 at 512^2 with shadows and one
// reflection bounce (render/spheres2000/256/skip), beside Figure 5 on 256^3 in
// render_bench.cpp (render/figure5/256/skip): compare their rays/s; and the
// same through the analytic tracer (render/spheres2000/256/analytic, beside
// render/figure5/256/analytic), which finds each ray's objects through the BVH.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "render_timing.h"
#include "volsample/core/error.h"
#include "volsample/render/render.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

using namespace vs;

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 3.0;  // filter radius, voxels

// A dense sink whose buffer is kept between calls and cleared on acquire.
class ReusedSink final : public VoxelSink {
 public:
  void begin(const Grid&, const IndexBox&, DType dtype,
             const std::map<std::string, std::string>&) override {
    dtype_ = dtype;
  }
  std::int64_t slabDepth() const override { return 0; }
  SlabView acquire(const IndexBox& box) override {
    const std::size_t n = static_cast<std::size_t>(box.voxelCount()) * dtypeSize(dtype_);
    if (buf_.size() != n) buf_.assign(n, 0);
    std::memset(buf_.data(), 0, n);
    return {box, dtype_, buf_.data()};
  }
  void commit(const SlabView&) override {}
  void finish() override {}

 private:
  DType dtype_ = DType::UInt8;
  std::vector<std::uint8_t> buf_;
};

// The shell within R of a sphere's surface (all of it when r < R).
double sphereBand(double r) {
  return 4.0 / 3.0 * kPi * (std::pow(r + kR, 3) - std::pow(std::max(0.0, r - kR), 3));
}
double capsuleBand(double r, double len) {
  return sphereBand(r) + kPi * len * (std::pow(r + kR, 2) - std::pow(std::max(0.0, r - kR), 2));
}

struct ManyCase {
  Scene scene;
  double objectBand = 0.0;  // analytic object-band voxels
};

std::string gridJson(int n) {
  return fmt::format(
      R"("grid": {{ "dims": [{0}, {0}, {0}] }}, "model": "distance", "dtype": "uint8")", n);
}

ManyCase spheres(int count, double radius, int dims, std::uint32_t seed) {
  ManyCase c;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(radius, dims - 1 - radius);
  nlohmann::json centers = nlohmann::json::array();
  for (int i = 0; i < count; ++i) centers.push_back({pos(rng), pos(rng), pos(rng)});
  const std::string text = fmt::format(
      R"({{ {}, "objects": [ {{ "type": "spheres", "radius": {}, "centers": {} }} ] }})",
      gridJson(dims), radius, centers.dump());
  c.scene = parseScene(text, "bench");
  c.objectBand = count * sphereBand(radius);
  return c;
}

ManyCase bccLattice() {
  ManyCase c;
  c.scene = parseScene(
      fmt::format(R"({{ {}, "objects": [ {{ "type": "lattice", "cell": "bcc", "cell_size": 12,
                   "cells": [20, 20, 20], "origin": [8, 8, 8], "radius": 1 }} ] }})",
                  gridJson(256)),
      "bench");
  // 20^3 cells: 8 half-diagonals (length 6 sqrt 3) per cell, and the cube
  // edges (length 12) of a 21^3-node grid.
  const double diagonals = 8.0 * 8000, edges = 3.0 * 20 * 21 * 21;
  c.objectBand =
      diagonals * capsuleBand(1.0, 6.0 * std::sqrt(3.0)) + edges * capsuleBand(1.0, 12.0);
  if (c.scene.objects.size() != std::size_t(diagonals + edges))
    throw Error(fmt::format("bcc lattice: {} struts", c.scene.objects.size()));
  return c;
}

// CPU seconds of the whole process (all threads): on a shared machine, where
// wall time waits for other jobs, CPU time / 2 estimates the 2-core wall time.
double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double secondsOf(const Scene& s, VoxelSink& sink, VoxelizeStats* stats = nullptr,
                 double* cpu = nullptr) {
  VoxelizeOptions o;
  o.model = Model::Distance;
  o.dtype = DType::UInt8;
  const double c0 = cpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  const VoxelizeSummary sum = voxelizeToSink(s.grid, s.objects, o, sink);
  benchmark::DoNotOptimize(sum.stats.bandVoxels);
  if (stats) *stats = sum.stats;
  if (cpu) *cpu = cpuSeconds() - c0;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_Many(benchmark::State& state, const ManyCase& c) {
  ReusedSink sink;
  Scene empty = c.scene;
  empty.objects.clear();
  // The peer: the empty scene on the same grid, best of 5 (untimed here).
  secondsOf(empty, sink);
  double emptySec = 1e9, emptyCpu = 1e9;
  for (int i = 0; i < 5; ++i) {
    double cpu = 0.0;
    emptySec = std::min(emptySec, secondsOf(empty, sink, nullptr, &cpu));
    emptyCpu = std::min(emptyCpu, cpu);
  }
  VoxelizeStats stats;
  secondsOf(c.scene, sink, &stats);  // warm-up
  double total = 0.0, totalCpu = 0.0;
  for (auto _ : state) {
    double cpu = 0.0;
    total += secondsOf(c.scene, sink, nullptr, &cpu);
    totalCpu += cpu;
  }
  const double mean = total / double(state.iterations());
  const double meanCpu = totalCpu / double(state.iterations());
  // The same figure from CPU time on 2 cores (see cpuSeconds).
  state.counters["obj_band/s_cpu2"] = c.objectBand / std::max(1e-9, 0.5 * (meanCpu - emptyCpu));
  state.counters["cpu_ms"] = 1e3 * meanCpu;
  state.counters["objects"] = double(c.scene.objects.size());
  state.counters["obj_band"] = c.objectBand;
  state.counters["evaluated"] = double(stats.bandVoxels);  // voxels the model evaluated
  state.counters["empty_ms"] = 1e3 * emptySec;
  state.counters["obj_band/s"] = c.objectBand / std::max(1e-9, mean - emptySec);
  state.counters["ns/obj_band"] = 1e9 * std::max(1e-9, mean - emptySec) / c.objectBand;
}

// Rendering the 2000 spheres (the renderer's object index), on the render
// bench's settings: 512^2, shadows, one reflection bounce.
struct Prepared {
  Scene scene;
  Volume volume;
  RenderInputs in;
};

const Prepared& spheresForRender() {
  static std::unique_ptr<Prepared> p;
  if (p) return *p;
  p = std::make_unique<Prepared>();
  ManyCase c = spheres(2000, 8.0, 256, 1);
  p->scene = std::move(c.scene);
  p->scene.camera = {{"type", "pinhole"},
                     {"eye", {620, -380, 470}},
                     {"look_at", {128, 128, 128}},
                     {"up", {0, 0, 1}},
                     {"fov_deg", 38}};
  p->scene.lights =
      nlohmann::json::array({{{"type", "directional"}, {"direction", {-0.4, 0.6, -1}}}});
  p->scene.render = {{"width", 512}, {"height", 512}, {"max_depth", 1}};
  VoxelizeOptions o;
  p->volume = voxelize(p->scene.grid, p->scene.objects, o).volume;
  p->in = renderInputsFromScene(p->scene, "bench");
  p->in.volume = &p->volume;
  p->in.model = p->scene.model;
  p->in.filter = p->scene.filter;
  p->in.thresholds =
      objectThresholds(p->scene, p->in.model, p->in.filter, &p->volume, std::nullopt);
  return *p;
}

void BM_RenderSpheres(benchmark::State& state, bool analytic) {
  RenderInputs in = spheresForRender().in;
  if (analytic) in.settings.tracer = TracerKind::Analytic;
  bench::timeRenders(state, in);
}

void registerAll() {
  static std::map<std::string, ManyCase> cases;
  const auto add = [](const std::string& name, auto make, int iterations) {
    benchmark::RegisterBenchmark(name.c_str(),
                                 [name, make](benchmark::State& st) {
                                   if (!cases.count(name)) cases.emplace(name, make());
                                   BM_Many(st, cases.at(name));
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(iterations);
  };
  for (int n : {200, 2000, 20000})
    add(
        fmt::format("many/spheres/{}", n), [n] { return spheres(n, 8.0, 256, 1); }, 5);
  add(
      "many/bcc", [] { return bccLattice(); }, 3);
  for (int n : {1000, 10000, 100000, 1000000}) {
    const int dims = static_cast<int>(std::lround(100.0 * std::cbrt(n / 1000.0)));
    add(
        fmt::format("many/scaling/{}", n), [n, dims] { return spheres(n, 2.0, dims, 2); },
        n >= 1000000 ? 1 : 3);
  }
  for (const bool analytic : {false, true})
    benchmark::RegisterBenchmark(
        analytic ? "render/spheres2000/256/analytic" : "render/spheres2000/256/skip",
        [analytic](benchmark::State& st) { BM_RenderSpheres(st, analytic); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(analytic ? 5 : 2);
}

const int kRegistered = (registerAll(), 0);

}  // namespace
