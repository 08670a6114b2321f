// Empty-space skipping for rays through a VolumeSampler (Sec. 3: "step quickly
// through the empty space by utilizing a discrete ray, and once the ray reaches
// any non-transparent voxel, a more accurate continuous ray is used").
//
// The index box [-1, dims] (where the field may be non-zero) is cut into cubic
// bricks of B voxels. Each brick stores the minimum and maximum of every voxel
// that a trilinear sample inside it can read ((B+1)^3 voxels, the shared faces
// included), so "max < threshold" proves that no trilinear sample in the brick
// reaches the threshold. traverse() walks the bricks a ray crosses in order
// with the 3D DDA of Amanatides & Woo (1987), in world-ray parameter t.
//
// Memory: 8 bytes per brick (2 floats): 1/8 byte per voxel at B = 4.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "volsample/render/camera.h"
#include "volsample/render/sampler.h"

namespace vs {

class SkipGrid {
 public:
  /// Builds the min/max bricks (oneTBB over brick slabs); B >= 2.
  explicit SkipGrid(const VolumeSampler& sampler, int brickSize = 4);

  int brickSize() const { return B_; }
  const std::array<std::int64_t, 3>& dims() const { return nb_; }
  float minAt(std::int64_t bx, std::int64_t by, std::int64_t bz) const {
    return min_[index(bx, by, bz)];
  }
  float maxAt(std::int64_t bx, std::int64_t by, std::int64_t bz) const {
    return max_[index(bx, by, bz)];
  }

  /// The t range where `ray` is inside the field's domain, clipped to [t0, t1];
  /// false when it misses.
  bool clip(const Ray& ray, double& t0, double& t1) const;

  /// Calls visit(tEnter, tExit, minD, maxD) for each brick the ray crosses in
  /// [t0, t1], in order, until visit returns false. Returns false when stopped.
  template <class Visit>
  bool traverse(const Ray& ray, double t0, double t1, Visit&& visit) const;

 private:
  std::size_t index(std::int64_t bx, std::int64_t by, std::int64_t bz) const {
    return static_cast<std::size_t>(bx + nb_[0] * (by + nb_[1] * bz));
  }

  const VolumeSampler* sampler_;
  int B_;
  std::array<std::int64_t, 3> nb_{0, 0, 0};
  std::vector<float> min_, max_;
};

template <class Visit>
bool SkipGrid::traverse(const Ray& ray, double t0, double t1, Visit&& visit) const {
  if (!clip(ray, t0, t1)) return true;
  const Grid& g = sampler_->grid();
  // Brick coordinates: index space shifted by the domain's -1 corner, in bricks.
  const Vec3 o = (g.indexFromWorld(ray.origin) + Vec3(1.0)) / double(B_);
  const Vec3 d = g.indexFromWorldVector(ray.dir) / double(B_);
  const Vec3 p = o + d * t0;
  std::int64_t cell[3];
  std::int64_t stepDir[3];
  double tMax[3], tDelta[3];
  for (int a = 0; a < 3; ++a) {
    cell[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(p[a])), 0, nb_[a] - 1);
    if (d[a] > 0) {
      stepDir[a] = 1;
      tMax[a] = (double(cell[a] + 1) - o[a]) / d[a];
      tDelta[a] = 1.0 / d[a];
    } else if (d[a] < 0) {
      stepDir[a] = -1;
      tMax[a] = (double(cell[a]) - o[a]) / d[a];
      tDelta[a] = -1.0 / d[a];
    } else {
      stepDir[a] = 0;
      tMax[a] = std::numeric_limits<double>::infinity();
      tDelta[a] = std::numeric_limits<double>::infinity();
    }
  }
  double tEnter = t0;
  while (tEnter < t1) {
    // Amanatides-Woo: leave through the nearest of the three next planes.
    const int a = tMax[0] < tMax[1] ? (tMax[0] < tMax[2] ? 0 : 2) : (tMax[1] < tMax[2] ? 1 : 2);
    const double tExit = std::min(tMax[a], t1);
    const std::size_t i = index(cell[0], cell[1], cell[2]);
    if (!visit(tEnter, tExit, min_[i], max_[i])) return false;
    tEnter = tExit;
    cell[a] += stepDir[a];
    if (cell[a] < 0 || cell[a] >= nb_[a]) break;
    tMax[a] += tDelta[a];
  }
  return true;
}

}  // namespace vs
