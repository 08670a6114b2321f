// What a command overrides in a scene: `volsample voxelize/render/accuracy`'s
// --model, --dtype, --filter, --radius, --sigma, --threads and --like, and the
// same keywords of Python's voxelize(), render() and Scene methods. Every
// front end fills a SceneOverrides and calls applyOverrides, so an option
// means the same thing everywhere: a given value replaces the scene file's.
#pragma once

#include <optional>
#include <string>

#include "volsample/core/grid.h"
#include "volsample/core/volume.h"
#include "volsample/filters/filter.h"
#include "volsample/io/volume_format.h"
#include "volsample/models/model.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {

/// Each field, when set, replaces the scene's value; unset keeps it.
struct SceneOverrides {
  std::optional<Model> model;
  std::optional<DType> dtype;
  std::optional<Kernel> kernel;
  std::optional<double> radius, sigma;  // voxel units
  std::optional<int> threads;           // 0 = all cores; not part of the scene itself

  /// `--like FILE`: the grid of a reference volume and the write options it
  /// asks of the output (a NIfTI scan's sform/qform codes), which replace the
  /// scene's, set or not.
  std::optional<ReferenceGrid> like;
};

/// The overrides named as on the command line: names parsed by parseModel,
/// parseDType and parseKernel (whose vs::Error lists the valid names).
SceneOverrides parseOverrides(const std::optional<std::string>& model,
                              const std::optional<std::string>& dtype,
                              const std::optional<std::string>& kernel,
                              std::optional<double> radius = std::nullopt,
                              std::optional<double> sigma = std::nullopt);

/// Replaces the scene's model, dtype, filter fields and grid by the set ones.
/// Values are checked where they are used (Filter, the voxelizer), with the
/// messages those give for a scene file's own values.
void applyOverrides(Scene& scene, const SceneOverrides& overrides);

/// The filter part alone: a mesh's grid is fitted with the overridden filter
/// (its radius sets the margin), before there is a scene.
void applyOverrides(FilterSpec& filter, const SceneOverrides& overrides);

/// The voxelizer's options for `scene` with the overrides applied (model,
/// dtype, filter, threads); region, outputs and progress stay unset.
VoxelizeOptions voxelizeOptions(const Scene& scene, const SceneOverrides& overrides);

}  // namespace vs
