#include "volsample/shapes/cone.h"

#include <limits>

#include "volsample/shapes/common.h"

namespace vs {

Cone::Cone(const Vec3& base, const Vec3& apex, double radius) : base_(base), radius_(radius) {
  detail::requireFinite(base, "base");
  detail::requireFinite(apex, "apex");
  detail::requirePositive(radius, "radius");
  height_ = glm::length(apex - base);
  if (!(height_ > 0.0)) throw Error("cone base and apex coincide");
  axis_ = (apex - base) / height_;
  slant_ = std::hypot(radius_, height_);
  ex_ = -radius_ / slant_;
  ey_ = height_ / slant_;
}

Aabb Cone::bounds() const {
  Aabb b = detail::diskBounds(base_, axis_, radius_);
  b.expand(base_ + height_ * axis_);
  return b;
}

std::vector<EntityClass> Cone::entityClasses() const {
  return {{EntityKind::SolidFace, 0.0, 0.0},
          {EntityKind::SolidEdge, rimAngle(), 0.0},
          {EntityKind::SolidVertex, halfAngle(), 0.0}};
}

LocalShape Cone::localShape(const Vec3& p, double r) const {
  Meridian m = meridian(p);
  double d = std::sqrt(std::min(m.lat2, m.base2));
  if (!m.inside) {
    if (d >= r) return {LocalShape::Kind::Outside};
  } else if (d >= r) {
    return {LocalShape::Kind::Inside};
  }
  // Inside the infinite cone {latSigned <= 0} (convex, a solid of revolution) the
  // distance to its surface is -latSigned, so the ball only meets the base plane.
  if (m.latSigned <= -r) return {LocalShape::Kind::Plane, -m.s};
  return {LocalShape::Kind::Complex};
}

void Cone::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax, IntervalList& out) const {
  out.clear();
  // Along the ray the slab 0 <= s <= H is one interval; inside it the solid is
  // where f(t) = rho^2 - k^2 (H - s)^2 <= 0, a quadratic A t^2 + 2B t + C.
  double ts0, ts1;
  if (!detail::raySlab(origin, dir, base_, axis_, 0.0, height_, ts0, ts1)) return;
  ts0 = std::max(ts0, 0.0);
  ts1 = std::min(ts1, tmax);
  if (!(ts1 > ts0)) return;
  // Shift the origin next to the cone so the coefficients are well scaled.
  double shift = std::clamp(glm::dot(base_ + 0.5 * height_ * axis_ - origin, dir), ts0, ts1);
  Vec3 o = origin + shift * dir;
  Vec3 w = o - base_;
  double ws = glm::dot(w, axis_), ds = glm::dot(dir, axis_);
  Vec3 wp = w - ws * axis_, dp = dir - ds * axis_;
  double k2 = (radius_ / height_) * (radius_ / height_);
  double hs = height_ - ws;
  double A = glm::dot(dp, dp) - k2 * ds * ds;
  double B = glm::dot(wp, dp) + k2 * hs * ds;
  double C = glm::dot(wp, wp) - k2 * hs * hs;
  const double inf = std::numeric_limits<double>::infinity();
  double lo = ts0 - shift, hi = ts1 - shift;  // shifted parameter range
  auto emit = [&](double a, double b) {
    a = std::max(a, lo);
    b = std::min(b, hi);
    if (b > a) out.push_back({a + shift, b + shift});
  };
  double disc = B * B - A * C;
  if (std::abs(A) < 1e-14) {
    // Along a generator direction: f is linear (2B t + C).
    if (std::abs(B) < 1e-300) {
      if (C <= 0.0) emit(-inf, inf);
    } else if (B > 0.0) {
      emit(-inf, -C / (2 * B));
    } else {
      emit(-C / (2 * B), inf);
    }
    return;
  }
  if (disc < 0.0) {
    if (A < 0.0) emit(-inf, inf);  // f < 0 everywhere
    return;
  }
  double q = -(B + std::copysign(std::sqrt(disc), B));
  double r0 = q / A, r1 = q != 0.0 ? C / q : r0;
  if (r0 > r1) std::swap(r0, r1);
  if (A > 0.0) {
    emit(r0, r1);
  } else {
    emit(-inf, r0);
    emit(r1, inf);
  }
}

ShapePtr Cone::movedNatively(const Mat3& rotation, const Vec3& translation) const {
  const auto p = [&](const Vec3& q) { return rotation * q + translation; };
  return std::make_shared<Cone>(p(base_), p(base_ + height_ * axis_), radius_);
}

}  // namespace vs
