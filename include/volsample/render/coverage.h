// Pixel coverage from one ray (render key "antialias": "coverage").
//
// The distance model stores D = H(s): the filter's half-space profile of the
// signed distance s (voxels) to the surface. Where a ray passes closest to a
// surface it sees the density maximum D* = H(s*), so s* = H^-1(D*) is the
// ray's signed distance to the surface there (negative: the ray went in). With
// the pixel's footprint w (world units) at that depth and the edge's direction
// in the image (the density gradient projected on the screen), the pixel's
// covered fraction is the area of the unit square beyond a straight edge at
// distance s*/w from its centre (squareCoverage). The paper model's densities
// are rescaled to its object's threshold first (D * 0.5 / threshold), an
// approximation for its non-planar entity tables.
#pragma once

#include "volsample/filters/density_table.h"

namespace vs {

/// Area of {q in [-1/2, 1/2]^2 : q . n >= s} for a unit edge normal n = (nx, ny).
double squareCoverage(double s, double nx, double ny);

/// The inverse of a decreasing profile H (H(0) = 1/2): signed distance in voxels.
class ProfileInverse {
 public:
  explicit ProfileInverse(const DensityTable& profile);
  /// s with H(s) = D, clamped to the profile's support for D at 0 or 1.
  double distance(double density) const;

 private:
  const DensityTable* H_;
};

}  // namespace vs
