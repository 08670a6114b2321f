#include "volsample/shapes/polygon.h"

#include <fmt/format.h>

#include <algorithm>

namespace vs {

namespace {

double cross2(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }

double pointSegmentDistance(const Vec2& q, const Vec2& a, const Vec2& b) {
  Vec2 e = b - a, w = q - a;
  double l2 = glm::dot(e, e);
  double t = l2 > 0.0 ? std::clamp(glm::dot(w, e) / l2, 0.0, 1.0) : 0.0;
  return glm::length(w - t * e);
}

double segmentDistance(const Vec2& p0, const Vec2& p1, const Vec2& q0, const Vec2& q1) {
  double o1 = cross2(p1 - p0, q0 - p0), o2 = cross2(p1 - p0, q1 - p0);
  double o3 = cross2(q1 - q0, p0 - q0), o4 = cross2(q1 - q0, p1 - q0);
  if (((o1 < 0.0 && o2 > 0.0) || (o1 > 0.0 && o2 < 0.0)) &&
      ((o3 < 0.0 && o4 > 0.0) || (o3 > 0.0 && o4 < 0.0)))
    return 0.0;  // proper crossing
  return std::min(std::min(pointSegmentDistance(q0, p0, p1), pointSegmentDistance(q1, p0, p1)),
                  std::min(pointSegmentDistance(p0, q0, q1), pointSegmentDistance(p1, q0, q1)));
}

}  // namespace

Polygon::Polygon(const std::vector<Vec3>& vertices, double thickness) : thickness_(thickness) {
  const size_t n = vertices.size();
  if (n < 3) throw Error(fmt::format("polygon needs at least 3 vertices (got {})", n));
  for (size_t i = 0; i < n; ++i) detail::requireFinite(vertices[i], fmt::format("vertex {}", i));
  detail::requireNonNegative(thickness, "thickness");

  Aabb box;
  for (const Vec3& v : vertices) box.expand(v);
  const double size = glm::length(box.hi - box.lo);
  const double tol = 1e-12 * size;
  for (size_t i = 0; i < n; ++i) {
    size_t j = (i + 1) % n;
    if (glm::length(vertices[j] - vertices[i]) <= tol) {
      if (j == 0)
        throw Error(fmt::format(
            "polygon vertices {} and 0 coincide (do not repeat the first vertex at the end)", i));
      throw Error(fmt::format("polygon vertices {} and {} coincide", i, j));
    }
  }
  std::vector<Vec3> distinct;
  for (const Vec3& v : vertices) {
    if (std::none_of(distinct.begin(), distinct.end(),
                     [&](const Vec3& u) { return glm::length(u - v) <= tol; }))
      distinct.push_back(v);
    if (distinct.size() >= 3) break;
  }
  if (distinct.size() < 3) throw Error("polygon has fewer than 3 distinct vertices");

  // Plane through v0 and the first two vertices that span it well, so the
  // message names the first vertex off the plane the user started.
  const Vec3& v0 = vertices[0];
  size_t i1 = 1;
  while (glm::length(vertices[i1] - v0) <= 1e-3 * size) ++i1;  // exists: size > 0
  Vec3 span = vertices[i1] - v0;
  Vec3 best(0.0);
  for (size_t i = 1; i < n; ++i) {
    Vec3 c = glm::cross(span, vertices[i] - v0);
    if (glm::length(c) > glm::length(best)) best = c;
    if (glm::length(c) > 1e-3 * size * glm::length(span)) break;
  }
  if (glm::length(best) <= 1e-9 * size * glm::length(span))
    throw Error("polygon vertices are collinear");
  normal_ = glm::normalize(best);
  for (size_t i = 0; i < n; ++i) {
    double off = std::abs(glm::dot(vertices[i] - v0, normal_));
    if (off > 1e-6 * size)
      throw Error(fmt::format(
          "polygon vertices are not coplanar (vertex {} is {:.3g} off the plane)", i, off));
  }

  // Mid-plane through the vertices' mean; tiny deviations are projected away.
  origin_ = Vec3(0.0);
  for (const Vec3& v : vertices) origin_ += v;
  origin_ /= double(n);
  detail::orthonormalFrame(normal_, uAxis_, vAxis_);
  verts_.resize(n + 1);
  for (size_t i = 0; i < n; ++i) {
    double z;
    verts_[i] = project(vertices[i], z);
  }
  double area2 = 0.0;
  for (size_t i = 0; i < n; ++i) area2 += cross2(verts_[i], verts_[(i + 1) % n]);
  if (area2 < 0.0) {
    // Counter-clockwise about the normal: flip the frame, keep the vertex order.
    normal_ = -normal_;
    vAxis_ = -vAxis_;
    for (size_t i = 0; i < n; ++i) verts_[i].y = -verts_[i].y;
    area2 = -area2;
  }
  verts_[n] = verts_[0];

  for (size_t i = 0; i < n; ++i) {
    Vec2 e0 = verts_[i + 1] - verts_[i];
    Vec2 e1 = verts_[(i + 2) % n] - verts_[i + 1];
    if (std::abs(cross2(e0, e1)) <= 1e-12 * glm::length(e0) * glm::length(e1) &&
        glm::dot(e0, e1) < 0.0)
      throw Error(fmt::format("polygon folds back on itself at vertex {}", (i + 1) % n));
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through vertex 0
      if (segmentDistance(verts_[i], verts_[i + 1], verts_[j], verts_[j + 1]) <= 1e-9 * size)
        throw Error(fmt::format("polygon is self-intersecting (edges {}-{} and {}-{} touch)", i,
                                (i + 1) % n, j, (j + 1) % n));
    }
  }
  if (0.5 * area2 <= 1e-12 * size * size) throw Error("polygon has zero area");

