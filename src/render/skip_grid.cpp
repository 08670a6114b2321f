#include "volsample/render/skip_grid.h"

#include <oneapi/tbb/parallel_for.h>

#include "volsample/core/error.h"

namespace vs {

SkipGrid::SkipGrid(const VolumeSampler& sampler, int brickSize)
    : sampler_(&sampler), B_(brickSize) {
  if (B_ < 2) throw Error("skip grid brick size must be at least 2 voxels");
  const auto& dims = sampler.grid().dims;
  // Bricks cover the domain [-1, dims] (dims + 2 voxel positions per axis).
  for (int a = 0; a < 3; ++a) nb_[a] = (dims[a] + 1 + B_ - 1) / B_;
  const std::size_t count = static_cast<std::size_t>(nb_[0] * nb_[1] * nb_[2]);
  min_.assign(count, 0.0f);
  max_.assign(count, 0.0f);
  tbb::parallel_for(std::int64_t(0), nb_[2], [&](std::int64_t bz) {
    for (std::int64_t by = 0; by < nb_[1]; ++by)
      for (std::int64_t bx = 0; bx < nb_[0]; ++bx) {
        // Brick b spans index [-1 + bB, -1 + (b+1)B]: its trilinear samples read
        // voxels -1 + bB .. -1 + (b+1)B inclusive (outside the grid: 0).
        double lo = 1e300, hi = -1e300;
        const std::int64_t x0 = -1 + bx * B_, y0 = -1 + by * B_, z0 = -1 + bz * B_;
        for (std::int64_t k = z0; k <= z0 + B_; ++k)
          for (std::int64_t j = y0; j <= y0 + B_; ++j)
            for (std::int64_t i = x0; i <= x0 + B_; ++i) {
              const double v = sampler.voxel(i, j, k);
              lo = std::min(lo, v);
              hi = std::max(hi, v);
            }
        const std::size_t n = index(bx, by, bz);
        min_[n] = static_cast<float>(lo);
        // Round up so that "max < threshold" stays a proof after the float cast.
        max_[n] = std::nextafter(static_cast<float>(hi), 2.0f);
        if (hi == 0.0) max_[n] = 0.0f;
      }
  });
}

bool SkipGrid::clip(const Ray& ray, double& t0, double& t1) const {
  // Slab test against the domain in index space (the ray parameter is world t).
  const Grid& g = sampler_->grid();
  const Aabb box = sampler_->domainIndex();
  return clipToBox(g.indexFromWorld(ray.origin), g.indexFromWorldVector(ray.dir), box, t0, t1) &&
         t0 < t1;
}

}  // namespace vs
