#include "crease_model.h"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "robust_gradient.h"

namespace vs {

namespace {
// Patches whose normals are within about 18 degrees are of one face.
constexpr double kSameFace = 0.95;
// A cell's envelope has at most this many patches (envelopeOf); a mixed
// corner's (a face against an edge) at most kMaxMixedPatches.
constexpr std::size_t kMaxPatches = 16;
constexpr std::size_t kMaxMixedPatches = 8;
// A mixed corner's three faces are more than about 37 degrees apart.
constexpr double kCornerFaces = 0.8;
bool sameFace(const Vec3& a, const Vec3& b) {
  return glm::dot(a, b) > kSameFace * glm::length(a) * glm::length(b);
}

// How many voxels of the 4^3 around a cell (v6[1..4]) a patch about the
// cell's centre reproduces within tol (a NaN voxel none).
int supportOf(const crease_detail::Fit& patch, const double (&v6)[6][6][6], double tol) {
  int n = 0;
  for (int k = 1; k < 5; ++k)
    for (int j = 1; j < 5; ++j)
      for (int i = 1; i < 5; ++i)
        n += std::abs(patch.at(Vec3(i - 2.5, j - 2.5, k - 2.5)) - v6[k][j][i]) <= tol;
  return n;
}

// At o (about the cell's centre): each patch's value mirrored by sign into
// values[], and the patch that attains the envelope (the smallest).
std::size_t lowestPatch(const std::vector<crease_detail::Fit>& patches, const Vec3& o, double sign,
                        double* values) {
  std::size_t first = 0;
  double v1 = std::numeric_limits<double>::infinity();
  for (std::size_t q = 0; q < patches.size(); ++q) {
    values[q] = sign * patches[q].at(o);
    if (values[q] < v1) v1 = values[q], first = q;
  }
  return first;
}

// The smallest patch of another face than `first` (g1: its gradient at o,
// mirrored), not parallel to it: a curved face has several patches, nearly
// parallel, and they meet at no edge. patches.size() when there is none.
std::size_t otherFace(const std::vector<crease_detail::Fit>& patches, const Vec3& o, double sign,
                      const double* values, std::size_t first, const Vec3& g1) {
  std::size_t second = patches.size();
  double v2 = std::numeric_limits<double>::infinity();
  for (std::size_t q = 0; q < patches.size(); ++q) {
    if (q == first || !(values[q] < v2)) continue;
    if (sameFace(sign * patches[q].gradient(o), g1)) continue;
    v2 = values[q], second = q;
  }
  return second;
}
}  // namespace

namespace crease_detail {

// Which voxels of a 5^3 a least-squares pass took (a refit over the same
// voxels gives the same solution, so it stops there).
struct Selection {
  std::uint64_t bits[2] = {0, 0};
  void add(int q) { bits[q >> 6] |= std::uint64_t(1) << (q & 63); }
  bool operator==(const Selection& o) const { return bits[0] == o.bits[0] && bits[1] == o.bits[1]; }
};

// The quadratic's basis at the 5^3 offsets (q = (dx + 2) + 5 ((dy + 2) +
// 5 (dz + 2))), their pairwise products (upper triangle, row by row) and
// squared lengths: the fits' inner loops read them instead of forming them.
struct QuadraticBasis {
  double at[125][10];
  double products[125][55];
  double o2[125];
  static const QuadraticBasis& get() {
    static const QuadraticBasis table;
    return table;
  }

