// The voxelizer: traverses the grid and writes each object's densities.
//
// Contract. Input: a grid, objects (shapes or CSG trees) and a density model.
// Output: a dense volume where every voxel holds the union (maximum) of the
// objects' densities, quantized per the spec's value mapping.
//
// Pipeline, per object (objects in scene order):
//   1. restrict to the object's bounds dilated by the filter radius (only the
//      voxels the filter can reach are ever touched, Sec. 2);
//   2. classify 8x4x4 bricks with one distance bound at the brick centre:
//      far outside (skipped), deep inside (filled with 1, no per-voxel work),
//      or in the band; consecutive bricks of one class along x form runs;
//   3. fill the inside runs, evaluate the model along each voxel row of the
//      band runs (ObjectDensity::runAt: one inlined SIMD loop per run for
//      spheres and boxes) and keep the maximum.
// Bricks are distributed over threads (oneTBB) by whole brick rows, and every
// voxel is written by exactly one task per object, so the output is
// bit-identical for any thread count. docs/BENCHMARKS.md has the speeds.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "volsample/density_model.h"
#include "volsample/filter.h"
#include "volsample/object.h"
#include "volsample/volume.h"

namespace vs {

struct VoxelizeOptions {
  Model model = Model::Distance;
  FilterSpec filter;
  DType dtype = DType::UInt8;
  int threads = 0;  // 0 = all cores
  /// Called with a fraction in [0, 1] and a label, from any thread, at most ~100 times.
  std::function<void(double, const std::string&)> progress;
};

struct VoxelizeStats {
  std::uint64_t bandVoxels = 0;      // voxels evaluated by the model
  std::uint64_t interiorVoxels = 0;  // voxels filled as deep inside
  std::uint64_t skippedBricks = 0;
};

/// Per-object information recorded in the volume's metadata and returned.
struct ObjectInfo {
  std::string name, type;
  double surfaceDensity = 0.5;
};

struct VoxelizeResult {
  Volume volume;
  std::vector<ObjectInfo> objects;
  VoxelizeStats stats;
};

VoxelizeResult voxelize(const Grid& grid, const std::vector<Object>& objects,
                        const VoxelizeOptions& options);

/// Writes one object into an existing volume (union by maximum).
VoxelizeStats voxelizeInto(Volume& volume, const ObjectDensity& density,
                           const std::function<void(double)>& progress = {});

}  // namespace vs
