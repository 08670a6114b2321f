#include "volsample/mesh/mesh_voxelizer.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_invoke.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vs {

namespace {

constexpr int kGroup = 8;   // z slices per bin of triangles
constexpr int kChunk = 64;  // voxels per bit of Buffers::touched

// floor / ceil to an index, clamped first so that vertices far outside the
// grid convert without overflow.
std::int64_t floorIndex(double v) {
  return static_cast<std::int64_t>(std::floor(std::clamp(v, -1e15, 1e15)));
}
std::int64_t ceilIndex(double v) {
  return static_cast<std::int64_t>(std::ceil(std::clamp(v, -1e15, 1e15)));
}

// Per-thread slice buffers over the writer's reach in x and y (kept across
// slabs: they are reset where they were touched, never reallocated).
struct Buffers {
  std::vector<float> d2;  // per voxel of the slice: smallest squared distance (voxel units)
  std::vector<int> tri;   // and its triangle
  // Per row: which chunks of kChunk voxels a triangle touched (bit c of word
  // c / 64 of the row's `words`), so a row is scanned where the band is, not
  // across the interior between its two sides.
  std::vector<std::uint64_t> touched;
  std::size_t words = 0;
  std::vector<int> bandX;  // per row: band voxels and their sides
  std::vector<unsigned char> bandIn;
};

struct Pass {
  const MeshShape* mesh;
  NarrowBandRule rule;  // the model's (models/model.h)
  Grid g;
  IndexBox reach;  // the voxels this mesh can change (region ∩ dilated bounds)
  double u;        // voxel unit (world)
  float rb;        // band radius, voxel units
  Vec3 scale;      // voxel spacing in voxel units
  const DensityTable* H = nullptr;
  const std::vector<DensityTable>* entity = nullptr;  // paper model (ObjectDensity's)
  Aabb box;                                           // the mesh's bounds (world)
};

// Step 2 for one triangle on slice k: the branch-free point-triangle squared
// distance along each row of its dilated box. Every term is affine or
// quadratic in x with per-row constants, so the inner loop is a few
// multiply-adds, clamps and minima per voxel.
void scatter(const Pass& P, const glm::vec3& A, const glm::vec3& B, const glm::vec3& C, int t,
             int k, Buffers& buf) {
  using F = float;
  const std::int64_t X0 = P.reach.lo[0], X1 = P.reach.hi[0], Y0 = P.reach.lo[1], Y1 = P.reach.hi[1],
                     W = X1 - X0;
  const F rb = P.rb, sx = F(P.scale.x), sy = F(P.scale.y);
  const F z = F(k) * F(P.scale.z);
  const F a[3] = {F(A.x), F(A.y), F(A.z)}, b[3] = {F(B.x), F(B.y), F(B.z)},
          c[3] = {F(C.x), F(C.y), F(C.z)};
  const F* s[3] = {a, b, c};  // edge k starts at s[k]
  F e[3][3];
  for (int d = 0; d < 3; ++d) e[0][d] = b[d] - a[d], e[1][d] = c[d] - b[d], e[2][d] = a[d] - c[d];
  // Normal N = e0 x (c - a) = -(e0 x e2).
  const F N[3] = {-(e[0][1] * e[2][2] - e[0][2] * e[2][1]),
                  -(e[0][2] * e[2][0] - e[0][0] * e[2][2]),
                  -(e[0][0] * e[2][1] - e[0][1] * e[2][0])};
  const F nlen = std::sqrt(N[0] * N[0] + N[1] * N[1] + N[2] * N[2]);
  if (!(nlen > 0.0f)) return;
  const F n[3] = {N[0] / nlen, N[1] / nlen, N[2] / nlen};
  F m[3][3], il[3], ee[3];
  for (int q = 0; q < 3; ++q) {
    // Inward edge normal N x e_q.
    m[q][0] = N[1] * e[q][2] - N[2] * e[q][1];
    m[q][1] = N[2] * e[q][0] - N[0] * e[q][2];
    m[q][2] = N[0] * e[q][1] - N[1] * e[q][0];
    ee[q] = e[q][0] * e[q][0] + e[q][1] * e[q][1] + e[q][2] * e[q][2];
    il[q] = 1.0f / ee[q];
  }
  const F ylo = std::min({a[1], b[1], c[1]}) - rb, yhi = std::max({a[1], b[1], c[1]}) + rb;
  const F xlo0 = std::min({a[0], b[0], c[0]}) - rb, xhi0 = std::max({a[0], b[0], c[0]}) + rb;
  const std::int64_t j0 = std::max<std::int64_t>(Y0, ceilIndex(ylo / sy));
  const std::int64_t j1 = std::min<std::int64_t>(Y1 - 1, floorIndex(yhi / sy));
  float* const d2 = buf.d2.data();
  int* const tri = buf.tri.data();
  // The triangle seen along x (projected onto the yz plane): a row is within
  // rb of the triangle only if its (y, z) is within rb of the projection, and
  // then only over the triangle's x extent widened by sqrt(rb^2 - d^2). This
  // trims the box to about the true rb-neighbourhood (a ball for a small
  // triangle: half the box).
  const F txlo = std::min({a[0], b[0], c[0]}), txhi = std::max({a[0], b[0], c[0]});
  const F P0[2] = {a[1], a[2]}, P1[2] = {b[1], b[2]}, P2[2] = {c[1], c[2]};
  const F area2 = (P1[0] - P0[0]) * (P2[1] - P0[1]) - (P1[1] - P0[1]) * (P2[0] - P0[0]);
  auto yzDist2 = [&](F y, F zz) {
    const F* pts[3] = {P0, P1, P2};
    F best = std::numeric_limits<F>::infinity();
    int sides = 0;
    for (int q = 0; q < 3; ++q) {
      const F* u = pts[q];
      const F* v = pts[(q + 1) % 3];
      const F ex = v[0] - u[0], ez = v[1] - u[1], wx = y - u[0], wz = zz - u[1];
      const F l2 = ex * ex + ez * ez;
      const F tt = l2 > 0.0f ? std::clamp((wx * ex + wz * ez) / l2, 0.0f, 1.0f) : 0.0f;
      const F dx = wx - tt * ex, dz = wz - tt * ez;
      best = std::min(best, dx * dx + dz * dz);
      sides += (ex * wz - ez * wx) * area2 > 0.0f;
    }
    return sides == 3 ? 0.0f : best;
  };
  for (std::int64_t j = j0; j <= j1; ++j) {
    const F y = F(j) * sy;
    const F d2yz = yzDist2(y, z);
    if (d2yz >= rb * rb) continue;
    const F widen = std::sqrt(rb * rb - d2yz);
    // The x range: the box, trimmed as above and to the slab |n . (p - a)| < rb.
    F xlo = std::max(xlo0, txlo - widen), xhi = std::min(xhi0, txhi + widen);
    const F s0 = n[1] * (y - a[1]) + n[2] * (z - a[2]) - n[0] * a[0];
    if (std::abs(n[0]) > 1e-3f) {
      const F x1 = (-rb - s0) / n[0], x2 = (rb - s0) / n[0];
      xlo = std::max(xlo, std::min(x1, x2));
      xhi = std::min(xhi, std::max(x1, x2));
    } else if (std::abs(s0) >= rb) {
      continue;
    }
    const std::int64_t i0 = std::max<std::int64_t>(X0, ceilIndex(xlo / sx));
    std::int64_t i1 = std::min<std::int64_t>(X1 - 1, floorIndex(xhi / sx));
    if (i0 > i1) continue;
    // Whole groups of four where the row allows: a voxel beyond the trimmed
    // range just gets this triangle's true distance as a candidate (never a
    // band voxel's minimum, so the band does not depend on where the range
    // was clipped).
    i1 = std::min<std::int64_t>(X1 - 1, i0 + ((i1 - i0) / 4) * 4 + 3);
    F in0[3], g0[3], h0[3];
    for (int q = 0; q < 3; ++q) {
      const F wy = y - s[q][1], wz = z - s[q][2];
      in0[q] = m[q][1] * wy + m[q][2] * wz - m[q][0] * s[q][0];
      g0[q] = e[q][1] * wy + e[q][2] * wz - e[q][0] * s[q][0];
      h0[q] = wy * wy + wz * wz;
    }
    // rowD[i - X0] is voxel (i, j) of the slice.
    float* const rowD = d2 + (j - Y0) * W;
    int* const rowT = tri + (j - Y0) * W;
    // Named scalars (not arrays) so that the loop below is one straight-line
    // body the compiler vectorizes (4 voxels per SSE instruction).
    const F n0 = n[0], ma = m[0][0], mb = m[1][0], mc = m[2][0];
    const F ia = in0[0], ib = in0[1], ic = in0[2];
    const F ea = e[0][0], eb = e[1][0], ec = e[2][0];
    const F ga = g0[0], gb = g0[1], gc = g0[2];
    const F la = il[0], lb = il[1], lc = il[2];
    const F qa = ee[0], qb = ee[1], qc = ee[2];
    const F sa = s[0][0], sb = s[1][0], sc = s[2][0];
    const F ha = h0[0], hb = h0[1], hc = h0[2];
    auto seg = [](F x, F e1, F g1, F l1, F q1, F s1, F h1) {
      const F we = e1 * x + g1;
      F tt = we * l1;
      tt = tt < 0.0f ? 0.0f : tt;
      tt = tt > 1.0f ? 1.0f : tt;
      const F wx = x - s1;
      return wx * wx + h1 - tt * (2.0f * we - tt * q1);
    };
    auto voxel = [&](int i) {
      const F x = F(i) * sx;
      const F sd = n0 * x + s0;
      F in = ma * x + ia;
      const F inB = mb * x + ib, inC = mc * x + ic;
      in = in < inB ? in : inB;
      in = in < inC ? in : inC;
      const F da = seg(x, ea, ga, la, qa, sa, ha), db = seg(x, eb, gb, lb, qb, sb, hb),
              dc = seg(x, ec, gc, lc, qc, sc, hc);
      F best = da < db ? da : db;
      best = best < dc ? best : dc;
      const F dd = in >= 0.0f ? sd * sd : best;
      if (dd < rowD[i - X0]) rowD[i - X0] = dd, rowT[i - X0] = t;
    };
    int i = int(i0);
#if defined(__SSE2__)
    // The same operations, four voxels at a time (GCC does not vectorize the
    // loop by itself); SSE2 is part of x86-64. Without FMA contraction
    // (-std=c++20 implies -ffp-contract=off) lanes equal the scalar code.
    {
      const __m128 vsx = _mm_set1_ps(sx), zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f),
                   two = _mm_set1_ps(2.0f);
      const __m128i vt = _mm_set1_epi32(t);
      auto vseg = [&](__m128 x, F e1, F g1, F l1, F q1, F s1, F h1) {
        const __m128 we = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(e1), x), _mm_set1_ps(g1));
        __m128 tt = _mm_mul_ps(we, _mm_set1_ps(l1));
        tt = _mm_min_ps(_mm_max_ps(tt, zero), one);
        const __m128 wx = _mm_sub_ps(x, _mm_set1_ps(s1));
        return _mm_sub_ps(
            _mm_add_ps(_mm_mul_ps(wx, wx), _mm_set1_ps(h1)),
            _mm_mul_ps(tt, _mm_sub_ps(_mm_mul_ps(two, we), _mm_mul_ps(tt, _mm_set1_ps(q1)))));
      };
      auto affine = [](__m128 x, F a1, F b1) {
        return _mm_add_ps(_mm_mul_ps(_mm_set1_ps(a1), x), _mm_set1_ps(b1));
      };
      for (; i + 3 <= int(i1); i += 4) {
        const __m128 x = _mm_mul_ps(_mm_cvtepi32_ps(_mm_setr_epi32(i, i + 1, i + 2, i + 3)), vsx);
        const __m128 sd = affine(x, n0, s0);
        const __m128 in =
            _mm_min_ps(_mm_min_ps(affine(x, ma, ia), affine(x, mb, ib)), affine(x, mc, ic));
        const __m128 best =
            _mm_min_ps(_mm_min_ps(vseg(x, ea, ga, la, qa, sa, ha), vseg(x, eb, gb, lb, qb, sb, hb)),
                       vseg(x, ec, gc, lc, qc, sc, hc));
        const __m128 inside = _mm_cmpge_ps(in, zero);
        const __m128 dd =
            _mm_or_ps(_mm_and_ps(inside, _mm_mul_ps(sd, sd)), _mm_andnot_ps(inside, best));
        const __m128 old = _mm_loadu_ps(rowD + (i - X0));
        const __m128 closer = _mm_cmplt_ps(dd, old);
        _mm_storeu_ps(rowD + (i - X0),
                      _mm_or_ps(_mm_and_ps(closer, dd), _mm_andnot_ps(closer, old)));
        const __m128i oldT = _mm_loadu_si128(reinterpret_cast<const __m128i*>(rowT + (i - X0)));
        const __m128i mask = _mm_castps_si128(closer);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(rowT + (i - X0)),
                         _mm_or_si128(_mm_and_si128(mask, vt), _mm_andnot_si128(mask, oldT)));
      }
    }
