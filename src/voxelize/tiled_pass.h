// The voxelizer's many-object pass: every object on the generic writer
// (ObjectWriter::mode() == WriteMode::Tiled) in one pass over the region's
// tiles (object_bins.h) per slab. Internal to src/voxelize.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "brick_pass.h"
#include "volsample/voxelize/object_bins.h"

namespace vs::voxelize_detail {

// Many objects in one pass over the region (object_bins.h): its tiles in
// parallel, and in each tile the objects that reach it, in object order, by
// the one task that owns the tile. Each object is classified and evaluated
// brick by brick exactly as its own pass (writeBricks) would, so the result
// equals writing the objects one at a time (max is order-free), whatever the
// thread count; the per-object set-up is a few pointers per tile.
struct TiledObjects {
  std::vector<const ObjectDensity*> densities;
  std::vector<IndexBox> reach;
  std::vector<char> unionable;  // exact model: may join a set union (not sampled data)
  ObjectBins bins;
  // Exact model: Eq. 1 of the set union of objects, by their indices (sorted)
  // at world point p.
  std::function<double(const std::vector<std::uint32_t>&, const Vec3&)> unionDensity;
};

// Tiles: 8 x 4 x 4 bricks, so a tile is a few thousand voxels of work.
constexpr std::array<std::int64_t, 3> kTile{8 * kBx, 4 * kBy, 4 * kBz};

/// Writes the objects of `objs` into `slab` (within `region`, the output's
/// voxels), any sample type.
VoxelizeStats writeTiledAnyType(const Grid& g, const IndexBox& region, const TiledObjects& objs,
                                const SlabView& slab, const std::function<void(double)>& progress);

}  // namespace vs::voxelize_detail
