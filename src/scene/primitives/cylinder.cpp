// The "cylinder" scene object (shapes/cylinder.h): capped, from base to top.
#include "volsample/shapes/cylinder.h"

#include "volsample/scene/primitives.h"

namespace vs {

namespace {

ShapePtr parseCylinder(const JsonAt& n, const PrimitiveContext&) {
  const Vec3 b = n.at("base").vec3(), t = n.at("top").vec3();
  const double r = n.at("radius").positive();
  return madeAt(n, [&] { return std::make_shared<Cylinder>(b, t, r); });
}

}  // namespace

extern const PrimitiveType kCylinderPrimitive = {
    "cylinder",
    {"base", "top", "radius"},
    parseCylinder,
    R"({"type": "cylinder", "base": [0, 0, -2], "top": [0, 0, 2], "radius": 1})"};

}  // namespace vs
