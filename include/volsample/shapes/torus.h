// Solid torus: points within `minor` of the circle of radius `major` around the axis.
#pragma once

#include <cmath>

#include "volsample/shapes/shape.h"

namespace vs {

class Torus final : public ShapeImpl<Torus> {
 public:
  /// Throws vs::Error unless 0 < minor < major, the axis is non-zero and all is finite.
  Torus(const Vec3& center, const Vec3& axis, double major, double minor);

  const Vec3& center() const { return center_; }
  const Vec3& axis() const { return axis_; }  // unit
  double majorRadius() const { return major_; }
  double minorRadius() const { return minor_; }

  double sdf(const Vec3& p) const {
    Vec3 w = p - center_;
    double z = glm::dot(w, axis_);
    double rho = glm::length(w - z * axis_);
    double dr = rho - major_;
    return std::sqrt(dr * dr + z * z) - minor_;
  }
  /// One class {Tube, minor}; the distance is the signed distance.
  EntityHit entity(const Vec3& p) const { return {0, sdf(p)}; }

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Inside / Outside / Complex.
  ShapePtr movedNatively(const Mat3& rotation, const Vec3& translation) const override;
  LocalShape localShape(const Vec3& p, double r) const override;
  /// Roots of the ray's quartic, isolated through the roots of its derivatives
  /// and refined by safeguarded Newton, so none is missed and each is accurate
  /// to about 1e-15 of the torus size (less at grazing incidence).
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  Vec3 center_, axis_;
  double major_, minor_;
};

}  // namespace vs
