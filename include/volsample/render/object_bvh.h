// The renderer's spatial index over a scene's objects, so that a ray point
// only meets the objects that can matter there (scenes of 10^3-10^6 struts,
// atoms or particles).
//
// Contract. ObjectBvh: a bounding volume hierarchy over the objects' distance
// boxes, answering "which object has the smallest signed distance at p"
// (ties: the lowest index), the same answer as a search over all objects, in
// O(log N) for scenes of separate objects. Memory 32 bytes per node (2N - 1
// nodes) plus 4 bytes per object.
//
// Pipeline of ObjectBvh::nearest: descend the node nearer to p first, prune a
// node whose lower bound on every signed distance inside it (the distance
// from p to its box outside it, minus the distance to the box's boundary
// inside it) exceeds the best distance found so far.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "volsample/core/math.h"

namespace vs {

class ObjectBvh {
 public:
  ObjectBvh() = default;
  /// `boxes[o]`: a box such that object o's signed distance at any p is at
  /// least the distance from p to the box (for exact distances: its bounds).
  explicit ObjectBvh(const std::vector<Aabb>& boxes);

  /// The index minimizing distance(o) (ties: the lowest index), found by
  /// visiting only nodes that can hold a smaller one; -1 when empty.
  /// `distance(o)` is object o's signed distance at p.
  template <class F>
  int nearest(const Vec3& p, F&& distance) const;

  /// The first hit along the ray origin + t dir, t in (tmin, tmax): visits the
  /// leaves whose boxes the ray enters before the best hit so far, nearer
  /// first, and calls `hit(o)` for their objects, which returns the object's
  /// first hit t (+inf for none; boxes are the objects' bounds). Returns the
  /// object with the smallest t (ties: the lowest index), -1 for none, and
  /// its t in `tHit`: the answer of a search over all objects.
  template <class F>
  int firstHit(const Vec3& origin, const Vec3& dir, double tmin, double tmax, F&& hit,
               double& tHit) const;

  std::size_t size() const { return order_.size(); }
  std::size_t memoryBytes() const {
    return nodes_.capacity() * sizeof(Node) + order_.capacity() * sizeof(std::uint32_t);
  }

 private:
  struct Node {
    float lo[3], hi[3];   // the box, rounded outwards to float
    std::uint32_t first;  // leaf: first index into order_; inner: right child
    std::uint32_t count;  // leaf: object count (> 0); inner: 0 (left child = this + 1)
  };
  std::uint32_t build(std::uint32_t first, std::uint32_t count, const std::vector<Aabb>& boxes,
                      std::vector<Vec3>& centres);
  static double lowerBound(const Node& n, const Vec3& p);
  // The ray's entry t into the node's box (slabs, inverse direction), or +inf
  // when it misses [tmin, tmax].
  static double entry(const Node& n, const Vec3& o, const Vec3& invDir, double tmin, double tmax);
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> order_;
};

template <class F>
int ObjectBvh::nearest(const Vec3& p, F&& distance) const {
  if (nodes_.empty()) return -1;
  int best = -1;
  double bestD = 0.0;
  // A stack of (node, lower bound); the nearer child is visited first, and a
  // node is dropped when its bound exceeds the best distance.
  std::uint32_t stack[64];
  double bound[64];
  int top = 0;
  stack[top] = 0;
  bound[top++] = lowerBound(nodes_[0], p);
  while (top > 0) {
    --top;
    if (best >= 0 && bound[top] > bestD) continue;
    const Node& n = nodes_[stack[top]];
    if (n.count > 0) {
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i) {
        const int o = static_cast<int>(order_[i]);
        const double d = distance(o);
        if (best < 0 || d < bestD || (d == bestD && o < best)) best = o, bestD = d;
      }
      continue;
    }
    const std::uint32_t a = stack[top] + 1, b = n.first;
    const double la = lowerBound(nodes_[a], p), lb = lowerBound(nodes_[b], p);
    // Pushed far child first, so the near one is popped next.
    if (la <= lb) {
      stack[top] = b, bound[top++] = lb;
      stack[top] = a, bound[top++] = la;
    } else {
      stack[top] = a, bound[top++] = la;
      stack[top] = b, bound[top++] = lb;
    }
  }
  return best;
}

template <class F>
int ObjectBvh::firstHit(const Vec3& origin, const Vec3& dir, double tmin, double tmax, F&& hit,
                        double& tHit) const {
  tHit = std::numeric_limits<double>::infinity();
  if (nodes_.empty()) return -1;
  const Vec3 invDir(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z);
  int best = -1;
  std::uint32_t stack[64];
  double enter[64];
  int top = 0;
  const double e0 = entry(nodes_[0], origin, invDir, tmin, tmax);
  if (!(e0 < std::numeric_limits<double>::infinity())) return -1;
  stack[top] = 0, enter[top++] = e0;
  while (top > 0) {
    --top;
    // A box entered after the best hit holds no nearer one (a tie may be a
    // lower index: entered at the same t, it is still visited).
    if (enter[top] > tHit) continue;
    const Node& n = nodes_[stack[top]];
    if (n.count > 0) {
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i) {
        const int o = static_cast<int>(order_[i]);
        const double t = hit(o);
        if (t < tHit || (t == tHit && best >= 0 && o < best)) best = o, tHit = t;
      }
      continue;
    }
    const std::uint32_t a = stack[top] + 1, b = n.first;
    const double ea = entry(nodes_[a], origin, invDir, tmin, tmax),
                 eb = entry(nodes_[b], origin, invDir, tmin, tmax);
    const auto push = [&](std::uint32_t node, double e) {
      if (e < std::numeric_limits<double>::infinity()) stack[top] = node, enter[top++] = e;
    };
    if (ea <= eb) {
      push(b, eb);
      push(a, ea);
    } else {
      push(a, ea);
      push(b, eb);
    }
  }
  return tHit < std::numeric_limits<double>::infinity() ? best : -1;
}

}  // namespace vs
