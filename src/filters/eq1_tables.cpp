#include "volsample/filters/eq1_tables.h"

#include <fmt/format.h>

#include <algorithm>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/math/quadrature/tanh_sinh.hpp>
#include <cmath>
#include <limits>

#include "canonical_shapes.h"
#include "eq1_integrator_impl.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_integrator.h"
#include "volsample/filters/quadrature.h"
#include "volsample/filters/table_cache.h"

namespace vs {

using canonical::ConeApexShape;
using canonical::PlaneSetShape;

namespace {

using GK = boost::math::quadrature::gauss_kronrod<double, 21>;
constexpr double kQuadTol = 1e-11;
constexpr unsigned kQuadDepth = 12;

// ∫ f over [a, b] split at the sorted breakpoints inside it (kinks of the
// integrand), adding up the error estimates.
template <class F>
double integratePiecewise(F&& f, double a, double b, std::vector<double> breaks, double* error) {
  breaks.push_back(a);
  breaks.push_back(b);
  std::sort(breaks.begin(), breaks.end());
  double sum = 0.0, err = 0.0;
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double lo = std::max(a, breaks[i]), hi = std::min(b, breaks[i + 1]);
    if (hi <= lo) continue;
    double e = 0.0;
    sum += GK::integrate(f, lo, hi, kQuadDepth, kQuadTol, &e);
    err += e;
  }
  if (error) *error = err;
  return sum;
}

}  // namespace

std::shared_ptr<Eq1Tables> Eq1Tables::forFilter(const Filter& filter) {
  // Kept for the life of the process: tables are small (a few MiB at most) and
  // costly to build, and a process typically uses one or two filters.
  static std::mutex m;
  static std::map<std::string, std::shared_ptr<Eq1Tables>> instances;
  std::lock_guard lock(m);
  auto& slot = instances[filter.key()];
  if (!slot) slot = std::make_shared<Eq1Tables>(filter);
  return slot;
}

Eq1Tables::Eq1Tables(const Filter& filter) : filter_(filter) {}

namespace {
// The on-disk cache (table_cache.h) for the tables that are the same for every
// scene with this filter, or costly to integrate (the numeric entity tables);
// not the per-radius sphere, tube and slab tables, which are quick to build
// and would leave a file per radius of a many-object scene.
template <class Build>
DensityTable onDiskFor(const Filter& filter, const std::string& key, Build&& build) {
  return table_cache::loadOrBuild(filter.key() + "|" + key, std::forward<Build>(build));
}
}  // namespace

const DensityTable& Eq1Tables::lazy(LazyTable& slot,
                                    const std::function<DensityTable()>& build) const {
  // Read per voxel by some models: after the first build, one acquire load.
  if (const DensityTable* t = slot.ready.load(std::memory_order_acquire)) return *t;
  std::call_once(slot.once, [&] {
    slot.table = std::make_unique<const DensityTable>(build());
    std::lock_guard lock(mutex_);
    built_.push_back(slot.table->name());
  });
  slot.ready.store(slot.table.get(), std::memory_order_release);
  return *slot.table;
}

// 4097 samples over 2R keep the linear interpolation error near 1e-7 for
// every kernel (it scales with the profile's curvature times dx²/8).
const DensityTable& Eq1Tables::halfSpace() const {
  return lazy(halfSpace_, [this] {
    return onDiskFor(filter_, "half-space", [this] {
      const double R = filter_.radius();
      return DensityTable("half-space", -R, R, 4097,
                          [this](double s, double* e) { return halfSpaceDirect(s, e); });
    });
  });
}

const DensityTable& Eq1Tables::planeMarginal() const {
  return lazy(planeMarginal_, [this] {
    return onDiskFor(filter_, "thin-plane", [this] {
      const double R = filter_.radius();
      return DensityTable("thin-plane", -R, R, 4097,
                          [this](double z, double* e) { return planeMarginalDirect(z, e); });
    });
  });
}

const DensityTable& Eq1Tables::radialMass() const {
  return lazy(radialMass_, [this] {
    return onDiskFor(filter_, "radial-mass", [this] {
      return DensityTable("radial-mass", 0.0, filter_.radius(), 4097, [this](double r, double* e) {
        return integratePiecewise(
            [this](double x) { return 4.0 * kPi * x * x * filter_.weight(x); }, 0.0, r, {}, e);
      });
    });
  });
}

