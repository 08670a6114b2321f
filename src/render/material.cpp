#include "volsample/render/material.h"

#include "volsample/core/json_at.h"

namespace vs {

Material parseMaterial(const nlohmann::json& j, const std::string& path) {
  Material m;
  if (j.is_null()) return m;
  const JsonAt n(j, path);
  n.requireObject({"color", "ambient", "diffuse", "specular", "shininess", "reflectivity"});
  if (n.has("color")) m.color = n.at("color").color();
  if (n.has("ambient")) m.ambient = n.at("ambient").nonNegative();
  if (n.has("diffuse")) m.diffuse = n.at("diffuse").nonNegative();
  if (n.has("specular")) m.specular = n.at("specular").nonNegative();
  if (n.has("shininess")) m.shininess = n.at("shininess").nonNegative();
  if (n.has("reflectivity")) m.reflectivity = n.at("reflectivity").inRange(0.0, 1.0);
  return m;
}

}  // namespace vs
