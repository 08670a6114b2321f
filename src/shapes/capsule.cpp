#include "volsample/shapes/capsule.h"

#include <fmt/format.h>

#include "volsample/shapes/common.h"
#include "volsample/shapes/inlined.h"
#include "volsample/shapes/intervals.h"

namespace vs {

Capsule::Capsule(const Vec3& a, const Vec3& b, double radius) : a_(a), radius_(radius) {
  detail::requireFinite(a, "a");
  detail::requireFinite(b, "b");
  detail::requirePositive(radius, "radius");
  length_ = glm::length(b - a);
  if (!(length_ > 0.0)) throw Error("segment end points coincide");
  axis_ = (b - a) / length_;
}

RoundSolid Capsule::roundSolid() const {
  return RoundSolid::segment(a(), b(), axis(), length(), radius());
}
int Capsule::inlinedKernel() const { return inlinedIndex<Capsule>(); }

Aabb Capsule::bounds() const {
  Aabb box;
  box.expand(a_);
  box.expand(b());
  return box.dilated(radius_);
}

std::vector<EntityClass> Capsule::entityClasses() const {
  return {{EntityKind::Tube, radius_, 0.0}, {EntityKind::Sphere, radius_, 0.0}};
}

LocalShape Capsule::localShape(const Vec3& p, double r) const {
  double d = sdf(p);
  if (d >= r) return {LocalShape::Kind::Outside};
  if (d <= -r) return {LocalShape::Kind::Inside};
  Vec3 w = p - a_;
  double s = glm::dot(w, axis_);
  if (s - r >= 0.0 && s + r <= length_)
    return {LocalShape::Kind::Tube, glm::length(w - s * axis_), radius_};
  // Beyond an end plane the capsule is exactly the end sphere.
  if (s + r <= 0.0) return {LocalShape::Kind::Sphere, glm::length(w), radius_};
  if (s - r >= length_) return {LocalShape::Kind::Sphere, glm::length(p - b()), radius_};
  return {LocalShape::Kind::Complex};
}

void Capsule::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                           IntervalList& out) const {
  out.clear();
  double t0, t1;
  if (detail::rayCylinder(origin, dir, a_, axis_, 0.0, length_, radius_, t0, t1))
    detail::appendClipped(out, t0, t1, tmax);
  if (detail::raySphere(origin, dir, a_, radius_, t0, t1)) detail::appendClipped(out, t0, t1, tmax);
  if (detail::raySphere(origin, dir, b(), radius_, t0, t1))
    detail::appendClipped(out, t0, t1, tmax);
  normalizeIntervals(out);
}

// ---------------------------------------------------------------------------

Polyline::Polyline(const std::vector<Vec3>& points, double radius) : radius_(radius) {
  if (points.size() < 2)
    throw Error(fmt::format("polyline needs at least 2 points (got {})", points.size()));
  for (size_t i = 0; i < points.size(); ++i)
    detail::requireFinite(points[i], fmt::format("point {}", i));
  detail::requirePositive(radius, "radius");
  segs_.reserve(points.size() - 1);
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    if (points[i] == points[i + 1])
      throw Error(fmt::format("polyline points {} and {} coincide", i, i + 1));
    segs_.emplace_back(points[i], points[i + 1], radius);
  }
  std::vector<Vec3> centers(segs_.size());
  order_.resize(segs_.size());
  for (size_t i = 0; i < segs_.size(); ++i) {
    order_[i] = int(i);
    centers[i] = segs_[i].a() + 0.5 * segs_[i].length() * segs_[i].axis();
  }
  nodes_.reserve(2 * segs_.size());
  build(0, int(segs_.size()), centers);
}

int Polyline::build(int first, int count, std::vector<Vec3>& centers) {
  int index = int(nodes_.size());
  nodes_.push_back({});
  Aabb box;
  for (int i = first; i < first + count; ++i) box.expand(segs_[order_[i]].bounds());
  nodes_[index].box = box;
  constexpr int kLeaf = 4;
  if (count <= kLeaf) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  // Median split along the longest axis of the box.
  Vec3 ext = box.hi - box.lo;
  int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
  int half = count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + first + half,
                   order_.begin() + first + count,
                   [&](int x, int y) { return centers[x][axis] < centers[y][axis]; });
  int left = build(first, half, centers);
  int right = build(first + half, count - half, centers);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