// The line marginal q(u) has a square-root edge at u = R; tabulated against
// L = sqrt(R² - u²), the half-length of the chord, it is smooth.
const DensityTable& Eq1Tables::lineMarginal() const {
  return lazy(lineMarginal_, [this] {
    return onDiskFor(filter_, "line-marginal", [this] {
      const double R = filter_.radius();
      return DensityTable("line-marginal", 0.0, R, 4097, [this, R](double L, double* e) {
        return lineMarginalDirect(std::sqrt(std::max(0.0, R * R - L * L)), e);
      });
    });
  });
}

const Eq1Integrator& Eq1Tables::integrator() const {
  std::call_once(integratorsOnce_, [this] {
    integrator_ = std::make_unique<Eq1Integrator>(filter_, radialMass(), halfSpace(), 24, 64);
    tableIntegrator_ = std::make_unique<Eq1Integrator>(filter_, radialMass(), halfSpace(), 48, 128);
    std::lock_guard lock(mutex_);
    built_.push_back("integrators");
  });
  return *integrator_;
}

const Eq1Integrator& Eq1Tables::tableIntegrator() const {
  integrator();
  return *tableIntegrator_;
}

std::vector<std::string> Eq1Tables::builtTables() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> names = built_;
  for (const auto& [key, table] : cache_) names.push_back(key);
  return names;
}

Eq1Tables::~Eq1Tables() = default;

double Eq1Tables::halfSpaceDirect(double s, double* error) const {
  // Archimedes: on a sphere shell of radius r the height z is uniform on
  // [-r, r], so the shell's share inside {z < -s} is clamp((r - s) / 2r, 0, 1).
  const double R = filter_.radius();
  auto f = [&](double r) {
    const double frac = r > 0.0 ? std::clamp((r - s) / (2.0 * r), 0.0, 1.0) : (s < 0 ? 1.0 : 0.0);
    return filter_.weight(r) * 4.0 * kPi * r * r * frac;
  };
  return integratePiecewise(f, 0.0, R, {std::abs(s)}, error);
}

double Eq1Tables::planeMarginalDirect(double z, double* error) const {
  const double R = filter_.radius();
  if (std::abs(z) >= R) {
    if (error) *error = 0.0;
    return 0.0;
  }
  return integratePiecewise([&](double r) { return 2.0 * kPi * r * filter_.weight(r); },
                            std::abs(z), R, {}, error);
}

double Eq1Tables::sphereDirect(double a, double s, double* error) const {
  // Eq. 1 for a ball of radius a whose centre is rho from the sample: the share
  // of the shell of radius r inside the ball is a spherical cap (Archimedes).
  const double R = filter_.radius();
  const double rho = std::max(0.0, a + s);
  if (rho + R <= a || rho - R >= a) {  // the ball is wholly inside or outside
    if (error) *error = 0.0;
    return rho + R <= a ? 1.0 : 0.0;
  }
  auto f = [&](double r) {
    double frac;
    if (rho < 1e-12 || r < 1e-12) {
      frac = r < a ? 1.0 : 0.0;
      if (r < 1e-12) frac = rho < a ? 1.0 : 0.0;
    } else {
      const double c = (rho * rho + r * r - a * a) / (2.0 * rho * r);
      frac = 0.5 * (1.0 - std::clamp(c, -1.0, 1.0));
    }
    return filter_.weight(r) * 4.0 * kPi * r * r * frac;
  };
  return integratePiecewise(f, 0.0, R, {std::abs(rho - a), rho + a}, error);
}

double Eq1Tables::lineMarginalDirect(double u, double* error) const {
  // The filter integrated along a line at distance u from its centre.
  const double R = filter_.radius();
  if (u >= R) {
    if (error) *error = 0.0;
    return 0.0;
  }
  const double zmax = std::sqrt(R * R - u * u);
  return 2.0 * integratePiecewise([&](double z) { return filter_.weight(std::hypot(u, z)); }, 0.0,
                                  zmax, {}, error);
}