  edges_.resize(n);
  invLen2_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    edges_[i] = verts_[i + 1] - verts_[i];
    invLen2_[i] = 1.0 / glm::dot(edges_[i], edges_[i]);
  }

  // Interior angle = pi - turning angle (counter-clockwise outline).
  classes_ = {{EntityKind::PlateFace, thickness_, 0.0}, {EntityKind::PlateEdge, thickness_, 0.0}};
  angles_.resize(n);
  vertexClass_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec2& ein = edges_[(i + n - 1) % n];
    const Vec2& eout = edges_[i];
    angles_[i] = kPi - std::atan2(cross2(ein, eout), glm::dot(ein, eout));
    int cls = -1;
    for (size_t c = 2; c < classes_.size(); ++c)
      if (std::abs(classes_[c].param2 - angles_[i]) <= 1e-6) cls = int(c);
    if (cls < 0) {
      cls = int(classes_.size());
      classes_.push_back({EntityKind::PlateVertex, thickness_, angles_[i]});
    }
    vertexClass_[i] = cls;
  }
  corners_.resize(n);
  for (size_t i = 0; i < n; ++i)
    corners_[i] = origin_ + verts_[i].x * uAxis_ + verts_[i].y * vAxis_;
}

bool Polygon::inside2d(const Vec2& q) const {
  bool in = false;
  for (size_t i = 0; i + 1 < verts_.size(); ++i) {
    const Vec2& a = verts_[i];
    const Vec2& b = verts_[i + 1];
    if ((a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) * edges_[i].x / edges_[i].y) in = !in;
  }
  return in;
}

Aabb Polygon::bounds() const {
  Aabb b;
  Vec3 h = 0.5 * thickness_ * normal_;
  for (const Vec3& c : corners_) {
    b.expand(c + h);
    b.expand(c - h);
  }
  return b;
}

LocalShape Polygon::localShape(const Vec3& p, double r) const {
  double z;
  Near n = nearest(project(p, z));
  double d2 = n.signedDist();
  double dz = std::abs(z) - 0.5 * thickness_;
  double d = detail::cappedSdf(d2, dz);
  if (d >= r) return {LocalShape::Kind::Outside};
  if (d <= -r) return {LocalShape::Kind::Inside};
  if (d2 <= -r) return {LocalShape::Kind::Slab, dz, thickness_};
  return {LocalShape::Kind::Complex};
}

