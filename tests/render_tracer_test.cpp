// The discrete ray tracer (issue 4): camera conventions, the trilinear sampler
// and its gradients, the skip grid's DDA, Fig. 4's intersection against
// analytic spheres and planes, bisection, normals, soft shadows and coverage.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>

#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/io/nrrd.h"
#include "volsample/io/pfm.h"
#include "volsample/io/png.h"
#include "volsample/render/accuracy.h"
#include "volsample/render/camera.h"
#include "volsample/render/coverage.h"
#include "volsample/render/discrete_tracer.h"
#include "volsample/render/render.h"
#include "volsample/render/sampler.h"
#include "volsample/render/skip_grid.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {
namespace {

namespace fs = std::filesystem;
constexpr double kInf = std::numeric_limits<double>::infinity();

// --- Camera ------------------------------------------------------------------------

TEST(Camera, OrthographicRaysAndProjectionFollowTheSpec) {
  const Camera cam = Camera::fromJson(nlohmann::json::parse(
      R"({"type": "orthographic", "eye": [10, -20, 5], "look_at": [10, 0, 5], "up": [0, 0, 1],
          "width": 40})"));
  // forward +y, right +x, true_up +z; pixel (0, 0) of 80x40: sx = -0.49375, sy = 0.4875.
  const Ray r = cam.pixelRay(0, 0, 80, 40);
  EXPECT_NEAR(r.origin.x, 10 - 0.49375 * 40, 1e-12);
  EXPECT_NEAR(r.origin.y, -20, 1e-12);
  EXPECT_NEAR(r.origin.z, 5 + 0.4875 * 40 * 40 / 80, 1e-12);
  EXPECT_NEAR(glm::length(r.dir - Vec3(0, 1, 0)), 0.0, 1e-15);
  // A known point: x = 20 is sx = 0.25 (px 60); z = 0 is sy = -0.25 (py 30).
  const auto p = cam.project(Vec3(20, 3, 0), 80, 40);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x, 60.0, 1e-12);
  EXPECT_NEAR(p->y, 30.0, 1e-12);
  // Every pixel's ray passes through the point projecting to its centre.
  const Ray q = cam.pixelRay(59, 29, 80, 40);
  const auto c = cam.project(q.at(7.0), 80, 40);
  EXPECT_NEAR(c->x, 59.5, 1e-9);
  EXPECT_NEAR(c->y, 29.5, 1e-9);
  EXPECT_DOUBLE_EQ(cam.pixelWidthAt(q, 100.0, 80, 40), 0.5);
  // Pinhole: a pixel spans 2 tan(fov/2) / H per unit of depth along forward.
  const Camera pin(Camera::Type::Pinhole, Vec3(0.0), Vec3(0, 10, 0), Vec3(0, 0, 1), 90.0);
  const Ray c0 = pin.pixelRay(50, 25, 100, 50);
  EXPECT_NEAR(pin.pixelWidthAt(c0, 10.0, 100, 50), 10.0 * glm::dot(c0.dir, pin.forward()) * 2 / 50,
              1e-12);
}

TEST(Camera, PinholeRaysAndProjectionFollowTheSpec) {
  const Camera cam = Camera::fromJson(nlohmann::json::parse(
      R"({"type": "pinhole", "eye": [0, 0, 0], "look_at": [0, 10, 0], "fov_deg": 90})"));
  // up defaults to +z. Pixel (150, 25) of 200x100: sx = 0.2525, sy = 0.245, tan(45°) = 1:
  // direction forward + right * sx * 2 * (W/H) + up * sy * 2.
  const Ray r = cam.pixelRay(150, 25, 200, 100);
  EXPECT_EQ(r.origin, Vec3(0.0));
  const Vec3 expect = glm::normalize(Vec3(0.2525 * 4, 1, 0.245 * 2));
  EXPECT_NEAR(glm::length(r.dir - expect), 0.0, 1e-12);
  const auto p = cam.project(Vec3(0.2525 * 40, 10, 0.245 * 20), 200, 100);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x, 150.5, 1e-9);
  EXPECT_NEAR(p->y, 25.5, 1e-9);
  EXPECT_FALSE(cam.project(Vec3(0, -1, 0), 200, 100)) << "behind the eye";
  // The image centre is the look_at direction.
  EXPECT_NEAR(glm::length(cam.generate(100, 50, 200, 100).dir - Vec3(0, 1, 0)), 0.0, 1e-12);
}

