// The "cone" scene object (shapes/cone.h): capped at the base.
#include "volsample/shapes/cone.h"

#include "volsample/scene/primitives.h"

namespace vs {

namespace {

ShapePtr parseCone(const JsonAt& n, const PrimitiveContext&) {
  const Vec3 b = n.at("base").vec3(), a = n.at("apex").vec3();
  const double r = n.at("radius").positive();
  return madeAt(n, [&] { return std::make_shared<Cone>(b, a, r); });
}

}  // namespace

extern const PrimitiveType kConePrimitive = {
    "cone",
    {"base", "apex", "radius"},
    parseCone,
    R"({"type": "cone", "base": [0, 0, -2], "apex": [0, 0, 2], "radius": 1.5})"};

}  // namespace vs
