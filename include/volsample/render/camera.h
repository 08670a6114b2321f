// The spec's camera (docs/INTERFACE.md "Camera frame"): scene "camera" JSON → rays.
//
//   forward = normalize(look_at - eye), right = normalize(cross(forward, up)),
//   true_up = cross(right, forward).
// Pixel (x, y), x to the right and y downwards (row 0 at the top of the PNG), is
// sampled through its centre at screen coordinates sx = (x + 0.5)/W - 0.5,
// sy = 0.5 - (y + 0.5)/H. Orthographic: origin eye + right*sx*width +
// true_up*sy*width*H/W, direction forward. Pinhole: origin eye, direction
// normalize(forward + right*sx*2*tan(fov/2)*W/H + true_up*sy*2*tan(fov/2)), fov
// vertical. Sub-pixel positions (supersampling) use the same formulas with
// x + u, y + v in place of x + 0.5, y + 0.5.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "volsample/core/math.h"

namespace vs {

/// A ray: origin + t * dir, dir unit length, t in world units.
struct Ray {
  Vec3 origin{0.0};
  Vec3 dir{0.0, 0.0, 1.0};
  Vec3 at(double t) const { return origin + t * dir; }
};

class Camera {
 public:
  enum class Type { Pinhole, Orthographic };

  /// Builds the frame; throws vs::Error (without location) when eye == look_at,
  /// up is parallel to the view direction, fov is not in (0, 180) or width <= 0.
  Camera(Type type, const Vec3& eye, const Vec3& lookAt, const Vec3& up, double fovDegOrWidth);
  /// An orthographic camera 1 wide at z = 1 looking down -z (placeholder until parsed).
  Camera() : Camera(Type::Orthographic, Vec3(0, 0, 1), Vec3(0.0), Vec3(0, 1, 0), 1.0) {}

  /// Parses the scene's "camera" object (required keys: type-specific). Errors
  /// name the key path, e.g. "camera.fov_deg: must be in (0, 180) (got 190)".
  static Camera fromJson(const nlohmann::json& j, const std::string& path = "camera");

  Type type() const { return type_; }
  const Vec3& eye() const { return eye_; }
  const Vec3& forward() const { return forward_; }
  const Vec3& right() const { return right_; }
  const Vec3& trueUp() const { return up_; }
  double fovDeg() const { return fovDeg_; }
  double width() const { return width_; }

  /// The ray through image position (px, py) in pixel units of a W x H image:
  /// (x + 0.5, y + 0.5) is the centre of pixel (x, y).
  Ray generate(double px, double py, int W, int H) const;
  Ray pixelRay(int x, int y, int W, int H) const { return generate(x + 0.5, y + 0.5, W, H); }

  /// Where a world point projects, in the same continuous pixel coordinates
  /// (pixel (x, y) covers [x, x+1) x [y, y+1)); nullopt behind a pinhole eye.
  std::optional<Vec2> project(const Vec3& p, int W, int H) const;

  /// The side of one pixel, in world units, at distance t along `ray` (the
  /// footprint that antialiasing integrates over): constant for orthographic,
  /// growing with depth for a pinhole.
  double pixelWidthAt(const Ray& ray, double t, int W, int H) const;

 private:
  Type type_;
  Vec3 eye_, forward_, right_, up_;
  double fovDeg_ = 40.0, width_ = 1.0, tanHalf_ = 0.0;
};

}  // namespace vs