void expectCameraError(const std::string& json, const std::string& needle) {
  try {
    Camera::fromJson(nlohmann::json::parse(json));
    ADD_FAILURE() << "no error for " << json;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Camera, BadInputNamesTheKey) {
  expectCameraError(R"({"type": "pinhole", "eye": [0,0,0], "look_at": [0,1,0], "fov_deg": 190})",
                    "camera.fov_deg: must be in (0, 180)");
  expectCameraError(R"({"type": "pinhole", "eye": [0,0,0], "look_at": [0,0,5]})",
                    "camera: up must not be zero or parallel");
  expectCameraError(R"({"type": "pinhole", "eye": [0,0,0], "look_at": [0,1,0], "fov": 40})",
                    "camera.fov: unknown key");
  expectCameraError(R"({"type": "orthographic", "look_at": [0,1,0], "width": 3})",
                    "camera: missing required key 'eye'");
  expectCameraError(R"({"type": "orthographic", "eye": [0,0,0], "look_at": [0,1,0], "width": -3})",
                    "camera.width: must be positive");
  expectCameraError(R"({"type": "fisheye", "eye": [0,0,0], "look_at": [0,1,0]})",
                    "camera.type: unknown camera type 'fisheye'");
  expectCameraError(R"({"type": "pinhole", "eye": [0,0,0], "look_at": [0,0,0]})",
                    "camera.look_at: must differ from eye");
}

// --- Sampler and skip grid ---------------------------------------------------------------

// A float32 volume holding D(i, j, k) = f(i, j, k).
template <class F>
Volume fieldVolume(const Grid& g, F&& f) {
  Volume v(g, DType::Float32);
  float* d = v.as<float>();
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) d[g.linear(i, j, k)] = float(f(i, j, k));
  return v;
}

TEST(Sampler, TrilinearCubicAndEveryGradientAreExactOnALinearField) {
  Grid g;
  g.dims = {10, 9, 8};
  g.origin = Vec3(1, 2, 3);
  g.spacing = Vec3(1.0, 0.5, 2.0);
  const Volume v =
      fieldVolume(g, [](auto i, auto j, auto k) { return 0.01 * (i + 2 * j + 3 * k); });
  const VolumeSampler s(v);
  const Vec3 grad(0.01 / 1.0, 0.02 / 0.5, 0.03 / 2.0);  // dD/dworld
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int n = 0; n < 200; ++n) {
    // Inside by 2 voxels, so the 4^3 cubic stencil and the ±1 differences stay in the grid.
    const Vec3 ijk(2 + U(rng) * 5, 2 + U(rng) * 4, 2 + U(rng) * 3);
    const double expect = 0.01 * (ijk.x + 2 * ijk.y + 3 * ijk.z);
    const Vec3 p = g.worldFromIndex(ijk);
    EXPECT_NEAR(s.at(p), expect, 1e-6);
    EXPECT_NEAR(s.cubicAt(p), expect, 1e-6);
    EXPECT_NEAR(s.cubicAt(p, true), expect, 1e-6);
    for (GradientMethod m :
         {GradientMethod::Central, GradientMethod::CatmullRom, GradientMethod::BSpline})
      EXPECT_NEAR(glm::length(s.gradient(p, m) - grad), 0.0, 1e-6) << gradientMethodName(m);
  }
  // Outside the grid the voxels read 0: halfway out of the last voxel, half its value.
  EXPECT_EQ(s.voxel(-1, 0, 0), 0.0);
  EXPECT_EQ(s.voxel(10, 0, 0), 0.0);
  EXPECT_NEAR(s.atIndex(Vec3(9.5, 0, 0)), 0.5 * 0.01 * 9, 1e-7);
  EXPECT_EQ(s.atIndex(Vec3(10.5, 3, 3)), 0.0);
  EXPECT_EQ(s.atIndex(Vec3(-1.5, 3, 3)), 0.0);
}

