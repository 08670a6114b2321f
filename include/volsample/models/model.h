// The density models (--model), as a registry: what each is called and what
// it does. The evaluation of each lives in density_model.h.
#pragma once

#include <span>
#include <string_view>

namespace vs {

enum class Model { Paper, Distance, Exact, Point };

/// One entry of the model registry.
struct ModelInfo {
  Model model;
  std::string_view name;  // as in --model and the scene's "model"
  std::string_view help;  // one line
};

/// Every model, in registry order.
std::span<const ModelInfo> modelInfos();

std::string_view modelName(Model m);
Model parseModel(std::string_view name);  // throws vs::Error

}  // namespace vs
