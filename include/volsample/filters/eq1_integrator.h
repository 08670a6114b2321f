// Direct numerical integration of Eq. 1 for any solid that answers rayIntervals.
//
// Eq. 1 in spherical coordinates around the sample point p:
//   D(p) = (1/4π) ∫_{S²} dω Σ_{inside intervals [a,b] of the ray p + tω, t ≤ R} (M(b) - M(a))
// where M(r) = 4π ∫_0^r h(s) s² ds is the filter mass within radius r (a table).
// The radial part is therefore exact given the ray intervals; only the angular
// part is a quadrature: Gauss-Legendre in u = ω·n (n the surface normal at the
// nearest point) split at the tangent plane's horizon u* = -s/R, times a
// uniform rule in the azimuth. The half-space through the nearest surface point
// is a control variate: D = D_halfspace(s) + Σ w (F_solid(ω) - F_plane(ω)), so a
// flat surface is integrated exactly and curved or cornered ones only carry
// the quadrature error of their (small) difference from the plane.
//
// densityWith() is the same integral with the radial mass along a direction
// supplied by the caller (a shape whose rays it can cast without a virtual
// call, src/filters/eq1_integrator_impl.h); density() is densityWith() with the
// shape's rayIntervals. Both give the same value bit for bit for the same
// masses: the arithmetic is one template.
#pragma once

#include <vector>

#include "volsample/filters/density_table.h"
#include "volsample/filters/filter.h"
#include "volsample/shapes/shape.h"

namespace vs {

class Eq1Integrator {
 public:
  /// nU Gauss-Legendre nodes on each side of the horizon, nPhi azimuth steps.
  Eq1Integrator(const Filter& filter, const DensityTable& radialMass, const DensityTable& halfSpace,
                int nU, int nPhi);

  /// Density at world point p; `voxelUnit` converts world lengths to voxel units.
  double density(const Shape& shape, const Vec3& p, double voxelUnit) const;

  /// density() with mass(dir) the radial mass inside the solid along the ray
  /// p + t dir, t <= R (world units): what density() sums from rayIntervals.
  /// Defined in src/filters/eq1_integrator_impl.h.
  template <class Mass>
  double densityWith(const Shape& shape, const Vec3& p, double voxelUnit, Mass&& mass) const;

  int directionCount() const { return 2 * static_cast<int>(gl_.size()) * nPhi_; }
  const DensityTable& radialMass() const { return radialMass_; }

  /// Cells of the azimuth rule where the integrand jumps are resampled at
  /// kRefine directions each.
  static constexpr int kRefine = 8;

 private:
  const DensityTable& radialMass_;
  const DensityTable& halfSpace_;
  double radius_;
  int nPhi_;
  std::vector<std::pair<double, double>> gl_;  // nodes/weights on [-1, 1]
  std::vector<double> cosPhi_, sinPhi_;
  // The refined directions of azimuth cell j, at j * kRefine + k: computed
  // once, with the expression the resampling used to evaluate per cell.
  std::vector<double> cosRefine_, sinRefine_;
};

}  // namespace vs
