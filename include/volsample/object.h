// A scene object as the voxelizer sees it: a shape, or a CSG node over objects.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "volsample/shape.h"

namespace vs {

struct Object {
  std::string type;  // scene "type" ("sphere", "csg", ...)
  std::string name;
  /// The solid. For a CSG node this is the combined set (CsgShape), which gives
  /// bounds, the culling distance bound and the exact model's Eq. 1 domain.
  ShapePtr shape;
  bool isCsg = false;
  CsgOp op = CsgOp::Union;
  std::vector<Object> children;
  nlohmann::json material;  // kept for the renderer
};

}  // namespace vs