#endif
    for (; i <= int(i1); ++i) voxel(i);
    std::uint64_t* const rowBits = buf.touched.data() + std::size_t(j - Y0) * buf.words;
    for (std::int64_t ch = (i0 - X0) / kChunk; ch <= (i1 - X0) / kChunk; ++ch)
      rowBits[ch / 64] |= std::uint64_t(1) << (ch % 64);
  }
}

// Steps 3 and 4 for row j of slice k, over the reach's x range. line[i - lx]
// is the output voxel (i, j, k). `prevSide` is the side (1 inside) of voxel
// (X0, j - 1, k) when that row was just done (else -1); the function returns
// the side of voxel (X0, j, k) for the next row.
template <class T, NarrowBandRule Rule>
int finishRow(const Pass& P, std::int64_t j, std::int64_t k, Buffers& buf, T* line, std::int64_t lx,
              int prevSide, std::uint64_t& band, std::uint64_t& interior) {
  const MeshShape& mesh = *P.mesh;
  const std::int64_t X0 = P.reach.lo[0], X1 = P.reach.hi[0], W = X1 - X0;
  const bool solid = mesh.solid();
  const float rb2 = P.rb * P.rb;
  const float inv = static_cast<float>(1.0 / P.u);
  const double invU = 1.0 / P.u;
  const double half = 0.5 * mesh.thickness();
  const auto& V = mesh.vertices();
  const auto& Tr = mesh.triangles();
  buf.bandX.clear();
  buf.bandIn.clear();
  const std::int64_t row = j - P.reach.lo[1];
  float* const rowD = buf.d2.data() + row * W;  // rowD[i - X0]: voxel i
  const int* const rowT = buf.tri.data() + row * W;
  const Vec3 p0 = P.g.worldFromIndex(0, j, k);
  const bool oriented = !P.g.axisAligned();
  auto world = [&](std::int64_t i) {  // worldFromIndex(i, j, k)
    if (oriented) return P.g.worldFromIndex(i, j, k);
    return Vec3(P.g.origin.x + P.g.spacing.x * double(i), p0.y, p0.z);
  };
  // The touched chunks in increasing x (so band voxels come in order), each
  // reset for the next slice once read.
  std::uint64_t* const rowBits = buf.touched.data() + std::size_t(row) * buf.words;
  auto bandVoxel = [&](std::int64_t i) {
    const Vec3 p = world(i);
    const auto& t = Tr[rowT[i - X0]];
    TriangleBvh::Hit h;
    h.triangle = rowT[i - X0];
    h.point = closestPointOnTriangle(p, V[t[0]], V[t[1]], V[t[2]], h.feature);
    h.dist2 = glm::dot(p - h.point, p - h.point);
    const double d = std::sqrt(h.dist2);
    bool in = false;
    double sd;
    if (solid) {
      in = mesh.inside(p, h);
      sd = in ? -d : d;
    } else {
      sd = d - half;
    }
    float v = 0.0f;
    // The model's rule, fixed per pass (a template argument), so the band
    // loop has no branch on it.
    if constexpr (Rule == NarrowBandRule::HalfSpaceProfile) {
      v = (*P.H)(static_cast<float>(sd) * inv);
    } else if constexpr (Rule == NarrowBandRule::Step) {
      v = static_cast<float>(sd) <= 0.0f ? 1.0f : 0.0f;
    } else if constexpr (Rule == NarrowBandRule::EntityTables) {
      const EntityHit e = mesh.entityOf(p, h);
      v = (*P.entity)[e.classIndex](e.distance * invU);
    }
    T& out = line[i - lx];
    out = std::max(out, quantizeAs<T>(v));
    buf.bandX.push_back(int(i));
    buf.bandIn.push_back(in);
  };
  for (std::size_t w = 0; w < buf.words; ++w) {
    for (std::uint64_t bits = rowBits[w]; bits != 0; bits &= bits - 1) {
      const std::int64_t c = std::int64_t(w * 64) + std::countr_zero(bits);
      const std::int64_t a = X0 + c * kChunk, b = std::min(X1, a + kChunk);
      for (std::int64_t i = a; i < b; ++i)
        if (rowD[i - X0] < rb2) bandVoxel(i);
      std::fill(rowD + (a - X0), rowD + (b - X0), std::numeric_limits<float>::infinity());
    }
    rowBits[w] = 0;
  }
  band += buf.bandX.size();
  if (!solid) return 0;

  // 4. Interior fill between band voxels. A non-band voxel is farther than the
  // band radius (> one voxel spacing) from the surface, so no surface passes
  // between it and a neighbour (along the row, or in the next row): it has
  // the side of its neighbours. An end of the reach takes the side of the
  // band voxel next to it, or outside when it lies outside the mesh's bounds;
  // this depends on the voxels alone, not on where the region clips the row,
  // so a region is the block of the whole grid's result.
  auto outsideBox = [&](const Vec3& p) {
    return p.x < P.box.lo.x || p.x > P.box.hi.x || p.y < P.box.lo.y || p.y > P.box.hi.y ||
           p.z < P.box.lo.z || p.z > P.box.hi.z;
  };
  auto endSide = [&](std::int64_t endVoxel, int neighbourSide) -> int {
    return outsideBox(world(endVoxel)) ? 0 : neighbourSide;
  };
  auto fill = [&](std::int64_t a, std::int64_t b) {
    std::fill(line + (a - lx), line + (b - lx), fullDensityAs<T>());
    interior += static_cast<std::uint64_t>(b - a);
  };
  // Where the sides disagree (a row through a hole): the winding number per voxel.
  auto perVoxel = [&](std::int64_t a, std::int64_t b) {
    for (std::int64_t i = a; i < b; ++i)
      if (mesh.winding(world(i)) >= 0.5) {
        line[i - lx] = fullDensityAs<T>();
        ++interior;
      }
  };
  auto run = [&](std::int64_t a, std::int64_t b, int left, int right) {
    if (a >= b) return;
    if (left == right) {
      if (left == 1) fill(a, b);
    } else {
      perVoxel(a, b);
    }
  };
  const std::size_t nb = buf.bandX.size();
  if (nb == 0) {
    // No surface crosses the row: one side for all of it, that of an end
    // outside the bounds, else of the row before, else a winding number.
    int side;
    if (outsideBox(world(X0)) || outsideBox(world(X1 - 1)))
      side = 0;
    else if (prevSide >= 0)
      side = prevSide;
    else
      side = mesh.winding(world((X0 + X1) / 2)) >= 0.5;
    if (side == 1) fill(X0, X1);
    return side;
  }
  const std::int64_t first = buf.bandX.front(), last = buf.bandX.back();
  const int leftSide = endSide(X0, buf.bandIn.front());
  run(X0, first, leftSide, buf.bandIn.front());
  for (std::size_t m = 0; m + 1 < nb; ++m)
    run(buf.bandX[m] + 1, buf.bandX[m + 1], buf.bandIn[m], buf.bandIn[m + 1]);
  run(last + 1, X1, buf.bandIn.back(), endSide(X1 - 1, buf.bandIn.back()));
  if (first == X0) return buf.bandIn.front();
  if (leftSide == buf.bandIn.front()) return leftSide;
  return mesh.winding(world(X0)) >= 0.5;
}

