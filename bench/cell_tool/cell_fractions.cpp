// The exact cell fractions of a closed mesh on the grid `volsample voxelize
// MESH --res N` fits, written as a float32 volume (any format writeVolume
// knows), straight from PolyhedronCells: bench/cell_vs_mesh2voxel.py uses it
// where the CLI has no `--filter cell` yet, and as the reference either way.
//
//   volsample_cell_fractions MESH RES OUT
#include <fmt/format.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "volsample/core/error.h"
#include "volsample/io/volume_formats.h"
#include "volsample/scene/mesh_scene.h"
#include "volsample/voxelize/cell_polyhedron.h"

int main(int argc, char** argv) {
  using namespace vs;
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s MESH RES OUT\n", argv[0]);
    return 2;
  }
  try {
    const auto t0 = std::chrono::steady_clock::now();
    MeshSceneOptions o;
    o.res = std::stoi(argv[2]);
    const Scene scene = meshScene(argv[1], o);
    const Grid& g = scene.grid;
    std::vector<std::array<Vec3, 3>> tris;
    if (!scene.objects.at(0).shape->boundaryTriangles(tris))
      throw Error(fmt::format("{}: not a closed solid mesh", argv[1]));
    for (auto& t : tris)
      for (Vec3& p : t) p = g.indexFromWorld(p);
    const auto t1 = std::chrono::steady_clock::now();
    const PolyhedronCells cells(std::move(tris));
    const auto t1b = std::chrono::steady_clock::now();
    Volume vol(g, DType::Float32);
    const std::int64_t slab = 16;
    tbb::enumerable_thread_specific<std::vector<double>> buffers;  // reused, as a writer would
    tbb::parallel_for(std::int64_t(0), (g.dims[2] + slab - 1) / slab, [&](std::int64_t s) {
      IndexBox b = g.box();
      b.lo[2] = s * slab, b.hi[2] = std::min(g.dims[2], b.lo[2] + slab);
      std::vector<double>& d = buffers.local();
      d.resize(std::size_t(b.voxelCount()));
      cells.fill(b, d);
      float* out = vol.as<float>() + g.linear(0, 0, b.lo[2]);
      for (std::size_t i = 0; i < d.size(); ++i) out[i] = static_cast<float>(d[i]);
    });
    const auto t2 = std::chrono::steady_clock::now();
    writeVolume(vol, argv[3]);
    const auto t3 = std::chrono::steady_clock::now();
    auto s = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    std::printf(
        "load %.3f s, cells %.3f s (%zu crossed; prepare %.3f s, fill %.3f s), write %.3f s\n",
        s(t0, t1), s(t1, t2), cells.crossedCells(), s(t1, t1b), s(t1b, t2), s(t2, t3));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
