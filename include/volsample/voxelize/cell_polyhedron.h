// Exact partial volumes of a polyhedral solid: for every voxel cell, the
// fraction of the cell inside a closed triangulated surface (the `cell`
// filter, docs/PARTIAL_VOLUMES.md).
//
// Contract. The solid is given by its boundary triangles in the grid's index
// space: voxel (i, j, k) has its centre at (i, j, k) and its cell is the unit
// cube [i - 1/2, i + 1/2] x [j - 1/2, j + 1/2] x [k - 1/2, k + 1/2]. (An
// anisotropic or oriented grid is an affine map of index space, and affine
// maps keep volume ratios, so the fraction in index space is the fraction of
// the world-space parallelepiped.) Triangles are oriented with outward
// normals (counter-clockwise seen from outside); a set whose signed volume is
// negative (mapped by a reflection: a left-handed grid) is turned round.
//
// fill() gives each cell of a block its fraction D = |cell ∩ solid|, exact up
// to rounding (within 1e-9 per cell for a closed surface); for a closed
// surface the sum of D over all cells equals the solid's volume (in cells)
// within 1e-12 relative. Inside-ness is that of the generalized winding
// number where the surface is not closed; values are clamped to [0, 1].
// A cell's value depends only on the triangles and its global index, never on
// the block asked for, so any tiling of the grid into blocks (slabs,
// --region, threads) gives the same bits. fill() is const and thread-safe.
#pragma once

#include <array>
#include <memory>
#include <span>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/core/math.h"
#include "volsample/core/triangle_list.h"

namespace vs {

/// One boundary triangle, vertices in index space, outward normal by the
/// right-hand rule (a, b, c counter-clockwise seen from outside).
using IndexTriangle = std::array<Vec3, 3>;

class PolyhedronCells {
 public:
  /// Prepares the triangles (bins them by the cells they cross). Throws
  /// vs::Error for a non-finite vertex.
  explicit PolyhedronCells(TriangleList triangles);
  ~PolyhedronCells();
  PolyhedronCells(PolyhedronCells&&) noexcept;
  PolyhedronCells& operator=(PolyhedronCells&&) noexcept;

  /// The cells that can have a non-zero fraction: the triangles' bounds,
  /// rounded out to whole cells.
  IndexBox reach() const;

  /// Writes D for every cell of `block` to out (i fastest, then j, then k;
  /// out.size() == block.voxelCount()). Cells outside reach() get 0.
  void fill(const IndexBox& block, std::span<double> out) const;

  /// How many cells a triangle reaches (the cells with geometric work; the
  /// others are 0 or 1), for statistics.
  std::size_t crossedCells() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vs
