#include "volsample/shapes/sphere.h"

#include "volsample/shapes/common.h"
#include "volsample/shapes/inlined.h"
#include "volsample/shapes/round_solid.h"

namespace vs {

Sphere::Sphere(const Vec3& center, double radius) : center_(center), radius_(radius) {
  detail::requireFinite(center, "center");
  detail::requirePositive(radius, "radius");
}

RoundSolid Sphere::roundSolid() const { return RoundSolid::sphere(center_, radius_); }
int Sphere::inlinedKernel() const { return inlinedIndex<Sphere>(); }

Aabb Sphere::bounds() const { return {center_ - Vec3(radius_), center_ + Vec3(radius_)}; }

std::vector<EntityClass> Sphere::entityClasses() const {
  return {{EntityKind::Sphere, radius_, 0.0}};
}

LocalShape Sphere::localShape(const Vec3& p, double r) const {
  double dc = glm::length(p - center_);
  if (dc - radius_ >= r) return {LocalShape::Kind::Outside};
  if (dc + r <= radius_) return {LocalShape::Kind::Inside};
  return {LocalShape::Kind::Sphere, dc, radius_};
}

void Sphere::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                          IntervalList& out) const {
  out.clear();
  double t0, t1;
  if (detail::raySphere(origin, dir, center_, radius_, t0, t1))
    detail::appendClipped(out, t0, t1, tmax);
}

ShapePtr Sphere::movedNatively(const Mat3& rotation, const Vec3& translation) const {
  return std::make_shared<Sphere>(rotation * center_ + translation, radius_);
}

}  // namespace vs
