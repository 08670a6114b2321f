// The `cell` filter's quadrature path (docs/PARTIAL_VOLUMES.md): the
// fraction of an axis-aligned box (a voxel's cell in the grid's own frame)
// inside a solid that is not polyhedral (curved primitives, CSG nodes), or
// inside the union of several solids (labels and fractions, where objects
// overlap). Internal to src/voxelize.
//
// Contract. cellFraction(shapes, lo, hi, tol) integrates, over the cell's
// cross-section perpendicular to one of its axes, the length of the union of
// the shapes' rayIntervals (exact in 1D) along lines parallel to that axis,
// divided by the cell's volume; the axis is the one most aligned with the
// surface normal at the centre (fewest tangent lines). Only the part of the
// cross-section inside the shapes' bounds is integrated, so that a part much
// smaller than the cell is not lost between nodes. The 2D integral is a
// nested, globally adaptive Gauss-Lobatto-Kronrod (4/7) rule (its nodes
// include the ends of every piece, so features touching the cell's boundary
// are seen), started from a few pieces, cut again where the surface crosses
// the cell's edges (the integrand's kinks, found by rays along the edges),
// and refined until |K7 - L4| sums to 1e-4 of `tol`: the margin makes the
// estimate a bound in practice (an adaptive rule can still miss a feature
// thinner than its node spacing; the tests compare with an independent
// closed form). The result is clamped to [0, 1] and depends only on the
// shapes and the box, so it is the same bits for any thread, slab or region.
#pragma once

#include <span>

#include "volsample/core/math.h"
#include "volsample/shapes/shape.h"

namespace vs::voxelize_detail {

/// The estimated error bound per cell the writer asks for: curved primitives
/// and CSG nodes (whose signed distance is only a bound).
inline constexpr double kCellTolerance = 1e-7;
inline constexpr double kCellCsgTolerance = 1e-6;

/// |[lo, hi] ∩ (shapes[0] ∪ shapes[1] ∪ ...)| / |[lo, hi]|, within `tol`.
/// `axis` in {0, 1, 2} picks the lines' direction; -1 chooses it from the
/// first shape's signed-distance gradient at the centre.
double cellFraction(std::span<const Shape* const> shapes, const Vec3& lo, const Vec3& hi,
                    double tol, int axis = -1);

/// The line direction cellFraction(axis = -1) uses for `shape` at `centre`
/// (the axis of the largest component of the signed distance's gradient).
int cellLineAxis(const Shape& shape, const Vec3& centre, const Vec3& size);

}  // namespace vs::voxelize_detail
