// The voxelizer: traverses the grid and writes each object's densities.
//
// Contract. Input: a grid, objects (shapes or CSG trees), a density model and
// optionally a region (a block of the grid). Output, into a sink
// (voxel_sink.h): every voxel of the region holds the union (maximum) of the
// objects' densities, quantized per the spec's value mapping; a region's
// voxels are bit-identical to the same voxels of the whole grid's result.
//
// Pipeline (voxelizeToSink, src/voxelize/voxelizer.cpp, one named stage each):
//   1. prepare, per object, once: its density model (ObjectDensity) and its
//      writer (object_writer.h): the shape's fast path (a mesh's narrow band)
//      or the generic brick writer, which restricts itself to the object's
//      bounds dilated by the filter radius (only the voxels the filter can
//      reach are ever touched, Sec. 2); then the header's provenance
//      (provenance.h) and the labels/fractions outputs (object_scratch.h);
//   2. plan the passes (pass_plan.h): the objects whose writer declares
//      WriteMode::Tiled go through the object bins (object_bins.h) in one
//      tiled pass per slab (tiled_pass.h), the others through their own writer;
//   3. the slab loop: the region is walked in z-slabs as deep as the sink asks
//      (all of it for a dense volume, one OpenVDB leaf layer for a sparse
//      file); each slab starts at zero and every object that reaches it is
//      written into it;
//   4. the brick pass (brick_pass.h), for each generic object: 8x4x4 bricks
//      (aligned to the grid, not to the region) classified with one distance
//      bound at the brick centre: far outside (skipped), deep inside (filled
//      with 1, no per-voxel work), or in the band; consecutive bricks of one
//      class along x form runs; it fills the inside runs, evaluates the model
//      along each voxel row of the band runs (ObjectDensity::runAt: one
//      inlined SIMD loop per run for spheres and boxes) and keeps the maximum.
//      In the tiled pass, small spheres and capsules with analytic row spans
//      (ObjectDensity::rowSpans) skip the classification.
// An oriented grid (grid.h) is voxelized in its own frame: each object is
// moved rigidly there (object.h: inGridFrame), where the grid is axis-aligned
// with origin 0, and steps 1-4 run unchanged; a mesh's narrow band works in
// that frame by itself. A rigid motion keeps distances, so only rounding
// separates the densities from the world's, and an axis-aligned grid takes
// the path above untouched.
// Bricks are distributed over threads (oneTBB) by whole brick rows, and every
// voxel is written by exactly one task per object, so the output is
// bit-identical for any thread count. docs/BENCHMARKS.md has the speeds.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "volsample/core/volume.h"
#include "volsample/filters/filter.h"
#include "volsample/models/density_model.h"
#include "volsample/models/object.h"
#include "volsample/voxelize/object_writer.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

struct VoxelizeOptions {
  Model model = Model::Distance;
  FilterSpec filter;
  DType dtype = DType::UInt8;
  int threads = 0;  // 0 = all cores
  /// Only these voxels of the grid (`--region`): the result is the block of
  /// the whole grid's result, bit for bit, at a cost that follows the block.
  /// Must lie within grid.box() and be non-empty. Unset: the whole grid.
  std::optional<IndexBox> region;
  /// Per-object outputs (`--labels`, `--fractions`), on the region's grid:
  /// labels hold 1 + the index of the object with the largest density where
  /// that density is at least 0.5, else 0 (uint8 below 256 objects, else
  /// uint16); fractions each object's densities in `dtype`, object o in z
  /// slices [o * nz, (o + 1) * nz) of one volume (a 4D image's layout). Each
  /// object is written into a float scratch slab and merged from there, so the
  /// main output is the same, byte for byte.
  bool labels = false, fractions = false;
  /// Called with a fraction in [0, 1] and a label, from any thread, at most ~100 times.
  std::function<void(double, const std::string&)> progress;
};

/// Per-object information recorded in the volume's metadata and returned.
struct ObjectInfo {
  std::string name, type;
  double surfaceDensity = 0.5;
};

/// What a voxelization wrote besides the voxels.
struct VoxelizeSummary {
  std::vector<ObjectInfo> objects;
  VoxelizeStats stats;
  /// The key/value metadata handed to the sink (model, filter, thresholds).
  std::map<std::string, std::string> metadata;
  /// VoxelizeOptions::labels / fractions (empty volumes otherwise).
  Volume labels, fractions;
};

struct VoxelizeResult {
  Volume volume;  // on grid.subGrid(region) when a region was given
  std::vector<ObjectInfo> objects;
  VoxelizeStats stats;
  Volume labels, fractions;  // as VoxelizeSummary's
};

/// Voxelizes into a dense volume (a DenseSink).
VoxelizeResult voxelize(const Grid& grid, const std::vector<Object>& objects,
                        const VoxelizeOptions& options);

/// Voxelizes into any sink (voxel_sink.h), slab by slab: sparse and streaming
/// outputs never hold the dense grid. The voxels are those voxelize() gives.
VoxelizeSummary voxelizeToSink(const Grid& grid, const std::vector<Object>& objects,
                               const VoxelizeOptions& options, VoxelSink& sink);

/// Throws vs::Error unless `region` is a non-empty box within grid.box();
/// `what` names it in the message (e.g. "--region").
void checkRegion(const Grid& grid, const IndexBox& region, const std::string& what);

/// Writes one object into an existing volume (union by maximum) with the
/// generic brick writer.
VoxelizeStats voxelizeInto(Volume& volume, const ObjectDensity& density,
                           const std::function<void(double)>& progress = {});

}  // namespace vs
