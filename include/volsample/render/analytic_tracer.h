// The conventional ray tracer the paper compares against: exact ray-primitive
// intersection of the scene's objects (Shape::rayIntervals, CSG included), hit
// or miss, normals from the gradient of the exact signed distance. One sample
// per pixel gives the jagged image; many (integrator.h, spp) the reference.
#pragma once

#include <vector>

#include "volsample/render/object_bvh.h"
#include "volsample/render/tracer.h"
#include "volsample/shapes/shape.h"

namespace vs {

class AnalyticTracer : public Tracer {
 public:
  /// `voxelUnit` sets the numerical scales (surface offsets, derivative step).
  AnalyticTracer(std::vector<const Shape*> shapes, double voxelUnit);

  TraceResult trace(const Ray& ray, double tmin, double tmax, bool fromSurface, bool nearMisses,
                    TraceCounters& counters) const override;
  Vec3 normal(const Vec3& p, int object) const override;
  double transmittance(const Ray& ray, double tmax, bool soft,
                       TraceCounters& counters) const override;
  bool fuzzy() const override { return false; }

 private:
  std::vector<const Shape*> shapes_;
  double unit_;
  Aabb bounds_;
  ObjectBvh objects_;  // the shapes' bounds: a ray meets O(log N) of them
};

}  // namespace vs
