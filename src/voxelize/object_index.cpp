#include "volsample/voxelize/object_index.h"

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

// ---------------------------------------------------------------------------

ObjectBvh::ObjectBvh(const std::vector<Aabb>& boxes) {
  if (boxes.empty()) return;
  if (boxes.size() > std::numeric_limits<std::uint32_t>::max() / 2)
    throw Error("too many objects for the object index");
  order_.resize(boxes.size());
  std::vector<Vec3> centres(boxes.size());
  for (std::size_t o = 0; o < boxes.size(); ++o) {
    order_[o] = static_cast<std::uint32_t>(o);
    // An empty box (an object that is nowhere) sorts anywhere; its lower bound is +inf.
    centres[o] = boxes[o].empty() ? Vec3(0.0) : 0.5 * (boxes[o].lo + boxes[o].hi);
  }
  nodes_.reserve(2 * boxes.size());
  build(0, static_cast<std::uint32_t>(boxes.size()), boxes, centres);
}

std::uint32_t ObjectBvh::build(std::uint32_t first, std::uint32_t count,
                               const std::vector<Aabb>& boxes, std::vector<Vec3>& centres) {
  const std::uint32_t index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back({});
  Aabb box, cbox;
  for (std::uint32_t i = first; i < first + count; ++i) {
    if (!boxes[order_[i]].empty()) box.expand(boxes[order_[i]]);
    cbox.expand(centres[order_[i]]);
  }
  {
    Node& n = nodes_[index];
    for (int a = 0; a < 3; ++a) {
      // Rounded outwards, so the float box still contains the double one.
      const float lo = static_cast<float>(box.lo[a]), hi = static_cast<float>(box.hi[a]);
      n.lo[a] = box.empty() ? std::numeric_limits<float>::infinity()
                            : (double(lo) > box.lo[a] ? std::nextafter(lo, -INFINITY) : lo);
      n.hi[a] = box.empty() ? -std::numeric_limits<float>::infinity()
                            : (double(hi) < box.hi[a] ? std::nextafter(hi, INFINITY) : hi);
    }
  }
  constexpr std::uint32_t kLeaf = 4;
  if (count <= kLeaf) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  // Median split along the longest axis of the centres (balanced: depth log2 N).
  const Vec3 ext = cbox.hi - cbox.lo;
  const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
  const std::uint32_t half = count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + first + half,
                   order_.begin() + first + count, [&](std::uint32_t a, std::uint32_t b) {
                     const double ca = centres[a][axis], cb = centres[b][axis];
                     return ca < cb || (ca == cb && a < b);
                   });
  build(first, half, boxes, centres);
  const std::uint32_t right = build(first + half, count - half, boxes, centres);
  nodes_[index].first = right;
  nodes_[index].count = 0;
  return index;
}

double ObjectBvh::lowerBound(const Node& n, const Vec3& p) {
  if (!(n.lo[0] <= n.hi[0])) return std::numeric_limits<double>::infinity();
  // Outside: the distance to the box bounds every distance to what it holds.
  // Inside: a solid within the box is at most as deep as the box's boundary.
  double out = 0.0, in = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double lo = n.lo[a], hi = n.hi[a];
    const double e = std::max(lo - p[a], p[a] - hi);
    if (e > 0.0) out += e * e;
    in = std::min(in, -e);
  }
  const double lb = out > 0.0 ? std::sqrt(out) : -in;
  // A margin for the rounding of this bound and of the shapes' own distances.
  return lb - 1e-9 * (1.0 + std::abs(lb));
}

double ObjectBvh::entry(const Node& n, const Vec3& o, const Vec3& invDir, double tmin,
                        double tmax) {
  if (!(n.lo[0] <= n.hi[0])) return std::numeric_limits<double>::infinity();
  double t0 = tmin, t1 = tmax;
  for (int a = 0; a < 3; ++a) {
    // (lo - o) * inv: an axis the ray does not move along gives +-inf, or NaN
    // on a slab face (0 * inf), which the comparisons below ignore.
    double ta = (double(n.lo[a]) - o[a]) * invDir[a], tb = (double(n.hi[a]) - o[a]) * invDir[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = ta > t0 ? ta : t0;
    t1 = tb < t1 ? tb : t1;
  }
  // A margin for the rounding of the slabs (boxes are already rounded outwards).
  const double margin = 1e-9 * (1.0 + std::abs(t0) + std::abs(t1));
  return t0 <= t1 + margin ? t0 - margin : std::numeric_limits<double>::infinity();
}

}  // namespace vs