// The narrow-band writer of one top-level mesh: steps 1-4 of the header.
class MeshBandWriter final : public ObjectWriter {
 public:
  MeshBandWriter(const WriterContext& c, const MeshShape& mesh) {
    const ObjectDensity& density = *c.density;
    P_.mesh = &mesh;
    P_.rule = modelInfo(c.model).narrowBand;
    P_.g = *c.grid;
    P_.u = P_.g.voxelUnit();
    P_.scale = P_.g.spacing / P_.u;
    const double maxSpacing = std::max({P_.scale.x, P_.scale.y, P_.scale.z});
    // The band: where the model's density is not 0 or 1, and at least a little
    // more than one voxel spacing, which the interior fill relies on.
    const double support = density.supportRadius() / P_.u;
    const double shell = mesh.solid() ? 0.0 : 0.5 * mesh.thickness() / P_.u;
    P_.rb = static_cast<float>(std::max(support + shell, 1.01 * maxSpacing + shell));
    P_.H = &c.tables->halfSpace();
    P_.box = mesh.bounds();
    P_.entity = &density.entityTables();  // paper model; empty otherwise
    P_.reach = reachOf(P_.g, c.region, P_.box, double(P_.rb) * P_.u);
    // The band's signs read the feature tables: built beside the binning. (The
    // BVH is built only if a row needs a winding number.)
    if (!P_.reach.empty()) tbb::parallel_invoke([&] { bin(); }, [&] { mesh.prepareFeatures(); });
  }