void Polygon::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                           IntervalList& out) const {
  out.clear();
  if (thickness_ <= 0.0) return;
  double ts0, ts1;
  if (!detail::raySlab(origin, dir, origin_, normal_, -0.5 * thickness_, 0.5 * thickness_, ts0,
                       ts1))
    return;
  ts0 = std::max(ts0, 0.0);
  ts1 = std::min(ts1, tmax);
  if (!(ts1 > ts0)) return;
  double z;
  Vec2 p0 = project(origin, z);
  Vec2 d(glm::dot(dir, uAxis_), glm::dot(dir, vAxis_));
  if (glm::dot(d, d) < 1e-24) {
    // Along the normal: the projection does not move.
    if (inside2d(p0 + 0.5 * (ts0 + ts1) * d)) out.push_back({ts0, ts1});
    return;
  }
  // Parameters where the projected line crosses an edge, then classify the gaps
  // by their midpoints (robust where the line passes through a vertex). (On
  // the stack for outlines of up to 62 edges: the exact model casts rays by
  // the thousand per voxel, and a heap list per ray was most of their cost.)
  constexpr std::size_t kOnStack = 64;
  double onStack[kOnStack];
  double* ts = onStack;
  if (angles_.size() + 2 > kOnStack) {
    thread_local std::vector<double> onHeap;
    onHeap.resize(angles_.size() + 2);
    ts = onHeap.data();
  }
  std::size_t n = 0;
  ts[n++] = ts0;
  for (size_t i = 0; i < angles_.size(); ++i) {
    double den = cross2(d, edges_[i]);
    if (den == 0.0) continue;
    Vec2 w = verts_[i] - p0;
    double s = cross2(w, d) / den;
    if (s < -1e-12 || s > 1.0 + 1e-12) continue;
    double t = cross2(w, edges_[i]) / den;
    if (t > ts0 && t < ts1) ts[n++] = t;
  }
  ts[n++] = ts1;
  // Insertion sort: a ray crosses a few edges (the same order as std::sort).
  for (std::size_t i = 2; i + 1 < n; ++i)
    for (std::size_t j = i; j > 1 && ts[j] < ts[j - 1]; --j) std::swap(ts[j], ts[j - 1]);
  for (size_t i = 0; i + 1 < n; ++i) {
    double a = ts[i], b = ts[i + 1];
    // An unbounded last gap (ray in the plane, tmax = inf) lies outside the bounded outline.
    if (!(b > a) || !std::isfinite(b) || !inside2d(p0 + 0.5 * (a + b) * d)) continue;
    if (!out.empty() && out.back().t1 >= a) {
      out.back().t1 = b;
    } else {
      out.push_back({a, b});
    }
  }
}

std::vector<std::array<std::size_t, 3>> Polygon::triangulate2d() const {
  // Ear clipping: O(n^2) per ear scan, fine for outlines typed into scenes.
  const std::size_t n = angles_.size();
  std::vector<std::size_t> ring(n);
  for (std::size_t i = 0; i < n; ++i) ring[i] = i;
  std::vector<std::array<std::size_t, 3>> tris;
  auto inTriangle = [](const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
    return cross2(b - a, p - a) >= 0.0 && cross2(c - b, p - b) >= 0.0 &&
           cross2(a - c, p - c) >= 0.0;
  };
  while (ring.size() > 3) {
    const std::size_t m = ring.size();
    std::size_t ear = m;
    for (std::size_t e = 0; e < m && ear == m; ++e) {
      const Vec2& a = verts_[ring[(e + m - 1) % m]];
      const Vec2& b = verts_[ring[e]];
      const Vec2& c = verts_[ring[(e + 1) % m]];
      if (cross2(b - a, c - b) <= 0.0) continue;  // reflex or straight
      bool empty = true;
      for (std::size_t o = 0; o < m && empty; ++o) {
        if (o == e || o == (e + 1) % m || o == (e + m - 1) % m) continue;
        empty = !inTriangle(verts_[ring[o]], a, b, c);
      }
      if (empty) ear = e;
    }
    // Only straight runs left (rounding): any vertex gives a flat triangle.
    if (ear == m) ear = 0;
    tris.push_back({ring[(ear + m - 1) % m], ring[ear], ring[(ear + 1) % m]});
    ring.erase(ring.begin() + std::ptrdiff_t(ear));
  }
  tris.push_back({ring[0], ring[1], ring[2]});
  return tris;
}

bool Polygon::boundaryTriangles(TriangleList& out) const {
  if (thickness_ == 0.0) return true;
  const std::size_t n = angles_.size(), from = out.size();
  auto at = [&](std::size_t i, double z) {
    return origin_ + verts_[i].x * uAxis_ + verts_[i].y * vAxis_ + z * normal_;
  };
  const double h = 0.5 * thickness_;
  for (const auto& t : triangulate2d()) {
    out.push_back({at(t[0], h), at(t[1], h), at(t[2], h)});     // top, along the normal
    out.push_back({at(t[0], -h), at(t[2], -h), at(t[1], -h)});  // bottom, against it
  }
  for (std::size_t i = 0; i < n; ++i) {  // sides: outward is right of a ccw edge
    const std::size_t j = (i + 1) % n;
    out.push_back({at(i, -h), at(j, -h), at(j, h)});
    out.push_back({at(i, -h), at(j, h), at(i, h)});
  }
  detail::orientOutward(out, from);  // whatever the handedness of (u, v, normal)
  return true;
}

}  // namespace vs
