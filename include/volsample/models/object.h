// A scene object as the voxelizer sees it: exactly one of a shape leaf, a CSG
// node over objects, or a leaf of sampled data (a "volume"). What only the
// scene file and the renderer need (the raw material, input warnings) lives
// in the scene's SceneObjectInfo (scene/scene.h), so models/ depends neither on
// the JSON library nor on sampled/.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/models/density_field.h"
#include "volsample/shapes/shape.h"

namespace vs {

struct Object;

/// A primitive, a mesh or any other Shape: its density comes from the model.
struct ShapeLeaf {};

/// A CSG node; Object::shape is the combined set (CsgShape), which gives
/// bounds, the culling distance bound and the exact model's Eq. 1 domain.
struct CsgNode {
  CsgOp op = CsgOp::Union;
  /// How densities combine (docs/SAMPLED.md): min/max (false, the paper's
  /// matte volumes) or the product algebra.
  bool productMatte = false;
  std::vector<Object> children;
};

/// Sampled data: the densities are the field's (Object::shape is its support).
struct SampledLeaf {
  DensityFieldPtr field;
};

struct Object {
  std::string type;  // scene "type" ("sphere", "csg", ...): metadata and messages
  std::string name;
  /// The solid: the leaf's shape, a CSG node's combined set, or the support
  /// of sampled data.
  ShapePtr shape;
  std::variant<ShapeLeaf, CsgNode, SampledLeaf> node;

  bool isCsg() const { return std::holds_alternative<CsgNode>(node); }
  const CsgNode* csg() const { return std::get_if<CsgNode>(&node); }
  CsgNode* csg() { return std::get_if<CsgNode>(&node); }
  /// The CSG node's op, algebra and children (Union, false, none for a leaf).
  CsgOp op() const { return isCsg() ? csg()->op : CsgOp::Union; }
  bool productMatte() const { return isCsg() && csg()->productMatte; }
  const std::vector<Object>& children() const;
  /// The sampled leaf's field, or null.
  const DensityField* sampled() const {
    const auto* s = std::get_if<SampledLeaf>(&node);
    return s ? s->field.get() : nullptr;
  }
  const DensityFieldPtr* sampledField() const {
    const auto* s = std::get_if<SampledLeaf>(&node);
    return s ? &s->field : nullptr;
  }
};

/// A CSG node object of `type` "csg" over `children`, with its combined shape.
Object csgObject(CsgOp op, std::vector<Object> children, bool productMatte = false);

/// Whether the object or any CSG child under it is sampled data (a "volume").
inline bool containsSampledData(const Object& o) {
  if (o.sampled()) return true;
  for (const Object& c : o.children())
    if (containsSampledData(c)) return true;
  return false;
}

/// The object moved rigidly, p -> rotation * p + translation (shapes through
/// movedShape, sampled data re-placed, CSG children alike; name and type
/// kept).
Object movedObject(const Object& object, const Mat3& rotation, const Vec3& translation);

/// The object in `grid`'s own frame (Grid::localFrame), where the grid is
/// axis-aligned with origin 0: local = directions^T (world - origin).
Object inGridFrame(const Object& object, const Grid& grid);

}  // namespace vs