TEST(SkipGrid, BrickMaximaBoundEverySampleAndTheDdaVisitsBricksInOrder) {
  Grid g;
  g.dims = {21, 17, 13};
  g.spacing = Vec3(1.0, 1.5, 0.75);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> val(0, 255);
  Volume v(g, DType::UInt8);
  for (std::size_t i = 0; i < v.byteSize(); ++i) v.data()[i] = (i % 7 == 0) ? val(rng) : 0;
  const VolumeSampler s(v);
  const SkipGrid skip(s, 4);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int visited = 0;
  for (int n = 0; n < 200; ++n) {
    Ray r;
    r.origin = g.worldFromIndex(Vec3(10, 8, 6)) + Vec3(U(rng), U(rng), U(rng)) * 40.0;
    r.dir = glm::normalize(g.worldFromIndex(Vec3(10, 8, 6)) + Vec3(U(rng), U(rng), U(rng)) * 8.0 -
                           r.origin);
    if (n % 10 == 0) r.dir = Vec3(0, 0, r.origin.z > 4 ? -1 : 1);  // axis-parallel rays too
    double c0 = 0.0, c1 = kInf;
    const bool inside = skip.clip(r, c0, c1);
    double last = -1.0;
    skip.traverse(r, 0.0, kInf, [&](double a, double b, float lo, float hi) {
      ++visited;
      if (last >= 0.0) {
        EXPECT_NEAR(a, last, 1e-9) << "bricks must be contiguous along the ray";
      }
      EXPECT_LE(a, b);
      last = b;
      for (int k = 0; k <= 8; ++k) {
        const double d = s.at(r.at(a + (b - a) * k / 8.0));
        EXPECT_LE(d, double(hi) + 1e-12);
        EXPECT_GE(d, double(lo) - 1e-12);
      }
      return true;
    });
    if (inside) {
      EXPECT_NEAR(last, c1, 1e-9) << "the walk ends where the ray leaves the domain";
    }
  }
  EXPECT_GT(visited, 500);
}

// --- Discrete intersection -----------------------------------------------------------------

// One object voxelized on a cubic grid of side n (spacing 1).
struct Voxelized {
  Scene scene;
  VoxelizeResult result;
  std::unique_ptr<VolumeSampler> sampler;
};

std::unique_ptr<Voxelized> voxelizeOne(int n, const std::string& object, DType dtype,
                                       Model model = Model::Distance) {
  auto v = std::make_unique<Voxelized>();
  v->scene = parseScene("{\"grid\": {\"dims\": [" + std::to_string(n) + ", " + std::to_string(n) +
                            ", " + std::to_string(n) + "]}, \"objects\": [" + object + "]}",
                        "test");
  VoxelizeOptions o;
  o.dtype = dtype;
  o.model = model;
  v->result = voxelize(v->scene.grid, v->scene.objects, o);
  v->sampler = std::make_unique<VolumeSampler>(v->result.volume);
  return v;
}

DiscreteTracer tracerFor(const Voxelized& v, DiscreteTracerOptions o = {}) {
  std::vector<const Shape*> shapes;
  std::vector<double> thr;
  for (std::size_t i = 0; i < v.scene.objects.size(); ++i) {
    shapes.push_back(v.scene.objects[i].shape.get());
    thr.push_back(v.result.objects[i].surfaceDensity);
  }
  return DiscreteTracer(*v.sampler, shapes, thr, o);
}

