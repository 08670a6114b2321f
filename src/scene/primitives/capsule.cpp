// The "segment" and "polyline" scene objects (shapes/capsule.h): capsules
// around a segment, and unions of them along a polyline.
#include "volsample/shapes/capsule.h"

#include "volsample/scene/primitives.h"

namespace vs {

namespace {

ShapePtr parseSegment(const JsonAt& n, const PrimitiveContext&) {
  const Vec3 a = n.at("a").vec3(), b = n.at("b").vec3();
  const double r = n.at("radius").positive();
  return madeAt(n, [&] { return std::make_shared<Capsule>(a, b, r); });
}

ShapePtr parsePolyline(const JsonAt& n, const PrimitiveContext&) {
  const auto pts = n.at("points").vec3List(2);
  const double r = n.at("radius").positive();
  return madeAt(n, [&] { return std::make_shared<Polyline>(pts, r); });
}

}  // namespace

extern const PrimitiveType kSegmentPrimitive = {
    "segment",
    {"a", "b", "radius"},
    parseSegment,
    R"({"type": "segment", "a": [0, 0, -2], "b": [0, 0, 2], "radius": 1})"};

extern const PrimitiveType kPolylinePrimitive = {
    "polyline",
    {"points", "radius"},
    parsePolyline,
    R"({"type": "polyline", "points": [[0, 0, 0], [2, 0, 0], [2, 2, 0]], "radius": 0.5})"};

}  // namespace vs
