// Oblique against axis-aligned grids (issue 14, docs/BENCHMARKS.md "Oriented
// grids"): the same object on a grid of the same dims and spacing, once with
// the world's axes and once turned by 30 degrees about (1, 2, 3), both centred
// on the object, timed through voxelize() (a dense volume: object setup, the
// move into the grid's frame, the writers). The target: oblique costs at most
// 10% more. `labels` adds --labels and --fractions to the axis-aligned run.
// One thread; the figure to read is CPU time.
//
//   build/volsample_bench --benchmark_filter=Oriented --benchmark_repetitions=5
//   (with --benchmark_report_aggregates_only=true for the medians alone)
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>

#include <cmath>
#include <string>
#include <vector>

#include "volsample/mesh/mesh_shape.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/transformed.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

using namespace vs;

constexpr int kDims = 128;

// A grid of kDims^3 voxels of 0.8 x 0.9 x 1.0 centred on the world origin.
Grid benchGrid(bool oblique) {
  Grid g;
  g.dims = {kDims, kDims, kDims};
  g.spacing = Vec3(0.8, 0.9, 1.0);
  if (oblique) g.directions = rotationFromAxisAngle(Vec3(1, 2, 3), 30.0);
  const Vec3 half = 0.5 * Vec3(kDims - 1) * g.spacing;
  g.origin = -(g.directions * half);
  return g;
}

// A closed torus mesh (about 20,000 triangles) around the origin, turned so
// that it is aligned with neither grid (as the box below).
ShapePtr torusMesh() {
  TriangleMesh m;
  const int nu = 128, nv = 80;
  const double R = 32, r = 12;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * i / nu, v = 2 * kPi * j / nv;
      m.vertices.push_back(Vec3((R + r * std::cos(v)) * std::cos(u),
                                (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)));
    }
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const auto at = [&](int a, int b) { return std::uint32_t(((a % nu) * nv) + (b % nv)); };
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  const Mat3 turn = rotationFromAxisAngle(Vec3(3, -1, 2), 25.0);
  for (Vec3& v : m.vertices) v = turn * v;
  return std::make_shared<MeshShape>(std::move(m), MeshSolid::Solid, 0.0);
}

std::vector<Object> objectsOf(const std::string& kind) {
  if (kind == "mesh") {
    Object o;
    o.type = "mesh";
    o.shape = torusMesh();
    return {o};
  }
  const char* json = kind == "sphere" ? R"({"type": "sphere", "center": [1, 2, 3], "radius": 40})"
                     // Turned in the world, so that it is aligned with neither grid (an
                     // aligned box's faces fall on brick boundaries: fewer band bricks).
                     : kind == "box"
                         ? R"({"type": "box", "center": [1, 2, 3], "size": [60, 66, 70],
                             "rotate": [20, 30, 15]})"
                         : R"({"type": "cylinder", "base": [0, 0, -40], "top": [5, 5, 40],
                             "radius": 30})";
  return parseScene(fmt::format(R"({{"grid": {{"dims": [4, 4, 4]}}, "objects": [{}]}})", json),
                    "bench")
      .objects;
}

void BM_Oriented(benchmark::State& state, std::string kind, bool oblique, bool perObject) {
  // One thread: the work runs on the timing thread, so its CPU time is a
  // steady measure on a shared, loaded machine (wall time is not).
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  const Grid g = benchGrid(oblique);
  const std::vector<Object> objects = objectsOf(kind);
  VoxelizeOptions opt;
  opt.labels = opt.fractions = perObject;
  VoxelizeResult r = voxelize(g, objects, opt);  // warm-up: tables, pages
  for (auto _ : state) {
    r = voxelize(g, objects, opt);
    benchmark::DoNotOptimize(r.volume.data());
  }
  state.counters["band"] = double(r.stats.bandVoxels);
  state.counters["voxels/s"] =
      benchmark::Counter(double(g.voxelCount()), benchmark::Counter::kIsIterationInvariantRate);
}

const bool kRegistered = [] {
  for (const char* kind : {"sphere", "box", "cylinder", "mesh"}) {
    for (const auto& [name, oblique, perObject] :
         {std::tuple{"axis", false, false}, std::tuple{"oblique", true, false},
          std::tuple{"axis_labels", false, true}})
      benchmark::RegisterBenchmark(fmt::format("Oriented/{}/{}", kind, name).c_str(), BM_Oriented,
                                   std::string(kind), oblique, perObject)
          ->Unit(benchmark::kMillisecond)
          ->MinTime(0.5);
  }
  return true;
}();

}  // namespace