 private:
  QuadraticBasis() {
    for (int q = 0; q < 125; ++q) {
      const int dx = q % 5 - 2, dy = q / 5 % 5 - 2, dz = q / 25 - 2;
      double* x = at[q];
      x[0] = 1.0, x[1] = dx, x[2] = dy, x[3] = dz;
      x[4] = 0.5 * dx * dx, x[5] = 0.5 * dy * dy, x[6] = 0.5 * dz * dz;
      x[7] = double(dx * dy), x[8] = double(dx * dz), x[9] = double(dy * dz);
      for (int r = 0, u = 0; r < 10; ++r)
        for (int t = r; t < 10; ++t, ++u) products[q][u] = x[r] * x[t];
      o2[q] = double(dx * dx + dy * dy + dz * dz);
    }
  }
};

enum class Refit { Solved, Same, Failed };

// One least-squares pass of the basis' first N terms (4: a plane, 10: a
// quadratic; a small ridge on the curvatures, where voxels that span no
// extent along some direction leave it undetermined, then 0) over the
// voxels of the 5^3 (v, in basis order) that agree with the model c within
// fitTol + curv |o|^2. It takes *sel and *n; c is solved for unless the
// voxels are `prev`'s (Same: the same voxels give the same solution), and
// stays as it was when fewer than minVoxels agree or the system is singular
// (Failed).
template <int N>
Refit refit(const double (&v)[125], double (&c)[N], double fitTol, double curv, int minVoxels,
            const Selection* prev, Selection* sel, int* n) {
  const QuadraticBasis& basis = QuadraticBasis::get();
  int chosen[125];
  *sel = Selection{}, *n = 0;
  for (int q = 0; q < 125; ++q) {
    const double* x = basis.at[q];
    double model = 0.0;
    for (int r = 0; r < N; ++r) model += c[r] * x[r];
    if (!(std::abs(model - v[q]) < fitTol + curv * basis.o2[q])) continue;  // NaN too
    sel->add(q);
    chosen[(*n)++] = q;
  }
  if (*n < minVoxels) return Refit::Failed;
  if (prev && *sel == *prev) return Refit::Same;
  double M[N][N] = {}, b[N] = {};
  for (int m = 0; m < *n; ++m) {
    const int q = chosen[m];
    const double* x = basis.at[q];
    const double* pr = basis.products[q];
    for (int r = 0, u = 0; r < N; ++r, u += 10 - N) {  // u: (r, t) in the 10-term triangle
      b[r] += x[r] * v[q];
      for (int t = r; t < N; ++t, ++u) M[r][t] += pr[u];
    }
  }
  for (int r = 4; r < N; ++r) M[r][r] += 1e-3;
  for (int r = 0; r < N; ++r)
    for (int t = 0; t < r; ++t) M[r][t] = M[t][r];
  return solveNormalEquations<N>(M, b, c) ? Refit::Solved : Refit::Failed;
}

// The patch of the face at voxel (i, j, k): the difference stencil most of
// its 3^3 agrees with, refitted over the agreeing voxels of its 5^3 as a
// plane and, where the face curves, a quadratic.
Fit voxelPatch(const Field& f, std::int64_t i, std::int64_t j, std::int64_t k,
               const CreaseParams& p) {
  Fit out;
  // The 5^3 around the voxel, read once (NaN where untrusted).
  double n5[5][5][5];
  int nValid = 0;
  for (int dz = 0; dz < 5; ++dz)
    for (int dy = 0; dy < 5; ++dy)
      for (int dx = 0; dx < 5; ++dx) {
        n5[dz][dy][dx] = f.at(i + dx - 2, j + dy - 2, k + dz - 2);
        nValid += !std::isnan(n5[dz][dy][dx]);
      }
  const double v0 = n5[2][2][2];
  if (std::isnan(v0)) return out;
  // Per axis: backward, forward and central differences (NaN when unusable).
  const double lo[3] = {n5[2][2][1], n5[2][1][2], n5[1][2][2]};
  const double hi[3] = {n5[2][2][3], n5[2][3][2], n5[3][2][2]};
  double d[3][3];
  for (int a = 0; a < 3; ++a)
    d[a][0] = v0 - lo[a], d[a][1] = hi[a] - v0, d[a][2] = 0.5 * (hi[a] - lo[a]);
  // How many of the 3^3 agree with the plane through the voxel with gradient g.
  auto agrees3 = [&](const Vec3& g) {
    int n = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const double v = n5[dz + 2][dy + 2][dx + 2];
          const double o2 = double(dx * dx + dy * dy + dz * dz);
          n += std::abs(v0 + g.x * dx + g.y * dy + g.z * dz - v) < p.fitTol + p.curvTol * o2;
        }
    return n;  // NaN never agrees
  };
  // First the essentially non-oscillatory choice per axis (central where
  // the axis is straight, else the straighter side); the search over all 27
  // stencils only when too few neighbours agree with it.
  Vec3 bestG(0.0);
  {
    auto second = [](double a, double b, double c) {
      const double e = std::abs(a - 2.0 * b + c);
      return std::isnan(e) ? std::numeric_limits<double>::infinity() : e;
    };
    const double lo2[3] = {n5[2][2][0], n5[2][0][2], n5[0][2][2]};
    const double hi2[3] = {n5[2][2][4], n5[2][4][2], n5[4][2][2]};
    for (int a = 0; a < 3; ++a) {
      const double straight = second(lo[a], v0, hi[a]);
      bestG[a] = straight < p.fitTol                                      ? d[a][2]
                 : second(lo2[a], lo[a], v0) <= second(v0, hi[a], hi2[a]) ? d[a][0]
                                                                          : d[a][1];
    }
  }
  int best = std::isnan(bestG.x + bestG.y + bestG.z) ? -1 : agrees3(bestG);
  for (int cx = 0; cx < 3 && best < 8; ++cx)
    for (int cy = 0; cy < 3; ++cy)
      for (int cz = 0; cz < 3; ++cz) {
        const Vec3 g(d[0][cx], d[1][cy], d[2][cz]);
        if (std::isnan(g.x) || std::isnan(g.y) || std::isnan(g.z)) continue;
        const int n = agrees3(g);
        if (n > best) best = n, bestG = g;
      }
  if (best < 8) return out;
  // Least squares over the agreeing voxels of the 5^3 (offsets from the
  // voxel): first a plane, then three times a quadratic (the face's own
  // curvature: a curved face's neighbours then agree within the rounding,
  // and a voxel across the kink, whose offset grows linearly, drops out).
  const double(&v)[125] = reinterpret_cast<const double(&)[125]>(n5);
  const double curv[3] = {p.curvTol, p.refitCurvTol, p.refitCurvTol};
  double cp[4] = {v0, bestG.x, bestG.y, bestG.z};
  double loose[4] = {};  // the first pass's plane: where the quadratic starts
  bool flat = true;
  int nTight = 0;
  Selection prev, sel;
  for (int pass = 0; pass < 3; ++pass) {
    int n;
    const Refit r = refit<4>(v, cp, p.fitTol, curv[pass], 8, pass ? &prev : nullptr, &sel, &n);
    if (r == Refit::Same) break;
    if (r == Refit::Failed) {
      if (pass == 0) return out;
      flat = false;
      break;
    }
    if (pass == 0) std::copy(cp, cp + 4, loose);
    prev = sel, nTight = n;
  }
  Fit plane;
  plane.ok = flat && std::abs(glm::length(Vec3(cp[1], cp[2], cp[3]) * p.metric) - 1.0) < p.normTol;
  plane.a = cp[0], plane.g = Vec3(cp[1], cp[2], cp[3]);
  // The quadratic could not keep quadraticGain times the plane's voxels.
  if (plane.ok && p.quadraticGain * nTight > nValid) return plane;
  // q(o) = c0 + c1..3 . o + c4 x^2/2 + c5 y^2/2 + c6 z^2/2 + c7 xy + c8 xz + c9 yz.
  double c[10] = {loose[0], loose[1], loose[2], loose[3], 0, 0, 0, 0, 0, 0};
  int nQuad = 0;
  for (int pass = 0; pass < 3; ++pass) {
    int n;
    const Refit r = refit<10>(v, c, p.fitTol, pass == 0 ? p.curvTol : p.refitCurvTol, 14,
                              pass ? &prev : nullptr, &sel, &n);
    if (r == Refit::Failed) return plane;
    if (r == Refit::Same) break;
    prev = sel, nQuad = n;
  }
  const Vec3 g(c[1], c[2], c[3]);
  if (!(std::abs(glm::length(g * p.metric) - 1.0) < p.normTol)) return plane;
  out.ok = true;
  out.a = c[0];
  out.g = g;
  // Only a gently curved face keeps its curvature (radius over 1 / maxCurv
  // voxels): a patch of the rounded distance outside a convex edge curves
  // sharply, and extrapolated to the other cells it would fall below the
  // distance and cut the edge; its tangent plane stays above it.
  const double curvature = std::sqrt(c[4] * c[4] + c[5] * c[5] + c[6] * c[6] +
                                     2.0 * (c[7] * c[7] + c[8] * c[8] + c[9] * c[9]));
  // A rounded flat face near a kink also bends its quadratic a little; it is
  // curved only where the quadratic explains clearly more voxels than the
  // plane did (quadraticGain; on a curved face the plane keeps a thin slab).
  if (plane.ok && nQuad < p.quadraticGain * nTight) return plane;
  if (!(curvature >= p.minCurvature && curvature < p.maxCurvature)) return plane;
  out.h[0] = c[4], out.h[1] = c[5], out.h[2] = c[6], out.h[3] = c[7], out.h[4] = c[8],
  out.h[5] = c[9];
  return out;
}

// Whether a cell can have an envelope at all, before any plane is fitted:
// the surface may pass it (a corner within sqrt(3)/2 of it, the farthest a
// point of the cell lies from its nearest corner) and its stencil has a kink.
bool mayHaveEnvelope(const Field& f, std::int64_t ci, std::int64_t cj, std::int64_t ck,
                     double kink) {
  double nearest = 1e9;
  for (int q = 0; q < 8; ++q) {
    const double v = f.at(ci + (q & 1), cj + (q >> 1 & 1), ck + (q >> 2));
    if (!std::isnan(v)) nearest = std::min(nearest, std::abs(v));
  }
  if (nearest > 0.9) return false;
  for (std::int64_t k = ck - 1; k <= ck + 2; ++k)
    for (std::int64_t j = cj - 1; j <= cj + 2; ++j)
      for (std::int64_t i = ci - 1; i <= ci + 2; ++i) {
        const double v = f.at(i, j, k);
        if (std::abs(f.at(i - 1, j, k) - 2 * v + f.at(i + 1, j, k)) > kink ||
            std::abs(f.at(i, j - 1, k) - 2 * v + f.at(i, j + 1, k)) > kink ||
            std::abs(f.at(i, j, k - 1) - 2 * v + f.at(i, j, k + 1)) > kink)
          return true;  // NaN fails each test
      }
  return false;
}

}  // namespace crease_detail

