#include "volsample/voxelize/pass_plan.h"

namespace vs {

PassPlan planPasses(const std::vector<std::unique_ptr<ObjectWriter>>& writers, Model model,
                    bool perObject) {
  PassPlan plan;
  // Objects on the generic writer under exact, where the union is not the maximum.
  std::size_t generic = 0;
  for (const auto& w : writers) generic += w->mode() == WriteMode::Tiled;
  plan.exactUnion = model == Model::Exact && generic > 1;
  plan.inTiledPass.assign(writers.size(), 0);
  for (std::size_t o = 0; o < writers.size(); ++o) {
    if (writers[o]->mode() == WriteMode::Tiled && (!perObject || plan.exactUnion)) {
      plan.tiled.push_back(o);
      plan.inTiledPass[o] = 1;
    }
  }
  return plan;
}

}  // namespace vs
