#include "volsample/models/model.h"

#include <fmt/format.h>

#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/strings.h"

namespace vs {

namespace {
constexpr ModelInfo kModels[] = {
    {Model::Paper, "paper",
     "the paper's per-entity Eq. 1 tables, normalized so one threshold finds the surface"},
    {Model::Distance, "distance",
     "the filtered half-space profile of the signed distance: the surface is the 0.5 level"},
    {Model::Exact, "exact", "Eq. 1 itself: the filter ball's integral over the solid"},
    {Model::Point, "point", "point sampling, 0 or 1 at the voxel centre (the baseline)"},
};
}  // namespace

std::span<const ModelInfo> modelInfos() { return kModels; }

std::string_view modelName(Model m) {
  for (const ModelInfo& info : kModels)
    if (info.model == m) return info.name;
  return "?";
}

Model parseModel(std::string_view name) {
  std::vector<std::string_view> names;
  for (const ModelInfo& info : kModels) {
    if (info.name == name) return info.model;
    names.push_back(info.name);
  }
  throw Error(fmt::format("unknown model '{}' (expected {})", name, joinOr(names)));
}

}  // namespace vs