const Vec3 kC(23.6, 24.3, 23.9);
constexpr double kR = 14.0;
const char* kSphere = R"({"type": "sphere", "center": [23.6, 24.3, 23.9], "radius": 14})";

// Rays from far outside aimed within `impact` of the sphere's centre.
std::vector<Ray> raysAtSphere(int count, double impact, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N;
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<Ray> out;
  while (int(out.size()) < count) {
    const Vec3 d = glm::normalize(Vec3(N(rng), N(rng), N(rng)));
    Vec3 off(U(rng), U(rng), U(rng));
    off -= d * glm::dot(off, d);
    if (glm::length(off) > 1.0) continue;
    out.push_back({kC + off * impact - d * 30.0, d});
  }
  return out;
}

double exactSphereT(const Ray& r) {
  const Vec3 oc = r.origin - kC;
  const double b = glm::dot(oc, r.dir), c = glm::dot(oc, oc) - kR * kR;
  return -b - std::sqrt(b * b - c);
}

TEST(DiscreteTracer, FindsTheAnalyticSphereWithinTolerance) {
  // Stated tolerance: 0.06 voxel along the ray for rays up to 0.8 radii off centre
  // (docs/RENDER.md: the trilinear 0.5 level sits ~1/(4r) voxel inside the sphere).
  for (DType dt : {DType::Float32, DType::UInt8}) {
    const auto v = voxelizeOne(48, kSphere, dt);
    const DiscreteTracer tr = tracerFor(*v);
    TraceCounters c;
    double maxErr = 0.0;
    for (const Ray& r : raysAtSphere(300, 0.8 * kR, 11)) {
      const TraceResult h = tr.trace(r, 0.0, kInf, false, false, c);
      ASSERT_TRUE(h.hit);
      EXPECT_EQ(h.object, 0);
      maxErr = std::max(maxErr, std::abs(h.t - exactSphereT(r)));
    }
    EXPECT_LT(maxErr, 0.06) << dtypeName(dt);
    // A ray missing by 4 voxels (beyond the filter's reach) misses.
    const Ray miss{kC + Vec3(0, 0, kR + 4.0) - Vec3(30, 0, 0), Vec3(1, 0, 0)};
    EXPECT_FALSE(tr.trace(miss, 0.0, kInf, false, false, c).hit);
  }
}

TEST(DiscreteTracer, FindsAPlaneWithinTolerance) {
  // The top face z = 20.3 of a large box; rays from above at up to 70° from the normal.
  const auto v = voxelizeOne(
      40, R"({"type": "box", "min": [-10, -10, -10], "max": [50, 50, 20.3]})", DType::Float32);
  const DiscreteTracer tr = tracerFor(*v);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  TraceCounters c;
  for (int n = 0; n < 200; ++n) {
    const double theta = std::abs(U(rng)) * 70.0 * kPi / 180.0, phi = U(rng) * kPi;
    const Vec3 d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                 -std::cos(theta));
    const Vec3 target(20 + 5 * U(rng), 20 + 5 * U(rng), 20.3);
    const Ray r{target - d * (15.0 / std::cos(theta)), d};
    const TraceResult h = tr.trace(r, 0.0, kInf, false, false, c);
    ASSERT_TRUE(h.hit);
    EXPECT_NEAR(h.position.z, 20.3, 0.01);
    const Vec3 nrm = tr.normal(h.position, 0);
    EXPECT_LT(std::acos(std::min(1.0, nrm.z)) * 180 / kPi, 0.05) << "plane normal";
  }
}

