#include "volsample/render/discrete_tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "volsample/core/error.h"
#include "volsample/shapes/csg.h"

namespace vs {

DiscreteTracerOptions DiscreteTracerOptions::from(const RenderSettings& s) {
  DiscreteTracerOptions o;
  o.step = s.step;
  o.bisectionLevels = s.bisectionLevels;
  o.normals = s.normals;
  o.cubicHits = s.cubicHits;
  o.skipEmpty = s.skipEmpty;
  o.brickSize = s.brickSize;
  o.reconstruction = s.reconstruction;
  return o;
}

namespace {

// A secondary ray has left its own surface once the density rose again by this
// much above its running minimum (uint8 quantization is 1/255 ≈ 0.004), or
// fell below a quarter of the threshold.
constexpr double kEscapeRise = 0.02;
constexpr double kEscapeFloor = 0.25;

// The vertex of the parabola through three samples (t0 < t1 < t2, D1 the
// largest): where a near miss really peaks between the samples.
void parabolaPeak(double t0, double d0, double t1, double d1, double t2, double d2, double* tp,
                  double* dp) {
  const double a = t0 - t1, b = t2 - t1;  // t1 at 0
  const double denom = a * b * (a - b);
  *tp = t1;
  *dp = d1;
  if (denom == 0.0) return;
  const double A = (b * (d0 - d1) - a * (d2 - d1)) / denom;
  const double B = (a * a * (d2 - d1) - b * b * (d0 - d1)) / denom;
  if (!(A < 0.0)) return;
  const double x = std::clamp(-B / (2.0 * A), a, b);
  *tp = t1 + x;
  *dp = std::max(d1, d1 + B * x + A * x * x);
}

// The ray in fractional index space: world t maps to index o + d * t.
struct IndexRay {
  Vec3 o, d;
  IndexRay(const Grid& g, const Ray& ray)
      : o(g.indexFromWorld(ray.origin)), d(g.indexFromWorldVector(ray.dir)) {}
  Vec3 at(double t) const { return o + d * t; }
};

// The reconstructed field minus the surface's level along a ray, counting
// each sample: what refine() and peakCrossing() search.
struct LevelAlongRay {
  const ReconstructedField& field;
  IndexRay ray;
  double level;
  std::uint64_t& samples;
  double operator()(double t) const {
    ++samples;
    return field.value(ray.at(t)) - level;
  }
};

// A box that bounds the shape's signed distance from below outside it (the
// BVH's pruning test): the bounds of an exact distance; a CSG node's distance
// is only a bound, min (union) or max with its first child's (intersection,
// difference), so it takes the union's boxes or its first child's.
Aabb distanceBox(const Shape& s) {
  if (const auto* csg = dynamic_cast<const CsgShape*>(&s)) {
    if (csg->op() != CsgOp::Union) return distanceBox(*csg->children()[0]);
    Aabb b;
    for (const ShapePtr& c : csg->children()) b.expand(distanceBox(*c));
    return b;
  }
  return s.bounds();
}

}  // namespace

DiscreteTracer::DiscreteTracer(const VolumeSampler& sampler, std::vector<const Shape*> shapes,
                               std::vector<double> thresholds, const DiscreteTracerOptions& options)
    : sampler_(&sampler),
      shapes_(std::move(shapes)),
      thresholds_(std::move(thresholds)),
      options_(options),
      stepWorld_(options.step * sampler.grid().voxelUnit()),
      skip_(sampler, options.brickSize) {
  if (shapes_.size() != thresholds_.size())
    throw Error("discrete tracer: one threshold per object needed");
  if (!(options.step > 0.0)) throw Error("discrete tracer: step must be positive");
  minThreshold_ =
      thresholds_.empty() ? 0.5 : *std::min_element(thresholds_.begin(), thresholds_.end());
  uniformThreshold_ = std::all_of(thresholds_.begin(), thresholds_.end(),
                                  [&](double t) { return t == minThreshold_; });
  if (shapes_.size() > 1) {
    std::vector<Aabb> boxes;
    boxes.reserve(shapes_.size());
    for (const Shape* s : shapes_) boxes.push_back(distanceBox(*s));
    objects_ = ObjectBvh(boxes);
  }
  // The reconstructions keep a float copy (padded): past kMaxReconstructedVoxels
  // (1 GiB of floats) the tracer reads the stored voxels trilinearly instead.
  const Grid& g = sampler.grid();
  const double voxels = double(g.dims[0]) * double(g.dims[1]) * double(g.dims[2]);
  if (options.reconstruction != Reconstruction::Trilinear && voxels <= kMaxReconstructedVoxels) {
    const bool distance = (options.reconstruction == Reconstruction::Distance ||
                           options.reconstruction == Reconstruction::Creases) &&
                          options.profile;
    const Reconstruction kind = distance ? options.reconstruction : Reconstruction::Cubic;
    field_ = std::make_shared<ReconstructedField>(sampler.volume(), kind, options.profile);
    distanceMarch_ = distance;
    creases_ = kind == Reconstruction::Creases;
    // |grad s| <= 1: a sample more than a step (and the stand-in's margin of
    // a quarter voxel) outside the surface cannot neighbour a hidden crossing.
    // The refined field is no bound of the voxels: near a convex edge the
    // crease envelope, and Catmull-Rom's overshoot, reach past every voxel
    // density of their cell. A point on the surface lies within sqrt(3)/2 of
    // a voxel of its brick, so a brick whose voxels all lie more than that
    // (and a step) outside holds no crossing.
    if (distanceMarch_) {
      const double surface = -field_->level(minThreshold_);
      peakFloor_ = (*options.profile)(surface + options.step + 0.25);
      skipFloor_ = (*options.profile)(surface + options.step + 0.87);
    }
  }
}

Vec3 DiscreteTracer::fieldGradient(const Vec3& p, GradientMethod method) const {
  if (!field_) return sampler_->gradient(p, method);
  // Rounded densities: the interpolant's gradient follows their rounding
  // steps; the B-spline approximant of the same voxels averages them.
  if (field_->kind() == Reconstruction::Cubic && sampler_->volume().dtype() != DType::Float32)
    return sampler_->gradient(p, GradientMethod::BSpline);
  const Grid& g = sampler_->grid();
  return g.worldGradientFromIndex(field_->gradient(g.indexFromWorld(p)));
}

bool DiscreteTracer::creaseEdge(const Vec3& p, Vec3* point, Vec3* direction,
                                Vec3* faceNormals) const {
  if (!creases_) return false;
  const Grid& g = sampler_->grid();
  Vec3 q, d, fg[2];
  if (!field_->creaseEdge(g.indexFromWorld(p), &q, &d, fg)) return false;
  if (faceNormals)
    for (int f = 0; f < 2; ++f) {
      faceNormals[f] = outwardNormal(g.worldGradientFromIndex(fg[f]));
      if (faceNormals[f] == Vec3(0.0)) return false;
    }
  *point = g.worldFromIndex(q);
  const Vec3 w = g.worldFromIndex(q + d) - *point;
  const double len = glm::length(w);
  if (!(len > 0.0)) return false;
  *direction = w / len;
  return true;
}

int DiscreteTracer::owner(const Vec3& p) const {
  if (shapes_.size() <= 1) return 0;
  return objects_.nearest(p, [&](int o) { return shapes_[o]->signedDistance(p); });
}

Vec3 DiscreteTracer::normal(const Vec3& p, int) const {
  return outwardNormal(fieldGradient(p, options_.normals));
}

namespace {

// March along a ray in [t0, t1]: fine samples on the lattice t0 + k h inside
// bricks that may hold what we look for, none in the others (skip grid DDA).
// f(t, D, contiguous) returns false to stop; contiguous is false for the first
// sample after skipped space (taken at the brick's entry).
template <class F>
void march(const DiscreteTracer& s, const SkipGrid& skip, bool skipEmpty, const Ray& ray, double t0,
           double t1, double h, double skipBelow, std::uint64_t& samples, F&& f,
           bool creases = true) {
  if (!skip.clip(ray, t0, t1)) return;
  const IndexRay ir(s.sampler().grid(), ray);
  bool contiguous = false;
  auto fine = [&](double a, double b) -> bool {
    auto k = static_cast<std::int64_t>(std::ceil((a - t0) / h));
    if (!contiguous) {
      ++samples;
      if (!f(a, s.marchAt(ir.at(a), creases), false)) return false;
      contiguous = true;
      if (t0 + double(k) * h <= a) ++k;
    }
    for (double t = t0 + double(k) * h; t < b; t = t0 + double(++k) * h) {
      ++samples;
      if (!f(t, s.marchAt(ir.at(t), creases), true)) return false;
    }
    return true;
  };
  if (!skipEmpty) {
    fine(t0, t1);
    return;
  }
  skip.traverse(ray, t0, t1, [&](double a, double b, float, float mx) {
    if (mx == 0.0f || double(mx) < skipBelow) {
      contiguous = false;  // nothing here reaches skipBelow
      return true;
    }
    return fine(a, b);
  });
}

}  // namespace

TraceResult DiscreteTracer::trace(const Ray& ray, double tmin, double tmax, bool fromSurface,
                                  bool nearMisses, TraceCounters& counters) const {
  TraceResult r;
  const double tauMin = minThreshold_;
  double prevT = tmin, prevD = 0.0;
  bool havePrev = false, escaping = fromSurface, found = false, peakHit = false;
  double runMin = 2.0, tEscaped = tmin;
  double t1s = 0, d1s = -1, t2s = 0, d2s = -1;  // the last two samples, for peaks
  double hitA = 0, hitB = 0, dA = 0, dB = 0;
  int hitObject = -1;
  // Near misses need every non-zero brick; a plain hit only bricks reaching tauMin.
  const double skipBelow = nearMisses ? 0.0 : std::min(tauMin, skipFloor_);
  const IndexRay indexRay(sampler_->grid(), ray);
  march(*this, skip_, options_.skipEmpty, ray, tmin, tmax, stepWorld_, skipBelow, counters.samples,
        [&](double t, double D, bool contiguous) {
          if (!contiguous) d1s = d2s = -1, havePrev = false;
          if (escaping) {
            runMin = std::min(runMin, D);
            if (D > runMin + kEscapeRise || runMin < kEscapeFloor * tauMin) {
              escaping = false;
              tEscaped = prevT;
            } else {
              prevT = t, prevD = D, havePrev = true;
              return true;
            }
          }
          // Fig. 4: the threshold is crossed between the previous and this sample.
          if (D >= tauMin && havePrev) {
            // The owner is searched for only at the crossing when all
            // thresholds are equal (thresholdAt).
            const double tau = thresholdAt(ray.at(t));
            if (D >= tau && prevD < tau) {
              found = true;
              hitA = prevT, dA = prevD, hitB = t, dB = D, hitObject = owner(ray.at(t));
              return false;
            }
          }
          // A peak of the samples below the threshold: the field's own peak
          // between them may cross it (a ray grazing an edge, whose chord
          // through the solid is shorter than a step).
          double fieldPeakT = -1.0;  // the field's own peak, where searched
          if (distanceMarch_ && contiguous && d2s >= 0.0 && d1s >= d2s && d1s >= D &&
              d1s >= peakFloor_ && d1s < tauMin) {
            double tp;
            if (peakCrossing(ray, t2s, t, tauMin, &tp, counters, &fieldPeakT)) {
              found = peakHit = true;
              hitA = t2s, hitB = tp, hitObject = owner(ray.at(tp));
              return false;
            }
          }
          // Sec. 3: a near miss is a local density maximum below the threshold.
          if (nearMisses && d2s >= 0.0 && d1s > d2s && d1s > D) {
            double tp, dp;
            parabolaPeak(t2s, d2s, t1s, d1s, t, D, &tp, &dp);
            // Past a sharp edge the density peaks in a kink that no parabola
            // through samples half a voxel apart reaches: the field's peak,
            // searched above, is the near miss.
            if (fieldPeakT >= 0.0) {
              // Only a peak the distance can reach from the best sample (it
              // changes by at most the length between them): a crease
              // cell's envelope may read too near off its solid's side.
              const Vec3 at = indexRay.at(fieldPeakT), from = indexRay.at(t1s);
              const double peak = field_->value(at);
              counters.samples += 2;
              if (peak - field_->value(from) <= glm::length(at - from) + 0.02) {
                const double df = field_->densityOf(peak);
                if (df > dp) tp = fieldPeakT, dp = df;
              }
            }
            const double ratio = std::min(1.0, dp / thresholdAt(ray.at(tp)));
            if (ratio > r.nearRatio) {
              r.nearRatio = ratio, r.nearDensity = dp, r.nearT = tp;
              r.nearObject = owner(ray.at(tp));
            }
          }
          t2s = t1s, d2s = d1s, t1s = t, d1s = D;
          prevT = t, prevD = D, havePrev = true;
          return true;
        });
  if (!found) return r;
  // Fig. 4's Binary_Search between the last two positions, then one linear
  // interpolation inside the final bracket.
  const double tau = thresholds_[hitObject];
  const IndexRay ir(sampler_->grid(), ray);
  if (peakHit) {
    // The field's crossing before its peak at hitB (refine brackets it).
    if (!refine(ray, std::max(tEscaped, hitA - stepWorld_), hitB - stepWorld_, tau, &r.t, counters))
      r.t = hitB;
    r.hit = true;
    r.position = ray.at(r.t);
    r.object = hitObject;
    if (r.nearT >= r.t) r.nearRatio = 0.0, r.nearObject = -1;
    return r;
  }
  double a = hitA, b = hitB;
  for (int level = 0; level < options_.bisectionLevels; ++level) {
    const double m = 0.5 * (a + b);
    const double dm = marchAt(ir.at(m));
    ++counters.samples;
    if (dm >= tau)
      b = m, dB = dm;
    else
      a = m, dA = dm;
  }
  const double f = dB > dA ? std::clamp((tau - dA) / (dB - dA), 0.0, 1.0) : 0.5;
  r.hit = true;
  r.t = a + f * (b - a);
  if (field_) {
    // The reconstruction's own crossing; none near the march's: a false hit
    // of the stand-in (a grazing ray past an edge), so the ray goes on.
    if (!refine(ray, tEscaped, r.t, tau, &r.t, counters)) {
      TraceResult next = trace(ray, hitB, tmax, false, nearMisses, counters);
      if (r.nearRatio > next.nearRatio && r.nearT < (next.hit ? next.t : tmax))
        next.nearRatio = r.nearRatio, next.nearDensity = r.nearDensity, next.nearT = r.nearT,
        next.nearObject = r.nearObject;
      return next;
    }
  } else if (options_.cubicHits) {
    // The tricubic field's crossing near the trilinear one: bisection from a
    // bracket four steps before to one after (at a grazing hit the two
    // surfaces' crossings lie far apart along the ray), then a final linear
    // interpolation.
    auto g = [&](double t) {
      ++counters.samples;
      return sampler_->cubicAtIndex(ir.at(t)) - tau;
    };
    double lo = std::max(tmin, r.t - 4.0 * stepWorld_), hi = r.t + stepWorld_;
    double glo = g(lo), ghi = g(hi);
    if (glo < 0.0 && ghi >= 0.0) {
      for (int i = 0; i < 24; ++i) {
        const double m = 0.5 * (lo + hi), gm = g(m);
        if (gm >= 0.0)
          hi = m, ghi = gm;
        else
          lo = m, glo = gm;
      }
      r.t = lo + (hi - lo) * (-glo / (ghi - glo));
    }
  }
  r.position = ray.at(r.t);
  r.object = hitObject;
  if (r.nearT >= r.t) r.nearRatio = 0.0, r.nearObject = -1;
  return r;
}

bool DiscreteTracer::refine(const Ray& ray, double tLo, double tGuess, double tau, double* t,
                            TraceCounters& counters) const {
  const LevelAlongRay g{*field_, IndexRay(sampler_->grid(), ray), field_->level(tau),
                        counters.samples};
  // A bracket around the guess: forward until the field is inside (a convex
  // edge the stand-in rounds outwards), back until it is outside (at a grazing
  // hit the two crossings lie far apart along the ray).
  double hi = tGuess + stepWorld_, ghi = g(hi);
  for (int n = 0; n < 4 && ghi < 0.0; ++n) hi += stepWorld_, ghi = g(hi);
  if (ghi < 0.0) {
    // Never inside ahead: the field may still peak inside near the guess (a
    // chord through an edge shorter than a step).
    double tp;
    if (!peakCrossing(ray, std::max(tLo, tGuess - stepWorld_), tGuess + stepWorld_, tau, &tp,
                      counters))
      return false;
    hi = tp, ghi = g(hi);
  }
  double lo = std::max(tLo, tGuess - stepWorld_), glo = g(lo);
  for (int n = 0; n < 8 && glo >= 0.0 && lo > tLo; ++n)
    lo = std::max(tLo, lo - stepWorld_), glo = g(lo);
  if (glo >= 0.0) {
    *t = tGuess;  // inside from tLo on: keep the march's crossing
    return true;
  }
  // Regula falsi, Illinois variant: superlinear on the nearly linear distance.
  int side = 0;
  double m = tGuess;
  for (int it = 0; it < 40; ++it) {
    m = (lo * ghi - hi * glo) / (ghi - glo);
    const double gm = g(m);
    if (std::abs(gm) < 1e-7 || hi - lo < 1e-9) break;
    if (gm >= 0.0) {
      hi = m, ghi = gm;
      if (side == -1) glo *= 0.5;
      side = -1;
    } else {
      lo = m, glo = gm;
      if (side == 1) ghi *= 0.5;
      side = 1;
    }
  }
  *t = m;
  return true;
}

bool DiscreteTracer::peakCrossing(const Ray& ray, double a, double b, double tau, double* t,
                                  TraceCounters& counters, double* peakT) const {
  const LevelAlongRay g{*field_, IndexRay(sampler_->grid(), ray), field_->level(tau),
                        counters.samples};
  constexpr double kInvPhi = 0.6180339887498949;
  double x1 = b - kInvPhi * (b - a), x2 = a + kInvPhi * (b - a);
  double g1 = g(x1), g2 = g(x2);
  for (int it = 0; it < 24 && g1 < 0.0 && g2 < 0.0; ++it) {
    if (g1 < g2)
      a = x1, x1 = x2, g1 = g2, x2 = a + kInvPhi * (b - a), g2 = g(x2);
    else
      b = x2, x2 = x1, g2 = g1, x1 = b - kInvPhi * (b - a), g1 = g(x1);
  }
  if (peakT) *peakT = g1 >= g2 ? x1 : x2;
  if (g1 < 0.0 && g2 < 0.0) return false;
  *t = g1 >= g2 ? x1 : x2;
  return true;
}

double DiscreteTracer::transmittance(const Ray& ray, double tmax, bool soft,
                                     TraceCounters& counters) const {
  ++counters.shadowRays;
  const double tauMin = minThreshold_;
  bool blocked = false;
  // The ray starts on the lit surface, inside its fuzzy band, where the
  // density falls as it leaves; only a rise above the running minimum is
  // something else in the way (so the own band never shadows, and uint8
  // noise on it neither).
  double runMin = 2.0, maxRatio = 0.0;
  march(
      *this, skip_, options_.skipEmpty, ray, 0.0, tmax, stepWorld_, soft ? 0.0 : tauMin,
      counters.samples,
      [&](double t, double D, bool) {
        runMin = std::min(runMin, D);
        const double rise = D - runMin;
        if (rise <= kEscapeRise) return true;
        if (D >= tauMin || (soft && rise > maxRatio * tauMin)) {
          const double tau = thresholdAt(ray.at(t));
          if (D >= tau) {
            blocked = true;
            return false;
          }
          // Sec. 3: partial blockage of light through the fuzzy silhouette.
          maxRatio = std::max(maxRatio, rise / tau);
        }
        return true;
      },
      /*creases=*/false);  // a shadow needs no sharp edge, and it is most of the samples
  if (blocked) return 0.0;
  return soft ? 1.0 - std::min(1.0, maxRatio) : 1.0;
}

void DiscreteTracer::interiorPeak(const Ray& ray, double tHit, double* peakDensity, double* tExit,
                                  TraceCounters& counters) const {
  const double u = sampler_->grid().voxelUnit();
  const double tEnd = tHit + 64.0 * u;
  const IndexRay ir(sampler_->grid(), ray);
  const double tau = thresholdAt(ray.at(tHit));
  double peak = marchAt(ir.at(tHit));
  double tPeak = tHit, dPrev = -1.0;  // the peak's sample and the one before it
  bool rising = true;
  *tExit = std::numeric_limits<double>::infinity();
  for (double t = tHit + stepWorld_; t < tEnd; t += stepWorld_) {
    const double D = marchAt(ir.at(t));
    ++counters.samples;
    if (rising) {
      if (D >= 0.999) {  // saturated: deep inside, full coverage
        *peakDensity = 1.0;
        return;
      }
      if (D > peak) {
        dPrev = peak, tPeak = t;
        peak = D;
        continue;
      }
      rising = false;
      // A short chord (a ray grazing an edge) peaks between its samples.
      if (dPrev >= 0.0) {
        double tp, dp;
        parabolaPeak(tPeak - stepWorld_, dPrev, tPeak, peak, t, D, &tp, &dp);
        peak = std::min(dp, 0.999);
      }
    }
    if (D < tau) {
      *tExit = t;
      break;
    }
  }
  *peakDensity = peak;
}

}  // namespace vs