double Eq1Tables::tubeDirect(double a, double s, double* error) const {
  // Eq. 1 in cylindrical coordinates around the sample: rings of radius u in
  // the cross-section carry the line marginal q(u); the share of a ring inside
  // the tube's disk is an arc.
  const double R = filter_.radius();
  const double rho = std::max(0.0, a + s);
  if (rho + R <= a || rho - R >= a) {
    if (error) *error = 0.0;
    return rho + R <= a ? 1.0 : 0.0;
  }
  double innerErr = 0.0;
  const DensityTable& q = lineMarginal();
  auto f = [&](double u) {
    double frac;
    if (rho < 1e-12 || u < 1e-12) {
      frac = (u < 1e-12 ? rho : u) < a ? 1.0 : 0.0;
    } else {
      const double c = (rho * rho + u * u - a * a) / (2.0 * rho * u);
      frac = std::acos(std::clamp(c, -1.0, 1.0)) / kPi;
    }
    return frac == 0.0 ? 0.0 : q(std::sqrt(std::max(0.0, R * R - u * u))) * 2.0 * kPi * u * frac;
  };
  innerErr = q.maxError();
  // The arc share has square-root edges at the breakpoints: tanh-sinh handles
  // endpoint singularities where Gauss-Kronrod would subdivide endlessly.
  thread_local boost::math::quadrature::tanh_sinh<double> tanhSinh;
  std::vector<double> br = {0.0, R, std::abs(rho - a), rho + a};
  std::sort(br.begin(), br.end());
  double outer = 0.0, v = 0.0;
  for (std::size_t i = 0; i + 1 < br.size(); ++i) {
    const double lo = br[i], hi = std::min(R, br[i + 1]);
    if (hi <= lo) continue;
    double e = 0.0;
    v += tanhSinh.integrate(f, lo, hi, 1e-10, &e);
    outer += e * std::abs(v);
  }
  if (error) *error = outer + innerErr;
  return v;
}

namespace {
// Angular measure of the circle of radius u (about the origin) inside the
// quadrant {x <= -a, y <= -b}: the intersection of two arcs.
double quadrantArc(double a, double b, double u) {
  // An allowed arc {θ : cos(θ - centre) >= c/u}; returns its pieces in
  // [0, 2π), or -1 for the whole circle.
  auto arc = [u](double c, double centre, double out[2][2]) -> int {
    const double k = c / u;
    if (k >= 1.0) return 0;         // the plane lies beyond the circle
    if (k <= -1.0) return -1;       // the circle lies inside the half-plane
    const double w = std::acos(k);  // half-width about `centre`
    double lo = centre - w, hi = centre + w;
    // Normalize into [0, 2π) as up to two intervals.
    const double twoPi = 2 * kPi;
    while (lo < 0) lo += twoPi, hi += twoPi;
    while (lo >= twoPi) lo -= twoPi, hi -= twoPi;
    if (hi <= twoPi) {
      out[0][0] = lo, out[0][1] = hi;
      return 1;
    }
    out[0][0] = lo, out[0][1] = twoPi;
    out[1][0] = 0.0, out[1][1] = hi - twoPi;
    return 2;
  };
  // x <= -a  ⇔  cos(θ) <= -a/u  ⇔  cos(θ - π) >= a/u: half-width acos(a/u) about π.
  double A[2][2], B[2][2];
  const int na = arc(a, kPi, A), nb = arc(b, 1.5 * kPi, B);
  if (na == 0 || nb == 0) return 0.0;
  if (na < 0 && nb < 0) return 2 * kPi;
  auto measure = [](const double I[2][2], int n) {
    double m = 0;
    for (int i = 0; i < n; ++i) m += I[i][1] - I[i][0];
    return m;
  };
  if (na < 0) return measure(B, nb);
  if (nb < 0) return measure(A, na);
  double m = 0;
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < nb; ++j)
      m += std::max(0.0, std::min(A[i][1], B[j][1]) - std::max(A[i][0], B[j][0]));
  return m;
}
}  // namespace

namespace {
// ∫ f over [lo, hi] with the smoothstep substitution (smooth at square-root
// edges at both ends) and a fixed Gauss-Legendre rule.
template <class F>
double smoothstepGL(const std::vector<std::pair<double, double>>& gl, double lo, double hi, F&& f) {
  if (hi <= lo) return 0.0;
  double sum = 0.0;
  for (const auto& [x, w] : gl) {
    const double t = 0.5 * (x + 1.0);
    sum += 0.5 * w * f(lo + (hi - lo) * t * t * (3.0 - 2.0 * t)) * (hi - lo) * 6.0 * t * (1.0 - t);
  }
  return sum;
}
}  // namespace

