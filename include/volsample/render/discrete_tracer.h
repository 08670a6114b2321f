// The discrete ray tracer of Sec. 3: rays through the volume's trilinear field.
//
// Intersection (Fig. 4): trilinear samples every `step` voxels; where the
// density reaches the surface threshold, binary search between the last two
// positions (`bisection_levels` halvings, then one linear interpolation in the
// final bracket). Empty space is skipped with the skip grid's 3D DDA (bricks
// whose maximum is below what the ray looks for), fine stepping inside the
// others; with skipping off every sample along the ray is taken (the peer the
// benchmark compares against).
//
// Thresholds: one per object (the paper model's own surface densities, else
// 0.5). The volume holds the union (max) of the objects, so a sample does not
// say which object made it; where a sample reaches the lowest threshold, the
// owner is the object with the smallest exact signed distance there (shapes'
// signedDistance; no label volume), found through a BVH over the objects
// (object_bvh.h: O(log N) per query, 32 bytes per node), and its threshold
// decides. Normals: gradient estimator of sampler.h at the hit point.
//
// Near misses (antialiasing): the strongest local maximum of the density along
// the ray below the threshold, refined by a parabola through three samples.
// Shadow rays: hard = blocked on any crossing; soft = 1 - max closeness ratio
// along the ray (the paper's partial blockage through fuzzy silhouettes).
// Secondary rays start on a surface: they first "leave" it (the density falls
// from the threshold) before anything counts.
#pragma once

#include <memory>
#include <vector>

#include "volsample/render/object_bvh.h"
#include "volsample/render/reconstruction.h"
#include "volsample/render/render_settings.h"
#include "volsample/render/sampler.h"
#include "volsample/render/skip_grid.h"
#include "volsample/render/tracer.h"
#include "volsample/shapes/shape.h"

namespace vs {

/// The largest volume (voxels) the cubic and distance reconstructions build
/// their float field for; larger ones are traced trilinearly.
inline constexpr double kMaxReconstructedVoxels = 268435456.0;  // 2^28: 1 GiB of floats

struct DiscreteTracerOptions {
  double step = 0.5;  // voxels (smallest spacing)
  int bisectionLevels = 8;
  GradientMethod normals = GradientMethod::Central;
  /// Refine each hit on the tricubic Catmull-Rom interpolant (a secant search
  /// within a step of the trilinear hit) instead of stopping at the trilinear
  /// threshold crossing (the paper's).
  bool cubicHits = false;
  bool skipEmpty = true;
  int brickSize = 4;
  /// The field traced (reconstruction.h). Trilinear: the paper's, normals by
  /// `normals`. Cubic, Distance: the march brackets each crossing on the
  /// trilinear stand-in, the crossing is found on the reconstruction, and
  /// normals are its gradient. Distance needs `profile` (the volume's
  /// half-space profile; borrowed) and falls back to Cubic without one.
  /// Volumes over kMaxReconstructedVoxels are traced trilinearly.
  Reconstruction reconstruction = Reconstruction::Trilinear;
  const DensityTable* profile = nullptr;

  /// The options the render settings ask for: every mode that traces with the
  /// discrete tracer (surface, dvr) builds them here, so none drops a setting.
  static DiscreteTracerOptions from(const RenderSettings& s);
};

class DiscreteTracer : public Tracer {
 public:
  /// `shapes[i]` and `thresholds[i]` per top-level object; all borrowed.
  DiscreteTracer(const VolumeSampler& sampler, std::vector<const Shape*> shapes,
                 std::vector<double> thresholds, const DiscreteTracerOptions& options);

  TraceResult trace(const Ray& ray, double tmin, double tmax, bool fromSurface, bool nearMisses,
                    TraceCounters& counters) const override;
  Vec3 normal(const Vec3& p, int object) const override;
  /// The outward unit normal of a field gradient (the field rises inwards,
  /// Sec. 3); 0 for a zero gradient.
  static Vec3 outwardNormal(const Vec3& gradient) {
    const double len = glm::length(gradient);
    return len > 0.0 ? -gradient / len : Vec3(0.0);
  }
  double transmittance(const Ray& ray, double tmax, bool soft,
                       TraceCounters& counters) const override;
  bool fuzzy() const override { return true; }

  /// The object whose surface is nearest p (smallest signed distance; ties:
  /// the lowest index), through the object BVH.
  int owner(const Vec3& p) const;
  double threshold(int object) const { return thresholds_[object]; }
  /// The threshold of the object that owns p (no search when all are equal).
  double thresholdAt(const Vec3& p) const {
    return uniformThreshold_ ? minThreshold_ : thresholds_[owner(p)];
  }
  const VolumeSampler& sampler() const { return *sampler_; }
  /// The reconstruction in use (Distance falls back to Cubic without a profile).
  Reconstruction reconstruction() const {
    return field_ ? (creases_ ? Reconstruction::Creases : field_->kind())
                  : Reconstruction::Trilinear;
  }
  /// The gradient of the traced field at p (dfield/dworld, rising inwards):
  /// the reconstruction's own, or `method`'s estimate of the trilinear field's.
  Vec3 fieldGradient(const Vec3& p, GradientMethod method) const;
  /// With the crease model: the sharp edge nearest the world point p, as a
  /// point on it and a unit direction (world), and the outward unit normals
  /// of its two faces (if asked for); false where there is none.
  bool creaseEdge(const Vec3& p, Vec3* point, Vec3* direction, Vec3* faceNormals = nullptr) const;
  /// The density the ray march reads at a fractional voxel index.
  double marchAt(const Vec3& ijk, bool creases = true) const {
    return distanceMarch_ ? field_->marchDensity(ijk, creases) : sampler_->atIndex(ijk);
  }

  /// After a hit at tHit on `object`: the density maximum along the ray just
  /// past the hit (the ray's deepest point in the fuzzy band, for coverage) and
  /// where the ray leaves the object again (infinity when it does not within
  /// the search range of 64 voxels).
  void interiorPeak(const Ray& ray, double tHit, double* peakDensity, double* tExit,
                    TraceCounters& counters) const;

 private:
  const VolumeSampler* sampler_;
  std::vector<const Shape*> shapes_;
  std::vector<double> thresholds_;
  double minThreshold_ = 0.5;
  bool uniformThreshold_ = true;  // every object's threshold is minThreshold_
  DiscreteTracerOptions options_;
  double stepWorld_;
  SkipGrid skip_;
  ObjectBvh objects_;
  std::shared_ptr<const ReconstructedField> field_;  // null: trilinear
  bool distanceMarch_ = false;
  bool creases_ = false;  // distance with the crease model
  // The crossing of the reconstruction near the march's at tGuess (threshold
  // tau), searched from tLo on; false when it has none there.
  bool refine(const Ray& ray, double tLo, double tGuess, double tau, double* t,
              TraceCounters& counters) const;
  // The reconstruction's maximum along the ray in [a, b] (golden section);
  // true, with *t its position, when it reaches the level of threshold tau;
  // *peakT (if given) is where the search ended, crossing or not.
  bool peakCrossing(const Ray& ray, double a, double b, double tau, double* t,
                    TraceCounters& counters, double* peakT = nullptr) const;
  double peakFloor_ = 2.0;  // the least sample peak that can hide a crossing
  double skipFloor_ = 2.0;  // distance march: bricks below it hold no crossing of the refined field
};

}  // namespace vs