  // The narrow band writes its own slabs; the tiled pass knows bricks only.
  WriteMode mode() const override { return WriteMode::Own; }
  IndexBox reach() const override { return P_.reach; }

  VoxelizeStats write(const SlabView& slab, const std::function<void(double)>& progress) override {
    return withSampleType(slab.dtype, [&](auto t) {
      using T = decltype(t);
      switch (P_.rule) {
        case NarrowBandRule::HalfSpaceProfile:
          return writeSlab<T, NarrowBandRule::HalfSpaceProfile>(slab, progress);
        case NarrowBandRule::Step:
          return writeSlab<T, NarrowBandRule::Step>(slab, progress);
        case NarrowBandRule::EntityTables:
          return writeSlab<T, NarrowBandRule::EntityTables>(slab, progress);
        case NarrowBandRule::None:
          break;  // not made (MeshShape::fastWriter)
      }
      return VoxelizeStats{};
    });
  }

 private:
  // Step 1: vertices in voxel units relative to the grid origin, along the
  // grid's axes (the scatter's frame: voxel (i, j, k) at scale * (i, j, k)),
  // and the triangles that reach the writer's box binned
  // by group of slices (in triangle order), each with its slice range.
  void bin() {
    const MeshShape& mesh = *P_.mesh;
    const auto& V = mesh.vertices();
    const auto& Tr = mesh.triangles();
    const Grid& g = P_.g;
    const IndexBox& R = P_.reach;
    L_.resize(V.size());
    const Mat3 localFromWorld = glm::transpose(g.directions);
    const bool aligned = g.axisAligned();
    for (std::size_t i = 0; i < V.size(); ++i)
      L_[i] =
          glm::vec3(aligned ? (V[i] - g.origin) / P_.u : localFromWorld * (V[i] - g.origin) / P_.u);
    auto range = [&](const MeshShape::Tri& t, int a, std::int64_t& i0, std::int64_t& i1) {
      const double lo = double(std::min({L_[t[0]][a], L_[t[1]][a], L_[t[2]][a]})) - P_.rb;
      const double hi = double(std::max({L_[t[0]][a], L_[t[1]][a], L_[t[2]][a]})) + P_.rb;
      i0 = std::max<std::int64_t>(R.lo[a], ceilIndex(lo / P_.scale[a]));
      i1 = std::min<std::int64_t>(R.hi[a] - 1, floorIndex(hi / P_.scale[a]));
    };
    groupBase_ = R.lo[2] / kGroup;
    const std::int64_t groups = (R.hi[2] - 1) / kGroup - groupBase_ + 1;
    start_.assign(groups + 1, 0);
    slices_.assign(Tr.size(), {0, -1});
    for (std::size_t ti = 0; ti < Tr.size(); ++ti) {
      std::int64_t i0, i1, j0, j1, k0, k1;
      range(Tr[ti], 0, i0, i1);
      range(Tr[ti], 1, j0, j1);
      range(Tr[ti], 2, k0, k1);
      if (i0 > i1 || j0 > j1 || k0 > k1) continue;  // does not reach the box
      slices_[ti] = {std::int32_t(k0), std::int32_t(k1)};
      for (std::int64_t q = k0 / kGroup; q <= k1 / kGroup; ++q) ++start_[q - groupBase_ + 1];
    }
    for (std::int64_t q = 0; q < groups; ++q) start_[q + 1] += start_[q];
    bins_.resize(start_[groups]);
    std::vector<std::uint32_t> at(start_.begin(), start_.end() - 1);
    for (std::uint32_t ti = 0; ti < Tr.size(); ++ti) {
      const std::int64_t k0 = slices_[ti][0], k1 = slices_[ti][1];
      for (std::int64_t q = k0 / kGroup; k0 <= k1 && q <= k1 / kGroup; ++q)
        bins_[at[q - groupBase_]++] = ti;
    }
  }

