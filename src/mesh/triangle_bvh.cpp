#include "volsample/mesh/triangle_bvh.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_invoke.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>

namespace vs {

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                            int& feature) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return feature = 4, a;
  const Vec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return feature = 5, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    feature = 1;
    return a + (d1 / (d1 - d3)) * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return feature = 6, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    feature = 3;  // edge c -> a
    return a + (d2 / (d2 - d6)) * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    feature = 2;
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  feature = 0;
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double solidAngle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 A = a - p, B = b - p, C = c - p;
  const double la = glm::length(A), lb = glm::length(B), lc = glm::length(C);
  const double det = glm::dot(A, glm::cross(B, C));
  const double div = la * lb * lc + glm::dot(A, B) * lc + glm::dot(B, C) * la + glm::dot(C, A) * lb;
  return 2.0 * std::atan2(det, div);
}

TriangleBvh::TriangleBvh(const std::vector<Vec3>& vertices, const std::vector<Tri>& triangles)
    : v_(&vertices), t_(&triangles) {
  const int n = static_cast<int>(triangles.size());
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);
  if (n == 0) return;
  // Each triangle's terms once; the nodes sum them in the order the build
  // leaves order_ in, as they always did.
  std::vector<TriTerms> terms(n);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 2048), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i) {
      const Tri& t = triangles[i];
      const Vec3 &a = vertices[t[0]], &b = vertices[t[1]], &c = vertices[t[2]];
      TriTerms& q = terms[i];
      q.box.expand(a), q.box.expand(b), q.box.expand(c);
      q.centroid = (a + b + c) / 3.0;
      const Vec3 n2 = glm::cross(b - a, c - a);  // twice the area-weighted normal
      q.area = 0.5 * glm::length(n2);
      q.moment = 0.5 * n2;
    }
  });
  // Every node's place is known before it is built (subtreeNodes), so the
  // subtrees are built in parallel into the same layout as one depth-first
  // pass would give.
  nodes_.resize(std::size_t(subtreeNodes(n, 0)));
  build(0, 0, n, 1, terms, 0);
}

int TriangleBvh::subtreeNodes(int count, int depth) {
  if (count <= kLeafSize || depth >= kMaxDepth) return 1;
  return 1 + subtreeNodes(count / 2, depth + 1) + subtreeNodes(count - count / 2, depth + 1);
}

void TriangleBvh::build(int self, int first, int count, int next,
                        const std::vector<TriTerms>& terms, int depth) {
  Aabb box, cb;
  Vec3 moment(0.0), centre(0.0);
  double area = 0.0;
  for (int i = first; i < first + count; ++i) {
    const TriTerms& q = terms[order_[i]];
    box.expand(q.box);
    cb.expand(q.centroid);
    moment += q.moment;
    centre += q.area * q.centroid;
    area += q.area;
  }
  centre = area > 0.0 ? centre / area : 0.5 * (box.lo + box.hi);
  // The largest distance of a vertex from the centre (sqrt is monotonic and
  // correctly rounded: the root of the largest square is the largest root).
  double radius2 = 0.0;
  for (int i = first; i < first + count; ++i)
    for (std::uint32_t k : (*t_)[order_[i]]) {
      const Vec3 d = (*v_)[k] - centre;
      radius2 = std::max(radius2, glm::dot(d, d));
    }
  const double radius = std::sqrt(radius2);
  Node node{};
  for (int a = 0; a < 3; ++a) {
    // Rounded outwards, so that the float box contains the double one.
    float lo = float(box.lo[a]), hi = float(box.hi[a]);
    if (double(lo) > box.lo[a]) lo = std::nextafter(lo, -INFINITY);
    if (double(hi) < box.hi[a]) hi = std::nextafter(hi, INFINITY);
    node.box.lo[a] = lo, node.box.hi[a] = hi;
    node.centre[a] = float(centre[a]);
    node.moment[a] = float(moment[a]);
  }
  // The radius about the float centre, rounded up.
  const Vec3 fc(node.centre[0], node.centre[1], node.centre[2]);
  node.radius = std::nextafter(float(radius + glm::length(fc - centre)), INFINITY);
  node.first = first;
  // Leaves of up to 8 triangles; the depth cap keeps the query stacks (64) safe.
  if (count <= kLeafSize || depth >= kMaxDepth) {
    node.count = count;
    nodes_[self] = node;
    return;
  }
  const Vec3 ext = cb.hi - cb.lo;
  const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
  const int mid = first + count / 2;
  // Median split by centroid (ties by index, so the tree is deterministic).
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](int x, int y) {
                     const double cx = terms[x].centroid[axis], cy = terms[y].centroid[axis];
                     return cx < cy || (cx == cy && x < y);
                   });
  node.left = next;
  nodes_[self] = node;
  // The children at next, next + 1; the left one's subtree below them, then the right one's.
  const int leftNext = next + 2;
  const int rightNext = leftNext + subtreeNodes(mid - first, depth + 1) - 1;
  auto left = [&] { build(next, first, mid - first, leftNext, terms, depth + 1); };
  auto right = [&] { build(next + 1, mid, first + count - mid, rightNext, terms, depth + 1); };
  if (count >= 8192) {
    tbb::parallel_invoke(left, right);
  } else {
    left();
    right();
  }
}

