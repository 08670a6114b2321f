// PolyhedronCells (voxelize/cell_polyhedron.h): exact cell fractions of
// triangulated solids against closed forms and an independent convex
// reference, conservation, block and translation invariance, degenerate
// input; and the shapes' boundaryTriangles() overrides.
#include "volsample/voxelize/cell_polyhedron.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "test_meshes.h"
#include "volsample/core/error.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/shapes/box.h"
#include "volsample/shapes/polygon.h"
#include "volsample/shapes/sphere.h"
#include "volsample/shapes/transformed.h"

namespace vs {
namespace {

using Tris = TriangleList;

Tris fromMesh(const TriangleMesh& m) {
  Tris t;
  for (const auto& f : m.triangles)
    t.push_back({m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]});
  return t;
}

Tris boxTris(const Vec3& lo, const Vec3& hi) { return fromMesh(test::boxMesh(lo, hi)); }

long double signedVolume(const Tris& t) {
  long double v = 0.0L;
  for (const auto& f : t) {
    const long double ax = f[0].x, ay = f[0].y, az = f[0].z, bx = f[1].x, by = f[1].y, bz = f[1].z,
                      cx = f[2].x, cy = f[2].y, cz = f[2].z;
    v += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
  }
  return v / 6.0L;
}

std::vector<double> fillBox(const PolyhedronCells& p, const IndexBox& b) {
  std::vector<double> out(std::size_t(b.voxelCount()));
  p.fill(b, out);
  return out;
}

IndexBox grown(const IndexBox& b, int g) {
  IndexBox r = b;
  for (int a = 0; a < 3; ++a) r.lo[a] -= g, r.hi[a] += g;
  return r;
}

long double sumOf(const std::vector<double>& v) {
  long double s = 0.0L;
  for (double x : v) s += x;
  return s;
}

// ---- An independent reference for convex solids: the cell cube cut by the
// solid's half-spaces, its volume from the vertices on each plane (every
// triple of planes solved, the points inside all of them kept), as the sum of
// (1/3) * distance * area over the faces. Nothing of the column method.
struct Plane {
  Vec3 n;    // outward
  double c;  // n . x <= c inside
};

std::vector<Plane> convexPlanes(const Tris& t) {
  std::vector<Plane> planes;
  for (const auto& f : t) {
    Vec3 n = glm::cross(f[1] - f[0], f[2] - f[0]);
    if (glm::length(n) == 0.0) continue;
    n = glm::normalize(n);
    const double c = glm::dot(n, f[0]);
    bool dup = false;
    for (const Plane& p : planes) dup |= glm::length(p.n - n) < 1e-12 && std::abs(p.c - c) < 1e-12;
    if (!dup) planes.push_back({n, c});
  }
  return planes;
}

double convexCellVolume(std::vector<Plane> planes, const Vec3& centre) {
  for (int a = 0; a < 3; ++a) {
    Vec3 e(0.0);
    e[a] = 1.0;
    for (const Plane& p : {Plane{e, centre[a] + 0.5}, Plane{-e, -(centre[a] - 0.5)}}) {
      bool dup = false;  // a face of the solid on the cell's plane: one face
      for (const Plane& q : planes) dup |= q.n == p.n && std::abs(q.c - p.c) < 1e-12;
      if (!dup) planes.push_back(p);
    }
  }
  const double tol = 1e-11;
  std::vector<Vec3> pts;
  std::vector<std::vector<int>> on(planes.size());
  const int n = int(planes.size());
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c) {
        const Mat3 m = glm::transpose(Mat3(planes[a].n, planes[b].n, planes[c].n));
        const double det = glm::determinant(m);
        if (std::abs(det) < 1e-12) continue;
        const Vec3 x = glm::inverse(m) * Vec3(planes[a].c, planes[b].c, planes[c].c);
        bool inside = true;
        for (const Plane& p : planes) inside &= glm::dot(p.n, x) <= p.c + tol;
        if (!inside) continue;
        const int id = int(pts.size());
        pts.push_back(x);
        for (int q = 0; q < n; ++q)
          if (std::abs(glm::dot(planes[q].n, x) - planes[q].c) <= tol) on[q].push_back(id);
      }
  if (pts.size() < 4) return 0.0;
  Vec3 g(0.0);
  for (const Vec3& p : pts) g += p;
  g /= double(pts.size());
  double vol = 0.0;
  for (int q = 0; q < n; ++q) {
    if (on[q].size() < 3) continue;
    Vec3 fc(0.0);
    for (int id : on[q]) fc += pts[id];
    fc /= double(on[q].size());
    Vec3 u, v;
    const Vec3 nn = planes[q].n;
    u = glm::normalize(std::abs(nn.x) < 0.9 ? glm::cross(nn, Vec3(1, 0, 0))
                                            : glm::cross(nn, Vec3(0, 1, 0)));
    v = glm::cross(nn, u);
    std::vector<std::pair<double, Vec3>> ring;
    for (int id : on[q]) {
      const Vec3 d = pts[id] - fc;
      ring.push_back({std::atan2(glm::dot(d, v), glm::dot(d, u)), pts[id]});
    }
    std::sort(ring.begin(), ring.end(), [](auto& x, auto& y) { return x.first < y.first; });
    double area = 0.0;
    for (std::size_t i = 0; i < ring.size(); ++i)
      area +=
          glm::dot(nn, glm::cross(ring[i].second - fc, ring[(i + 1) % ring.size()].second - fc));
    area *= 0.5;
    vol += (planes[q].c - glm::dot(nn, g)) * area / 3.0;
  }
  return vol;
}

