// The voxel grid: where voxel (i, j, k) sits in the world.
//
// Convention (spec/INTERFACE.md): voxel (i, j, k) has its *centre* at
// origin + spacing * (i, j, k); i varies fastest in memory. This is the one
// place that convention lives; everything else calls worldFromIndex /
// indexFromWorld.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "volsample/math.h"

namespace vs {

/// A box of voxel indices [lo, hi) per axis (i, j, k): a region of a grid
/// (`--region I0 J0 K0 I1 J1 K1`), a z-slab of the output, a tile.
struct IndexBox {
  std::array<std::int64_t, 3> lo{0, 0, 0}, hi{0, 0, 0};

  std::int64_t size(int axis) const { return std::max<std::int64_t>(0, hi[axis] - lo[axis]); }
  std::array<std::int64_t, 3> dims() const { return {size(0), size(1), size(2)}; }
  std::int64_t voxelCount() const { return size(0) * size(1) * size(2); }
  bool empty() const { return voxelCount() == 0; }
  bool contains(const IndexBox& b) const {
    for (int a = 0; a < 3; ++a)
      if (b.lo[a] < lo[a] || b.hi[a] > hi[a]) return false;
    return true;
  }
  /// The common part (empty when they do not overlap).
  IndexBox intersected(const IndexBox& b) const {
    IndexBox r;
    for (int a = 0; a < 3; ++a) {
      r.lo[a] = std::max(lo[a], b.lo[a]);
      r.hi[a] = std::max(r.lo[a], std::min(hi[a], b.hi[a]));
    }
    return r;
  }
  bool operator==(const IndexBox&) const = default;
};

struct Grid {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  Vec3 origin{0.0};
  Vec3 spacing{1.0};

  std::int64_t voxelCount() const { return dims[0] * dims[1] * dims[2]; }
  /// All voxels: [0, dims).
  IndexBox box() const { return {{0, 0, 0}, dims}; }
  /// The grid of a region of this one: dims of the box, voxel (0, 0, 0) at
  /// this grid's voxel box.lo (what `--region` writes).
  Grid subGrid(const IndexBox& b) const {
    Grid g = *this;
    g.dims = b.dims();
    g.origin = worldFromIndex(b.lo[0], b.lo[1], b.lo[2]);
    return g;
  }

  /// Linear index of voxel (i, j, k), i fastest.
  std::size_t linear(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return static_cast<std::size_t>(i + dims[0] * (j + dims[1] * k));
  }

  /// World position of a (possibly fractional) voxel index.
  Vec3 worldFromIndex(const Vec3& ijk) const { return origin + spacing * ijk; }
  Vec3 worldFromIndex(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return worldFromIndex(Vec3(double(i), double(j), double(k)));
  }
  /// Fractional voxel index of a world position.
  Vec3 indexFromWorld(const Vec3& p) const { return (p - origin) / spacing; }

  /// The voxel unit that filter radii and table distances are measured in:
  /// the smallest spacing (spec: "with unequal spacing, of the smallest one").
  double voxelUnit() const { return std::min(spacing.x, std::min(spacing.y, spacing.z)); }
};

}  // namespace vs