using crease_detail::Field;
using crease_detail::Fit;
using crease_detail::mayHaveEnvelope;
using crease_detail::voxelPatch;

CreaseModel::CreaseModel(const std::vector<float>& samples, std::int64_t px, std::int64_t py,
                         int pad, const std::int64_t dims[3], const CreaseParams& p) {
  for (int a = 0; a < 3; ++a) dims_[a] = dims[a];
  const std::int64_t pz = std::int64_t(samples.size()) / (px * py);
  field_ = Field{&samples, px, py, pz, pad, p.valid};
  params_ = p;
  const Field& f = field_;
  const std::int64_t nx = dims[0], ny = dims[1], nz = dims[2];
  const std::int64_t keys = (nx + 2) * (ny + 2) * (nz + 2);
  // (1) The flagged voxels, per slab in parallel (most of the set-up's time).
  const std::vector<float>& a = samples;
  const std::int64_t sy = px, sz = px * py;
  std::vector<std::vector<std::int64_t>> flagged(static_cast<std::size_t>(nz + 2));
  tbb::parallel_for(std::int64_t(-1), nz + 1, [&](std::int64_t k) {
    std::vector<std::int64_t>& out = flagged[std::size_t(k + 1)];
    for (std::int64_t j = -1; j <= ny; ++j) {
      // Voxels -1 .. n and their neighbours lie in the padding (pad >= 2).
      const std::int64_t row = pad + px * ((j + pad) + py * (k + pad));
      for (std::int64_t i = -1; i <= nx; ++i) {
        const std::size_t q = std::size_t(row + i);
        const double v = a[q];
        if (!(std::abs(v) < p.valid)) continue;
        auto trusted = [&](double u) { return std::abs(u) < p.valid; };
        bool kink = false;
        for (const std::int64_t step : {std::int64_t(1), sy, sz}) {
          const std::size_t s1 = std::size_t(step), s2 = 2 * s1;
          const double lo = a[q - s1], hi = a[q + s1];
          if (!trusted(lo) || !trusted(hi) || !(std::abs(lo - 2.0 * v + hi) > p.kink)) continue;
          // Where the kink is: the lines through the two voxels either side
          // meet there. One deeper than kinkDepth is where the faces of a
          // thin plate (a floor, a disk) meet, not an edge the surface has.
          const double lo2 = a[q - s2], hi2 = a[q + s2];
          if (trusted(lo2) && trusted(hi2)) {
            const double sL = lo - lo2, sR = hi2 - hi;
            if (std::abs(sL - sR) > 1e-6) {
              const double x = (hi - lo - sL - sR) / (sL - sR);  // voxels from this one
              if (std::abs(x) <= 1.0 && std::abs(lo + sL * (x + 1.0)) > p.kinkDepth) continue;
            }
          }
          kink = true;
          break;
        }
        if (kink) out.push_back(cellKey(i, j, k));
      }
    }
  });
  // (2) They mark the cells whose stencil (voxels ci - 1 .. ci + 2) holds
  // them; of those, the ones the surface may pass. Each slab of cells is
  // one task (flagged voxels of slabs ck - 1 .. ck + 2), in key order.
  std::vector<std::vector<std::int64_t>> perSlab(flagged.size());
  tbb::parallel_for(std::int64_t(-1), nz + 1, [&](std::int64_t ck) {
    std::vector<std::uint8_t> marked(std::size_t((nx + 2) * (ny + 2)), 0);
    bool any = false;
    for (std::int64_t k = std::max<std::int64_t>(-1, ck - 1); k <= std::min(nz, ck + 2); ++k)
      for (const std::int64_t key : flagged[std::size_t(k + 1)]) {
        const auto [i, j, k0] = cellOf(key);
        for (std::int64_t cj = std::max<std::int64_t>(-1, j - 2); cj <= std::min(ny, j + 1); ++cj)
          for (std::int64_t ci = std::max<std::int64_t>(-1, i - 2); ci <= std::min(nx, i + 1); ++ci)
            marked[std::size_t((ci + 1) + (nx + 2) * (cj + 1))] = 1, any = true;
      }
    if (!any) return;
    for (std::int64_t cj = -1; cj <= ny; ++cj)
      for (std::int64_t ci = -1; ci <= nx; ++ci)
        if (marked[std::size_t((ci + 1) + (nx + 2) * (cj + 1))] &&
            mayHaveEnvelope(f, ci, cj, ck, p.kink))
          perSlab[std::size_t(ck + 1)].push_back(cellKey(ci, cj, ck));
  });
  flagged = {};
  std::vector<std::int64_t> creaseCells;
  for (const std::vector<std::int64_t>& slab : perSlab)
    creaseCells.insert(creaseCells.end(), slab.begin(), slab.end());
  perSlab = {};
  // (3), (4) wait for the first query of a cell (find): a render reads a
  // fraction of them. A cell's fits are of voxels ci - 2 .. ci + 3: each
  // padded slab of voxels is marked by its own task from the cells that
  // reach it (the keys are sorted by slab).
  std::vector<std::uint64_t> cellBits(std::size_t((keys + 63) / 64), 0);
  for (const std::int64_t key : creaseCells)
    cellBits[std::size_t(key / 64)] |= std::uint64_t(1) << (key % 64);
  std::vector<std::uint8_t, LargeAllocator<std::uint8_t>> voxelMask(samples.size(), 0);
  const std::int64_t slabKeys = (nx + 2) * (ny + 2);
  tbb::parallel_for(std::int64_t(-pad), pz - pad, [&](std::int64_t k) {
    // Cells ck in [k - 3, k + 2], key slab ck + 1.
    const auto from = std::lower_bound(creaseCells.begin(), creaseCells.end(),
                                       (std::max<std::int64_t>(-1, k - 3) + 1) * slabKeys);
    const auto to = std::lower_bound(creaseCells.begin(), creaseCells.end(),
                                     (std::min(nz, k + 2) + 2) * slabKeys);
    for (auto it = from; it < to; ++it) {
      const std::int64_t key = *it;
      const auto [ci, cj, ck] = cellOf(key);
      for (std::int64_t j = cj - 2; j <= cj + 3; ++j)
        for (std::int64_t i = ci - 2; i <= ci + 3; ++i)
          if (f.inside(i, j, k))
            voxelMask[std::size_t((i + pad) + px * ((j + pad) + py * (k + pad)))] = 1;
    }
  });
  std::vector<std::uint64_t> voxelBits(std::size_t((samples.size() + 63) / 64), 0);
  tbb::parallel_for(std::size_t(0), voxelBits.size(), [&](std::size_t w) {
    std::uint64_t word = 0;
    for (std::size_t b = 0; b < 64 && 64 * w + b < voxelMask.size(); ++b)
      word |= std::uint64_t(voxelMask[64 * w + b]) << b;
    voxelBits[w] = word;
  });
  cells_.assign(std::move(cellBits));
  fits_.assign(std::move(voxelBits));
}