TriangleBvh::Hit TriangleBvh::closest(const Vec3& p) const {
  Hit best;
  if (nodes_.empty()) return best;
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (boxDist2(n.box, p) > best.dist2) continue;
    if (n.count > 0) {
      for (int i = n.first; i < n.first + n.count; ++i) {
        const int ti = order_[i];
        const Tri& t = (*t_)[ti];
        int f;
        const Vec3 q = closestPointOnTriangle(p, (*v_)[t[0]], (*v_)[t[1]], (*v_)[t[2]], f);
        const double d2 = glm::dot(p - q, p - q);
        if (d2 < best.dist2 || (d2 == best.dist2 && ti < best.triangle)) best = {d2, ti, f, q};
      }
      continue;
    }
    // Nearer child last, so it is popped first.
    const double dl = boxDist2(nodes_[n.left].box, p), dr = boxDist2(nodes_[n.left + 1].box, p);
    if (dl < dr) {
      stack[top++] = n.left + 1;
      stack[top++] = n.left;
    } else {
      stack[top++] = n.left;
      stack[top++] = n.left + 1;
    }
  }
  return best;
}

void TriangleBvh::windings(const Vec3* points, const int* exclude, std::size_t n,
                           double* out) const {
  // Up to 16 points walk the tree together: a node is visited while it is
  // near one of them, and each point adds what its own walk would add at that
  // node, in the same depth-first order, so every sum is winding()'s bit for
  // bit; the tree's nodes are read once per packet instead of once per point.
  constexpr int kPacket = 16;
  constexpr double kBeta = 2.0;
  for (std::size_t start = 0; start < n; start += kPacket) {
    const int m = int(std::min<std::size_t>(kPacket, n - start));
    const Vec3* const p = points + start;
    const int* const ex = exclude + start;
    double omega[kPacket] = {};
    if (!nodes_.empty()) {
      struct Entry {
        int node;
        std::uint32_t lanes;
      };
      Entry stack[64];
      int top = 0;
      stack[top++] = {0, (1u << m) - 1};
      while (top > 0) {
        const Entry at = stack[--top];
        const Node& nd = nodes_[at.node];
        const Vec3 c(nd.centre[0], nd.centre[1], nd.centre[2]);
        const Vec3 moment(nd.moment[0], nd.moment[1], nd.moment[2]);
        const double far2 = kBeta * kBeta * double(nd.radius) * double(nd.radius);
        std::uint32_t near = 0;
        for (std::uint32_t bits = at.lanes; bits != 0; bits &= bits - 1) {
          const int l = std::countr_zero(bits);
          const Vec3 d = c - p[l];
          const double r2 = glm::dot(d, d);
          if (r2 > far2)
            omega[l] += glm::dot(moment, d) / (r2 * std::sqrt(r2));
          else
            near |= 1u << l;
        }
        if (near == 0) continue;
        if (nd.count > 0) {
          for (std::uint32_t bits = near; bits != 0; bits &= bits - 1) {
            const int l = std::countr_zero(bits);
            for (int i = nd.first; i < nd.first + nd.count; ++i) {
              if (order_[i] == ex[l]) continue;
              const Tri& t = (*t_)[order_[i]];
              omega[l] += solidAngle(p[l], (*v_)[t[0]], (*v_)[t[1]], (*v_)[t[2]]);
            }
          }
        } else {
          stack[top++] = {nd.left, near};
          stack[top++] = {nd.left + 1, near};
        }
      }
    }
    for (int l = 0; l < m; ++l) out[start + l] = omega[l] / (4.0 * kPi);
  }
}

// windings() for one point, kept apart: a packet's sums live in memory, one
// point's in a register (a packet of one made an open bunny's command 5 %
// slower). The two walks must stay the same operations in the same order
// (tests/mesh_band_test.cpp compares them).
double TriangleBvh::winding(const Vec3& p, int exclude) const {
  if (nodes_.empty()) return 0.0;
  constexpr double kBeta = 2.0;
  double omega = 0.0;
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    const Vec3 d = Vec3(n.centre[0], n.centre[1], n.centre[2]) - p;
    const double r2 = glm::dot(d, d);
    // A node holding `exclude` is never far: p lies on that triangle, so within
    // the node's radius of its centre.
    if (r2 > kBeta * kBeta * double(n.radius) * double(n.radius)) {
      // Dipole: the solid angle of the moment N seen at d.
      omega += glm::dot(Vec3(n.moment[0], n.moment[1], n.moment[2]), d) / (r2 * std::sqrt(r2));
    } else if (n.count > 0) {
      for (int i = n.first; i < n.first + n.count; ++i) {
        if (order_[i] == exclude) continue;
        const Tri& t = (*t_)[order_[i]];
        omega += solidAngle(p, (*v_)[t[0]], (*v_)[t[1]], (*v_)[t[2]]);
      }
    } else {
      stack[top++] = n.left;
      stack[top++] = n.left + 1;
    }
  }
  return omega / (4.0 * kPi);
}

}  // namespace vs
