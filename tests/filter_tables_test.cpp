// Eq. 1 tables against closed forms derived by hand, identities, and an
// independent cubature (cylindrical coordinates instead of spherical shells).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/filters/eq1_integrator.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/filters/filter.h"
#include "volsample/filters/quadrature.h"

namespace vs {
namespace {

// --- Closed forms (derivations in docs/MODELS.md) ---------------------------
// With x = |s|/R, the half-space profile is D(s) = 1/2 - sgn(s) F(x) and the
// thin-plane profile (the filter's 1D marginal) is p(z):
//   bartlett: F = x - x³ + x⁴/2          p = (1 - 3x² + 2x³) / R
//   box:      F = (3x - x³) / 4          p = 3 (1 - x²) / (4R)
//   gaussian: F = 2πcσ²[σ√(π/2) erf(|s|/(σ√2)) - |s| e^{-R²/2σ²}],
//             p = 2πcσ²(e^{-z²/2σ²} - e^{-R²/2σ²}),
//             1/c = 4πσ³[√(π/2) erf(R/(σ√2)) - (R/σ) e^{-R²/2σ²}]
double gaussNorm(double R, double s) {
  return 1.0 / (4 * kPi * s * s * s *
                (std::sqrt(kPi / 2) * std::erf(R / (s * std::sqrt(2.0))) -
                 (R / s) * std::exp(-R * R / (2 * s * s))));
}

double closedHalfSpace(Kernel k, double R, double sigma, double s) {
  const double x = std::min(std::abs(s) / R, 1.0), sg = s < 0 ? -1.0 : 1.0;
  double F = 0;
  switch (k) {
    case Kernel::Bartlett:
      F = x - x * x * x + 0.5 * x * x * x * x;
      break;
    case Kernel::Box:
      F = (3 * x - x * x * x) / 4;
      break;
    case Kernel::Gaussian: {
      const double c = gaussNorm(R, sigma), u = std::min(std::abs(s), R);
      F = 2 * kPi * c * sigma * sigma *
          (sigma * std::sqrt(kPi / 2) * std::erf(u / (sigma * std::sqrt(2.0))) -
           u * std::exp(-R * R / (2 * sigma * sigma)));
      break;
    }
    case Kernel::Cell:  // no radial profile (the cases below are radial kernels only)
      break;
  }
  return 0.5 - sg * F;
}

double closedPlane(Kernel k, double R, double sigma, double z) {
  const double x = std::abs(z) / R;
  if (x >= 1) return 0;
  switch (k) {
    case Kernel::Bartlett:
      return (1 - 3 * x * x + 2 * x * x * x) / R;
    case Kernel::Box:
      return 3 * (1 - x * x) / (4 * R);
    case Kernel::Gaussian:
      return 2 * kPi * gaussNorm(R, sigma) * sigma * sigma *
             (std::exp(-z * z / (2 * sigma * sigma)) - std::exp(-R * R / (2 * sigma * sigma)));
    case Kernel::Cell:
      break;
  }
  return 0;
}

struct FilterCase {
  Kernel kernel;
  double radius;
};

class TablesByFilter : public ::testing::TestWithParam<FilterCase> {};

TEST_P(TablesByFilter, HalfSpaceMatchesClosedForm) {
  const FilterSpec spec{GetParam().kernel, GetParam().radius, 0.0};
  const Filter f(spec);
  const Eq1Tables t(f);
  const double R = f.radius();
  double worst = 0;
  for (int i = -600; i <= 600; ++i) {
    const double s = R * i / 500.0;
    const double ref = closedHalfSpace(f.kernel(), R, f.sigma(), s);
    worst = std::max(worst, std::abs(t.halfSpace()(s) - ref));
    EXPECT_NEAR(t.halfSpaceDirect(s), ref, 1e-9) << "s=" << s;
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(t.halfSpace().maxError(), 1e-6);
}

TEST_P(TablesByFilter, HalfSpaceSymmetry) {
  const Filter f({GetParam().kernel, GetParam().radius, 0.0});
  const Eq1Tables t(f);
  EXPECT_NEAR(t.halfSpace()(0.0), 0.5, 1e-7);
  EXPECT_FLOAT_EQ(t.halfSpace()(-f.radius() - 1), 1.0f);
  EXPECT_FLOAT_EQ(t.halfSpace()(f.radius() + 1), 0.0f);
  for (double s = 0.01; s < f.radius(); s += 0.173)
    EXPECT_NEAR(t.halfSpace()(-s), 1.0 - t.halfSpace()(s), 1e-6) << s;
}

TEST_P(TablesByFilter, ThinPlaneMatchesClosedForm) {
  const Filter f({GetParam().kernel, GetParam().radius, 0.0});
  const Eq1Tables t(f);
  for (double z = -f.radius(); z <= f.radius(); z += 0.01)
    EXPECT_NEAR(t.planeMarginal()(z), closedPlane(f.kernel(), f.radius(), f.sigma(), z), 1e-6) << z;
}

TEST_P(TablesByFilter, SlabIsDifferenceOfHalfSpacesAndThinLimitIsThePlaneProfile) {
  const Filter f({GetParam().kernel, GetParam().radius, 0.0});
  const Eq1Tables t(f);
  const auto slab = t.slab(1.0);
  for (double s = -0.5; s < f.radius(); s += 0.05)
    EXPECT_NEAR((*slab)(s), t.halfSpace()(s) - t.halfSpace()(s + 1.0), 2e-6);
  const double eps = 1e-3;
  const auto thin = t.slab(eps);
  for (double z = 0.05; z < f.radius() - 0.05; z += 0.1)
    EXPECT_NEAR((*thin)(z - eps / 2) / eps, t.planeMarginal()(z), 1e-3) << z;
}

TEST_P(TablesByFilter, DeepInsideIsExactlyOne) {
  const Filter f({GetParam().kernel, GetParam().radius, 0.0});
  const Eq1Tables t(f);
  EXPECT_NEAR(t.radialMass()(f.radius()), 1.0, 1e-9);
  EXPECT_FLOAT_EQ((*t.sphere(10.0))(-f.radius()), 1.0f);
  EXPECT_FLOAT_EQ((*t.tube(10.0))(-f.radius()), 1.0f);
  EXPECT_FLOAT_EQ((*t.sphere(10.0))(f.radius()), 0.0f);
}

// Independent cubature of Eq. 1 for a ball of radius a whose centre lies rho
// along +z: rings around the z axis are wholly inside or outside the ball, so
// D = ∫ dz ∫ du 2πu h(√(u²+z²)) over u² + (z - rho)² <= a², with Gauss-Legendre
// in z and in u (cylindrical coordinates; the tables use spherical shells).
double sphereByCylindricalCubature(const Filter& f, double a, double rho) {
  const double R = f.radius();
  static const auto nodes = gaussLegendre(64);
  auto gl = [&](double lo, double hi, auto&& g) {
    double s = 0;
    for (auto [x, w] : nodes) s += w * g(0.5 * (lo + hi) + 0.5 * (hi - lo) * x);
    return 0.5 * (hi - lo) * s;
  };
  const double zlo = std::max(-R, rho - a), zhi = std::min(R, rho + a);
  if (zhi <= zlo) return 0;
  // Split z where the u limit switches between the filter ball and the sphere.
  std::vector<double> zs = {zlo, zhi};
  if (rho > 1e-12) {
    const double zc = (R * R - a * a + rho * rho) / (2 * rho);
    if (zc > zlo && zc < zhi) zs.push_back(zc);
  }
  std::sort(zs.begin(), zs.end());
  double total = 0;
  for (std::size_t i = 0; i + 1 < zs.size(); ++i) {
    total += gl(zs[i], zs[i + 1], [&](double z) {
      const double umax =
          std::sqrt(std::max(0.0, std::min(R * R - z * z, a * a - (z - rho) * (z - rho))));
      return gl(0, umax, [&](double u) { return 2 * kPi * u * f.weight(std::hypot(u, z)); });
    });
  }
  return total;
}

TEST_P(TablesByFilter, SphereTableMatchesIndependentCubature) {
  const Filter f({GetParam().kernel, GetParam().radius, 0.0});
  const Eq1Tables t(f);
  for (double a : {1.0, 2.5, 6.0, 30.0}) {
    const auto table = t.sphere(a);
    EXPECT_LT(table->maxError(), 1e-6) << a;
    for (double s = std::max(-a, -f.radius()); s <= f.radius(); s += 0.0731) {
      const double ref = sphereByCylindricalCubature(f, a, a + s);
      EXPECT_NEAR((*table)(s), ref, 2e-6) << "a=" << a << " s=" << s;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllKernels, TablesByFilter,
                         ::testing::Values(FilterCase{Kernel::Bartlett, 3.0},
                                           FilterCase{Kernel::Box, 3.0},
                                           FilterCase{Kernel::Gaussian, 3.0},
                                           FilterCase{Kernel::Bartlett, 1.5}));

TEST(Tables, SphereTableAgreesWithMonteCarlo) {
  // A third, statistical check of Eq. 1 for a sphere: uniform points in the
  // filter ball weighted by h(r).
  const Filter f({Kernel::Bartlett, 3.0, 0.0});
  const Eq1Tables t(f);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> U(-3, 3);
  const double a = 4.0, rho = 4.5;
  const int N = 400000;
  double sum = 0;
  int n = 0;
  while (n < N) {
    const Vec3 q(U(rng), U(rng), U(rng));
    const double r = glm::length(q);
    if (r > 3) continue;
    ++n;
    if (glm::length(q - Vec3(0, 0, rho)) <= a) sum += f.weight(r);
  }
  const double mc = sum / N * (4.0 / 3.0 * kPi * 27.0);
  EXPECT_NEAR((*t.sphere(a))(rho - a), mc, 3e-3);
}

TEST(Tables, TubeMatchesIndependentCubature) {
  // Tube of radius a along y: D(rho) = ∫∫_{disk ∩ ...} q(√(x²+z²)) dx dz with
  // q the line marginal; integrate x, z by a fine midpoint rule.
  const Filter f({Kernel::Bartlett, 3.0, 0.0});
  const Eq1Tables t(f);
  const double a = 2.0;
  for (double rho : {0.0, 1.0, 2.0, 3.5}) {
    const int n = 600;
    const double h = 6.0 / n;
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < n; ++k) {
        const double x = -3 + (i + 0.5) * h, z = -3 + (k + 0.5) * h;
        const double u2 = x * x + z * z;
        if (u2 >= 9 || (x - rho) * (x - rho) + z * z > a * a) continue;
        // Line integral of the filter along y at distance u (closed form for Bartlett).
        const double u = std::sqrt(u2), L = std::sqrt(9 - u2);
        const double c = 3 / (kPi * 27);
        // ∫_{-L}^{L} (1 - √(u²+y²)/3) dy = 2L - (1/3)[L√(u²+L²) + u² asinh(L/u)]
        const double ln = u > 0 ? u2 * std::asinh(L / u) : 0.0;
        sum += c * (2 * L - (L * 3 + ln) / 3) * h * h;
      }
    }
    EXPECT_NEAR((*t.tube(a))(rho - a), sum, 2e-3) << rho;
  }
}

TEST(Tables, EntityTablesStartAtTheirSolidAngle) {
  const Filter f({Kernel::Bartlett, 3.0, 0.0});
  const Eq1Tables t(f);
  // On the edge of a wedge of dihedral angle α the filter sees α / 2π of itself.
  EXPECT_NEAR((*t.entity({EntityKind::SolidEdge, kPi / 2}))(0.0), 0.25, 5e-4);
  EXPECT_NEAR((*t.entity({EntityKind::SolidEdge, kPi / 3}))(0.0), 1.0 / 6.0, 5e-4);
  EXPECT_NEAR((*t.entity({EntityKind::SolidVertex, 0.0}))(0.0), 0.125, 5e-4);
  const double beta = 0.5;
  EXPECT_NEAR((*t.entity({EntityKind::SolidVertex, beta}))(0.0), (1 - std::cos(beta)) / 2, 5e-4);
  // A plate's edge sees half of the plate; a reflex corner of 270° sees 3/4.
  const double plate = t.halfSpace()(-0.5) - t.halfSpace()(0.5);
  EXPECT_NEAR((*t.entity({EntityKind::PlateEdge, 1.0}))(0.0), plate / 2, 5e-4);
  EXPECT_NEAR((*t.entity({EntityKind::PlateVertex, 1.0, kPi / 2}))(0.0), plate / 4, 5e-4);
  EXPECT_NEAR((*t.entity({EntityKind::PlateVertex, 1.0, 1.5 * kPi}))(0.0), plate * 0.75, 5e-4);
  // Beyond the filter radius nothing is seen.
  EXPECT_NEAR((*t.entity({EntityKind::SolidEdge, kPi / 2}))(3.0), 0.0, 1e-6);
}

TEST(Tables, WedgeObeysInclusionExclusion) {
  // Two complementary quarter spaces make a half space: Q(x, y) + Q(-x, y) = H(y).
  // Checked with the numerical integrator on points off the bisector.
  const Filter f({Kernel::Bartlett, 3.0, 0.0});
  const Eq1Tables t(f);
  struct Quarter final : public Shape {
    double sx;
    explicit Quarter(double s) : sx(s) {}
    Aabb bounds() const override { return {Vec3(-1e9), Vec3(1e9)}; }
    double signedDistance(const Vec3& p) const override {
      const double dx = sx * p.x, dy = p.y;
      if (dx > 0 && dy > 0) return std::hypot(dx, dy);
      return std::max(dx, dy);
    }
    std::vector<EntityClass> entityClasses() const override { return {{}}; }
    EntityHit nearestEntity(const Vec3& p) const override { return {0, signedDistance(p)}; }
    LocalShape localShape(const Vec3&, double) const override { return {}; }
    void rayIntervals(const Vec3& o, const Vec3& d, double tmax, IntervalList& out) const override {
      out.clear();
      double t0 = 0, t1 = tmax;
      auto clip = [&](double n, double c) {  // n*t + c <= 0
        if (std::abs(n) < 1e-300) {
          if (c > 0) t1 = -1;
        } else if (n > 0) {
          t1 = std::min(t1, -c / n);
        } else {
          t0 = std::max(t0, -c / n);
        }
      };
      clip(sx * d.x, sx * o.x);
      clip(d.y, o.y);
      if (t1 > t0) out.push_back({t0, t1});
    }
  };
  const Quarter left(1.0), right(-1.0);
  for (auto [x, y] : {std::pair{0.7, 0.3}, {1.5, -0.8}, {0.2, 1.9}, {-1.1, 0.4}}) {
    const Vec3 p(x, y, 0.25);
    const double sum = t.integrator().density(left, p, 1.0) + t.integrator().density(right, p, 1.0);
    EXPECT_NEAR(sum, t.halfSpace()(y), 1e-3) << x << "," << y;
  }
}

TEST(Filter, RejectsBadParameters) {
  EXPECT_THROW(Filter({Kernel::Bartlett, 0.0, 0.0}), Error);
  EXPECT_THROW(Filter({Kernel::Bartlett, -1.0, 0.0}), Error);
  EXPECT_THROW(Filter({Kernel::Bartlett, std::nan(""), 0.0}), Error);
  EXPECT_THROW(Filter({Kernel::Gaussian, 3.0, std::numeric_limits<double>::infinity()}), Error);
  EXPECT_THROW(parseKernel("lanczos"), Error);
  EXPECT_EQ(Filter({Kernel::Gaussian, 3.0, 0.0}).sigma(), 1.5);
}

TEST(Tables, OctantIsExactOnItsIdentities) {
  // Box corner by signed distances: O(0,0,0) = 1/8, O(a,b,c) + O(-a,b,c) = Q(b,c),
  // symmetric in its arguments, and a far plane leaves the quadrant.
  for (const FilterSpec& spec : {FilterSpec{}, FilterSpec{Kernel::Gaussian, 2.0, 0.0}}) {
    const Filter f(spec);
    const Eq1Tables t(f);
    const double R = f.radius();
    EXPECT_NEAR(t.octantDirect(0, 0, 0), 0.125, 1e-7);
    EXPECT_NEAR(t.octantDirect(-R, -R, -R), 1.0, 1e-7);
    for (double a : {-1.7, -0.3, 0.0, 0.8, 2.1}) {
      for (double b : {-0.9, 0.4, 1.3}) {
        for (double c : {-1.2, 0.2, 1.6}) {
          const double sum = t.octantDirect(a, b, c) + t.octantDirect(-a, b, c);
          EXPECT_NEAR(sum, t.quadrantDirect(b, c), 1e-6) << a << "," << b << "," << c;
          EXPECT_NEAR(t.octantDirect(a, b, c), t.octantDirect(c, a, b), 1e-6);
        }
        EXPECT_NEAR(t.octantDirect(a, b, -R), t.quadrantDirect(a, b), 1e-6);
      }
    }
  }
}

}  // namespace
}  // namespace vs

namespace vs {
namespace {

// The quadrant by an independent cubature, in Cartesian coordinates of the
// cross-section with the Bartlett line marginal in closed form (R = 3):
// Q(a,b) = ∫∫_{x <= -a, y <= -b, x²+y² <= 9} q(√(x²+y²)) dx dy.
double quadrantByCartesianCubature(double a, double b) {
  static const auto gl = gaussLegendre(64);
  const double c = 3 / (kPi * 27);
  auto q = [&](double u2) {
    const double L = std::sqrt(std::max(0.0, 9 - u2)), u = std::sqrt(u2);
    return c * (2 * L - (3 * L + (u > 0 ? u2 * std::asinh(L / u) : 0.0)) / 3);
  };
  auto integrate = [&](double lo, double hi, auto&& g) {
    double sum = 0;
    if (hi <= lo) return 0.0;
    // Smoothstep substitution: the integrands have square-root edges at the disk.
    for (auto [x, w] : gl) {
      const double t = 0.5 * (x + 1), s = lo + (hi - lo) * t * t * (3 - 2 * t);
      sum += 0.5 * w * g(s) * (hi - lo) * 6 * t * (1 - t);
    }
    return sum;
  };
  const double xhi = std::min(-a, 3.0);
  std::vector<double> xs = {-3.0, xhi};
  if (std::abs(b) < 3 && -std::sqrt(9 - b * b) < xhi) xs.push_back(-std::sqrt(9 - b * b));
  if (std::abs(b) < 3 && std::sqrt(9 - b * b) < xhi) xs.push_back(std::sqrt(9 - b * b));
  std::sort(xs.begin(), xs.end());
  double total = 0;
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    total += integrate(std::max(-3.0, xs[i]), std::min(xhi, xs[i + 1]), [&](double x) {
      const double ymax = std::sqrt(std::max(0.0, 9 - x * x));
      return integrate(-ymax, std::min(-b, ymax), [&](double y) { return q(x * x + y * y); });
    });
  }
  return total;
}

TEST(Tables, QuadrantIsExactOnItsIdentities) {
  // Box edge (two perpendicular half-spaces) by signed distances a, b:
  // Q(a,b) + Q(-a,b) = H(b); Q(a,b) = Q(b,a); Q(0,0) = 1/4; far inside = 1.
  const Filter f({Kernel::Bartlett, 3.0, 0.0});
  const Eq1Tables t(f);
  const DensityTable2D& Q = t.quadrant();
  EXPECT_LT(Q.maxError(), 5e-5);  // bilinear on a 193² grid
  EXPECT_NEAR(Q(0, 0), 0.25, 1e-6);
  EXPECT_FLOAT_EQ(Q(-3, -3), 1.0f);
  EXPECT_FLOAT_EQ(Q(3, -1), 0.0f);
  for (double a = -2.9; a < 3; a += 0.37) {
    for (double b = -2.9; b < 3; b += 0.41) {
      EXPECT_NEAR(t.quadrantDirect(a, b) + t.quadrantDirect(-a, b), t.halfSpace()(b), 1e-6);
      EXPECT_NEAR(Q(a, b), Q(b, a), 1e-6);
      EXPECT_NEAR(Q(a, b), t.quadrantDirect(a, b), 5e-5);
      EXPECT_NEAR(t.quadrantDirect(a, b), quadrantByCartesianCubature(a, b), 2e-6) << a << "," << b;
      // Far from one plane it is the other's half-space.
      EXPECT_NEAR(t.quadrantDirect(-3.0, b), t.halfSpace()(b), 1e-6);
    }
  }
}

// The filter registry is the one list of kernels: in order, each parses by
// its name and names itself, has help, says whether sigma applies (and the
// filter's key depends on sigma exactly then), and its weight, from the
// entry's shape and normalization, integrates to 1 over the ball and is 0
// beyond it.
TEST(FilterRegistry, EveryKernelParsesNormalizesAndTheErrorListsThemAll) {
  std::vector<std::string> names;
  for (const KernelInfo& info : kernelInfos()) {
    SCOPED_TRACE(std::string(info.name));
    names.emplace_back(info.name);
    EXPECT_EQ(parseKernel(info.name), info.kernel);
    EXPECT_EQ(kernelName(info.kernel), info.name);
    EXPECT_FALSE(info.help.empty());
    const Filter a({info.kernel, 2.5, 0.8}), b({info.kernel, 2.5, 1.1});
    EXPECT_EQ(a.info().name, info.name);
    EXPECT_EQ(a.key() != b.key(), info.takesSigma);
    if (!info.radial) {
      // The voxel's own cell (partial volumes): no h(r), and asking fails loudly.
      EXPECT_EQ(info.kernel, Kernel::Cell);
      EXPECT_FALSE(info.takesSigma);
      EXPECT_THROW(a.weight(0.0), Error);
      EXPECT_THROW(a.weight(10.0), Error);
      continue;
    }
    for (const Filter& f : {a, b}) {
      // Composite Simpson over [0, R] of 4π r² h(r).
      const double R = f.radius();
      const int steps = 4000;
      double sum = 0.0;
      for (int i = 0; i <= steps; ++i) {
        const double r = R * i / steps;
        const double w = (i == 0 || i == steps) ? 1.0 : (i % 2 ? 4.0 : 2.0);
        sum += w * 4.0 * kPi * r * r * f.weight(r);
      }
      EXPECT_NEAR(sum * R / steps / 3.0, 1.0, 1e-9);
      EXPECT_EQ(f.weight(R * 1.0001), 0.0);
      EXPECT_EQ(f.weight(-0.1), 0.0);
      EXPECT_GT(f.weight(0.0), f.weight(R) - 1e-15);
    }
  }
  EXPECT_EQ(names, (std::vector<std::string>{"bartlett", "box", "gaussian", "cell"}));
  try {
    parseKernel("lanczos");
    FAIL() << "parseKernel accepted an unknown name";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected bartlett, box, gaussian or cell"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace vs
