#include "volsample/mesh/mesh_voxelizer.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vs {

namespace {

constexpr int kGroup = 8;  // z slices per task

// floor / ceil to an index, clamped first so that vertices far outside the
// grid convert without overflow.
std::int64_t floorIndex(double v) {
  return static_cast<std::int64_t>(std::floor(std::clamp(v, -1e15, 1e15)));
}
std::int64_t ceilIndex(double v) {
  return static_cast<std::int64_t>(std::ceil(std::clamp(v, -1e15, 1e15)));
}

struct Buffers {
  std::vector<float> d2;    // per voxel of the slice: smallest squared distance (voxel units)
  std::vector<int> tri;     // and its triangle
  std::vector<int> lo, hi;  // per row: the x range touched
  std::vector<int> bandX;   // per row: band voxels and their sides
  std::vector<unsigned char> bandIn;
};

struct Pass {
  const MeshShape* mesh;
  Model model;
  Grid g;
  double u;    // voxel unit (world)
  float rb;    // band radius, voxel units
  Vec3 scale;  // voxel spacing in voxel units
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
  const std::int64_t nx = P.g.dims[0], ny = P.g.dims[1];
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
  const std::int64_t j0 = std::max<std::int64_t>(0, ceilIndex(ylo / sy));
  const std::int64_t j1 = std::min<std::int64_t>(ny - 1, floorIndex(yhi / sy));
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
    const std::int64_t i0 = std::max<std::int64_t>(0, ceilIndex(xlo / sx));
    std::int64_t i1 = std::min<std::int64_t>(nx - 1, floorIndex(xhi / sx));
    if (i0 > i1) continue;
    // Whole groups of four where the row allows: a voxel beyond the trimmed
    // range just gets this triangle's true distance as a candidate.
    i1 = std::min<std::int64_t>(nx - 1, i0 + ((i1 - i0) / 4) * 4 + 3);
    F in0[3], g0[3], h0[3];
    for (int q = 0; q < 3; ++q) {
      const F wy = y - s[q][1], wz = z - s[q][2];
      in0[q] = m[q][1] * wy + m[q][2] * wz - m[q][0] * s[q][0];
      g0[q] = e[q][1] * wy + e[q][2] * wz - e[q][0] * s[q][0];
      h0[q] = wy * wy + wz * wz;
    }
    float* const rowD = d2 + j * nx;
    int* const rowT = tri + j * nx;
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
      if (dd < rowD[i]) rowD[i] = dd, rowT[i] = t;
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
        const __m128 old = _mm_loadu_ps(rowD + i);
        const __m128 closer = _mm_cmplt_ps(dd, old);
        _mm_storeu_ps(rowD + i, _mm_or_ps(_mm_and_ps(closer, dd), _mm_andnot_ps(closer, old)));
        const __m128i oldT = _mm_loadu_si128(reinterpret_cast<const __m128i*>(rowT + i));
        const __m128i mask = _mm_castps_si128(closer);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(rowT + i),
                         _mm_or_si128(_mm_and_si128(mask, vt), _mm_andnot_si128(mask, oldT)));
      }
    }
#endif
    for (; i <= int(i1); ++i) voxel(i);
    buf.lo[j] = std::min<int>(buf.lo[j], int(i0));
    buf.hi[j] = std::max<int>(buf.hi[j], int(i1 + 1));
  }
}

