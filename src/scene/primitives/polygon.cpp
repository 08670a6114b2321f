// The "polygon" scene object (shapes/polygon.h): a prism "thickness" thick.
#include "volsample/shapes/polygon.h"

#include "volsample/scene/primitives.h"

namespace vs {

namespace {

ShapePtr parsePolygon(const JsonAt& n, const PrimitiveContext& context) {
  const auto v = n.at("vertices").vec3List(3);
  const double t = plateThickness(n, context);
  return madeAt(n, [&] { return std::make_shared<Polygon>(v, t); });
}

}  // namespace

extern const PrimitiveType kPolygonPrimitive = {
    "polygon",
    {"vertices", "thickness"},
    parsePolygon,
    R"({"type": "polygon", "vertices": [[0, 0, 0], [3, 0, 0], [0, 3, 0]], "thickness": 1})"};

}  // namespace vs
