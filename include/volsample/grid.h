// The voxel grid: where voxel (i, j, k) sits in the world.
//
// Convention (spec/INTERFACE.md): voxel (i, j, k) has its *centre* at
// origin + spacing * (i, j, k); i varies fastest in memory. This is the one
// place that convention lives; everything else calls worldFromIndex /
// indexFromWorld.
#pragma once

#include <cstddef>
#include <cstdint>

#include "volsample/math.h"

namespace vs {

struct Grid {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  Vec3 origin{0.0};
  Vec3 spacing{1.0};

  std::int64_t voxelCount() const { return dims[0] * dims[1] * dims[2]; }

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