Fit CreaseModel::fit(std::int64_t i, std::int64_t j, std::int64_t k) const {
  if (!field_.inside(i, j, k)) return Fit{};
  const std::int64_t key =
      (i + field_.pad) + field_.px * ((j + field_.pad) + field_.py * (k + field_.pad));
  Fit scratch;
  return fits_.get(
      key, [&](std::int64_t) { return voxelPatch(field_, i, j, k, params_); }, &scratch);
}

const CreaseModel::Entry& CreaseModel::entry(std::int64_t key, Entry* scratch) const {
  return cells_.get(
      key,
      [&](std::int64_t) {
        Entry e;
        cellEnvelope(key, &e);
        const auto [ci, cj, ck] = cellOf(key);
        e.centre = Vec3(double(ci) + 0.5, double(cj) + 0.5, double(ck) + 0.5);
        return e;
      },
      scratch);
}

void CreaseModel::cellEnvelope(std::int64_t key, Entry* e) const {
  const Field& f = field_;
  const CreaseParams& p = params_;
  const auto [ci, cj, ck] = cellOf(key);
  // The 6^3 around the cell (voxels ci - 2 .. ci + 3), NaN where untrusted.
  double v6[6][6][6];
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) v6[k][j][i] = f.at(ci - 2 + i, cj - 2 + j, ck - 2 + k);
  // (Only crease cells come here: mayHaveEnvelope found the surface may pass.)
  // The envelope's side: the sign of the kink (v = -s of a convex solid is
  // concave, so its second differences are negative).
  double kinkSum = 0.0;
  for (int k = 1; k < 5; ++k)
    for (int j = 1; j < 5; ++j)
      for (int i = 1; i < 5; ++i) {
        const double v = v6[k][j][i];
        for (double sd :
             {v6[k][j][i - 1] - 2 * v + v6[k][j][i + 1], v6[k][j - 1][i] - 2 * v + v6[k][j + 1][i],
              v6[k - 1][j][i] - 2 * v + v6[k + 1][j][i]})
          if (std::abs(sd) > p.kink) kinkSum += sd;  // NaN fails the test
      }
  if (kinkSum == 0.0) return;
  const bool lower = kinkSum < 0.0;
  // The patches of the 4^3 (of the 6^3 where those do not make a
  // consistent envelope: a corner), merged where they agree.
  std::vector<Patch> means[2];
  e->lower = lower, e->split = -1;
  e->has = false;
  for (int reach = 1; reach <= 2 && !e->has; ++reach) {
    e->patches.clear();
    e->has = envelopeOf(v6, ci, cj, ck, lower, reach, &e->patches, &means[reach - 1]);
  }
  // Mixed corners only where neither makes an envelope of one kind.
  for (int reach = 0; reach < 2 && !e->has; ++reach) e->has = mixedCorner(v6, means[reach], e);
  if (!e->has) {
    e->patches.clear();
    return;
  }
  for (const Patch& pl : e->patches) e->support.push_back(supportOf(pl, v6, p.envTol));
}

