#include "volsample/scene/overrides.h"

namespace vs {

SceneOverrides parseOverrides(const std::optional<std::string>& model,
                              const std::optional<std::string>& dtype,
                              const std::optional<std::string>& kernel,
                              std::optional<double> radius, std::optional<double> sigma) {
  SceneOverrides o;
  if (model) o.model = parseModel(*model);
  if (dtype) o.dtype = parseDType(*dtype);
  if (kernel) o.kernel = parseKernel(*kernel);
  o.radius = radius;
  o.sigma = sigma;
  return o;
}

void applyOverrides(FilterSpec& filter, const SceneOverrides& o) {
  if (o.kernel) filter.kernel = *o.kernel;
  if (o.radius) filter.radius = *o.radius;
  if (o.sigma) filter.sigma = *o.sigma;
}

void applyOverrides(Scene& scene, const SceneOverrides& o) {
  if (o.model) scene.model = *o.model;
  if (o.dtype) scene.dtype = *o.dtype;
  applyOverrides(scene.filter, o);
  if (o.like) {
    scene.grid = o.like->grid;
    scene.outputOptions = o.like->writeOptions;
  }
}

VoxelizeOptions voxelizeOptions(const Scene& scene, const SceneOverrides& o) {
  VoxelizeOptions opt;
  opt.model = o.model.value_or(scene.model);
  opt.dtype = o.dtype.value_or(scene.dtype);
  opt.filter = scene.filter;
  applyOverrides(opt.filter, o);
  opt.threads = o.threads.value_or(0);
  return opt;
}

}  // namespace vs
