// Moving objects rigidly (object.h): how the voxelizer brings a scene into an
// oriented grid's own frame.
#include "volsample/models/object.h"

#include "volsample/sampled/sampled_shape.h"

namespace vs {

Object movedObject(const Object& object, const Mat3& rotation, const Vec3& translation) {
  Object m = object;
  for (Object& c : m.children) c = movedObject(c, rotation, translation);
  if (object.sampled) {
    // The samples stay; their placement gains the motion.
    glm::dmat4 motion(rotation);
    motion[3] = glm::dvec4(translation, 1.0);
    m.sampled = std::make_shared<const SampledField>(
        object.sampled->placed(motion * object.sampled->worldFromIndex()));
    m.shape = std::make_shared<SampledShape>(m.sampled);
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