namespace {

double boxDistance(const Aabb& b, const Vec3& p) {
  Vec3 d = glm::max(glm::max(b.lo - p, p - b.hi), Vec3(0.0));
  return glm::length(d);
}

}  // namespace

size_t Polyline::nearestSegment(const Vec3& p) const {
  // Best-first descent. A capsule's sdf is at least its (dilated) box's distance
  // from p, and at least -radius, so such a box cannot hold a closer capsule.
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  double best = std::numeric_limits<double>::infinity();
  size_t bestSeg = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    double bd = boxDistance(node.box, p);
    if ((bd > 0.0 ? bd : -radius_) >= best) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        double d = segs_[order_[i]].sdf(p);
        if (d < best || (d == best && size_t(order_[i]) < bestSeg)) {
          best = d;
          bestSeg = size_t(order_[i]);
        }
      }
      continue;
    }
    const Node& l = nodes_[node.left];
    const Node& r = nodes_[node.right];
    // Push the farther child first so the nearer one is visited first.
    bool leftNear = boxDistance(l.box, p) <= boxDistance(r.box, p);
    stack[top++] = leftNear ? node.right : node.left;
    stack[top++] = leftNear ? node.left : node.right;
  }
  return bestSeg;
}

template <class Visit>
void Polyline::forNear(const Vec3& p, double reach, const Visit& visit) const {
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (boxDistance(node.box, p) >= reach) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) visit(size_t(order_[i]));
      continue;
    }
    stack[top++] = node.left;
    stack[top++] = node.right;
  }
}

Aabb Polyline::bounds() const { return nodes_[0].box; }

std::vector<EntityClass> Polyline::entityClasses() const {
  return {{EntityKind::Tube, radius_, 0.0}, {EntityKind::Sphere, radius_, 0.0}};
}

LocalShape Polyline::localShape(const Vec3& p, double r) const {
  // Capsules with sdf >= r do not meet the ball; their boxes are within r of p otherwise.
  int reaching = 0;
  size_t only = 0;
  bool anyInside = false;
  forNear(p, r, [&](size_t i) {
    if (anyInside) return;
    double d = segs_[i].sdf(p);
    if (d >= r) return;
    if (d <= -r) anyInside = true;
    ++reaching;
    only = i;
  });
  if (anyInside) return {LocalShape::Kind::Inside};
  if (reaching == 0) return {LocalShape::Kind::Outside};
  if (reaching == 1) return segs_[only].localShape(p, r);
  return {LocalShape::Kind::Complex};
}

void Polyline::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                            IntervalList& out) const {
  out.clear();
  // Descend only into boxes the ray segment [0, tmax] passes through.
  Vec3 inv(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z);
  auto hits = [&](const Aabb& b) {
    double t0 = 0.0, t1 = tmax;
    for (int a = 0; a < 3; ++a) {
      if (dir[a] == 0.0) {
        if (origin[a] < b.lo[a] || origin[a] > b.hi[a]) return false;
        continue;
      }
      double ta = (b.lo[a] - origin[a]) * inv[a], tb = (b.hi[a] - origin[a]) * inv[a];
      t0 = std::max(t0, std::min(ta, tb));
      t1 = std::min(t1, std::max(ta, tb));
    }
    return t0 <= t1;
  };
  IntervalList piece;
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (!hits(node.box)) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        segs_[order_[i]].rayIntervals(origin, dir, tmax, piece);
        out.insert(out.end(), piece.begin(), piece.end());
      }
      continue;
    }
    stack[top++] = node.left;
    stack[top++] = node.right;
  }
  normalizeIntervals(out);
}

ShapePtr Capsule::movedNatively(const Mat3& rotation, const Vec3& translation) const {
  const auto p = [&](const Vec3& q) { return rotation * q + translation; };
  return std::make_shared<Capsule>(p(a_), p(b()), radius_);
}

}  // namespace vs