// Steps 3 and 4 for row j of slice k.
template <class T>
void finishRow(const Pass& P, std::int64_t j, std::int64_t k, Buffers& buf, T* line,
               std::uint64_t& band, std::uint64_t& interior) {
  const MeshShape& mesh = *P.mesh;
  const std::int64_t nx = P.g.dims[0];
  const bool solid = mesh.solid();
  const float rb2 = P.rb * P.rb;
  const float inv = static_cast<float>(1.0 / P.u);
  const double invU = 1.0 / P.u;
  const double half = 0.5 * mesh.thickness();
  const auto& V = mesh.vertices();
  const auto& Tr = mesh.triangles();
  buf.bandX.clear();
  buf.bandIn.clear();
  const int lo = buf.lo[j], hi = buf.hi[j];
  float* const rowD = buf.d2.data() + j * nx;
  const int* const rowT = buf.tri.data() + j * nx;
  const Vec3 p0 = P.g.worldFromIndex(0, j, k);
  auto world = [&](std::int64_t i) {  // worldFromIndex(i, j, k)
    return Vec3(P.g.origin.x + P.g.spacing.x * double(i), p0.y, p0.z);
  };
  for (int i = lo; i < hi; ++i) {
    if (!(rowD[i] < rb2)) continue;
    const Vec3 p = world(i);
    const auto& t = Tr[rowT[i]];
    TriangleBvh::Hit h;
    h.triangle = rowT[i];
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
    switch (P.model) {
      case Model::Distance:
        v = (*P.H)(static_cast<float>(sd) * inv);
        break;
      case Model::Point:
        v = static_cast<float>(sd) <= 0.0f ? 1.0f : 0.0f;
        break;
      case Model::Paper: {
        const EntityHit e = mesh.entityOf(p, h);
        v = (*P.entity)[e.classIndex](e.distance * invU);
        break;
      }
      case Model::Exact:
        break;  // not taken (voxelizeMeshInto)
    }
    line[i] = std::max(line[i], quantizeAs<T>(v));
    buf.bandX.push_back(i);
    buf.bandIn.push_back(in);
  }
  band += buf.bandX.size();
  // Reset the slice buffer for the next slice.
  if (hi > lo) std::fill(rowD + lo, rowD + hi, std::numeric_limits<float>::infinity());
  buf.lo[j] = std::numeric_limits<int>::max();
  buf.hi[j] = std::numeric_limits<int>::min();
  if (!solid) return;

  // 4. Interior fill between band voxels. A non-band voxel is farther than the
  // band radius (> one voxel) from the surface, so its side is that of its
  // neighbours along the row; the ends of a row take the side of the point
  // there (outside when outside the mesh's bounds).
  auto outsideBox = [&](const Vec3& p) {
    return p.x < P.box.lo.x || p.x > P.box.hi.x || p.y < P.box.lo.y || p.y > P.box.hi.y ||
           p.z < P.box.lo.z || p.z > P.box.hi.z;
  };
  auto endSide = [&](std::int64_t a, std::int64_t b, std::int64_t endVoxel) -> int {
    if (outsideBox(world(endVoxel))) return 0;
    return mesh.winding(world((a + b) / 2)) >= 0.5;
  };
  auto fill = [&](std::int64_t a, std::int64_t b) {
    std::fill(line + a, line + b, fullDensityAs<T>());
    interior += static_cast<std::uint64_t>(b - a);
  };
  // Where the sides disagree (a row through a hole): the winding number per voxel.
  auto perVoxel = [&](std::int64_t a, std::int64_t b) {
    for (std::int64_t i = a; i < b; ++i)
      if (mesh.winding(world(i)) >= 0.5) {
        line[i] = fullDensityAs<T>();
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
    if (endSide(0, nx, 0) == 1) fill(0, nx);
    return;
  }
  const std::int64_t first = buf.bandX.front(), last = buf.bandX.back();
  if (first > 0) run(0, first, endSide(0, first, 0), buf.bandIn.front());
  for (std::size_t m = 0; m + 1 < nb; ++m)
    run(buf.bandX[m] + 1, buf.bandX[m + 1], buf.bandIn[m], buf.bandIn[m + 1]);
  if (last + 1 < nx) run(last + 1, nx, buf.bandIn.back(), endSide(last + 1, nx, nx - 1));
}

template <class T>
VoxelizeStats write(Volume& vol, const Pass& P, const std::function<void(double)>& progress) {
  const Grid& g = P.g;
  const std::int64_t nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  const MeshShape& mesh = *P.mesh;
  const auto& V = mesh.vertices();
  const auto& Tr = mesh.triangles();
  // Vertices in voxel units relative to the grid origin (the scatter's frame).
  std::vector<glm::vec3> L(V.size());
  for (std::size_t i = 0; i < V.size(); ++i) L[i] = glm::vec3((V[i] - g.origin) / P.u);
  auto kRange = [&](const MeshShape::Tri& t, std::int64_t& k0, std::int64_t& k1) {
    const double zlo = double(std::min({L[t[0]].z, L[t[1]].z, L[t[2]].z})) - P.rb;
    const double zhi = double(std::max({L[t[0]].z, L[t[1]].z, L[t[2]].z})) + P.rb;
    k0 = std::max<std::int64_t>(0, ceilIndex(zlo / P.scale.z));
    k1 = std::min<std::int64_t>(nz - 1, floorIndex(zhi / P.scale.z));
  };
  // 1. Bins of triangles per group of slices (in triangle order), and each
  // triangle's slice range.
  const std::int64_t groups = (nz + kGroup - 1) / kGroup;
  std::vector<std::uint32_t> start(groups + 1, 0);
  std::vector<std::array<std::int32_t, 2>> slices(Tr.size());
  for (std::size_t ti = 0; ti < Tr.size(); ++ti) {
    std::int64_t k0, k1;
    kRange(Tr[ti], k0, k1);
    slices[ti] = {std::int32_t(std::min<std::int64_t>(k0, nz)),
                  std::int32_t(std::max<std::int64_t>(k1, -1))};
    for (std::int64_t q = k0 / kGroup; k0 <= k1 && q <= k1 / kGroup; ++q) ++start[q + 1];
  }
  for (std::int64_t q = 0; q < groups; ++q) start[q + 1] += start[q];
  std::vector<std::uint32_t> bins(start[groups]);
  {
    std::vector<std::uint32_t> at(start.begin(), start.end() - 1);
    for (std::uint32_t ti = 0; ti < Tr.size(); ++ti) {
      const std::int64_t k0 = slices[ti][0], k1 = slices[ti][1];
      for (std::int64_t q = k0 / kGroup; k0 <= k1 && q <= k1 / kGroup; ++q) bins[at[q]++] = ti;
    }
  }

  tbb::enumerable_thread_specific<Buffers> local([&] {
    Buffers b;
    b.d2.assign(static_cast<std::size_t>(nx * ny), std::numeric_limits<float>::infinity());
    b.tri.assign(static_cast<std::size_t>(nx * ny), 0);
    b.lo.assign(static_cast<std::size_t>(ny), std::numeric_limits<int>::max());
    b.hi.assign(static_cast<std::size_t>(ny), std::numeric_limits<int>::min());
    return b;
  });
  std::atomic<std::uint64_t> band{0}, interior{0};
  std::atomic<std::int64_t> done{0};
  T* const data = vol.as<T>();
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, groups, 1), [&](const auto& r) {
    Buffers& buf = local.local();
    std::uint64_t nBand = 0, nInterior = 0;
    for (std::int64_t q = r.begin(); q != r.end(); ++q) {
      for (std::int64_t k = q * kGroup; k < std::min(nz, (q + 1) * kGroup); ++k) {
        for (std::uint32_t at = start[q]; at < start[q + 1]; ++at) {
          const auto& t = Tr[bins[at]];
          if (k < slices[bins[at]][0] || k > slices[bins[at]][1]) continue;
          scatter(P, L[t[0]], L[t[1]], L[t[2]], int(bins[at]), int(k), buf);
        }
        for (std::int64_t j = 0; j < ny; ++j)
          finishRow<T>(P, j, k, buf, data + g.linear(0, j, k), nBand, nInterior);
      }
      if (progress) {
        const std::int64_t d = ++done;
        if (100 * d / groups != 100 * (d - 1) / groups) progress(double(d) / double(groups));
      }
    }
    band += nBand;
    interior += nInterior;
  });
  VoxelizeStats stats;
  stats.bandVoxels = band;
  stats.interiorVoxels = interior;
  return stats;
}

}  // namespace

