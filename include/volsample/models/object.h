// A scene object as the voxelizer sees it: a shape, or a CSG node over objects.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/sampled/field.h"
#include "volsample/shapes/shape.h"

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
  /// CSG nodes: how densities combine (docs/SAMPLED.md): min/max (the
  /// default, the paper's matte volumes) or the product algebra.
  bool productMatte = false;
  /// A "volume" object: the sampled field (its shape is a SampledShape).
  SampledFieldPtr sampled;
  nlohmann::json material;  // kept for the renderer
  /// Non-fatal input problems (e.g. skipped degenerate mesh triangles); the CLI prints them.
  std::vector<std::string> warnings;
};

/// Whether the object or any CSG child under it is sampled data (a "volume").
inline bool containsSampledData(const Object& o) {
  if (o.sampled) return true;
  for (const Object& c : o.children)
    if (containsSampledData(c)) return true;
  return false;
}

/// The object moved rigidly, p -> rotation * p + translation (shapes through
/// movedShape, sampled data re-placed, CSG children alike; name, material and
/// the rest kept).
Object movedObject(const Object& object, const Mat3& rotation, const Vec3& translation);

/// The object in `grid`'s own frame (Grid::localFrame), where the grid is
/// axis-aligned with origin 0: local = directions^T (world - origin).
Object inGridFrame(const Object& object, const Grid& grid);

}  // namespace vs