void expectConvexMatches(const Tris& t, double tol = 1e-9) {
  const PolyhedronCells p(t);
  const IndexBox b = grown(p.reach(), 1);
  const std::vector<double> d = fillBox(p, b);
  const std::vector<Plane> planes = convexPlanes(t);
  std::size_t idx = 0, mixed = 0;
  for (std::int64_t k = b.lo[2]; k < b.hi[2]; ++k)
    for (std::int64_t j = b.lo[1]; j < b.hi[1]; ++j)
      for (std::int64_t i = b.lo[0]; i < b.hi[0]; ++i, ++idx) {
        const double ref = convexCellVolume(planes, Vec3(double(i), double(j), double(k)));
        ASSERT_NEAR(d[idx], ref, tol) << "cell " << i << " " << j << " " << k;
        mixed += ref > 1e-6 && ref < 1 - 1e-6;
      }
  EXPECT_GT(mixed, 0u);
  EXPECT_NEAR(double(sumOf(d)), double(signedVolume(t)), 1e-12 * double(signedVolume(t)));
}

double overlap1d(double lo, double hi, double c) {
  return std::max(0.0, std::min(hi, c + 0.5) - std::max(lo, c - 0.5));
}

void expectAxisBox(const Vec3& lo, const Vec3& hi, const Tris& extra = {}) {
  Tris t = boxTris(lo, hi);
  t.insert(t.end(), extra.begin(), extra.end());
  const PolyhedronCells p(t);
  const IndexBox b = grown(p.reach(), 2);
  const std::vector<double> d = fillBox(p, b);
  std::size_t idx = 0;
  for (std::int64_t k = b.lo[2]; k < b.hi[2]; ++k)
    for (std::int64_t j = b.lo[1]; j < b.hi[1]; ++j)
      for (std::int64_t i = b.lo[0]; i < b.hi[0]; ++i, ++idx) {
        const double ref = overlap1d(lo.x, hi.x, double(i)) * overlap1d(lo.y, hi.y, double(j)) *
                           overlap1d(lo.z, hi.z, double(k));
        ASSERT_NEAR(d[idx], ref, 1e-12) << "cell " << i << " " << j << " " << k;
      }
}