TEST(DiscreteTracer, BisectionConverges) {
  // Coarse steps (2 voxels), so the binary search has the work to do: each
  // level halves the bracket around the trilinear crossing.
  const auto v = voxelizeOne(48, kSphere, DType::Float32);
  const auto rays = raysAtSphere(100, 0.7 * kR, 2);
  auto hits = [&](int levels) {
    DiscreteTracerOptions o;
    o.step = 2.0;
    o.bisectionLevels = levels;
    const DiscreteTracer tr = tracerFor(*v, o);
    TraceCounters c;
    std::vector<double> t;
    for (const Ray& r : rays) t.push_back(tr.trace(r, 0.0, kInf, false, false, c).t);
    return t;
  };
  const std::vector<double> converged = hits(30);
  double lastGap = kInf;
  for (int levels : {0, 2, 4, 8, 12}) {
    const std::vector<double> t = hits(levels);
    double gap = 0.0, err = 0.0;
    for (std::size_t i = 0; i < rays.size(); ++i) {
      gap = std::max(gap, std::abs(t[i] - converged[i]));
      err = std::max(err, std::abs(t[i] - exactSphereT(rays[i])));
    }
    // Within the final bracket (2 voxels / 2^levels, a few times more along a
    // slanted ray), and shrinking with every level.
    EXPECT_LT(gap, 2.0 * 2.0 / std::pow(2.0, levels)) << levels << " levels";
    EXPECT_LT(gap, lastGap) << levels << " levels";
    lastGap = gap;
    if (levels >= 8) {
      EXPECT_LT(err, 0.06) << "the converged crossing is on the sphere";
    }
  }
}

double angleDeg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)) * 180.0 / kPi;
}

TEST(DiscreteTracer, SphereNormalsCentralAndTheBetterEstimator) {
  const auto v = voxelizeOne(48, kSphere, DType::UInt8);
  TraceCounters c;
  std::map<GradientMethod, double> mean, worst;
  for (GradientMethod m :
       {GradientMethod::Central, GradientMethod::CatmullRom, GradientMethod::BSpline}) {
    DiscreteTracerOptions o;
    o.normals = m;
    const DiscreteTracer tr = tracerFor(*v, o);
    double sum = 0.0, mx = 0.0;
    const auto rays = raysAtSphere(300, 0.9 * kR, 4);
    for (const Ray& r : rays) {
      const TraceResult h = tr.trace(r, 0.0, kInf, false, false, c);
      const double a = angleDeg(tr.normal(h.position, 0), glm::normalize(h.position - kC));
      sum += a;
      mx = std::max(mx, a);
    }
    mean[m] = sum / rays.size();
    worst[m] = mx;
  }
  // Stated: central (the paper's) within 2.5°, the B-spline gradient within 0.6°.
  EXPECT_LT(worst[GradientMethod::Central], 2.5);
  EXPECT_LT(worst[GradientMethod::CatmullRom], 4.0);
  EXPECT_LT(worst[GradientMethod::BSpline], 0.6);
  EXPECT_LT(mean[GradientMethod::BSpline], 0.5 * mean[GradientMethod::Central]);
}

TEST(DiscreteTracer, SkippingFindsTheSameHitsWithFewerSamples) {
  const auto v = voxelizeOne(48, kSphere, DType::UInt8);
  DiscreteTracerOptions plain;
  plain.skipEmpty = false;
  const DiscreteTracer fast = tracerFor(*v), slow = tracerFor(*v, plain);
  TraceCounters cf, cs;
  for (const Ray& r : raysAtSphere(200, 1.3 * kR, 9)) {
    for (bool near : {false, true}) {
      const TraceResult a = fast.trace(r, 0.0, kInf, false, near, cf);
      const TraceResult b = slow.trace(r, 0.0, kInf, false, near, cs);
      ASSERT_EQ(a.hit, b.hit);
      if (a.hit) {
        EXPECT_NEAR(a.t, b.t, 1e-3);
      }
      EXPECT_NEAR(a.nearRatio, b.nearRatio, 0.02);
    }
  }
  EXPECT_LT(double(cf.samples), 0.6 * double(cs.samples));
}