  template <class T, NarrowBandRule Rule>
  VoxelizeStats writeSlab(const SlabView& slab, const std::function<void(double)>& progress) {
    const IndexBox box = P_.reach.intersected(slab.box);
    VoxelizeStats stats;
    if (box.empty()) return stats;
    const IndexBox& R = P_.reach;
    const std::size_t W = std::size_t(R.size(0)), H = std::size_t(R.size(1));
    const auto& Tr = P_.mesh->triangles();
    std::atomic<std::uint64_t> band{0}, interior{0};
    std::atomic<std::int64_t> done{0};
    const std::int64_t slices = box.size(2);
    T* const data = slab.as<T>();
    // Slices are independent: each task scatters and finishes whole slices.
    tbb::parallel_for(
        tbb::blocked_range<std::int64_t>(box.lo[2], box.hi[2], 1), [&](const auto& r) {
          Buffers& buf = local_.local();
          if (buf.d2.size() != W * H) {
            buf.d2.assign(W * H, std::numeric_limits<float>::infinity());
            buf.tri.assign(W * H, 0);
            buf.words = std::size_t((W + kChunk * 64 - 1) / (kChunk * 64));
            buf.touched.assign(H * buf.words, 0);
          }
          std::uint64_t nBand = 0, nInterior = 0;
          for (std::int64_t k = r.begin(); k != r.end(); ++k) {
            // 2. Scatter the slice's triangles.
            const std::int64_t q = k / kGroup - groupBase_;
            for (std::uint32_t at = start_[q]; at < start_[q + 1]; ++at) {
              const std::uint32_t ti = bins_[at];
              if (k < slices_[ti][0] || k > slices_[ti][1]) continue;
              const auto& t = Tr[ti];
              scatter(P_, L_[t[0]], L_[t[1]], L_[t[2]], int(ti), int(k), buf);
            }
            // 3, 4. The band voxels and the interior, row by row (a slab spans
            // the region's x and y range, so it holds every row of the reach);
            // each row's side at the reach's start chains to the next.
            int side = -1;
            for (std::int64_t j = R.lo[1]; j < R.hi[1]; ++j) {
              T* const line = data + slab.offset(slab.box.lo[0], j, k);
              side =
                  finishRow<T, Rule>(P_, j, k, buf, line, slab.box.lo[0], side, nBand, nInterior);
            }
            if (progress) {
              const std::int64_t d = ++done;
              if (100 * d / slices != 100 * (d - 1) / slices) progress(double(d) / double(slices));
            }
          }
          band += nBand;
          interior += nInterior;
        });
    stats.bandVoxels = band;
    stats.interiorVoxels = interior;
    return stats;
  }

  Pass P_;
  std::vector<glm::vec3> L_;
  std::int64_t groupBase_ = 0;
  std::vector<std::uint32_t> start_, bins_;
  std::vector<std::array<std::int32_t, 2>> slices_;
  tbb::enumerable_thread_specific<Buffers> local_;
};

}  // namespace

std::unique_ptr<ObjectWriter> MeshShape::fastWriter(const WriterContext& context) const {
  // A model without a narrow-band rule (exact) takes the generic writer, which integrates Eq. 1.
  if (modelInfo(context.model).narrowBand == NarrowBandRule::None) return nullptr;
  return std::make_unique<MeshBandWriter>(context, *this);
}

bool voxelizeMeshInto(Volume& volume, const MeshShape& mesh, Model model,
                      const ObjectDensity& density, const Eq1Tables& tables,
                      const std::function<void(double)>& progress, VoxelizeStats& stats) {
  if (modelInfo(model).narrowBand == NarrowBandRule::None) return false;
  const Grid& g = volume.grid();
  const WriterContext context{&g, g.box(), model, &density, &tables};
  MeshBandWriter writer(context, mesh);
  stats = writer.write(SlabView{g.box(), volume.dtype(), volume.data()}, progress);
  return true;
}

}  // namespace vs
