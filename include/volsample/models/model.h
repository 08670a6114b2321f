// The density models (--model), as a registry: what each is called and what
// it does. The evaluation of each lives in density_model.h.
#pragma once

#include <span>
#include <string_view>

namespace vs {

enum class Model { Paper, Distance, Exact, Point };

/// How a writer that finds each band voxel's signed distance and nearest
/// entity by itself (a mesh's narrow band, mesh/mesh_voxelizer.h) turns them
/// into this model's density. A model declares it; such a writer asks this,
/// never the model.
enum class NarrowBandRule {
  HalfSpaceProfile,  // the filtered half-space profile of the signed distance
  Step,              // 1 where the signed distance is <= 0 (point sampling)
  EntityTables,      // the nearest entity's Eq. 1 table at its distance
  None,              // does not apply: the generic writer integrates Eq. 1
};

/// One entry of the model registry.
struct ModelInfo {
  Model model;
  std::string_view name;  // as in --model and the scene's "model"
  std::string_view help;  // one line
  NarrowBandRule narrowBand;
};

/// Every model, in registry order.
std::span<const ModelInfo> modelInfos();

std::string_view modelName(Model m);
Model parseModel(std::string_view name);  // throws vs::Error
const ModelInfo& modelInfo(Model m);      // throws vs::Error for an unknown value

}  // namespace vs
