// Objects (object.h): building CSG nodes and moving objects rigidly, which is
// how the voxelizer brings a scene into an oriented grid's own frame.
#include "volsample/models/object.h"

#include "volsample/shapes/csg.h"

namespace vs {

const std::vector<Object>& Object::children() const {
  static const std::vector<Object> none;
  const CsgNode* c = csg();
  return c ? c->children : none;
}

Object csgObject(CsgOp op, std::vector<Object> children, bool productMatte) {
  Object o;
  o.type = "csg";
  std::vector<ShapePtr> shapes;
  shapes.reserve(children.size());
  for (const Object& c : children) shapes.push_back(c.shape);
  o.shape = std::make_shared<CsgShape>(op, std::move(shapes));
  o.node = CsgNode{op, productMatte, std::move(children)};
  return o;
}

Object movedObject(const Object& object, const Mat3& rotation, const Vec3& translation) {
  Object m = object;
  if (CsgNode* csg = m.csg())
    for (Object& c : csg->children) c = movedObject(c, rotation, translation);
  if (const DensityField* field = object.sampled()) {
    // The samples stay; their placement gains the motion.
    DensityField::Moved moved = field->moved(rotation, translation);
    m.node = SampledLeaf{std::move(moved.field)};
    m.shape = std::move(moved.shape);
  } else if (object.shape) {
    m.shape = movedShape(object.shape, rotation, translation);
  }
  return m;
}

Object inGridFrame(const Object& object, const Grid& grid) {
  const Mat3 localFromWorld = glm::transpose(grid.directions);
  return movedObject(object, localFromWorld, -(localFromWorld * grid.origin));
}

}  // namespace vs
