// A bounding volume hierarchy over a triangle list, for the three queries a
// mesh shape needs: the closest point (exact unsigned distance, with the
// feature it lies on), the generalized winding number, and the triangles near
// a point or along a ray segment.
//
// Winding numbers follow Jacobson et al. 2013 (w(p) = sum of the triangles'
// signed solid angles / 4 pi; 1 inside a closed outward mesh, 0 outside,
// smooth across holes) evaluated fast as in Barill et al. 2018: a node whose
// triangles are far from p (|p - c| > beta * r, with c the area-weighted
// centroid and r the node's radius about it) contributes its dipole term
// N . (c - p) / (4 pi |c - p|^3), N = sum of area-weighted normals; near nodes
// recurse down to exact solid angles (Van Oosterom & Strackee 1983).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "volsample/core/math.h"

namespace vs {

/// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision
/// Detection, 5.1.5). feature: 0 face interior, 1 + k edge k (corner k to
/// corner k+1), 4 + k corner k.
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                            int& feature);

/// Signed solid angle of triangle (a, b, c) seen from p, positive when p is on
/// the side opposite to the normal (b - a) x (c - a).
double solidAngle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

class TriangleBvh {
 public:
  using Tri = std::array<std::uint32_t, 3>;
  TriangleBvh() = default;
  /// Keeps pointers to the vectors: they must outlive the tree and not change.
  TriangleBvh(const std::vector<Vec3>& vertices, const std::vector<Tri>& triangles);

  struct Hit {
    double dist2 = std::numeric_limits<double>::infinity();
    int triangle = -1;
    int feature = 0;  // as closestPointOnTriangle
    Vec3 point{0.0};
  };
  /// The closest point of the surface (ties: the lowest triangle index).
  Hit closest(const Vec3& p) const;

  /// Fast generalized winding number (beta = 2). `exclude` (a triangle index,
  /// or -1) is left out of the sum; p must then lie on that triangle.
  double winding(const Vec3& p, int exclude = -1) const;
  /// winding(points[i], exclude[i]) for i < n into out[i], the same values;
  /// faster for many points when neighbours in the list are neighbours in
  /// space (leafOrder()): a packet of points walks the tree once.
  void windings(const Vec3* points, const int* exclude, std::size_t n, double* out) const;

  /// Calls f(triangle) for every triangle whose bounding box meets the ball.
  template <class F>
  void forEachNear(const Vec3& c, double r, F&& f) const {
    if (nodes_.empty()) return;
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      if (boxDist2(n.box, c) > r * r) continue;
      if (n.count > 0) {
        for (int i = n.first; i < n.first + n.count; ++i) f(order_[i]);
      } else {
        stack[top++] = n.left;
        stack[top++] = n.left + 1;
      }
    }
  }

  /// Calls f(triangle) for every triangle whose box the segment o + t d,
  /// t in [0, tmax], passes through.
  template <class F>
  void forEachOnSegment(const Vec3& o, const Vec3& d, double tmax, F&& f) const {
    if (nodes_.empty()) return;
    const Vec3 inv(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      double t0 = 0.0, t1 = tmax;
      for (int a = 0; a < 3; ++a) {
        double ta = (double(n.box.lo[a]) - o[a]) * inv[a],
               tb = (double(n.box.hi[a]) - o[a]) * inv[a];
        if (ta > tb) std::swap(ta, tb);
        if (std::isnan(ta) || std::isnan(tb)) continue;  // parallel and on the slab's plane
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (t0 > t1) continue;
      if (n.count > 0) {
        for (int i = n.first; i < n.first + n.count; ++i) f(order_[i]);
      } else {
        stack[top++] = n.left;
        stack[top++] = n.left + 1;
      }
    }
  }

  std::size_t nodeCount() const { return nodes_.size(); }
  /// The triangles in leaf order (the tree's depth-first order): neighbours
  /// in space are mostly neighbours here.
  const std::vector<int>& leafOrder() const { return order_; }

 private:
  // 64 bytes: single-precision bounds rounded outwards (so the pruning stays
  // conservative) and dipole data; exact work uses the double vertices.
  struct Box3f {
    float lo[3], hi[3];
  };
  struct Node {
    Box3f box;
    float centre[3];   // area-weighted centroid (dipole position)
    float moment[3];   // sum of area-weighted normals (dipole moment)
    float radius;      // of the node's vertices about the centre
    int first, count;  // leaf: order_[first, first + count)
    int left;          // inner node: children left, left + 1
  };
  static double boxDist2(const Box3f& b, const Vec3& p) {
    double s = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double d = std::max({double(b.lo[a]) - p[a], p[a] - double(b.hi[a]), 0.0});
      s += d * d;
    }
    return s;
  }
  // What a node sums of each of its triangles.
  struct TriTerms {
    Aabb box;
    Vec3 centroid, moment;  // moment: the area-weighted normal
    double area;
  };
  static constexpr int kLeafSize = 8, kMaxDepth = 48;
  /// Nodes of the subtree over `count` triangles at `depth` (the split is by count alone).
  static int subtreeNodes(int count, int depth);
  void build(int self, int first, int count, int next, const std::vector<TriTerms>& terms,
             int depth);

  const std::vector<Vec3>* v_ = nullptr;
  const std::vector<Tri>* t_ = nullptr;
  std::vector<Node> nodes_;
  std::vector<int> order_;
};

}  // namespace vs