TEST(DiscreteTracer, PaperModelUsesEachObjectsOwnThreshold) {
  // A sphere's own surface density under the paper model is not 0.5; its hits
  // must still land on the sphere.
  const auto v = voxelizeOne(48, kSphere, DType::Float32, Model::Paper);
  const double tau = v->result.objects[0].surfaceDensity;
  EXPECT_GT(std::abs(tau - 0.5), 0.01);
  const DiscreteTracer tr = tracerFor(*v);
  TraceCounters c;
  for (const Ray& r : raysAtSphere(100, 0.8 * kR, 6)) {
    const TraceResult h = tr.trace(r, 0.0, kInf, false, false, c);
    ASSERT_TRUE(h.hit);
    EXPECT_NEAR(h.t, exactSphereT(r), 0.08);
  }
}

TEST(DiscreteTracer, ShadowRayThroughAFuzzyEdgeGivesPartialLight) {
  const auto v = voxelizeOne(48, kSphere, DType::UInt8);
  const DiscreteTracer tr = tracerFor(*v);
  TraceCounters c;
  // Rays along +x passing the top of the sphere at height d above its surface.
  auto T = [&](double d, bool soft) {
    const Ray r{Vec3(2.0, kC.y, kC.z + kR + d), Vec3(1, 0, 0)};
    return tr.transmittance(r, 44.0, soft, c);
  };
  EXPECT_EQ(T(-2.0, true), 0.0);
  EXPECT_EQ(T(-2.0, false), 0.0);
  EXPECT_EQ(T(5.0, true), 1.0) << "beyond the filter's reach";
  EXPECT_EQ(T(1.0, false), 1.0) << "a hard shadow ray misses";
  const double partial = T(1.0, true);
  EXPECT_GT(partial, 0.05);
  EXPECT_LT(partial, 0.95);
  double last = 0.0;
  for (double d = 0.1; d < 4.0; d += 0.3) {
    const double t = T(d, true);
    EXPECT_GE(t, last - 0.02) << "light grows with the distance from the silhouette, d = " << d;
    last = t;
  }
}

TEST(Coverage, SquareCoverageOfAnEdge) {
  EXPECT_DOUBLE_EQ(squareCoverage(0.0, 1, 0), 0.5);
  EXPECT_DOUBLE_EQ(squareCoverage(0.25, 1, 0), 0.25);
  EXPECT_DOUBLE_EQ(squareCoverage(-0.25, 0, 1), 0.75);
  EXPECT_DOUBLE_EQ(squareCoverage(0.6, 1, 0), 0.0);
  // A diagonal edge through a corner's neighbourhood: the corner triangle.
  const double s = 0.5;  // at 45° the square reaches q.n = sqrt(2)/2
  const double leg = std::sqrt(2.0) / 2 - s;
  EXPECT_NEAR(squareCoverage(s, 1, 1), leg * leg, 1e-12);
  for (double x = -1.0; x <= 1.0; x += 0.05)
    EXPECT_NEAR(squareCoverage(x, 0.3, 0.8) + squareCoverage(-x, 0.3, 0.8), 1.0, 1e-12);
}

// The coverage antialiasing's inverse of the half-space profile: H(distance(D)) = D
// across the band, and the ends of the support for densities at 0 and 1.
TEST(Coverage, ProfileInverseInvertsTheHalfSpaceProfile) {
  const auto tables = Eq1Tables::forFilter(Filter(FilterSpec{}));
  const DensityTable& H = tables->halfSpace();
  const ProfileInverse inverse(H);
  EXPECT_EQ(inverse.distance(1.0), H.x0());
  EXPECT_EQ(inverse.distance(0.0), H.x1());
  EXPECT_NEAR(inverse.distance(0.5), 0.0, 1e-6);
  double last = H.x0();
  for (double d = 0.999; d > 0.001; d -= 0.0137) {
    const double s = inverse.distance(d);
    EXPECT_NEAR(H(s), d, 1e-6) << d;
    EXPECT_GT(s, last) << "decreasing density, increasing distance";
    last = s;
  }
}

}  // namespace
}  // namespace vs
