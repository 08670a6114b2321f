// Solid ball: the paper's sphere primitive, one curved entity.
#pragma once

#include <cmath>

#include "volsample/shapes/shape.h"

namespace vs {

struct RoundSolid;  // shapes/round_solid.h

class Sphere final : public ShapeImpl<Sphere> {
 public:
  /// Throws vs::Error for a non-finite centre or a radius that is not positive.
  Sphere(const Vec3& center, double radius);

  const Vec3& center() const { return center_; }
  double radius() const { return radius_; }

  double sdf(const Vec3& p) const { return sdfLanes(p.x, p.y, p.z); }
  /// sdf() for D = double or a SIMD pack of doubles (the density models'
  /// inlined loops, shapes/inlined.h): one definition, so every lane equals
  /// sdf() bit for bit.
  /// D needs +, -, * and a sqrt() found by argument-dependent lookup.
  template <class D>
  D sdfLanes(const D& x, const D& y, const D& z) const {
    using std::sqrt;
    const D dx = x - D(center_.x), dy = y - D(center_.y), dz = z - D(center_.z);
    return sqrt(dx * dx + dy * dy + dz * dz) - D(radius_);  // glm::length's order
  }
  /// One class {Sphere, radius}; the distance is the signed distance.
  EntityHit entity(const Vec3& p) const { return {0, sdf(p)}; }

  // The inlined kernel (shapes/inlined.h): sdfLanes(), entity() and these.
  static constexpr EntityLanes kEntityLanes = EntityLanes::Distance;
  RoundSolid roundSolid() const;  // the ball itself
  int inlinedKernel() const override;

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Inside / Outside / Sphere{a = |p - c|, b = radius}.
  ShapePtr movedNatively(const Mat3& rotation, const Vec3& translation) const override;
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  Vec3 center_;
  double radius_;
};

}  // namespace vs
