// Lights (spec "lights"): point lights (no distance falloff) and directional
// lights, whose `direction` is the way the light travels.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "volsample/core/math.h"

namespace vs {

struct Light {
  enum class Type { Point, Directional };
  Type type = Type::Directional;
  Vec3 position{0.0};              // point lights
  Vec3 direction{0.0, 0.0, -1.0};  // directional lights: unit, the way light travels
  Vec3 color{1.0};
  double intensity = 1.0;

  /// Unit vector from p towards the light and the distance to it (infinity for
  /// directional lights).
  Vec3 toLight(const Vec3& p, double* distance) const;
  /// colour * intensity.
  Vec3 radiance() const { return color * intensity; }
};

/// Parses the scene's "lights" array (null = one default light: directional,
/// travelling along -z + a little x/y, see docs/RENDER.md). Errors name the
/// key path, e.g. "lights[1].intensity: must not be negative (got -1)".
std::vector<Light> parseLights(const nlohmann::json& j, const std::string& path = "lights");

}  // namespace vs
