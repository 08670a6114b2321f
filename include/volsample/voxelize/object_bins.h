// The voxelizer's spatial index over a scene's objects, so that a voxel only
// meets the objects that can matter there (scenes of 10^3-10^6 struts, atoms
// or particles).
//
// Contract. ObjectBins: the output region cut into tiles of whole voxelizer
// bricks, aligned to the grid; each tile lists, in increasing object order,
// the objects whose reach (bounds dilated by the filter support, as voxels)
// meets it. Built by a counting sort in O(N + entries); memory 8 bytes per
// tile plus 4 per (tile, object) pair. A tile is the unit of work: every voxel
// of it is written by the one task that owns it, so the output does not
// depend on the thread count.
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "volsample/core/grid.h"

namespace vs {

class ObjectBins {
 public:
  ObjectBins() = default;
  /// `reach[o]`: the voxels object o can change (empty boxes are allowed);
  /// `tile`: the tile size in voxels; tiles cover `region`, aligned to
  /// multiples of `tile` in global voxel indices.
  ObjectBins(const IndexBox& region, std::array<std::int64_t, 3> tile,
             const std::vector<IndexBox>& reach);

  std::int64_t tileCount() const { return static_cast<std::int64_t>(start_.size()) - 1; }
  /// The voxels of tile t (clipped to the region).
  IndexBox tileBox(std::int64_t t) const;
  /// Tiles whose z range meets [k0, k1), as a contiguous range [first, last).
  std::pair<std::int64_t, std::int64_t> tilesInZ(std::int64_t k0, std::int64_t k1) const;
  /// The objects reaching tile t, increasing.
  const std::uint32_t* begin(std::int64_t t) const { return items_.data() + start_[t]; }
  const std::uint32_t* end(std::int64_t t) const { return items_.data() + start_[t + 1]; }
  std::size_t entries() const { return items_.size(); }
  std::size_t memoryBytes() const {
    return start_.capacity() * sizeof(std::uint64_t) + items_.capacity() * sizeof(std::uint32_t);
  }

 private:
  IndexBox region_;
  std::array<std::int64_t, 3> tile_{1, 1, 1}, t0_{0, 0, 0}, n_{0, 0, 0};
  std::vector<std::uint64_t> start_{0};
  std::vector<std::uint32_t> items_;
};

}  // namespace vs
