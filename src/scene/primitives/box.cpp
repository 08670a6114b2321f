// The "box" scene object (shapes/box.h): min/max or center/size; a rotation
// (the common "rotate" key) is folded into the box itself by the scene.
#include "volsample/shapes/box.h"

#include <fmt/format.h>

#include "volsample/scene/primitives.h"

namespace vs {

namespace {

ShapePtr parseBox(const JsonAt& n, const PrimitiveContext&) {
  if (n.has("min") || n.has("max")) {
    if (n.has("center") || n.has("size")) n.fail("give either min/max or center/size, not both");
    const Vec3 lo = n.at("min").vec3(), hi = n.at("max").vec3();
    for (int a = 0; a < 3; ++a)
      if (!(hi[a] > lo[a]))
        n.at("max").fail(
            fmt::format("must exceed min on every axis (axis {}: {:g} <= {:g})", a, hi[a], lo[a]));
    return madeAt(
        n, [&] { return std::make_shared<Box>(0.5 * (lo + hi), 0.5 * (hi - lo), Mat3(1.0)); });
  }
  const Vec3 c = n.at("center").vec3(), size = n.at("size").vec3();
  for (int a = 0; a < 3; ++a)
    if (!(size[a] > 0)) n.at("size").fail(fmt::format("must be positive (got {:g})", size[a]));
  return madeAt(n, [&] { return std::make_shared<Box>(c, 0.5 * size, Mat3(1.0)); });
}

}  // namespace

extern const PrimitiveType kBoxPrimitive = {
    "box",
    {"min", "max", "center", "size"},
    parseBox,
    R"({"type": "box", "min": [-1, -2, -3], "max": [1, 2, 3]})"};

}  // namespace vs
