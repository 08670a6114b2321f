// The "sphere" scene object (shapes/sphere.h).
#include "volsample/shapes/sphere.h"

#include "volsample/scene/primitives.h"

namespace vs {

namespace {

ShapePtr parseSphere(const JsonAt& n, const PrimitiveContext&) {
  const Vec3 c = n.at("center").vec3();
  const double r = n.at("radius").positive();
  return madeAt(n, [&] { return std::make_shared<Sphere>(c, r); });
}

}  // namespace

extern const PrimitiveType kSpherePrimitive = {
    "sphere",
    {"center", "radius"},
    parseSphere,
    R"({"type": "sphere", "center": [0, 0, 0], "radius": 2})"};

}  // namespace vs