// A corner where a face cuts an edge of the other convexity (a CSG cut
// through a convex edge, a notch's concave edge ending on a face): one
// patch against the envelope of the others.
bool CreaseModel::mixedCorner(const double (&v6)[6][6][6], const std::vector<Patch>& means,
                              Entry* e) const {
  // One patch per face (patches within 18 degrees): the one that reproduces
  // most voxels of the 4^3 (near a corner a face's voxels are few, and the
  // rounded distance around the edges adds patches of their own).
  std::vector<Patch> faces;
  std::vector<int> support;
  for (const Patch& pl : means) {
    const int n = supportOf(pl, v6, params_.envTol);
    std::size_t f = 0;
    while (f < faces.size() && !sameFace(faces[f].g, pl.g)) ++f;
    if (f == faces.size())
      faces.push_back(pl), support.push_back(n);
    else if (n > support[f])
      faces[f] = pl, support[f] = n;
  }
  if (faces.size() < 3 || faces.size() > kMaxMixedPatches) return false;
  for (const double sign : {1.0, -1.0})
    for (std::size_t q = 0; q < faces.size(); ++q)
      if (mixedCornerFits(v6, faces, q, sign)) {
        e->patches = faces;
        e->lower = sign > 0.0;
        e->split = int(q);
        return true;
      }
  return false;
}

