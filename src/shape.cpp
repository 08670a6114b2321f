#include "volsample/shape.h"

#include "volsample/object_writer.h"

namespace vs {

void Shape::signedDistanceRow(const Vec3& p0, const Vec3& step, int n, float* out) const {
  for (int i = 0; i < n; ++i) out[i] = static_cast<float>(signedDistance(p0 + step * double(i)));
}

void Shape::nearestEntityRow(const Vec3& p0, const Vec3& step, int n, EntityHit* out) const {
  for (int i = 0; i < n; ++i) out[i] = nearestEntity(p0 + step * double(i));
}

std::unique_ptr<ObjectWriter> Shape::fastWriter(const WriterContext&) const { return nullptr; }

}  // namespace vs
