// The registry of primitive object types in scene files (docs/SCENE.md): each
// entry is a type's name, its own keys, its parser and an example, defined
// next to the parser in src/scene/primitives/<shape>.cpp. The scene reader
// dispatches by name through it, and the list of valid types in its error
// message, the docs' table and the fuzz dictionary come from it or are
// checked against it (tests/scene_registry_test.cpp).
//
// The parsers live here, not in shapes/, so that shapes/ stays free of the
// JSON library and of scene files.
//
// Adding a primitive: its shape (shapes/<shape>.h/.cpp), its entry and parser
// (src/scene/primitives/<shape>.cpp), and the entry's line in primitiveTypes()
// (src/scene/primitives/registry.cpp).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/json_at.h"
#include "volsample/shapes/shape.h"

namespace vs {

struct PrimitiveContext {
  double defaultThickness;  // plates' "thickness" when absent: one voxel (smallest spacing)
};

struct PrimitiveType {
  std::string_view name;  // the scene "type"
  /// Its own keys; every object also takes the common ones (type, name,
  /// material and the transform), and the scene checks them all before parse.
  std::vector<std::string> keys;
  /// The shape the object `n` describes, before its transform. Errors name
  /// the key (JsonAt::fail, or madeAt for the shape's constructor).
  ShapePtr (*parse)(const JsonAt& n, const PrimitiveContext& context);
  /// A valid object of this type (JSON), for the docs and the registry test.
  std::string_view example;
};

/// Every primitive type, in the order the docs and messages list them.
const std::vector<const PrimitiveType*>& primitiveTypes();

/// The primitive named `name`, or null.
const PrimitiveType* findPrimitive(std::string_view name);

/// make()'s shape; a vs::Error it throws (a constructor's, without a
/// location) is raised again at `n`.
template <class F>
ShapePtr madeAt(const JsonAt& n, F&& make) {
  try {
    return make();
  } catch (const Error& e) {
    n.fail(e.what());
  }
}

/// A plate's "thickness": the given one (>= 0) or the context's default.
inline double plateThickness(const JsonAt& n, const PrimitiveContext& context) {
  return n.has("thickness") ? n.at("thickness").nonNegative() : context.defaultThickness;
}

}  // namespace vs
