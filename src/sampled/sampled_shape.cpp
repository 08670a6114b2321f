#include "volsample/sampled/sampled_shape.h"

#include <algorithm>
#include <cmath>

#include "volsample/core/error.h"

namespace vs {

SampledShape::SampledShape(SampledFieldPtr field) : field_(std::move(field)) {
  if (!field_) throw Error("volume object without data");
}

double SampledShape::sdf(const Vec3& p) const {
  const Aabb& b = field_->bounds();
  const Vec3 d = glm::max(glm::max(b.lo - p, p - b.hi), Vec3(0.0));
  return glm::length(d);
}

LocalShape SampledShape::localShape(const Vec3& p, double r) const {
  LocalShape ls;
  ls.kind = sdf(p) > r ? LocalShape::Kind::Outside : LocalShape::Kind::Complex;
  return ls;
}

void SampledShape::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                                IntervalList& out) const {
  out.clear();
  const Aabb& b = field_->bounds();
  double t0 = 0.0, t1 = tmax;
  if (clipToBox(origin, dir, b, t0, t1) && t0 <= t1) out.push_back({t0, t1});
}

}  // namespace vs
