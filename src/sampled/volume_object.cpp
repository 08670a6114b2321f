#include "volsample/sampled/volume_object.h"

#include <fmt/format.h>

namespace vs {

SampledFieldPtr makeVolumeField(const Dataset& data, const VolumeSpec& spec) {
  auto values = std::make_shared<std::vector<float>>(data.values);
  std::pair<double, double> win;
  if (spec.window.kind == WindowSpec::Kind::Auto && data.storedRange)
    win = *data.storedRange;  // volsample's own uint8/uint16 densities
  else
    win = resolveWindow(spec.window, values->data(), values->size());
  applyWindow(win.first, win.second, values->data(), values->size());

  glm::dmat4 m = data.worldFromIndex;
  if (spec.origin || spec.spacing) {
    const glm::dmat4 file = data.worldFromIndex;
    m = glm::dmat4(1.0);
    for (int a = 0; a < 3; ++a) {
      m[a][a] = spec.spacing ? (*spec.spacing)[a] : glm::length(glm::dvec3(file[a]));
      m[3][a] = spec.origin ? (*spec.origin)[a] : file[3][a];
    }
  }
  return std::make_shared<const SampledField>(
      data.dims, std::move(values), m, spec.interpolation,
      fmt::format("{} (window {}: [{:g}, {:g}] -> [0, 1])", data.path, describeWindow(spec.window),
                  win.first, win.second));
}

}  // namespace vs
