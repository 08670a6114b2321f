// The exact cell fractions of a closed mesh on the grid `volsample voxelize
// MESH --res N` fits, written as a float32 volume (any format writeVolume
// knows), straight from PolyhedronCells: bench/cell_vs_mesh2voxel.py uses it
// where the CLI has no `--filter cell` yet, and as the reference either way.
// The file goes through the format's own sink (io/volume_formats.h), slab by
// slab, as the voxelizer writes it; "cells" in its timing line includes the
// slabs' conversion and streaming, "write" the sink's finish.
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
#include "volsample/voxelize/voxel_sink.h"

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
    TriangleList tris;
    if (!scene.objects.at(0).shape->boundaryTriangles(tris))
      throw Error(fmt::format("{}: not a closed solid mesh", argv[1]));
    for (auto& t : tris)
      for (Vec3& p : t) p = g.indexFromWorld(p);
    const auto t1 = std::chrono::steady_clock::now();
    const PolyhedronCells cells(std::move(tris));
    const auto t1b = std::chrono::steady_clock::now();
    // Through the output's own sink, slab by slab, as the voxelizer does
    // (a streaming format never holds the dense grid); each slab filled in
    // parallel in blocks of 16 slices.
    const std::unique_ptr<VoxelSink> sink = outputSink(argv[3]);
    sink->begin(g, g.box(), DType::Float32, {});
    const std::int64_t depth = sink->slabDepth() > 0 ? sink->slabDepth() : g.dims[2];
    tbb::enumerable_thread_specific<std::vector<double>> buffers;  // reused, as a writer would
    for (std::int64_t z0 = 0; z0 < g.dims[2]; z0 += depth) {
      IndexBox slab = g.box();
      slab.lo[2] = z0, slab.hi[2] = std::min(g.dims[2], z0 + depth);
      const SlabView view = sink->acquire(slab);
      const std::int64_t part = 16;
      tbb::parallel_for(std::int64_t(0), (slab.size(2) + part - 1) / part, [&](std::int64_t s) {
        IndexBox b = slab;
        b.lo[2] = slab.lo[2] + s * part, b.hi[2] = std::min(slab.hi[2], b.lo[2] + part);
        std::vector<double>& d = buffers.local();
        d.resize(std::size_t(b.voxelCount()));
        cells.fill(b, d);
        float* out = view.as<float>() + view.offset(0, 0, b.lo[2]);
        for (std::size_t i = 0; i < d.size(); ++i) out[i] = static_cast<float>(d[i]);
      });
      sink->commit(view);
    }
    const auto t2 = std::chrono::steady_clock::now();
    sink->finish();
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
