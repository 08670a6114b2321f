// The voxel grid: where voxel (i, j, k) sits in the world.
//
// Convention (docs/INTERFACE.md "Conventions"): voxel (i, j, k) has its *centre* at
// origin + i*sx*a + j*sy*b + k*sz*c, where a, b, c (the columns of
// `directions`) are the unit world directions of the i, j and k axes
// (orthonormal; the identity for an axis-aligned grid, where this is
// origin + spacing * (i, j, k)); i varies fastest in memory. This is the one
// place that convention lives; everything else calls worldFromIndex /
// indexFromWorld and the matrices below. An oblique scan's grid has any
// rotation, and a flipped axis (NIfTI's qfac = -1, radiological files) makes
// the directions a reflection (determinant -1): both are rigid, so distances
// in the grid's own frame equal those in the world.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <glm/mat4x4.hpp>
#include <string>

#include "volsample/core/math.h"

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
  /// Columns: the unit world directions of the i, j and k axes.
  Mat3 directions{1.0};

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

  /// Whether the axes are the world's (the directions are exactly the
  /// identity): then every map below is the axis-aligned arithmetic itself,
  /// bit for bit as before grids had directions.
  bool axisAligned() const { return directions == Mat3(1.0); }

  /// World position of a (possibly fractional) voxel index.
  Vec3 worldFromIndex(const Vec3& ijk) const {
    return axisAligned() ? origin + spacing * ijk : origin + directions * (spacing * ijk);
  }
  Vec3 worldFromIndex(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return worldFromIndex(Vec3(double(i), double(j), double(k)));
  }
  /// Fractional voxel index of a world position.
  Vec3 indexFromWorld(const Vec3& p) const {
    return axisAligned() ? (p - origin) / spacing
                         : (glm::transpose(directions) * (p - origin)) / spacing;
  }
  /// A world displacement (a ray direction) in voxel indices.
  Vec3 indexFromWorldVector(const Vec3& d) const {
    return axisAligned() ? d / spacing : (glm::transpose(directions) * d) / spacing;
  }
  /// The world gradient of a field from its gradient in voxel indices.
  Vec3 worldGradientFromIndex(const Vec3& g) const {
    return axisAligned() ? g / spacing : directions * (g / spacing);
  }

  /// The affine as a matrix, world = m · [i, j, k, 1] (column-major glm: m[3]
  /// is the origin): what NIfTI's sform/qform, NRRD's space directions,
  /// OpenVDB's transform and Python's `affine` hold.
  glm::dmat4 worldFromIndexMatrix() const {
    glm::dmat4 m(1.0);
    for (int a = 0; a < 3; ++a) {
      m[a] = glm::dvec4(directions[a] * spacing[a], 0.0);
      m[3][a] = origin[a];
    }
    return m;
  }

  /// The grid's own frame: the same voxels on an axis-aligned grid with
  /// origin 0, where local = directions^T (world - origin). The voxelizer
  /// works there for an oriented grid (voxelizer.cpp).
  Grid localFrame() const {
    Grid g = *this;
    g.origin = Vec3(0.0);
    g.directions = Mat3(1.0);
    return g;
  }

  /// The voxel unit that filter radii and table distances are measured in:
  /// the smallest spacing (spec: "with unequal spacing, of the smallest one").
  double voxelUnit() const { return std::min(spacing.x, std::min(spacing.y, spacing.z)); }
};

/// Sets `grid` to the grid whose affine is `worldFromIndex` (spacing = the
/// column lengths, directions = the unit columns, made exactly orthonormal)
/// and returns "", or returns why the matrix is no such grid (a non-finite
/// entry, a zero column, columns not orthogonal to `tolerance` relative to
/// their lengths: a sheared affine) and leaves `grid` unchanged.
std::string gridFromMatrix(const std::array<std::int64_t, 3>& dims,
                           const glm::dmat4& worldFromIndex, Grid& grid, double tolerance = 1e-4);

}  // namespace vs
