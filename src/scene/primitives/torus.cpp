// The "torus" scene object (shapes/torus.h).
#include "volsample/shapes/torus.h"

#include "volsample/scene/primitives.h"

namespace vs {

namespace {

ShapePtr parseTorus(const JsonAt& n, const PrimitiveContext&) {
  const Vec3 c = n.at("center").vec3(), ax = n.at("axis").vec3();
  const double R = n.at("major").positive(), r = n.at("minor").positive();
  return madeAt(n, [&] { return std::make_shared<Torus>(c, ax, R, r); });
}

}  // namespace

extern const PrimitiveType kTorusPrimitive = {
    "torus",
    {"center", "axis", "major", "minor"},
    parseTorus,
    R"({"type": "torus", "center": [0, 0, 0], "axis": [0, 0, 1], "major": 3, "minor": 1})"};

}  // namespace vs
