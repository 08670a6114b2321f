#include "volsample/render/camera.h"

#include <fmt/format.h>

#include "volsample/core/error.h"
#include "volsample/core/json_at.h"

namespace vs {

Camera::Camera(Type type, const Vec3& eye, const Vec3& lookAt, const Vec3& up, double fovDegOrWidth)
    : type_(type), eye_(eye) {
  const Vec3 f = lookAt - eye;
  if (!(glm::length(f) > 0.0)) throw Error("look_at must differ from eye");
  forward_ = glm::normalize(f);
  const Vec3 r = glm::cross(forward_, up);
  if (!(glm::length(r) > 1e-9 * glm::length(up)) || !(glm::length(up) > 0.0))
    throw Error("up must not be zero or parallel to look_at - eye");
  right_ = glm::normalize(r);
  up_ = glm::cross(right_, forward_);
  if (type == Type::Pinhole) {
    if (!(fovDegOrWidth > 0.0 && fovDegOrWidth < 180.0))
      throw Error(fmt::format("fov_deg: must be in (0, 180) (got {:g})", fovDegOrWidth));
    fovDeg_ = fovDegOrWidth;
    tanHalf_ = std::tan(0.5 * fovDeg_ * kPi / 180.0);
  } else {
    if (!(fovDegOrWidth > 0.0))
      throw Error(fmt::format("width: must be positive (got {:g})", fovDegOrWidth));
    width_ = fovDegOrWidth;
  }
}

Camera Camera::fromJson(const nlohmann::json& j, const std::string& path) {
  if (j.is_null()) throw Error(fmt::format("{}: missing (the renderer needs a camera)", path));
  const JsonAt n(j, path);
  n.requireObject({"type", "eye", "look_at", "up", "fov_deg", "width"});
  const std::string type = n.at("type").string();
  Type t;
  if (type == "pinhole") {
    t = Type::Pinhole;
    if (n.has("width")) n.at("width").fail("is for orthographic cameras (pinhole takes fov_deg)");
  } else if (type == "orthographic") {
    t = Type::Orthographic;
    if (n.has("fov_deg")) n.at("fov_deg").fail("is for pinhole cameras (orthographic takes width)");
  } else {
    n.at("type").fail(
        fmt::format("unknown camera type '{}' (expected pinhole or orthographic)", type));
  }
  const Vec3 eye = n.at("eye").vec3(), lookAt = n.at("look_at").vec3();
  const Vec3 up = n.has("up") ? n.at("up").vec3() : Vec3(0, 0, 1);
  double param;
  if (t == Type::Pinhole) {
    param = n.has("fov_deg") ? n.at("fov_deg").number() : 40.0;
    if (!(param > 0.0 && param < 180.0))
      n.at("fov_deg").fail(fmt::format("must be in (0, 180) (got {:g})", param));
  } else {
    param = n.at("width").positive();
  }
  if (!(glm::length(lookAt - eye) > 0.0)) n.at("look_at").fail("must differ from eye");
  try {
    return Camera(t, eye, lookAt, up, param);
  } catch (const Error& e) {
    n.fail(e.what());
  }
}

Ray Camera::generate(double px, double py, int W, int H) const {
  // Screen coordinates of the spec: sx right, sy up, both in [-0.5, 0.5].
  const double sx = px / W - 0.5;
  const double sy = 0.5 - py / H;
  const double aspect = double(W) / double(H);
  Ray r;
  if (type_ == Type::Orthographic) {
    r.origin = eye_ + right_ * (sx * width_) + up_ * (sy * width_ / aspect);
    r.dir = forward_;
  } else {
    r.origin = eye_;
    r.dir = glm::normalize(forward_ + right_ * (sx * 2.0 * tanHalf_ * aspect) +
                           up_ * (sy * 2.0 * tanHalf_));
  }
  return r;
}

std::optional<Vec2> Camera::project(const Vec3& p, int W, int H) const {
  const Vec3 v = p - eye_;
  const double aspect = double(W) / double(H);
  double sx, sy;
  if (type_ == Type::Orthographic) {
    sx = glm::dot(v, right_) / width_;
    sy = glm::dot(v, up_) * aspect / width_;
  } else {
    const double z = glm::dot(v, forward_);
    if (!(z > 0.0)) return std::nullopt;
    sx = glm::dot(v, right_) / z / (2.0 * tanHalf_ * aspect);
    sy = glm::dot(v, up_) / z / (2.0 * tanHalf_);
  }
  return Vec2((sx + 0.5) * W, (0.5 - sy) * H);
}

double Camera::pixelWidthAt(const Ray& ray, double t, int W, int H) const {
  if (type_ == Type::Orthographic) return width_ / W;
  // Perpendicular depth times the pixel's angular size (vertical fov over H).
  const double z = t * glm::dot(ray.dir, forward_);
  return z * 2.0 * tanHalf_ / H;
}

}  // namespace vs
