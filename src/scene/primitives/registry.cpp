// The primitive registry (scene/primitives.h): one line per type, in the
// order the docs and the scene's messages list them.
#include <algorithm>

#include "volsample/scene/primitives.h"

namespace vs {

// Defined next to their parsers (src/scene/primitives/<shape>.cpp).
extern const PrimitiveType kSpherePrimitive, kBoxPrimitive, kCylinderPrimitive, kConePrimitive,
    kTorusPrimitive, kDiskPrimitive, kPolygonPrimitive, kSegmentPrimitive, kPolylinePrimitive;

const std::vector<const PrimitiveType*>& primitiveTypes() {
  static const std::vector<const PrimitiveType*> all = {
      &kSpherePrimitive,  &kBoxPrimitive,     &kCylinderPrimitive,
      &kConePrimitive,    &kTorusPrimitive,   &kDiskPrimitive,
      &kPolygonPrimitive, &kSegmentPrimitive, &kPolylinePrimitive,
  };
  return all;
}

const PrimitiveType* findPrimitive(std::string_view name) {
  const auto& all = primitiveTypes();
  const auto it =
      std::find_if(all.begin(), all.end(), [&](const PrimitiveType* t) { return t->name == name; });
  return it == all.end() ? nullptr : *it;
}

}  // namespace vs