double Eq1Tables::quadrantDirect(double a, double b, double* error) const {
  // The wedge is invariant along its edge, so Eq. 1 reduces to the plane of the
  // cross-section: D = ∫₀ᴿ q(u) u Θ(u) du, with q the filter's line marginal and
  // Θ the angle of the circle of radius u inside the quadrant.
  const double R = filter_.radius();
  const DensityTable& line = lineMarginal();
  auto f = [&](double u) {
    if (u <= 0.0) return 0.0;
    const double q = line(std::sqrt(std::max(0.0, R * R - u * u)));
    return q * u * quadrantArc(a, b, u);
  };
  // Between breakpoints the arc measure has square-root edges (acos near ±1);
  // the smoothstep substitution u = lo + (hi - lo)(3t² - 2t³) makes the
  // integrand smooth at both ends, so a fixed 20-point Gauss-Legendre rule per
  // piece is accurate to ~1e-9 (checked against a Cartesian cubature in the tests).
  static const std::vector<std::pair<double, double>> gl = gaussLegendre(20);
  std::vector<double> br = {0.0, R, std::abs(a), std::abs(b), std::hypot(a, b)};
  std::sort(br.begin(), br.end());
  double v = 0.0;
  const double err = line.maxError() * kPi * R * R + 1e-9;
  for (std::size_t i = 0; i + 1 < br.size(); ++i) {
    const double lo = br[i], hi = std::min(R, br[i + 1]);
    if (hi <= lo) continue;
    v += smoothstepGL(gl, lo, hi, f);
  }
  if (error) *error = err;
  return std::clamp(v, 0.0, 1.0);
}

double Eq1Tables::octantDirect(double a, double b, double c) const {
  // Slice the octant {x <= -a, y <= -b, z <= -c} at heights z: each slice is a
  // quadrant, integrated like quadrantDirect but with the slice of the filter,
  // h(√(ρ² + z²)) for ρ <= √(R² - z²). Breaks where the slice radius passes the
  // quadrant's kinks keep both integrands smooth between breakpoints.
  static const std::vector<std::pair<double, double>> gl = gaussLegendre(16);
  const double R = filter_.radius();
  const double zhi = std::min(-c, R);
  if (zhi <= -R) return 0.0;
  // z = 0 too: the slices' profile has a kink there (|z|³ terms for Bartlett).
  std::vector<double> zb = {-R, zhi};
  if (zhi > 0.0) zb.push_back(0.0);
  for (double k : {std::abs(a), std::abs(b), std::hypot(a, b)}) {
    if (k < R) {
      const double z = std::sqrt(R * R - k * k);
      for (double zz : {-z, z})
        if (zz > -R && zz < zhi) zb.push_back(zz);
    }
  }
  std::sort(zb.begin(), zb.end());
  auto slice = [&](double z) {
    const double rmax = std::sqrt(std::max(0.0, R * R - z * z));
    std::vector<double> br = {0.0, rmax};
    for (double k : {std::abs(a), std::abs(b), std::hypot(a, b)})
      if (k < rmax) br.push_back(k);
    std::sort(br.begin(), br.end());
    double v = 0.0;
    for (std::size_t i = 0; i + 1 < br.size(); ++i)
      v += smoothstepGL(gl, br[i], br[i + 1], [&](double rho) {
        return rho <= 0.0 ? 0.0 : filter_.weight(std::hypot(rho, z)) * rho * quadrantArc(a, b, rho);
      });
    return v;
  };
  double total = 0.0;
  for (std::size_t i = 0; i + 1 < zb.size(); ++i)
    total += smoothstepGL(gl, zb[i], zb[i + 1], slice);
  return std::clamp(total, 0.0, 1.0);
}