// Whether min(q_split, max of the others) (the patches mirrored by sign: a
// face cutting a concave edge; sign -1 mirrors max(q_split, min of the
// others), a face filling a convex one) reproduces the 4^3 of v6 where
// such a corner's distance is that expression: everywhere but behind the
// inner edge (inside both of its faces the distance to it is larger) and
// past the cutting face (where the nearest point of the solid is an edge).
bool CreaseModel::mixedCornerFits(const double (&v6)[6][6][6], const std::vector<Patch>& patches,
                                  std::size_t split, double sign) const {
  const CreaseParams& p = params_;
  const Vec3 gs = patches[split].g;
  // The inner edge needs two faces, neither the cutting one, all three
  // clearly apart (a smooth, strongly curved surface is no corner, though
  // three of its patches may bound a 4^3 closely).
  auto apart = [](const Vec3& a, const Vec3& b) {
    return glm::dot(a, b) < kCornerFaces * glm::length(a) * glm::length(b);
  };
  bool edge = false;
  for (std::size_t a = 0; a < patches.size() && !edge; ++a)
    for (std::size_t b = a + 1; b < patches.size() && !edge; ++b)
      edge = a != split && b != split && apart(patches[a].g, patches[b].g) &&
             apart(patches[a].g, gs) && apart(patches[b].g, gs);
  if (!edge) return false;
  for (int k = 1; k < 5; ++k)
    for (int j = 1; j < 5; ++j)
      for (int i = 1; i < 5; ++i) {
        const double v = v6[k][j][i];
        if (std::isnan(v)) continue;
        const Vec3 o(i - 2.5, j - 2.5, k - 2.5);
        const double w = sign * v, a = sign * patches[split].at(o);
        double inner = -1e9;
        bool behind = false;  // inside two faces of the inner edge
        for (std::size_t q = 0; q < patches.size(); ++q) {
          if (q == split) continue;
          const double e = sign * patches[q].at(o);
          if (e > 0.0)
            for (std::size_t r = 0; r < q && !behind; ++r)
              behind = r != split && sign * patches[r].at(o) > 0.0 &&
                       !sameFace(patches[q].g, patches[r].g);
          inner = std::max(inner, e);
        }
        const double env = std::min(a, inner);
        bool ok;
        if (a < 0.0)
          ok = w <= p.envTol && env < p.envTol;  // past the cutting face: outside
        else if (behind && w > 0.0)
          ok = env <= w + p.envTol;  // an underestimate there
        else
          ok = std::abs(env - w) <= p.envTol;
        if (!ok) return false;
      }
  return true;
}

