// The "disk" scene object (shapes/disk.h): a plate "thickness" thick.
#include "volsample/shapes/disk.h"

#include "volsample/scene/primitives.h"

namespace vs {

namespace {

ShapePtr parseDisk(const JsonAt& n, const PrimitiveContext& context) {
  const Vec3 c = n.at("center").vec3(), nn = n.at("normal").vec3();
  const double r = n.at("radius").positive(), t = plateThickness(n, context);
  return madeAt(n, [&] { return std::make_shared<Disk>(c, nn, r, t); });
}

}  // namespace

extern const PrimitiveType kDiskPrimitive = {
    "disk",
    {"center", "normal", "radius", "thickness"},
    parseDisk,
    R"({"type": "disk", "center": [0, 0, 0], "normal": [0, 0, 1], "radius": 3})"};

}  // namespace vs
