#include "volsample/render/light.h"

#include <limits>

#include "volsample/core/json_at.h"

namespace vs {

Vec3 Light::toLight(const Vec3& p, double* distance) const {
  if (type == Type::Directional) {
    *distance = std::numeric_limits<double>::infinity();
    return -direction;
  }
  const Vec3 v = position - p;
  *distance = glm::length(v);
  return *distance > 0.0 ? v / *distance : Vec3(0, 0, 1);
}

std::vector<Light> parseLights(const nlohmann::json& j, const std::string& path) {
  std::vector<Light> out;
  if (j.is_null()) {
    // Default: one white directional light from the upper left, behind the viewer.
    Light l;
    l.direction = glm::normalize(Vec3(0.3, 0.5, -1.0));
    out.push_back(l);
    return out;
  }
  const JsonAt n(j, path);
  const std::size_t count = n.arraySize();
  for (std::size_t i = 0; i < count; ++i) {
    const JsonAt e = n.at(i);
    e.requireObject({"type", "position", "direction", "color", "intensity"});
    Light l;
    const std::string type = e.at("type").string();
    if (type == "point") {
      l.type = Light::Type::Point;
      if (e.has("direction")) e.at("direction").fail("is for directional lights");
      l.position = e.at("position").vec3();
    } else if (type == "directional") {
      l.type = Light::Type::Directional;
      if (e.has("position")) e.at("position").fail("is for point lights");
      const Vec3 d = e.at("direction").vec3();
      if (!(glm::length(d) > 0.0)) e.at("direction").fail("must not be the zero vector");
      l.direction = glm::normalize(d);
    } else {
      e.at("type").fail(
          fmt::format("unknown light type '{}' (expected point or directional)", type));
    }
    if (e.has("color")) l.color = e.at("color").color();
    if (e.has("intensity")) l.intensity = e.at("intensity").nonNegative();
    out.push_back(l);
  }
  return out;
}

}  // namespace vs