bool CreaseModel::envelopeOf(const double (&v6)[6][6][6], std::int64_t ci, std::int64_t cj,
                             std::int64_t ck, bool lower, int reach, std::vector<Patch>* out,
                             std::vector<Patch>* means) const {
  const CreaseParams& p = params_;
  const Vec3 centre(double(ci) + 0.5, double(cj) + 0.5, double(ck) + 0.5);
  // Each voxel's patch moved to the cell's centre; patches that agree there
  // (value within mergeTol, gradient within 0.03) are averaged.
  struct Merged {
    Patch sum;
    int n = 0;
    // sum / n, kept up to date: the search below compares with every
    // cluster for every voxel (a divide there was most of a curved cell's time).
    Vec3 meanG{0.0};
    double meanA = 0.0;
  };
  std::vector<Merged> merged;
  for (int k = 2 - reach; k < 4 + reach; ++k)
    for (int j = 2 - reach; j < 4 + reach; ++j)
      for (int i = 2 - reach; i < 4 + reach; ++i) {
        if (std::isnan(v6[k][j][i])) continue;
        const Vec3 at(double(ci - 2 + i), double(cj - 2 + j), double(ck - 2 + k));
        Fit fit = this->fit(ci - 2 + i, cj - 2 + j, ck - 2 + k);
        if (!fit.ok) continue;
        // Off the solid's side, near an edge the distance is the rounded one
        // around it, not a face's; rounded voxels there do not tell the two
        // apart, so only their tangent patches (upper bounds) are kept.
        if (!p.curvedOffSide && (lower ? v6[k][j][i] < 0.0 : v6[k][j][i] > 0.0))
          for (double& h : fit.h) h = 0.0;
        Patch moved = fit;
        moved.a = fit.at(centre - at);
        moved.g = fit.gradient(centre - at);
        auto same = std::find_if(merged.begin(), merged.end(), [&](const Merged& m) {
          const Vec3 dg = m.meanG - moved.g;
          return std::max({std::abs(dg.x), std::abs(dg.y), std::abs(dg.z)}) < 0.03 &&
                 std::abs(m.meanA - moved.a) < p.mergeTol;
        });
        if (same == merged.end()) {
          merged.push_back(Merged{moved, 1, moved.g, moved.a});
          continue;
        }
        same->sum.a += moved.a, same->sum.g += moved.g, ++same->n;
        for (int q = 0; q < 6; ++q) same->sum.h[q] += moved.h[q];
        same->meanG = same->sum.g / double(same->n), same->meanA = same->sum.a / double(same->n);
      }
  // Those that keep to the envelope's side at every voxel of the 4^3.
  std::vector<Patch>& patches = *out;
  means->clear();
  for (const Merged& m : merged) {
    Patch pl = m.sum;
    pl.a /= double(m.n), pl.g /= double(m.n);
    for (int q = 0; q < 6; ++q) pl.h[q] /= double(m.n);
    means->push_back(pl);
    bool keeps = true;
    for (int k = 1; k < 5 && keeps; ++k)
      for (int j = 1; j < 5 && keeps; ++j)
        for (int i = 1; i < 5 && keeps; ++i) {
          const double v = v6[k][j][i];
          if (std::isnan(v)) continue;
          const double e = pl.at(Vec3(i - 1.5 - 1.0, j - 1.5 - 1.0, k - 1.5 - 1.0)) - v;
          keeps = lower ? e >= -p.envTol : e <= p.envTol;
        }
    if (keeps) patches.push_back(pl);
  }
  return patches.size() >= 2 && patches.size() <= kMaxPatches &&
         pureEnvelopeFits(v6, patches, lower);
}

bool CreaseModel::pureEnvelopeFits(const double (&v6)[6][6][6], const std::vector<Patch>& patches,
                                   bool lower) const {
  const CreaseParams& p = params_;
  // The envelope is exact on the solid's side of the surface (inside a
  // convex solid the distance is the largest of its faces'), and on the
  // other side it must stay there: a patch that no voxel gave (a face of a
  // corner whose voxels fitted none) would otherwise claim space for the
  // solid.
  for (int k = 1; k < 5; ++k)
    for (int j = 1; j < 5; ++j)
      for (int i = 1; i < 5; ++i) {
        const double v = v6[k][j][i];
        if (std::isnan(v)) continue;
        const Vec3 o(i - 2.5, j - 2.5, k - 2.5);  // the voxel about the centre
        double env = lower ? 1e9 : -1e9;
        for (const Patch& pl : patches) {
          const double e = pl.at(o);
          env = lower ? std::min(env, e) : std::max(env, e);
        }
        const bool solidSide = lower ? v >= 0.0 : v <= 0.0;
        const bool ok =
            solidSide ? std::abs(env - v) <= p.envTol : (lower ? env < p.envTol : env > -p.envTol);
        if (!ok) return false;
      }
  return true;
}

