// Solid ball: the paper's sphere primitive, one curved entity.
#pragma once

#include "volsample/shape.h"

namespace vs {

class Sphere final : public ShapeImpl<Sphere> {
 public:
  /// Throws vs::Error for a non-finite centre or a radius that is not positive.
  Sphere(const Vec3& center, double radius);

  const Vec3& center() const { return center_; }
  double radius() const { return radius_; }

  double sdf(const Vec3& p) const { return glm::length(p - center_) - radius_; }
  /// One class {Sphere, radius}; the distance is the signed distance.
  EntityHit entity(const Vec3& p) const { return {0, sdf(p)}; }

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Inside / Outside / Sphere{a = |p - c|, b = radius}.
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  Vec3 center_;
  double radius_;
};

}  // namespace vs
