#include "volsample/shapes/shape.h"

#include "volsample/shapes/transformed.h"

namespace vs {

void Shape::signedDistanceRow(const Vec3& p0, const Vec3& step, int n, float* out) const {
  for (int i = 0; i < n; ++i) out[i] = static_cast<float>(signedDistance(p0 + step * double(i)));
}

void Shape::nearestEntityRow(const Vec3& p0, const Vec3& step, int n, EntityHit* out) const {
  for (int i = 0; i < n; ++i) out[i] = nearestEntity(p0 + step * double(i));
}

ShapePtr Shape::movedNatively(const Mat3&, const Vec3&) const { return nullptr; }

bool Shape::boundaryTriangles(TriangleList&) const { return false; }

ShapePtr movedShape(const ShapePtr& shape, const Mat3& rotation, const Vec3& translation) {
  if (ShapePtr s = shape->movedNatively(rotation, translation)) return s;
  return std::make_shared<TransformedShape>(shape, rotation, translation);
}

}  // namespace vs
