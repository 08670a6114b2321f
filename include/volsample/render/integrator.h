// Whitted-style shading of what the tracer finds (the "surface" render mode):
// Phong with shadows (hard or soft), reflections up to max_depth, and the
// antialiasing of silhouettes from one ray (Sec. 3's closeness ratio, or the
// profile coverage of coverage.h); or "flat": each object's colour times its
// coverage. Colours are linear RGB.
//
// A pixel whose ray nearly misses an object A (alpha a) before reaching B:
//   colour = a * shade(A at the closest approach) + (1 - a) * colour(rest of the ray)
// and with coverage a hit covering a fraction c of its pixel:
//   colour = c * shade(hit) + (1 - c) * colour(the ray continued behind the object).
// Phong: ambient * colour * ambient_light + sum over lights of transmittance *
// light * (diffuse * colour * n.l + specular * (r.v)^shininess); then
// (1 - reflectivity) * that + reflectivity * colour(reflected ray).
#pragma once

#include "volsample/render/coverage.h"
#include "volsample/render/discrete_tracer.h"
#include "volsample/render/render.h"
#include "volsample/render/tracer.h"

namespace vs {

class Integrator {
 public:
  /// `discrete` and `inverse` are given for the discrete tracer (fuzzy effects).
  Integrator(const RenderInputs& inputs, const Tracer& tracer, const DiscreteTracer* discrete,
             const ProfileInverse* inverse);

  using Pixel = PixelSample;
  /// Pixel (x, y) of the settings' image: one ray through its centre, or
  /// `spp` Hammersley-distributed rays (analytic reference).
  Pixel pixel(int x, int y, TraceCounters& counters) const;

  /// The ray pixel width at distance t: w0 + dw * t (world units).
  struct Footprint {
    double w0 = 0.0, dw = 0.0;
    double at(double t) const { return w0 + dw * t; }
  };

 private:
  Vec3 radiance(const Ray& ray, double tmin, bool fromSurface, int depth, int layer,
                const Footprint& fp, bool primary, Pixel* aov, TraceCounters& c) const;
  Vec3 shade(const Vec3& p, const Vec3& n, int object, const Ray& ray, double t, int depth,
             const Footprint& fp, TraceCounters& c) const;
  /// The near miss's alpha: its closeness ratio, or with coverage the pixel share
  /// of an edge at distance `sd` (bandDistance) from the ray. With coverage
  /// it also sets *normal to the tracer's normal at the near miss.
  double nearAlpha(const Ray& ray, const TraceResult& r, double sd, const Footprint& fp,
                   bool primary, Vec3* normal) const;
  /// Distance (world units) from the threshold surface of `object` to where
  /// its density is `density`, by the inverted profile (needs discrete_ and inverse_).
  double bandDistance(int object, double density) const;
  double screenEdge(const Vec3& g, bool primary, double* nx, double* ny) const;
  /// With the crease model: the ray's distance from the sharp edge nearest p
  /// (world units) and that edge's normal on screen, where the edge runs
  /// across the ray (a silhouette); false elsewhere.
  bool creaseSilhouette(const Ray& ray, const Vec3& p, bool primary, double* distance, double* nx,
                        double* ny) const;

  const RenderInputs& in_;
  const RenderSettings& s_;
  const Tracer& tracer_;
  const DiscreteTracer* discrete_;
  const ProfileInverse* inverse_;
  double unit_ = 1.0;
};

}  // namespace vs