bool CreaseModel::edgeAt(const Vec3& c, Vec3* point, Vec3* direction, Vec3* faceGradients) const {
  std::int64_t key;
  if (!cellKeyAt(c, &key) || !cells_.has(key)) return false;
  Entry scratch;
  const Entry& e = entry(key, &scratch);
  if (!e.has || e.split >= 0) return false;
  // The patch that attains the envelope and the nearest of another face, as
  // in envelopeAt.
  const double sign = e.lower ? 1.0 : -1.0;
  const Vec3 o = c - e.centre;
  double values[kMaxPatches];  // mirrored
  const std::size_t first = lowestPatch(e.patches, o, sign, values);
  const Vec3 g1 = e.patches[first].gradient(o);
  const std::size_t second = otherFace(e.patches, o, sign, values, first, sign * g1);
  if (second == e.patches.size()) return false;
  const Vec3 g2 = e.patches[second].gradient(o);
  const double v1 = values[first], v2 = values[second];
  // The planes v_k + g_k . (x - c) = 0 meet on the line through
  // c + a g1 + b g2 (the point nearest c) along g1 x g2.
  const double a11 = glm::dot(g1, g1), a12 = glm::dot(g1, g2), a22 = glm::dot(g2, g2);
  const double det = a11 * a22 - a12 * a12;
  if (!(det > 1e-9 * a11 * a22)) return false;
  const double r1 = -sign * v1, r2 = -sign * v2;  // unmirrored plane values, negated
  const double a = (r1 * a22 - r2 * a12) / det, b = (r2 * a11 - r1 * a12) / det;
  *point = c + a * g1 + b * g2;
  *direction = glm::normalize(glm::cross(g1, g2));
  if (faceGradients) faceGradients[0] = g1, faceGradients[1] = g2;
  return true;
}

bool CreaseModel::envelopeAt(std::int64_t key, const Vec3& c, double* value, Vec3* gradient) const {
  Entry scratch;
  const Entry& e = entry(key, &scratch);
  if (!e.has) return false;
  // The envelope: the smallest patch (a convex edge), the largest (concave);
  // mirrored (sign = -1) the concave case is the convex one.
  const double sign = e.lower ? 1.0 : -1.0;
  const Vec3 o = c - e.centre;
  if (e.split >= 0) {
    // A mixed corner: min(cutting face, max of the others), mirrored.
    const std::size_t s = std::size_t(e.split);
    double inner = -std::numeric_limits<double>::infinity();
    std::size_t innerAt = s;
    for (std::size_t q = 0; q < e.patches.size(); ++q) {
      if (q == s) continue;
      const double v = sign * e.patches[q].at(o);
      if (v > inner) inner = v, innerAt = q;
    }
    const double a = sign * e.patches[s].at(o);
    const std::size_t at = a <= inner ? s : innerAt;
    *value = a <= inner ? sign * a : sign * inner;
    if (gradient) *gradient = e.patches[at].gradient(o);
    return true;
  }
  double values[kMaxPatches];  // each patch's, mirrored
  const std::size_t first = lowestPatch(e.patches, o, sign, values);
  const double v1 = values[first];
  const Vec3 g1 = sign * e.patches[first].gradient(o);
  // The other face, off the solid's side only.
  double v2 = std::numeric_limits<double>::infinity();
  Vec3 g2(0.0);
  if (v1 < 0.0) {
    const std::size_t second = otherFace(e.patches, o, sign, values, first, g1);
    if (second < e.patches.size()) v2 = values[second], g2 = sign * e.patches[second].gradient(o);
  }
  // On the solid's side the envelope is the distance (v = min of the faces'
  // distances). Off it, the distance is to the nearest point of the solid:
  // past two faces that is the edge where they meet, farther than either
  // face, so the envelope alone would read the near misses around an edge
  // too close (coverage antialiasing turns that into bright streaks).
  // Linearised about c: faces with unit normals n1, n2 at distances
  // d1 = v1/|g1|, d2 = v2/|g2|, cos = n1.n2; the point is in the edge's
  // region when stepping onto face 1 leaves it outside face 2.
  double dist = v1;
  Vec3 grad = g1;
  // The normal of a face that two patches describe (rounded voxels fit a
  // face's plane a little differently by the edge): the one more voxels
  // bear out, wherever the two are within envTol of each other.
  for (std::size_t q = 0, best = first; q < e.patches.size(); ++q)
    if (q != first && e.support[q] > e.support[best] && values[q] - v1 <= params_.envTol &&
        sameFace(e.patches[q].g, e.patches[first].g))
      best = q, grad = sign * e.patches[q].gradient(o);
  if (v1 < 0.0 && v2 < 0.0) {
    const double l1 = glm::length(g1), l2 = glm::length(g2);
    if (l1 > 0.0 && l2 > 0.0) {
      const Vec3 n1 = g1 / l1, n2 = g2 / l2;
      const double d1 = v1 / l1, d2 = v2 / l2, cs = glm::dot(n1, n2), sn2 = 1.0 - cs * cs;
      if (d2 - d1 * cs < 0.0 && sn2 > 1e-6) {
        const double dd = std::sqrt(std::max(0.0, (d1 * d1 + d2 * d2 - 2.0 * cs * d1 * d2) / sn2));
        if (dd > 0.0) {
          dist = -dd * l1;  // in the first face's units (|g| = 1 up to the metric)
          grad = ((d1 - cs * d2) * n1 + (d2 - cs * d1) * n2) * (-l1 / (sn2 * dd));
        }
      }
    }
  }
  *value = sign * dist;
  if (gradient) *gradient = sign * grad;
  return true;
}

}  // namespace vs
