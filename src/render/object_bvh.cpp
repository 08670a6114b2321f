#include "volsample/render/object_bvh.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "volsample/core/error.h"

namespace vs {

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
