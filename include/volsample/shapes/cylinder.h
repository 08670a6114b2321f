// Capped solid cylinder: two flat caps, a tubular side and two rim edges.
#pragma once

#include "volsample/shapes/common.h"
#include "volsample/shapes/shape.h"

namespace vs {

class Cylinder final : public ShapeImpl<Cylinder> {
 public:
  /// Axis from `base` to `top`; throws vs::Error when they coincide, on a
  /// non-positive radius or non-finite input.
  Cylinder(const Vec3& base, const Vec3& top, double radius);

  const Vec3& base() const { return base_; }
  const Vec3& axis() const { return axis_; }  // unit, base -> top
  double height() const { return height_; }
  double radius() const { return radius_; }

  /// Axial parameter (0 at the base, height at the top) and distance to the axis.
  void axial(const Vec3& p, double& s, double& rho) const {
    Vec3 w = p - base_;
    s = glm::dot(w, axis_);
    rho = glm::length(w - s * axis_);
  }

  double sdf(const Vec3& p) const {
    double s, rho;
    axial(p, s, rho);
    return detail::cappedSdf(rho - radius_, std::abs(s - 0.5 * height_) - 0.5 * height_);
  }
  /// Classes: 0 {SolidFace} caps, 1 {Tube, radius} side, 2 {SolidEdge, pi/2} rims.
  EntityHit entity(const Vec3& p) const {
    double s, rho;
    axial(p, s, rho);
    double dr = rho - radius_;
    double dz = std::abs(s - 0.5 * height_) - 0.5 * height_;
    if (dr <= 0.0 && dz <= 0.0) return dz >= dr ? EntityHit{0, dz} : EntityHit{1, dr};
    if (dz <= 0.0) return {1, dr};
    if (dr <= 0.0) return {0, dz};
    return {2, std::sqrt(dr * dr + dz * dz)};
  }

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Inside / Outside; Tube{rho, radius} when the ball's axial extent is within
  /// the caps; Plane (one cap) or Slab{|s - H/2| - H/2, H} (both caps) when the
  /// ball is inside the infinite cylinder; else Complex.
  ShapePtr movedNatively(const Mat3& rotation, const Vec3& translation) const override;
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  Vec3 base_, axis_;
  double height_, radius_;
};

}  // namespace vs
