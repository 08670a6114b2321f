#include "volsample/shapes/transformed.h"

#include "volsample/shapes/common.h"

namespace vs {

namespace {

Mat3 axisRotation(int axis, double rad) {
  double c = std::cos(rad), s = std::sin(rad);
  Mat3 m(1.0);
  int i = (axis + 1) % 3, j = (axis + 2) % 3;
  // Column-major: m[col][row]. Rotates i towards j.
  m[i][i] = c;
  m[i][j] = s;
  m[j][i] = -s;
  m[j][j] = c;
  return m;
}

}  // namespace

Mat3 rotationFromEulerDeg(const Vec3& deg) {
  detail::requireFinite(deg, "rotation angles");
  const double k = kPi / 180.0;
  return axisRotation(2, deg.z * k) * axisRotation(1, deg.y * k) * axisRotation(0, deg.x * k);
}

Mat3 rotationFromAxisAngle(const Vec3& axis, double deg) {
  Vec3 n = detail::requireDirection(axis, "rotation axis");
  detail::requireFinite(deg, "rotation angle");
  double rad = deg * kPi / 180.0;
  double c = std::cos(rad), s = std::sin(rad), t = 1.0 - c;
  // Rodrigues: R = c I + s [n]x + t n n^T, built column by column.
  Mat3 m;
  for (int col = 0; col < 3; ++col) {
    Vec3 e(0.0);
    e[col] = 1.0;
    m[col] = c * e + s * glm::cross(n, e) + t * glm::dot(n, e) * n;
  }
  return m;
}

TransformedShape::TransformedShape(ShapePtr child, const Mat3& rotation, const Vec3& translation,
                                   double scale)
    : child_(std::move(child)),
      rotation_(rotation),
      rotT_(glm::transpose(rotation)),
      translation_(translation),
      scale_(scale),
      invScale_(1.0 / scale) {
  if (!child_) throw Error("transform has no shape");
  detail::requireOrthonormal(rotation, "rotation");
  detail::requireFinite(translation, "translation");
  detail::requirePositive(scale, "scale");
  invScale_ = 1.0 / scale;
  for (EntityClass c : child_->entityClasses()) {
    switch (c.kind) {
      case EntityKind::SolidFace:
      case EntityKind::SolidEdge:
      case EntityKind::SolidVertex:
        break;  // angles (or nothing)
      case EntityKind::PlateFace:
      case EntityKind::PlateEdge:
      case EntityKind::PlateVertex:  // param2 is an angle
      case EntityKind::Sphere:
      case EntityKind::Tube:
        c.param *= scale_;
        break;
    }
    classes_.push_back(c);
  }
}

Aabb TransformedShape::bounds() const {
  Aabb cb = child_->bounds();
  if (cb.empty()) return cb;
  Aabb b;
  for (int i = 0; i < 8; ++i) {
    Vec3 q((i & 1) ? cb.hi.x : cb.lo.x, (i & 2) ? cb.hi.y : cb.lo.y, (i & 4) ? cb.hi.z : cb.lo.z);
    b.expand(toWorld(q));
  }
  return b;
}

LocalShape TransformedShape::localShape(const Vec3& p, double r) const {
  LocalShape s = child_->localShape(toLocal(p), r * invScale_);
  s.a *= scale_;
  s.b *= scale_;
  s.c *= scale_;
  return s;
}

void TransformedShape::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                                    IntervalList& out) const {
  // Local parameter = world parameter / scale, since |rotT * dir| = 1.
  child_->rayIntervals(toLocal(origin), rotT_ * dir, tmax * invScale_, out);
  for (Interval& iv : out) {
    iv.t0 *= scale_;
    iv.t1 *= scale_;
  }
}

ShapePtr TransformedShape::movedNatively(const Mat3& rotation, const Vec3& translation) const {
  // q -> rotation * (R (s q) + t) + translation: one transform, not two.
  return std::make_shared<TransformedShape>(child_, rotation * rotation_,
                                            rotation * translation_ + translation, scale_);
}

bool TransformedShape::boundaryTriangles(TriangleList& out) const {
  const std::size_t from = out.size();
  if (!child_->boundaryTriangles(out)) {
    out.resize(from);
    return false;
  }
  const bool reflect = glm::determinant(rotation_) < 0.0;
  for (std::size_t t = from; t < out.size(); ++t) {
    for (Vec3& p : out[t]) p = toWorld(p);
    if (reflect) std::swap(out[t][1], out[t][2]);
  }
  return true;
}

}  // namespace vs
