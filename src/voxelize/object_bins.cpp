#include "volsample/voxelize/object_bins.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "volsample/core/error.h"

namespace vs {

namespace {

std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

}  // namespace

ObjectBins::ObjectBins(const IndexBox& region, std::array<std::int64_t, 3> tile,
                       const std::vector<IndexBox>& reach)
    : region_(region), tile_(tile) {
  if (reach.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error("too many objects for the object index (at most 2^32 - 1)");
  for (int a = 0; a < 3; ++a) {
    t0_[a] = floorDiv(region.lo[a], tile[a]);
    n_[a] = region.empty() ? 0 : floorDiv(region.hi[a] - 1, tile[a]) - t0_[a] + 1;
  }
  const std::size_t tiles = static_cast<std::size_t>(n_[0] * n_[1] * n_[2]);
  // The tile range an object's reach covers, for both passes of the counting sort.
  const auto range = [&](const IndexBox& r, std::array<std::int64_t, 3>& lo,
                         std::array<std::int64_t, 3>& hi) {
    const IndexBox c = r.intersected(region);
    if (c.empty()) return false;
    for (int a = 0; a < 3; ++a) {
      lo[a] = floorDiv(c.lo[a], tile[a]) - t0_[a];
      hi[a] = floorDiv(c.hi[a] - 1, tile[a]) - t0_[a] + 1;
    }
    return true;
  };
  // 1. Count the objects per tile; 2. prefix sums; 3. fill in object order,
  // so every tile's list is increasing.
  std::vector<std::uint64_t> count(tiles + 1, 0);
  std::array<std::int64_t, 3> lo{}, hi{};
  for (const IndexBox& r : reach) {
    if (!range(r, lo, hi)) continue;
    for (std::int64_t z = lo[2]; z < hi[2]; ++z)
      for (std::int64_t y = lo[1]; y < hi[1]; ++y)
        for (std::int64_t x = lo[0]; x < hi[0]; ++x)
          ++count[static_cast<std::size_t>(x + n_[0] * (y + n_[1] * z)) + 1];
  }
  for (std::size_t t = 0; t < tiles; ++t) count[t + 1] += count[t];
  start_ = count;
  items_.resize(start_.back());
  for (std::size_t o = 0; o < reach.size(); ++o) {
    if (!range(reach[o], lo, hi)) continue;
    for (std::int64_t z = lo[2]; z < hi[2]; ++z)
      for (std::int64_t y = lo[1]; y < hi[1]; ++y)
        for (std::int64_t x = lo[0]; x < hi[0]; ++x)
          items_[count[static_cast<std::size_t>(x + n_[0] * (y + n_[1] * z))]++] =
              static_cast<std::uint32_t>(o);
  }
}

IndexBox ObjectBins::tileBox(std::int64_t t) const {
  const std::int64_t x = t % n_[0], y = (t / n_[0]) % n_[1], z = t / (n_[0] * n_[1]);
  const std::array<std::int64_t, 3> c{x, y, z};
  IndexBox b;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = (t0_[a] + c[a]) * tile_[a];
    b.hi[a] = b.lo[a] + tile_[a];
  }
  return b.intersected(region_);
}

std::pair<std::int64_t, std::int64_t> ObjectBins::tilesInZ(std::int64_t k0, std::int64_t k1) const {
  if (n_[2] == 0 || k1 <= k0) return {0, 0};
  const std::int64_t z0 = std::clamp<std::int64_t>(floorDiv(k0, tile_[2]) - t0_[2], 0, n_[2]);
  const std::int64_t z1 =
      std::clamp<std::int64_t>(floorDiv(k1 - 1, tile_[2]) - t0_[2] + 1, 0, n_[2]);
  const std::int64_t layer = n_[0] * n_[1];
  return {z0 * layer, z1 * layer};
}

}  // namespace vs
