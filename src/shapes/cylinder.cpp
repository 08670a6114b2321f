#include "volsample/shapes/cylinder.h"

#include <fmt/format.h>

namespace vs {

Cylinder::Cylinder(const Vec3& base, const Vec3& top, double radius)
    : base_(base), radius_(radius) {
  detail::requireFinite(base, "base");
  detail::requireFinite(top, "top");
  detail::requirePositive(radius, "radius");
  height_ = glm::length(top - base);
  if (!(height_ > 0.0)) throw Error("cylinder base and top coincide");
  axis_ = (top - base) / height_;
}

Aabb Cylinder::bounds() const {
  Aabb b = detail::diskBounds(base_, axis_, radius_);
  b.expand(detail::diskBounds(base_ + height_ * axis_, axis_, radius_));
  return b;
}

std::vector<EntityClass> Cylinder::entityClasses() const {
  return {{EntityKind::SolidFace, 0.0, 0.0},
          {EntityKind::Tube, radius_, 0.0},
          {EntityKind::SolidEdge, kPi / 2, 0.0}};
}

LocalShape Cylinder::localShape(const Vec3& p, double r) const {
  double d = sdf(p);
  if (d >= r) return {LocalShape::Kind::Outside};
  if (d <= -r) return {LocalShape::Kind::Inside};
  double s, rho;
  axial(p, s, rho);
  const bool belowBase = (s - r < 0.0);
  const bool aboveTop = (s + r > height_);
  if (!belowBase && !aboveTop) return {LocalShape::Kind::Tube, rho, radius_};
  if (rho + r <= radius_) {
    if (belowBase && aboveTop)
      return {LocalShape::Kind::Slab, std::abs(s - 0.5 * height_) - 0.5 * height_, height_};
    return {LocalShape::Kind::Plane, belowBase ? -s : s - height_};
  }
  return {LocalShape::Kind::Complex};
}

void Cylinder::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                            IntervalList& out) const {
  out.clear();
  double t0, t1;
  if (detail::rayCylinder(origin, dir, base_, axis_, 0.0, height_, radius_, t0, t1))
    detail::appendClipped(out, t0, t1, tmax);
}

ShapePtr Cylinder::movedNatively(const Mat3& rotation, const Vec3& translation) const {
  const auto p = [&](const Vec3& q) { return rotation * q + translation; };
  return std::make_shared<Cylinder>(p(base_), p(base_ + height_ * axis_), radius_);
}

}  // namespace vs
