// Disk plate: a flat cylinder of height `thickness` centred on the disk's plane.
// thickness 0 is allowed: the solid is then empty (no ray intervals, contains()
// is true only on the disk itself) but sdf is the distance to the flat disk.
#pragma once

#include "volsample/shapes/common.h"
#include "volsample/shapes/shape.h"

namespace vs {

class Disk final : public ShapeImpl<Disk> {
 public:
  /// Throws vs::Error on a zero normal, a non-positive radius, a negative
  /// thickness or non-finite input.
  Disk(const Vec3& center, const Vec3& normal, double radius, double thickness);

  const Vec3& center() const { return center_; }
  const Vec3& normal() const { return normal_; }  // unit
  double radius() const { return radius_; }
  double thickness() const { return thickness_; }

  /// Height above the mid-plane and distance to the axis.
  void local(const Vec3& p, double& z, double& rho) const {
    Vec3 w = p - center_;
    z = glm::dot(w, normal_);
    rho = glm::length(w - z * normal_);
  }

  double sdf(const Vec3& p) const {
    double z, rho;
    local(p, z, rho);
    return detail::cappedSdf(rho - radius_, std::abs(z) - 0.5 * thickness_);
  }
  /// Classes: 0 {PlateFace, t}, 1 {PlateEdge, t}. Over the disk: the face with
  /// |z| - t/2; beyond the rim: the edge with the distance to the mid-plane rim
  /// circle; inside the plate nearer the rim than the faces: the edge with minus
  /// the in-plane distance to the rim.
  EntityHit entity(const Vec3& p) const {
    double z, rho;
    local(p, z, rho);
    // Inside the plate and nearer its rim side than its faces: the rim, at a
    // negative in-plane distance (the paper model's edge table covers it).
    if (rho <= radius_ && radius_ - rho < 0.5 * thickness_ - std::abs(z)) return {1, rho - radius_};
    if (rho <= radius_) return {0, std::abs(z) - 0.5 * thickness_};
    double dr = rho - radius_;
    return {1, std::sqrt(dr * dr + z * z)};
  }

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Outside / Inside; Slab{|z| - t/2, t} when the ball's projection stays on the
  /// disk (rho + r <= radius); else Complex.
  ShapePtr movedNatively(const Mat3& rotation, const Vec3& translation) const override;
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  Vec3 center_, normal_;
  double radius_, thickness_;
};

}  // namespace vs
