#include "volsample/shapes/csg.h"

#include <fmt/format.h>

#include <limits>

#include "volsample/core/error.h"
#include "volsample/shapes/intervals.h"

namespace vs {

CsgShape::CsgShape(CsgOp op, std::vector<ShapePtr> children)
    : op_(op), children_(std::move(children)) {
  if (children_.empty()) throw Error("csg needs at least one child");
  int offset = 0;
  for (size_t i = 0; i < children_.size(); ++i) {
    if (!children_[i]) throw Error(fmt::format("csg child {} is missing", i));
    classOffset_.push_back(offset);
    for (const EntityClass& c : children_[i]->entityClasses()) {
      classes_.push_back(c);
      // Subtracted children flip their signed kinds; edge / vertex distances are unsigned.
      bool isSigned = c.kind == EntityKind::SolidFace || c.kind == EntityKind::Sphere ||
                      c.kind == EntityKind::Tube || c.kind == EntityKind::PlateFace;
      flip_.push_back(op_ == CsgOp::Difference && i > 0 && isSigned);
    }
    offset = int(classes_.size());
  }
}

int CsgShape::decisive(const Vec3& p, double& d) const {
  const size_t n = children_.size();
  int best = 0;
  d = children_[0]->signedDistance(p);
  if (op_ == CsgOp::Difference) {
    // max(a, -b) with b the union (min) of the subtracted children.
    double b = std::numeric_limits<double>::infinity();
    int bi = -1;
    for (size_t i = 1; i < n; ++i) {
      double di = children_[i]->signedDistance(p);
      if (di < b) {
        b = di;
        bi = int(i);
      }
    }
    if (bi >= 0 && -b > d) {
      d = -b;
      best = bi;
    }
    return best;
  }
  for (size_t i = 1; i < n; ++i) {
    double di = children_[i]->signedDistance(p);
    if (op_ == CsgOp::Union ? di < d : di > d) {
      d = di;
      best = int(i);
    }
  }
  return best;
}

double CsgShape::sdf(const Vec3& p) const {
  double d;
  decisive(p, d);
  return d;
}

EntityHit CsgShape::entity(const Vec3& p) const {
  double d;
  int i = decisive(p, d);
  EntityHit hit = children_[size_t(i)]->nearestEntity(p);
  hit.classIndex += classOffset_[size_t(i)];
  if (flip_[size_t(hit.classIndex)]) hit.distance = -hit.distance;
  return hit;
}

Aabb CsgShape::bounds() const {
  Aabb b = children_[0]->bounds();
  if (op_ == CsgOp::Difference) return b;
  for (size_t i = 1; i < children_.size(); ++i) {
    Aabb c = children_[i]->bounds();
    if (op_ == CsgOp::Union) {
      b.expand(c);
    } else {
      b.lo = glm::max(b.lo, c.lo);
      b.hi = glm::min(b.hi, c.hi);
    }
  }
  return b;
}

namespace {

using Kind = LocalShape::Kind;

// Union of answers: any Inside wins; Outsides drop out; a single rest is exact.
LocalShape combineUnion(const std::vector<LocalShape>& parts) {
  const LocalShape* only = nullptr;
  int rest = 0;
  for (const LocalShape& s : parts) {
    if (s.kind == Kind::Inside) return s;
    if (s.kind == Kind::Outside) continue;
    ++rest;
    only = &s;
  }
  if (rest == 0) return {Kind::Outside};
  if (rest == 1) return *only;
  return {Kind::Complex};
}

}  // namespace

LocalShape CsgShape::localShape(const Vec3& p, double r) const {
  std::vector<LocalShape> parts;
  parts.reserve(children_.size());
  if (op_ == CsgOp::Union) {
    for (const ShapePtr& c : children_) {
      parts.push_back(c->localShape(p, r));
      if (parts.back().kind == Kind::Inside) return parts.back();
    }
    return combineUnion(parts);
  }
  if (op_ == CsgOp::Intersection) {
    const LocalShape* only = nullptr;
    int rest = 0;
    for (const ShapePtr& c : children_) {
      parts.push_back(c->localShape(p, r));
      if (parts.back().kind == Kind::Outside) return parts.back();
    }
    for (const LocalShape& s : parts) {
      if (s.kind == Kind::Inside) continue;
      ++rest;
      only = &s;
    }
    if (rest == 0) return {Kind::Inside};
    if (rest == 1) return *only;
    return {Kind::Complex};
  }
  LocalShape a = children_[0]->localShape(p, r);
  if (a.kind == Kind::Outside) return a;
  for (size_t i = 1; i < children_.size(); ++i) {
    parts.push_back(children_[i]->localShape(p, r));
    if (parts.back().kind == Kind::Inside) return {Kind::Outside};
  }
  LocalShape b = combineUnion(parts);
  if (b.kind == Kind::Outside) return a;
  // Inside A the result is the complement of B; of B's exact shapes only a
  // half-space has a complement of the same kind.
  if (a.kind == Kind::Inside && b.kind == Kind::Plane) return {Kind::Plane, -b.a, 0.0};
  return {Kind::Complex};
}

void CsgShape::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                            IntervalList& out) const {
  IntervalList acc, piece, tmp;
  children_[0]->rayIntervals(origin, dir, tmax, acc);
  if (op_ == CsgOp::Difference) {
    // Subtract the union of the rest.
    IntervalList sub;
    for (size_t i = 1; i < children_.size() && !acc.empty(); ++i) {
      children_[i]->rayIntervals(origin, dir, tmax, piece);
      intervalUnion(sub, piece, tmp);
      sub.swap(tmp);
    }
    intervalDifference(acc, sub, out);
    return;
  }
  for (size_t i = 1; i < children_.size(); ++i) {
    if (op_ == CsgOp::Intersection && acc.empty()) break;
    children_[i]->rayIntervals(origin, dir, tmax, piece);
    if (op_ == CsgOp::Union) {
      intervalUnion(acc, piece, tmp);
    } else {
      intervalIntersection(acc, piece, tmp);
    }
    acc.swap(tmp);
  }
  out.swap(acc);
}

ShapePtr CsgShape::movedNatively(const Mat3& rotation, const Vec3& translation) const {
  std::vector<ShapePtr> moved;
  for (const ShapePtr& c : children_) moved.push_back(movedShape(c, rotation, translation));
  return std::make_shared<CsgShape>(op_, std::move(moved));
}

}  // namespace vs
