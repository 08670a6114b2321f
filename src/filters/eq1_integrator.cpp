#include "volsample/filters/eq1_integrator.h"

#include <cmath>

#include "eq1_integrator_impl.h"
#include "volsample/filters/quadrature.h"

namespace vs {

Eq1Integrator::Eq1Integrator(const Filter& filter, const DensityTable& radialMass,
                             const DensityTable& halfSpace, int nU, int nPhi)
    : radialMass_(radialMass),
      halfSpace_(halfSpace),
      radius_(filter.radius()),
      nPhi_(nPhi),
      gl_(gaussLegendre(nU)) {
  cosPhi_.resize(nPhi);
  sinPhi_.resize(nPhi);
  cosRefine_.resize(static_cast<std::size_t>(nPhi) * kRefine);
  sinRefine_.resize(cosRefine_.size());
  for (int j = 0; j < nPhi; ++j) {
    const double phi = 2.0 * kPi * (j + 0.5) / nPhi;
    cosPhi_[j] = std::cos(phi);
    sinPhi_[j] = std::sin(phi);
    const double phi0 = 2.0 * kPi * j / nPhi, dphi = 2.0 * kPi / nPhi;
    for (int k = 0; k < kRefine; ++k) {
      const double phik = phi0 + dphi * (k + 0.5) / kRefine;
      cosRefine_[static_cast<std::size_t>(j) * kRefine + k] = std::cos(phik);
      sinRefine_[static_cast<std::size_t>(j) * kRefine + k] = std::sin(phik);
    }
  }
}

double Eq1Integrator::density(const Shape& shape, const Vec3& p, double voxelUnit) const {
  const double Rw = radius_ * voxelUnit;
  IntervalList intervals;
  intervals.reserve(8);
  return densityWith(shape, p, voxelUnit, [&](const Vec3& dir) {
    shape.rayIntervals(p, dir, Rw, intervals);
    return eq1_detail::intervalMass(radialMass_, intervals, Rw, voxelUnit);
  });
}

}  // namespace vs
