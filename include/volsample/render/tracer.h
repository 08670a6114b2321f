// What a ray finds: the interface the integrator (integrator.h) asks, answered
// by the discrete tracer over the volume (discrete_tracer.h, Fig. 4) or the
// analytic one over the scene's shapes (analytic_tracer.h).
#pragma once

#include <cstdint>
#include <limits>

#include "volsample/render/camera.h"

namespace vs {

struct TraceResult {
  bool hit = false;
  double t = std::numeric_limits<double>::infinity();  // world units along the ray
  Vec3 position{0.0};
  int object = -1;  // top-level object index
  /// The strongest near miss before the hit (discrete tracer with near misses
  /// requested): a local maximum of the density along the ray that stays below
  /// the threshold. ratio = density / threshold in (0, 1); 0 = none.
  double nearRatio = 0.0;
  double nearDensity = 0.0;
  double nearT = 0.0;
  int nearObject = -1;
};

/// Counters a thread accumulates (summed at the end; integers, so any order).
struct TraceCounters {
  std::uint64_t samples = 0, shadowRays = 0, reflectionRays = 0;
};

class Tracer {
 public:
  virtual ~Tracer() = default;
  /// First surface along `ray` in (tmin, tmax). `fromSurface`: the ray starts
  /// on a surface (reflection), which must not count as a hit. `nearMisses`:
  /// also report the strongest near miss before the hit.
  virtual TraceResult trace(const Ray& ray, double tmin, double tmax, bool fromSurface,
                            bool nearMisses, TraceCounters& counters) const = 0;
  /// Unit outward normal of `object` at p (a hit or near-miss position).
  virtual Vec3 normal(const Vec3& p, int object) const = 0;
  /// Fraction of light passing from a surface point along `ray` up to tmax
  /// (hard: 0 or 1; soft: partial blockage through fuzzy silhouettes).
  virtual double transmittance(const Ray& ray, double tmax, bool soft,
                               TraceCounters& counters) const = 0;
  /// True when near misses and profile coverage make sense (the discrete tracer).
  virtual bool fuzzy() const = 0;
};

}  // namespace vs
