// The `cell` filter's path for a ball (docs/PARTIAL_VOLUMES.md): the
// fraction of an axis-aligned box inside a sphere, from its cross-sections.
// Internal to src/voxelize; CellWriter takes it for a sphere leaf instead of
// the general 2D quadrature (cell_quadrature.h), 10-50x faster and more
// accurate (the 2D rule can undersample a ball much smaller than the cell).
//
// Contract. ballBoxFraction(c, r, lo, hi) = |[lo, hi] ∩ ball(c, r)| / |[lo, hi]|
// within about 1e-12 + 1e-16 (r / h)² for a cell of size h (1e-12 for a ball
// of 100 voxels, 1e-9 for one of 5000; tested against the 2D quadrature, a
// tiling and closed forms); clamped to [0, 1]. The
// area of a disk ∩ rectangle is exact (the chord length integrated in closed
// form between its breakpoints); only the integral over z is numerical: the
// area is analytic in z between the planes where the disk touches an edge
// line or a corner of the rectangle, so z is split there, each piece mapped
// through z = p + (q - p)(3s² - 2s³), which smooths the (z - p)^(3/2)
// behaviour at a tangency, and integrated by an adaptive Gauss-Kronrod
// rule. The result depends only on its arguments, so the
// same bits for any thread, slab or region.
#pragma once

#include "volsample/core/math.h"

namespace vs::voxelize_detail {

/// |[lo, hi] ∩ ball(centre, radius)| / |[lo, hi]|.
double ballBoxFraction(const Vec3& centre, double radius, const Vec3& lo, const Vec3& hi);

/// The area of {x² + y² < rho2} ∩ [x0, x1] x [y0, y1], exact up to rounding.
double diskRectArea(double rho2, double x0, double x1, double y0, double y1);

}  // namespace vs::voxelize_detail
