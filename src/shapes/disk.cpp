#include "volsample/shapes/disk.h"

namespace vs {

Disk::Disk(const Vec3& center, const Vec3& normal, double radius, double thickness)
    : center_(center), radius_(radius), thickness_(thickness) {
  detail::requireFinite(center, "center");
  normal_ = detail::requireDirection(normal, "normal");
  detail::requirePositive(radius, "radius");
  detail::requireNonNegative(thickness, "thickness");
}

Aabb Disk::bounds() const {
  Aabb b = detail::diskBounds(center_ - 0.5 * thickness_ * normal_, normal_, radius_);
  b.expand(detail::diskBounds(center_ + 0.5 * thickness_ * normal_, normal_, radius_));
  return b;
}

std::vector<EntityClass> Disk::entityClasses() const {
  return {{EntityKind::PlateFace, thickness_, 0.0}, {EntityKind::PlateEdge, thickness_, 0.0}};
}

LocalShape Disk::localShape(const Vec3& p, double r) const {
  double d = sdf(p);
  if (d >= r) return {LocalShape::Kind::Outside};
  if (d <= -r) return {LocalShape::Kind::Inside};
  double z, rho;
  local(p, z, rho);
  if (rho + r <= radius_)
    return {LocalShape::Kind::Slab, std::abs(z) - 0.5 * thickness_, thickness_};
  return {LocalShape::Kind::Complex};
}

void Disk::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax, IntervalList& out) const {
  out.clear();
  if (thickness_ <= 0.0) return;
  double t0, t1;
  if (detail::rayCylinder(origin, dir, center_, normal_, -0.5 * thickness_, 0.5 * thickness_,
                          radius_, t0, t1))
    detail::appendClipped(out, t0, t1, tmax);
}

ShapePtr Disk::movedNatively(const Mat3& rotation, const Vec3& translation) const {
  const auto p = [&](const Vec3& q) { return rotation * q + translation; };
  return std::make_shared<Disk>(p(center_), rotation * normal_, radius_, thickness_);
}

}  // namespace vs