TEST(CellPolyhedron, AxisAlignedBoxWithFractionalBoundsIsTheProductOfOverlaps) {
  expectAxisBox({0.13, -2.71, 1.9}, {4.77, 3.05, 2.3});
  expectAxisBox({-0.3, 0.2, 0.45}, {0.1, 0.4, 0.55});  // inside one cell
  expectAxisBox({-3.2, -1.1, -7.6}, {6.4, 5.3, 2.2});  // a large interior
}

TEST(CellPolyhedron, FacesOnCellPlanesAndCornersOnCellCorners) {
  // Every face on a cell plane, every corner on a cell corner.
  expectAxisBox({-0.5, -0.5, -0.5}, {2.5, 3.5, 1.5});
  // Faces on planes on some axes only; a face exactly halfway.
  expectAxisBox({0.5, 0.0, -1.5}, {3.5, 2.0, 0.5});
  // A degenerate (zero-area) triangle, a repeated vertex and a sliver lying
  // on a cell plane change nothing.
  const Tris extra = {{Vec3(1.5, 1.5, 0.5), Vec3(1.5, 1.5, 0.5), Vec3(2.0, 2.0, 0.5)},
                      {Vec3(0.1, 0.2, 0.3), Vec3(1.1, 1.2, 1.3), Vec3(2.1, 2.2, 2.3)}};
  expectAxisBox({-0.5, -0.5, -0.5}, {2.5, 3.5, 1.5}, extra);
  expectAxisBox({0.25, 0.25, 0.25}, {1.75, 2.75, 3.25}, extra);
}

TEST(CellPolyhedron, CubeOffsetByFractionsOfACell) {
  for (double f : {0.0, 0.125, 0.25, 0.5, 0.75, 1.0 / 3.0})
    for (int axis = 0; axis < 3; ++axis) {
      Vec3 off(0.0);
      off[axis] = f;
      off[(axis + 1) % 3] = 0.5 * f;
      expectAxisBox(Vec3(-1.5) + off, Vec3(1.5) + off);
    }
}

Tris rotated(const Tris& t, const Mat3& r, const Vec3& c) {
  Tris o = t;
  for (auto& f : o)
    for (Vec3& p : f) p = r * p + c;
  return o;
}

TEST(CellPolyhedron, RotatedBoxMatchesTheConvexReference) {
  const Tris box = boxTris({-1.7, -1.1, -0.8}, {1.7, 1.1, 0.8});
  expectConvexMatches(rotated(box, rotationFromEulerDeg({20, 35, 50}), {0.3, -0.2, 0.41}));
  expectConvexMatches(rotated(box, rotationFromAxisAngle({0, 0, 1}, 45), {0.5, 0.5, 0.0}));
}

TEST(CellPolyhedron, TetrahedronMatchesTheConvexReference) {
  const Vec3 a(0.1, 0.2, -0.3), b(3.3, 0.4, 0.1), c(0.7, 2.9, 0.6), d(1.2, 1.1, 2.7);
  Tris t = {{a, c, b}, {a, b, d}, {b, c, d}, {c, a, d}};
  if (signedVolume(t) < 0)
    for (auto& f : t) std::swap(f[1], f[2]);
  expectConvexMatches(t);
  // Vertices on cell corners and edges on cell planes.
  const Vec3 e(-0.5, -0.5, -0.5), f(2.5, -0.5, -0.5), g(-0.5, 2.5, -0.5), h(-0.5, -0.5, 2.5);
  expectConvexMatches({{e, g, f}, {e, f, h}, {f, g, h}, {g, e, h}});
}

TEST(CellPolyhedron, OctahedronMatchesTheConvexReference) {
  const double r = 2.3;
  const Vec3 c(0.21, -0.37, 0.5);
  const Vec3 px = c + Vec3(r, 0, 0), nx = c - Vec3(r, 0, 0), py = c + Vec3(0, r, 0),
             ny = c - Vec3(0, r, 0), pz = c + Vec3(0, 0, r), nz = c - Vec3(0, 0, r);
  const Tris t = {{px, py, pz}, {py, nx, pz}, {nx, ny, pz}, {ny, px, pz},
                  {py, px, nz}, {nx, py, nz}, {ny, nx, nz}, {px, ny, nz}};
  ASSERT_GT(signedVolume(t), 0);
  expectConvexMatches(t);
  expectConvexMatches(rotated(t, rotationFromEulerDeg({10, 70, -30}), {0.0, 0.0, 0.0}));
}