bool voxelizeMeshInto(Volume& volume, const MeshShape& mesh, Model model,
                      const ObjectDensity& density, const Eq1Tables& tables,
                      const std::function<void(double)>& progress, VoxelizeStats& stats) {
  if (model == Model::Exact) return false;
  Pass P;
  P.mesh = &mesh;
  P.model = model;
  P.g = volume.grid();
  P.u = P.g.voxelUnit();
  P.scale = P.g.spacing / P.u;
  const double maxSpacing = std::max({P.scale.x, P.scale.y, P.scale.z});
  // The band: where the model's density is not 0 or 1, and at least a little
  // more than one voxel, which the interior fill relies on.
  const double support = density.supportRadius() / P.u;
  const double shell = mesh.solid() ? 0.0 : 0.5 * mesh.thickness() / P.u;
  P.rb = static_cast<float>(std::max(support + shell, 1.01 * maxSpacing + shell));
  P.H = &tables.halfSpace();
  P.box = mesh.bounds();
  P.entity = &density.entityTables();  // paper model; empty otherwise
  switch (volume.dtype()) {
    case DType::UInt8:
      stats = write<std::uint8_t>(volume, P, progress);
      break;
    case DType::UInt16:
      stats = write<std::uint16_t>(volume, P, progress);
      break;
    case DType::Float32:
      stats = write<float>(volume, P, progress);
      break;
  }
  return true;
}

}  // namespace vs