const DensityTable2D& Eq1Tables::quadrant() const {
  std::call_once(quadrantOnce_, [this] {
    const double R = filter_.radius();
    quadrant_ = std::make_unique<DensityTable2D>(
        "box edge (quadrant)", -R, R, 193,
        [this](double a, double b, double* e) { return quadrantDirect(a, b, e); });
    std::lock_guard lock(mutex_);
    built_.push_back(quadrant_->name());
  });
  return *quadrant_;
}

Eq1Tables::TablePtr Eq1Tables::cached(const std::string& key,
                                      const std::function<DensityTable()>& build) const {
  {
    std::lock_guard lock(mutex_);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
  }
  // Built outside the lock so different tables build in parallel; a race
  // builds the same deterministic table twice and keeps the first.
  auto table = std::make_shared<const DensityTable>(build());
  std::lock_guard lock(mutex_);
  return cache_.emplace(key, table).first->second;
}

Eq1Tables::TablePtr Eq1Tables::slab(double t) const {
  const double R = filter_.radius();
  return cached(fmt::format("slab:{:.17g}", t), [=, this] {
    return DensityTable(fmt::format("slab t={:g}", t), -t / 2.0, R, 2049,
                        [=, this](double s, double* e) {
                          // Plate = half-space at depth s minus half-space at depth s + t.
                          double e1 = 0.0, e2 = 0.0;
                          const double v = halfSpaceDirect(s, &e1) - halfSpaceDirect(s + t, &e2);
                          if (e) *e = e1 + e2;
                          return v;
                        });
  });
}

Eq1Tables::TablePtr Eq1Tables::sphere(double a) const {
  const double R = filter_.radius();
  return cached(fmt::format("sphere:{:.17g}", a), [=, this] {
    return DensityTable(fmt::format("sphere a={:g}", a), std::max(-a, -R), R, 4097,
                        [=, this](double s, double* e) { return sphereDirect(a, s, e); });
  });
}

Eq1Tables::TablePtr Eq1Tables::tube(double a) const {
  const double R = filter_.radius();
  return cached(fmt::format("tube:{:.17g}", a), [=, this] {
    return DensityTable(fmt::format("tube a={:g}", a), std::max(-a, -R), R, 1025,
                        [=, this](double s, double* e) { return tubeDirect(a, s, e); });
  });
}

