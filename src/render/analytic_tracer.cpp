#include "volsample/render/analytic_tracer.h"

#include <cmath>
#include <limits>

namespace vs {

AnalyticTracer::AnalyticTracer(std::vector<const Shape*> shapes, double voxelUnit)
    : shapes_(std::move(shapes)), unit_(voxelUnit) {
  std::vector<Aabb> boxes;
  boxes.reserve(shapes_.size());
  for (const Shape* s : shapes_) {
    boxes.push_back(s->bounds());
    bounds_.expand(boxes.back());
  }
  objects_ = ObjectBvh(boxes);
}

namespace {

// The t range of a ray inside a box.
bool clipBox(const Aabb& b, const Ray& ray, double& t0, double& t1) {
  return clipToBox(ray.origin, ray.dir, b, t0, t1) && t0 <= t1;
}

}  // namespace

TraceResult AnalyticTracer::trace(const Ray& ray, double tmin, double tmax, bool fromSurface, bool,
                                  TraceCounters&) const {
  TraceResult r;
  // A secondary ray starts on a surface: entries closer than this are that surface.
  const double eps = fromSurface ? 1e-6 * unit_ : 0.0;
  double c0 = 0.0, c1 = tmax;
  if (bounds_.empty() || !clipBox(bounds_.dilated(unit_), ray, c0, c1)) return r;
  // The objects whose bounds the ray enters before the nearest hit so far
  // (object_bvh.h): each one's first entry beyond tmin, the nearest wins
  // (ties: the lowest index), as a search over all objects would find.
  const double limit = std::min(tmax, c1 + unit_);
  IntervalList iv;
  double t = 0.0;
  const int o = objects_.firstHit(
      ray.origin, ray.dir, tmin, limit,
      [&](int i) {
        shapes_[i]->rayIntervals(ray.origin, ray.dir, limit, iv);
        for (const Interval& in : iv)
          if (in.t0 > tmin + eps) return in.t0;
        return std::numeric_limits<double>::infinity();
      },
      t);
  if (o >= 0) r.hit = true, r.t = t, r.object = o, r.position = ray.at(t);
  return r;
}

Vec3 AnalyticTracer::normal(const Vec3& p, int object) const {
  // Gradient of the exact signed distance by central differences (h << voxel).
  const Shape& s = *shapes_[object];
  const double h = 1e-4 * unit_;
  Vec3 g;
  for (int a = 0; a < 3; ++a) {
    Vec3 e(0.0);
    e[a] = h;
    g[a] = s.signedDistance(p + e) - s.signedDistance(p - e);
  }
  const double len = glm::length(g);
  return len > 0.0 ? g / len : Vec3(0.0);
}

double AnalyticTracer::transmittance(const Ray& ray, double tmax, bool, TraceCounters& c) const {
  ++c.shadowRays;
  TraceCounters unused;
  const TraceResult r = trace(ray, 0.0, tmax, true, false, unused);
  return r.hit && r.t < tmax ? 0.0 : 1.0;
}

}  // namespace vs
