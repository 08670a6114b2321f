// Mesh benchmarks (docs/BENCHMARKS.md#meshes): the narrow-band mesh path
// (voxelizeMeshInto) on a tessellated sphere made here, so no data files are
// needed, and the generic path on the same mesh as its peer. The whole-command
// comparison with OpenVDB is bench/mesh_vs_openvdb.sh.
//
//   bandPath/MODEL/lon:N/threads:T   the narrow-band path: a sphere of radius 60 voxels made of
//                                    N x N/2 quads (2 N (N/2 - 1) triangles) on a 136^3 uint8 grid
//   genericPath/lon:N                the generic path on a radius-15 sphere, 40^3, 2 threads
// Counters: band (voxels the model evaluates), band/s, t/band (wall time per band voxel).
#include <benchmark/benchmark.h>
#include <oneapi/tbb/global_control.h>

#include <memory>

#include "../tests/test_meshes.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/mesh/mesh_voxelizer.h"
#include "volsample/shapes/csg.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

using namespace vs;

using test::sphereMesh;

void setCounters(benchmark::State& state, const VoxelizeStats& s) {
  using C = benchmark::Counter;
  const double band = double(s.bandVoxels);
  state.counters["band"] = C(band);
  state.counters["band/s"] = C(band, C::kIsIterationInvariantRate, C::kIs1000);
  // Seconds per band voxel (shown with an n suffix: nanoseconds).
  state.counters["t/band"] = C(band, C::kIsIterationInvariantRate | C::kInvert);
}

void bandPath(benchmark::State& state, Model model) {
  const int nLon = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  Grid g;
  g.dims = {136, 136, 136};
  Object obj;
  obj.type = "mesh";
  auto mesh = std::make_shared<MeshShape>(sphereMesh(Vec3(67.6, 68.1, 67.9), 60.0, nLon, nLon / 2),
                                          MeshSolid::Auto, 1.0);
  obj.shape = mesh;
  auto tables = Eq1Tables::forFilter(Filter(FilterSpec{}));
  const ObjectDensity density(obj, model, tables, 1.0);
  Volume vol(g, DType::UInt8);
  VoxelizeStats stats;
  voxelizeMeshInto(vol, *mesh, model, density, *tables, {}, stats);  // untimed warm-up
  for (auto _ : state) {
    VoxelizeStats s;
    voxelizeMeshInto(vol, *mesh, model, density, *tables, {}, s);
    benchmark::DoNotOptimize(s);
    benchmark::ClobberMemory();
  }
  setCounters(state, stats);
  state.counters["tris"] = double(mesh->triangles().size());
}

void genericPath(benchmark::State& state) {
  const int nLon = static_cast<int>(state.range(0));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  Grid g;
  g.dims = {40, 40, 40};
  Object leaf;
  leaf.type = "mesh";
  leaf.shape = std::make_shared<MeshShape>(sphereMesh(Vec3(19.6, 20.1, 19.9), 15.0, nLon, nLon / 2),
                                           MeshSolid::Auto, 1.0);
  // A csg union of the one mesh: the generic voxelizer (brick culling and a
  // distance query per band voxel).
  Object obj;
  obj.type = "csg";
  obj.shape = std::make_shared<CsgShape>(CsgOp::Union, std::vector<ShapePtr>{leaf.shape});
  obj.node = CsgNode{CsgOp::Union, false, {leaf}};
  auto tables = Eq1Tables::forFilter(Filter(FilterSpec{}));
  const ObjectDensity density(obj, Model::Distance, tables, 1.0);
  Volume vol(g, DType::UInt8);
  const VoxelizeStats stats = voxelizeInto(vol, density);
  for (auto _ : state) {
    VoxelizeStats s = voxelizeInto(vol, density);
    benchmark::DoNotOptimize(s);
    benchmark::ClobberMemory();
  }
  setCounters(state, stats);
}

void bandArgs(benchmark::internal::Benchmark* b) {
  for (int threads : {1, 2})
    for (int nLon : {64, 256}) b->Args({nLon, threads});
  b->ArgNames({"lon", "threads"})->UseRealTime()->Unit(benchmark::kMillisecond);
}

BENCHMARK_CAPTURE(bandPath, distance, Model::Distance)->Apply(bandArgs);
BENCHMARK_CAPTURE(bandPath, paper, Model::Paper)->Apply(bandArgs);
BENCHMARK_CAPTURE(bandPath, point, Model::Point)->Apply(bandArgs);
BENCHMARK(genericPath)->Arg(64)->ArgName("lon")->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
