// The models' registry: the one table of every model's name, help and kernel
// (model_kernel.h), from which the CLI's, Python's and the docs' lists come.
#include "volsample/models/model.h"

#include <fmt/format.h>

#include <array>
#include <vector>

#include "model_kernel.h"
#include "volsample/core/error.h"
#include "volsample/core/registry.h"
#include "volsample/core/strings.h"

namespace vs {

namespace {
struct ModelEntry {
  ModelInfo info;
  const ModelKernel& (*kernel)();
};

constexpr ModelEntry kModels[] = {
    {{Model::Paper, "paper",
      "the paper's per-entity Eq. 1 tables, normalized so one threshold finds the surface",
      NarrowBandRule::EntityTables},
     &paperModel},
    {{Model::Distance, "distance",
      "the filtered half-space profile of the signed distance: the surface is the 0.5 level",
      NarrowBandRule::HalfSpaceProfile},
     &distanceModel},
    {{Model::Exact, "exact", "Eq. 1 itself: the filter ball's integral over the solid",
      NarrowBandRule::None},
     &exactModel},
    {{Model::Point, "point", "point sampling, 0 or 1 at the voxel centre (the baseline)",
      NarrowBandRule::Step},
     &pointModel},
};

constexpr auto kInfos = [] {
  std::array<ModelInfo, std::size(kModels)> infos{};
  for (std::size_t i = 0; i < infos.size(); ++i) infos[i] = kModels[i].info;
  return infos;
}();

const ModelEntry* find(Model m) {
  for (const ModelEntry& e : kModels)
    if (e.info.model == m) return &e;
  return nullptr;
}
}  // namespace

std::span<const ModelInfo> modelInfos() { return kInfos; }

std::string_view modelName(Model m) {
  const ModelEntry* e = find(m);
  return e ? e->info.name : "?";
}

Model parseModel(std::string_view name) { return findByName(kInfos, name, "model").model; }

const ModelInfo& modelInfo(Model m) {
  const ModelEntry* e = find(m);
  if (!e) throw Error(fmt::format("unknown model {}", int(m)));
  return e->info;
}

const ModelKernel& modelKernel(Model m) {
  const ModelEntry* e = find(m);
  if (!e) throw Error(fmt::format("unknown model {}", int(m)));
  return e->kernel();
}

}  // namespace vs
