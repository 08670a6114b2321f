// Phong materials (spec: per object "material": color, ambient, diffuse,
// specular, shininess, reflectivity), one per top-level scene object.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "volsample/core/math.h"

namespace vs {

struct Material {
  Vec3 color{0.8};
  double ambient = 0.1;
  double diffuse = 0.7;
  double specular = 0.3;
  double shininess = 32.0;
  double reflectivity = 0.0;  // in [0, 1]: the share of the reflected ray's colour
};

/// Parses an object's "material" (null = the defaults above). The scene parser
/// already checked the keys' types; this checks the ranges (colour and
/// reflectivity in [0, 1]) with the key path in the message.
Material parseMaterial(const nlohmann::json& j, const std::string& path);

}  // namespace vs
