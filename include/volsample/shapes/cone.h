// Capped solid cone: flat base disk, lateral surface, rim edge and apex. All of
// it is computed in the meridian half-plane (rho = distance to the axis,
// s = height above the base), where the solid is the triangle
// (0,0), (R,0), (0,H).
#pragma once

#include <algorithm>
#include <cmath>

#include "volsample/shapes/shape.h"

namespace vs {

class Cone final : public ShapeImpl<Cone> {
 public:
  /// Throws vs::Error when base and apex coincide, on a non-positive radius or
  /// non-finite input.
  Cone(const Vec3& base, const Vec3& apex, double radius);

  const Vec3& base() const { return base_; }
  const Vec3& axis() const { return axis_; }  // unit, base -> apex
  double height() const { return height_; }
  double radius() const { return radius_; }
  /// Interior angle between base and lateral surface at the rim (rad).
  double rimAngle() const { return std::atan2(height_, radius_); }
  /// Half opening angle at the apex (rad).
  double halfAngle() const { return std::atan2(radius_, height_); }

  double sdf(const Vec3& p) const {
    Meridian m = meridian(p);
    double d = std::sqrt(std::min(m.lat2, m.base2));
    return m.inside ? -d : d;
  }
  /// Classes: 0 {SolidFace} (base and lateral side), 1 {SolidEdge, rimAngle},
  /// 2 {SolidVertex, halfAngle}. Inside points, and outside points nearest to the
  /// interior of the base or the side, get the face; the distance is the signed
  /// distance in every case (outside, the distance to the nearest feature).
  EntityHit entity(const Vec3& p) const {
    Meridian m = meridian(p);
    double d = std::sqrt(std::min(m.lat2, m.base2));
    if (m.inside) return {0, -d};
    if (m.base2 <= m.lat2) return {m.rho <= radius_ ? 0 : 1, d};
    if (m.tl <= 0.0) return {1, d};
    if (m.tl >= slant_) return {2, d};
    return {0, d};
  }

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Inside / Outside; Plane{-s} when the ball lies inside the infinite lateral
  /// cone with margin r (so only the base plane cuts it); else Complex.
  ShapePtr movedNatively(const Mat3& rotation, const Vec3& translation) const override;
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  struct Meridian {
    double rho, s;
    double lat2;       // squared distance to the lateral segment
    double base2;      // squared distance to the base disk
    double latSigned;  // signed distance to the lateral line (negative on the axis side)
    double tl;         // position of the foot on the lateral segment, 0 at rim .. slant at apex
    bool inside;
  };
  Meridian meridian(const Vec3& p) const {
    Meridian m;
    Vec3 w = p - base_;
    m.s = glm::dot(w, axis_);
    m.rho = glm::length(w - m.s * axis_);
    // Lateral segment from the rim (R, 0) along the unit direction (ex, ey).
    double px = m.rho - radius_, py = m.s;
    m.tl = px * ex_ + py * ey_;
    double tc = std::clamp(m.tl, 0.0, slant_);
    double dx = px - tc * ex_, dy = py - tc * ey_;
    m.lat2 = dx * dx + dy * dy;
    double bx = std::max(px, 0.0);
    m.base2 = bx * bx + m.s * m.s;
    m.latSigned = px * ey_ - py * ex_;
    m.inside = m.s >= 0.0 && m.latSigned <= 0.0;
    return m;
  }

  Vec3 base_, axis_;
  double height_, radius_, slant_;
  double ex_, ey_;  // unit meridian direction rim -> apex: (-R, H) / slant
};

}  // namespace vs