Eq1Tables::TablePtr Eq1Tables::entity(const EntityClass& cls) const {
  const double R = filter_.radius();
  // Integrated numerically on a canonical copy of the entity; the table's error
  // is the integrator's (measured in tests against identities and Monte Carlo).
  // On the entity itself (d = 0) the value is known exactly from symmetry: the
  // share of the filter in the entity's solid angle (`atEntity`).
  // These take 0.05-0.1 s each, so they are kept on disk (onDiskFor) under the
  // entity's key.
  auto numeric = [this, R](const std::string& key, std::string name, std::shared_ptr<Shape> shape,
                           Vec3 outward, double atEntity, std::function<double(double)> base = {},
                           double x0 = 0.0) {
    return onDiskFor(filter_, key, [&] {
      const int n = x0 < 0.0 ? 257 : 129;
      // 16 midpoint checks, not 64: the samples' stated error (1e-3, below)
      // is far above any interpolation error they could measure, and the
      // checks had been a fifth to a third of a first polygon's run.
      constexpr int kChecks = 16;
      return DensityTable(
          std::move(name), x0, R, n,
          [=, this](double d, double* e) {
            if (e)
              *e = d == 0.0 ? 0.0 : 1e-3;  // the integrator's stated accuracy for cornered sets
            if (d == 0.0) return atEntity;
            // A ball whose centre is R or farther from a convex entity along its
            // outward bisector does not reach it: exactly 0, not quadrature noise.
            if (d >= R && !base) return 0.0;
            const Vec3 p = outward * d;
            const auto* planes = dynamic_cast<const PlaneSetShape*>(shape.get());
            const double v = planes ? planes->density(tableIntegrator(), p, R)
                                    : tableIntegrator().density(*shape, p, 1.0);
            return base ? base(d) - v : v;
          },
          kChecks);
    });
  };
  switch (cls.kind) {
    case EntityKind::SolidFace:
      return cached("face", [this] { return halfSpace(); });
    case EntityKind::Sphere:
      return sphere(cls.param);
    case EntityKind::Tube:
      return tube(cls.param);
    case EntityKind::PlateFace:
      return slab(cls.param);
    case EntityKind::SolidEdge: {
      if (std::abs(cls.param - kPi / 2) < 1e-12) {
        // A right-angle edge: exact from the quadrant, along the bisector.
        return cached("edge:right", [this, R] {
          return onDiskFor(filter_, "edge:right", [this, R] {
            return DensityTable("solid edge 90 deg", 0.0, R, 257, [this](double d, double* e) {
              return quadrantDirect(d / std::sqrt(2.0), d / std::sqrt(2.0), e);
            });
          });
        });
      }
      const double h = std::clamp(cls.param, 1e-3, kPi) / 2.0;
      const std::string key = fmt::format("edge:{:.17g}", cls.param);
      return cached(key, [=] {
        auto wedge = std::make_shared<PlaneSetShape>(std::vector<PlaneSetShape::Plane>{
            {{-std::sin(h), std::cos(h), 0}, 0}, {{-std::sin(h), -std::cos(h), 0}, 0}});
        return numeric(key, fmt::format("solid edge {:g} deg", cls.param * 180 / kPi), wedge,
                       Vec3(-1, 0, 0), h / kPi);
      });
    }
    case EntityKind::SolidVertex: {
      if (cls.param <= 0.0) {
        return cached("corner", [=] {
          auto octant = std::make_shared<PlaneSetShape>(
              std::vector<PlaneSetShape::Plane>{{{1, 0, 0}, 0}, {{0, 1, 0}, 0}, {{0, 0, 1}, 0}});
          return numeric("corner", "box corner", octant, glm::normalize(Vec3(1, 1, 1)), 0.125);
        });
      }
      const std::string key = fmt::format("apex:{:.17g}", cls.param);
      return cached(key, [=] {
        return numeric(key, fmt::format("cone apex {:g} deg", cls.param * 180 / kPi),
                       std::make_shared<ConeApexShape>(cls.param), Vec3(0, 0, 1),
                       (1.0 - std::cos(cls.param)) / 2.0);
      });
    }
    case EntityKind::PlateEdge: {
      const double t = cls.param;
      const double plate = halfSpaceDirect(-t / 2) - halfSpaceDirect(t / 2);
      const std::string key = fmt::format("plate-edge:{:.17g}", t);
      return cached(key, [=] {
        auto shape = std::make_shared<PlaneSetShape>(std::vector<PlaneSetShape::Plane>{
            {{0, 0, 1}, t / 2}, {{0, 0, -1}, t / 2}, {{1, 0, 0}, 0}});
        // Negative d: inside the plate, in-plane, nearer the rim than the faces.
        return numeric(key, fmt::format("plate edge t={:g}", t), shape, Vec3(1, 0, 0), plate / 2,
                       {}, -R);
      });
    }
    case EntityKind::PlateVertex: {
      const double t = cls.param, alpha = std::clamp(cls.param2, 1e-3, 2 * kPi - 1e-3);
      const std::string key = fmt::format("plate-vertex:{:.17g}:{:.17g}", t, alpha);
      return cached(key, [=, this] {
        // A convex corner is slab ∩ wedge; a reflex one is the slab minus the
        // convex wedge of the exterior angle, on whose bisector we evaluate.
        const bool reflex = alpha > kPi;
        const double h = (reflex ? 2 * kPi - alpha : alpha) / 2.0;
        auto shape = std::make_shared<PlaneSetShape>(
            std::vector<PlaneSetShape::Plane>{{{0, 0, 1}, t / 2},
                                              {{0, 0, -1}, t / 2},
                                              {{-std::sin(h), std::cos(h), 0}, 0},
                                              {{-std::sin(h), -std::cos(h), 0}, 0}});
        const std::string name =
            fmt::format("plate vertex t={:g} angle={:g} deg", t, alpha * 180 / kPi);
        const double plate = halfSpaceDirect(-t / 2) - halfSpaceDirect(t / 2);
        const double atVertex = plate * alpha / (2 * kPi);
        if (!reflex) return numeric(key, name, shape, Vec3(-1, 0, 0), atVertex);
        return numeric(key, name, shape, Vec3(1, 0, 0), atVertex,
                       [plate](double) { return plate; });
      });
    }
  }
  throw Error("unknown entity kind");
}

}  // namespace vs
