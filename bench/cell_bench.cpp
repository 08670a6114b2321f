// The cell filter's exact polyhedral integrator (voxelize/cell_polyhedron.h)
// against the default distance model's mesh path, on the grid
// `volsample voxelize MESH --res N` fits (docs/PARTIAL_VOLUMES.md):
//
//   cellPolyhedron/res:N   PolyhedronCells on the mesh's triangles in index
//                          space, then fill() of the whole grid in z-slabs of
//                          16 in parallel, written as float32 (what the cell
//                          writer does, without the sink)
//   distanceModel/res:N    voxelize() of the same scene, default model, float32
// Counters: crossed (cells with a surface piece: the geometric work), tris.
// The mesh: $VOLSAMPLE_BENCH_MESH, else ../shared/data/meshes/bunny00.off
// beside the source tree; the benchmark is skipped when it is absent. The
// whole-command comparison with MRtrix3 is bench/cell_vs_mesh2voxel.py.
#include <benchmark/benchmark.h>
#include <oneapi/tbb/parallel_for.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "volsample/mesh/mesh_shape.h"
#include "volsample/scene/mesh_scene.h"
#include "volsample/voxelize/cell_polyhedron.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

using namespace vs;

std::filesystem::path benchMesh() {
  if (const char* p = std::getenv("VOLSAMPLE_BENCH_MESH")) return p;
  return std::filesystem::path(VOLSAMPLE_SOURCE_DIR) / "../shared/data/meshes/bunny00.off";
}

bool sceneFor(benchmark::State& state, Scene& scene) {
  const std::filesystem::path file = benchMesh();
  if (!std::filesystem::exists(file)) {
    state.SkipWithError(("no mesh at " + file.string()).c_str());
    return false;
  }
  MeshSceneOptions o;
  o.res = static_cast<int>(state.range(0));
  scene = meshScene(file, o);
  return true;
}

TriangleList indexTriangles(const Scene& scene) {
  TriangleList world;
  scene.objects.at(0).shape->boundaryTriangles(world);
  for (auto& t : world)
    for (Vec3& p : t) p = scene.grid.indexFromWorld(p);
  return world;
}

void cellPolyhedron(benchmark::State& state) {
  Scene scene;
  if (!sceneFor(state, scene)) return;
  const Grid& g = scene.grid;
  const TriangleList tris = indexTriangles(scene);
  Volume vol(g, DType::Float32);
  std::size_t crossed = 0;
  for (auto _ : state) {
    const PolyhedronCells cells(tris);
    const std::int64_t slab = 16;
    tbb::parallel_for(std::int64_t(0), (g.dims[2] + slab - 1) / slab, [&](std::int64_t s) {
      IndexBox b = g.box();
      b.lo[2] = s * slab, b.hi[2] = std::min(g.dims[2], b.lo[2] + slab);
      std::vector<double> d(std::size_t(b.voxelCount()));
      cells.fill(b, d);
      float* out = vol.as<float>() + g.linear(0, 0, b.lo[2]);
      for (std::size_t i = 0; i < d.size(); ++i) out[i] = static_cast<float>(d[i]);
    });
    benchmark::ClobberMemory();
    crossed = cells.crossedCells();
  }
  state.counters["crossed"] = double(crossed);
  state.counters["tris"] = double(tris.size());
}

void distanceModel(benchmark::State& state) {
  Scene scene;
  if (!sceneFor(state, scene)) return;
  VoxelizeOptions o;
  o.dtype = DType::Float32;
  for (auto _ : state) {
    VoxelizeResult r = voxelize(scene.grid, scene.objects, o);
    benchmark::DoNotOptimize(r.volume.data());
  }
}

BENCHMARK(cellPolyhedron)
    ->ArgName("res")
    ->Arg(128)
    ->Arg(256)
    ->Arg(512)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(distanceModel)
    ->ArgName("res")
    ->Arg(128)
    ->Arg(256)
    ->Arg(512)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