// ---- Generated closed meshes.
TriangleMesh icosphere(const Vec3& c, double r, int levels) {
  TriangleMesh m;
  const double t = (1 + std::sqrt(5.0)) / 2;
  m.vertices = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back(0.5 * (m.vertices[a] + m.vertices[b]));
      return mid[key] = std::uint32_t(m.vertices.size() - 1);
    };
    std::vector<std::array<std::uint32_t, 3>> next;
    for (const auto& f : m.triangles) {
      const std::uint32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]),
                          d = midpoint(f[2], f[0]);
      next.push_back({f[0], a, d});
      next.push_back({f[1], b, a});
      next.push_back({f[2], d, b});
      next.push_back({a, b, d});
    }
    m.triangles = next;
  }
  for (Vec3& v : m.vertices) v = c + r * glm::normalize(v);
  return m;
}

TriangleMesh torus(const Vec3& c, double big, double small, int nu, int nv) {
  TriangleMesh m;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * i / nu, v = 2 * kPi * j / nv;
      m.vertices.push_back(c + Vec3((big + small * std::cos(v)) * std::cos(u),
                                    (big + small * std::cos(v)) * std::sin(u),
                                    small * std::sin(v)));
    }
  auto at = [&](int i, int j) { return std::uint32_t((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return m;
}

// An L-shaped prism (a concave part) from the Polygon shape's own triangles.
Tris lPrism() {
  const Polygon poly({{0.3, 0.2, 0.1},
                      {5.6, 0.2, 0.1},
                      {5.6, 1.9, 0.1},
                      {2.1, 1.9, 0.1},
                      {2.1, 4.7, 0.1},
                      {0.3, 4.7, 0.1}},
                     2.35);
  Tris t;
  EXPECT_TRUE(poly.boundaryTriangles(t));
  return t;
}

void expectConserves(const Tris& t) {
  const long double vol = signedVolume(t);
  ASSERT_GT(vol, 0);
  const PolyhedronCells p(t);
  const std::vector<double> d = fillBox(p, grown(p.reach(), 1));
  EXPECT_NEAR(double(sumOf(d) / vol), 1.0, 1e-12);
  for (double x : d) ASSERT_TRUE(x >= 0.0 && x <= 1.0);
  EXPECT_TRUE(std::any_of(d.begin(), d.end(), [](double x) { return x == 1.0; }));
}

TEST(CellPolyhedron, ClosedMeshesConserveTheirVolume) {
  expectConserves(fromMesh(icosphere({0.3, -0.1, 0.17}, 7.3, 3)));
  expectConserves(fromMesh(icosphere({10.5, 10.5, 10.5}, 4.0, 2)));  // centre on a cell corner
  expectConserves(fromMesh(torus({0.1, 0.2, 0.3}, 6.2, 2.1, 48, 24)));
  expectConserves(fromMesh(test::sphereMesh({0.0, 0.0, 0.0}, 5.5, 32, 16)));
  expectConserves(lPrism());
}

TEST(CellPolyhedron, AnInsideOutSurfaceIsTurnedRound) {
  // What a reflection of index space (a left-handed grid) does to outward triangles.
  const Tris t = fromMesh(icosphere({0.3, -0.1, 0.17}, 4.3, 2));
  Tris r = t;
  for (auto& f : r) std::swap(f[1], f[2]);
  const PolyhedronCells a(t), b(r);
  ASSERT_EQ(a.reach(), b.reach());
  const IndexBox box = grown(a.reach(), 1);
  EXPECT_EQ(fillBox(a, box), fillBox(b, box));
}

TEST(CellPolyhedron, SphereMeshConvergesToTheBallVolumePerCell) {
  // A fine icosphere against the ball: the cells deep inside are 1, outside 0.
  const double r = 6.1;
  const PolyhedronCells p(fromMesh(icosphere({0.0, 0.0, 0.0}, r, 4)));
  const IndexBox b = grown(p.reach(), 1);
  const std::vector<double> d = fillBox(p, b);
  std::size_t idx = 0;
  for (std::int64_t k = b.lo[2]; k < b.hi[2]; ++k)
    for (std::int64_t j = b.lo[1]; j < b.hi[1]; ++j)
      for (std::int64_t i = b.lo[0]; i < b.hi[0]; ++i, ++idx) {
        const double c = glm::length(Vec3(double(i), double(j), double(k)));
        if (c < r - 1.0) {
          ASSERT_EQ(d[idx], 1.0);
        } else if (c > r + 1.0) {
          ASSERT_EQ(d[idx], 0.0);
        }
      }
}

// Coordinates on a 2^-20 lattice: moving them by whole cells is exact.
Tris snapped(Tris t) {
  for (auto& f : t)
    for (Vec3& p : f) p = glm::round(p * 1048576.0) / 1048576.0;
  return t;
}

TEST(CellPolyhedron, MovingTrianglesAndBlockByWholeCellsChangesNoBit) {
  const Tris base = snapped(fromMesh(torus({0.1, 0.2, 0.3}, 5.2, 1.9, 40, 20)));
  const PolyhedronCells p(base);
  const IndexBox b = grown(p.reach(), 1);
  const std::vector<double> ref = fillBox(p, b);
  for (const std::array<std::int64_t, 3>& s :
       {std::array<std::int64_t, 3>{3, -7, 11}, {-100, 250, -37}, {1000, 0, 0}}) {
    Tris moved = base;
    for (auto& f : moved)
      for (Vec3& v : f) v += Vec3(double(s[0]), double(s[1]), double(s[2]));
    const PolyhedronCells q(moved);
    IndexBox mb = b;
    for (int a = 0; a < 3; ++a) mb.lo[a] += s[a], mb.hi[a] += s[a];
    const std::vector<double> got = fillBox(q, mb);
    ASSERT_EQ(got.size(), ref.size());
    for (std::size_t i = 0; i < ref.size(); ++i) ASSERT_EQ(got[i], ref[i]) << i;
  }
}

TEST(CellPolyhedron, EveryBlockTilingGivesTheSameBits) {
  Tris t = fromMesh(icosphere({0.3, -0.1, 0.17}, 6.3, 3));
  const Tris l = lPrism();
  t.insert(t.end(), l.begin(), l.end());  // two shells, one crossing the other's reach
  const PolyhedronCells p(t);
  const IndexBox whole = grown(p.reach(), 2);
  const std::vector<double> ref = fillBox(p, whole);
  const auto dims = whole.dims();
  for (const std::array<std::int64_t, 3>& tile : {std::array<std::int64_t, 3>{dims[0], dims[1], 1},
                                                  {dims[0], dims[1], 3},
                                                  {5, 4, 7},
                                                  {1, 1, dims[2]},
                                                  {3, 8, 2}}) {
    std::vector<double> got(ref.size(), -1.0);
    for (std::int64_t k = whole.lo[2]; k < whole.hi[2]; k += tile[2])
      for (std::int64_t j = whole.lo[1]; j < whole.hi[1]; j += tile[1])
        for (std::int64_t i = whole.lo[0]; i < whole.hi[0]; i += tile[0]) {
          IndexBox blk{{i, j, k},
                       {std::min(i + tile[0], whole.hi[0]), std::min(j + tile[1], whole.hi[1]),
                        std::min(k + tile[2], whole.hi[2])}};
          const std::vector<double> part = fillBox(p, blk);
          std::size_t idx = 0;
          for (std::int64_t z = blk.lo[2]; z < blk.hi[2]; ++z)
            for (std::int64_t y = blk.lo[1]; y < blk.hi[1]; ++y)
              for (std::int64_t x = blk.lo[0]; x < blk.hi[0]; ++x)
                got[std::size_t((x - whole.lo[0]) +
                                dims[0] * ((y - whole.lo[1]) + dims[1] * (z - whole.lo[2])))] =
                    part[idx++];
        }
    for (std::size_t i = 0; i < ref.size(); ++i) ASSERT_EQ(got[i], ref[i]) << i;
  }
  // A block beyond the reach is all 0; one partly outside agrees on the common part.
  const std::vector<double> far = fillBox(p, {{100, 100, 100}, {104, 103, 102}});
  EXPECT_TRUE(std::all_of(far.begin(), far.end(), [](double x) { return x == 0.0; }));
}

TEST(CellPolyhedron, OpenMeshStaysInTheUnitInterval) {
  Tris t = boxTris({0.2, 0.3, 0.1}, {4.6, 3.7, 5.2});
  t.erase(t.begin() + 2, t.begin() + 4);  // the top face's two triangles
  Tris sheet = {{Vec3(0.1, 0.1, 0.1), Vec3(3.3, 0.4, 1.2), Vec3(1.1, 2.9, 2.4)}};
  for (const Tris& open : {t, sheet}) {
    const PolyhedronCells p(open);
    const std::vector<double> d = fillBox(p, grown(p.reach(), 1));
    for (double x : d) ASSERT_TRUE(x >= 0.0 && x <= 1.0) << x;
  }
}

TEST(CellPolyhedron, BadAndEmptyInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(PolyhedronCells({{Vec3(0.0), Vec3(1.0, 0, 0), Vec3(0, nan, 0)}}), Error);
  EXPECT_THROW(
      PolyhedronCells({{Vec3(0.0), Vec3(std::numeric_limits<double>::infinity()), Vec3(0, 1, 0)}}),
      Error);
  const PolyhedronCells none({});
  EXPECT_TRUE(none.reach().empty());
  const std::vector<double> d = fillBox(none, {{0, 0, 0}, {2, 2, 2}});
  EXPECT_TRUE(std::all_of(d.begin(), d.end(), [](double x) { return x == 0.0; }));
  const PolyhedronCells box(boxTris({0, 0, 0}, {1, 1, 1}));
  std::vector<double> wrong(3);
  EXPECT_THROW(box.fill({{0, 0, 0}, {2, 2, 2}}, wrong), Error);
}

// ---- boundaryTriangles(): closed, outward, the shape's volume.
void expectSolid(const Shape& s, double volume) {
  TriangleList t = {{Vec3(9.0), Vec3(9.0), Vec3(9.0)}};  // appended after
  ASSERT_TRUE(s.boundaryTriangles(t));
  ASSERT_EQ(t[0][0], Vec3(9.0));
  t.erase(t.begin());
  EXPECT_NEAR(double(signedVolume(t)), volume, 1e-12 * volume);
  // Closed: every directed edge has its reverse.
  std::map<std::pair<std::array<double, 3>, std::array<double, 3>>, int> edges;
  auto key = [](const Vec3& p) { return std::array<double, 3>{p.x, p.y, p.z}; };
  for (const auto& f : t)
    for (int e = 0; e < 3; ++e) {
      const Vec3 &a = f[e], &b = f[(e + 1) % 3];
      if (a == b) continue;
      ++edges[{key(a), key(b)}];
      --edges[{key(b), key(a)}];
    }
  for (const auto& [e, n] : edges) ASSERT_EQ(n, 0);
}

TEST(CellPolyhedron, BoundaryTrianglesOfTheShapes) {
  const Mat3 rot = rotationFromEulerDeg({15, 25, 35});
  expectSolid(Box({0.1, 0.2, 0.3}, {1.5, 0.5, 2.0}, rot), 8 * 1.5 * 0.5 * 2.0);
  Mat3 reflect = rot;
  reflect[0] = -reflect[0];
  expectSolid(Box({0.1, 0.2, 0.3}, {1.5, 0.5, 2.0}, reflect), 8 * 1.5 * 0.5 * 2.0);

  // A concave polygon plate (an L: area 5.3*1.7 + 1.8*2.8), both windings.
  std::vector<Vec3> l = {{0.3, 0.2, 0.1}, {5.6, 0.2, 0.1}, {5.6, 1.9, 0.1},
                         {2.1, 1.9, 0.1}, {2.1, 4.7, 0.1}, {0.3, 4.7, 0.1}};
  const double area = 5.3 * 1.7 + 1.8 * 2.8;
  expectSolid(Polygon(l, 0.7), area * 0.7);
  std::reverse(l.begin(), l.end());
  for (Vec3& v : l) v = rot * v;
  expectSolid(Polygon(l, 1.3), area * 1.3);
  TriangleList flat;
  EXPECT_TRUE(Polygon(l, 0.0).boundaryTriangles(flat));
  EXPECT_TRUE(flat.empty());

  // Moved, scaled and reflected children stay outward; curved ones have none.
  const auto box = std::make_shared<Box>(Vec3(0.0), Vec3(1.0, 2.0, 0.5));
  expectSolid(TransformedShape(box, rot, {1, 2, 3}, 1.5), 8 * 1.0 * 2.0 * 0.5 * 1.5 * 1.5 * 1.5);
  expectSolid(TransformedShape(box, reflect, {1, 2, 3}, 0.5), 8 * 1.0 * 0.5 * 0.125 * 2.0);
  TriangleList none;
  EXPECT_FALSE(TransformedShape(std::make_shared<Sphere>(Vec3(0.0), 1.0), rot, {0, 0, 0})
                   .boundaryTriangles(none));
  EXPECT_TRUE(none.empty());

  // A mesh: its cleaned triangles (an inside-out file is turned round);
  // open meshes and shells are not polyhedral solids.
  TriangleMesh inv = test::boxMesh({0, 0, 0}, {2, 3, 4});
  for (auto& f : inv.triangles) std::swap(f[1], f[2]);
  expectSolid(MeshShape(inv, MeshSolid::Auto, 0.0), 24.0);
  TriangleMesh open = test::boxMesh({0, 0, 0}, {2, 3, 4});
  open.triangles.pop_back();
  EXPECT_FALSE(MeshShape(open, MeshSolid::Auto, 0.0).boundaryTriangles(none));
  EXPECT_FALSE(MeshShape(test::boxMesh({0, 0, 0}, {1, 1, 1}), MeshSolid::Shell, 0.1)
                   .boundaryTriangles(none));
}

TEST(CellPolyhedron, PolygonPrismFractionsMatchTheExtrudedOutline) {
  // An axis-aligned L prism on cell planes in z: each cell is its column's
  // area fraction of the L times the z overlap (here 1 or 0).
  const Polygon poly({{0.25, 0.25, 0.0},
                      {5.75, 0.25, 0.0},
                      {5.75, 2.0, 0.0},
                      {2.5, 2.0, 0.0},
                      {2.5, 4.5, 0.0},
                      {0.25, 4.5, 0.0}},
                     1.0);  // z in [-0.5, 0.5]: exactly cell 0
  Tris t;
  ASSERT_TRUE(poly.boundaryTriangles(t));
  const PolyhedronCells p(t);
  const IndexBox b{{-1, -1, -1}, {8, 7, 2}};
  const std::vector<double> d = fillBox(p, b);
  std::size_t idx = 0;
  for (std::int64_t k = b.lo[2]; k < b.hi[2]; ++k)
    for (std::int64_t j = b.lo[1]; j < b.hi[1]; ++j)
      for (std::int64_t i = b.lo[0]; i < b.hi[0]; ++i, ++idx) {
        const double x = double(i), y = double(j);
        const double a = overlap1d(0.25, 5.75, x) * overlap1d(0.25, 2.0, y) +
                         overlap1d(0.25, 2.5, x) * overlap1d(2.0, 4.5, y);
        ASSERT_NEAR(d[idx], k == 0 ? a : 0.0, 1e-12) << i << " " << j << " " << k;
      }
}

}  // namespace
}  // namespace vs
