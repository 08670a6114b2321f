#include "crease_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "robust_gradient.h"

namespace vs {

namespace {

// The padded distances with validity: what the crease model reads.
struct Field {
  const std::vector<float>* a;
  std::int64_t px, py, pz;
  int pad;
  double valid;
  bool inside(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i >= -pad && j >= -pad && k >= -pad && i < px - pad && j < py - pad && k < pz - pad;
  }
  // NaN where the distance is not trusted (clamped, beyond the padding).
  double at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    if (!inside(i, j, k)) return std::numeric_limits<double>::quiet_NaN();
    const double v = (*a)[std::size_t((i + pad) + px * ((j + pad) + py * (k + pad)))];
    return std::abs(v) < valid ? v : std::numeric_limits<double>::quiet_NaN();
  }
};

struct Fit {
  bool ok = false;
  double a = 0.0;  // value at the voxel
  Vec3 g{0.0};
};

// The tangent plane at voxel (i, j, k): the difference stencil most of its
// 3^3 agrees with, refitted over the agreeing voxels of its 5^3.
Fit tangentPlane(const Field& f, std::int64_t i, std::int64_t j, std::int64_t k,
                 const CreaseParams& p) {
  Fit out;
  const double v0 = f.at(i, j, k);
  if (std::isnan(v0)) return out;
  const std::int64_t c[3] = {i, j, k};
  // Per axis: backward, forward and central differences (NaN when unusable).
  double d[3][3];
  for (int a = 0; a < 3; ++a) {
    std::int64_t lo[3] = {c[0], c[1], c[2]}, hi[3] = {c[0], c[1], c[2]};
    --lo[a], ++hi[a];
    const double vl = f.at(lo[0], lo[1], lo[2]), vh = f.at(hi[0], hi[1], hi[2]);
    d[a][0] = v0 - vl, d[a][1] = vh - v0, d[a][2] = 0.5 * (vh - vl);
  }
  auto agrees = [&](const Vec3& g, double a0, int r, auto&& visit) {
    int n = 0;
    for (int dz = -r; dz <= r; ++dz)
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const double v = f.at(i + dx, j + dy, k + dz);
          if (std::isnan(v)) continue;
          const Vec3 o(dx, dy, dz);
          const double e = std::abs(a0 + glm::dot(g, o) - v);
          if (e < p.fitTol + p.curvTol * glm::dot(o, o)) ++n, visit(o, v);
        }
    return n;
  };
  auto none = [](const Vec3&, double) {};
  int best = -1;
  Vec3 bestG(0.0);
  for (int cx = 0; cx < 3; ++cx)
    for (int cy = 0; cy < 3; ++cy)
      for (int cz = 0; cz < 3; ++cz) {
        const Vec3 g(d[0][cx], d[1][cy], d[2][cz]);
        if (std::isnan(g.x) || std::isnan(g.y) || std::isnan(g.z)) continue;
        const int n = agrees(g, v0, 1, none);
        if (n > best) best = n, bestG = g;
      }
  if (best < 8) return out;
  // Least squares over the agreeing voxels of the 5^3 (offsets from the
  // voxel), then twice more over those that agree with the refit within a
  // tighter curvature allowance (so that no voxel across the kink pulls it).
  Vec3 g = bestG;
  double a0 = v0, x[4] = {v0, g.x, g.y, g.z};
  const double curv[3] = {p.curvTol, p.refitCurvTol, p.refitCurvTol};
  for (int pass = 0; pass < 3; ++pass) {
    double M[4][4] = {}, b[4] = {};
    int n = 0;
    for (int dz = -2; dz <= 2; ++dz)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const double v = f.at(i + dx, j + dy, k + dz);
          if (std::isnan(v)) continue;
          const Vec3 o(dx, dy, dz);
          if (!(std::abs(a0 + glm::dot(g, o) - v) < p.fitTol + curv[pass] * glm::dot(o, o)))
            continue;
          ++n;
          const double xr[4] = {1.0, o.x, o.y, o.z};
          for (int r = 0; r < 4; ++r) {
            b[r] += xr[r] * v;
            for (int q = 0; q < 4; ++q) M[r][q] += xr[r] * xr[q];
          }
        }
    if (n < 8 || !solveNormalEquations4(M, b, x)) return out;
    a0 = x[0], g = Vec3(x[1], x[2], x[3]);
  }
  if (!(std::abs(glm::length(g * p.metric) - 1.0) < p.normTol)) return out;
  out.ok = true;
  out.a = x[0];
  out.g = g;
  return out;
}

}  // namespace

CreaseModel::CreaseModel(const std::vector<float>& samples, std::int64_t px, std::int64_t py,
                         int pad, const std::int64_t dims[3], const CreaseParams& p) {
  for (int a = 0; a < 3; ++a) dims_[a] = dims[a];
  const std::int64_t pz = std::int64_t(samples.size()) / (px * py);
  const Field f{&samples, px, py, pz, pad, p.valid};
  const std::int64_t nx = dims[0], ny = dims[1], nz = dims[2];
  const std::int64_t keys = (nx + 2) * (ny + 2) * (nz + 2);
  bits_.assign(std::size_t((keys + 63) / 64), 0);
  // (1), (2): flagged voxels mark the cells whose stencil holds them.
  std::vector<std::int64_t> creaseCells;
  std::vector<std::uint8_t> marked(std::size_t(keys), 0);
  for (std::int64_t k = -1; k <= nz; ++k)
    for (std::int64_t j = -1; j <= ny; ++j)
      for (std::int64_t i = -1; i <= nx; ++i) {
        const double v = f.at(i, j, k);
        if (std::isnan(v)) continue;
        bool kink = false;
        const std::int64_t c[3] = {i, j, k};
        for (int a = 0; a < 3 && !kink; ++a) {
          std::int64_t lo[3] = {c[0], c[1], c[2]}, hi[3] = {c[0], c[1], c[2]};
          --lo[a], ++hi[a];
          const double second = f.at(lo[0], lo[1], lo[2]) - 2.0 * v + f.at(hi[0], hi[1], hi[2]);
          kink = std::abs(second) > p.kink;  // false for NaN
        }
        if (!kink) continue;
        for (std::int64_t ck = std::max<std::int64_t>(-1, k - 2); ck <= std::min(nz, k + 1); ++ck)
          for (std::int64_t cj = std::max<std::int64_t>(-1, j - 2); cj <= std::min(ny, j + 1); ++cj)
            for (std::int64_t ci = std::max<std::int64_t>(-1, i - 2); ci <= std::min(nx, i + 1);
                 ++ci) {
              const std::int64_t key = cellKey(ci, cj, ck);
              if (!marked[std::size_t(key)])
                marked[std::size_t(key)] = 1, creaseCells.push_back(key);
            }
      }
  marked = {};
  std::sort(creaseCells.begin(), creaseCells.end());
  // (3): tangent planes, once per voxel that a crease cell's stencil reads.
  std::unordered_map<std::int64_t, Fit> fits;
  auto planeAt = [&](std::int64_t i, std::int64_t j, std::int64_t k) -> const Fit& {
    const std::int64_t key = (i + pad) + px * ((j + pad) + py * (k + pad));
    auto it = fits.find(key);
    if (it == fits.end()) it = fits.emplace(key, tangentPlane(f, i, j, k, p)).first;
    return it->second;
  };
  // (4): per crease cell, the envelope's side (the sign of the kink: v = -s
  // of a convex solid is concave), the planes that keep to it at every voxel
  // of the 4^3, merged.
  for (const std::int64_t key : creaseCells) {
    const std::int64_t ci = key % (nx + 2) - 1, cj = (key / (nx + 2)) % (ny + 2) - 1,
                       ck = key / ((nx + 2) * (ny + 2)) - 1;
    const Vec3 centre(double(ci) + 0.5, double(cj) + 0.5, double(ck) + 0.5);
    // Only near the surface (a corner within 1.5 of it): farther out the
    // stencil is mostly clamped and Catmull-Rom stays below the surface level.
    double nearest = 1e9;
    for (int q = 0; q < 8; ++q) {
      const double v = f.at(ci + (q & 1), cj + (q >> 1 & 1), ck + (q >> 2));
      if (!std::isnan(v)) nearest = std::min(nearest, std::abs(v));
    }
    if (nearest > 1.5) {
      continue;
    }
    double kinkSum = 0.0;
    for (std::int64_t k = ck - 1; k <= ck + 2; ++k)
      for (std::int64_t j = cj - 1; j <= cj + 2; ++j)
        for (std::int64_t i = ci - 1; i <= ci + 2; ++i) {
          const double v = f.at(i, j, k);
          if (std::isnan(v)) continue;
          const double sx = f.at(i - 1, j, k) - 2 * v + f.at(i + 1, j, k),
                       sy = f.at(i, j - 1, k) - 2 * v + f.at(i, j + 1, k),
                       sz = f.at(i, j, k - 1) - 2 * v + f.at(i, j, k + 1);
          for (double sd : {sx, sy, sz})
            if (std::abs(sd) > p.kink) kinkSum += sd;  // NaN fails the test
        }
    if (kinkSum == 0.0) {
      continue;
    }
    const bool lower = kinkSum < 0.0;
    // Does a plane keep to the envelope's side at every voxel of the 4^3?
    auto keeps = [&](const Vec3& g, double a) {
      for (std::int64_t k = ck - 1; k <= ck + 2; ++k)
        for (std::int64_t j = cj - 1; j <= cj + 2; ++j)
          for (std::int64_t i = ci - 1; i <= ci + 2; ++i) {
            const double v = f.at(i, j, k);
            if (std::isnan(v)) continue;
            const double e = a + glm::dot(g, Vec3(i, j, k)) - v;
            if (lower ? e < -p.envTol : e > p.envTol) return false;
          }
      return true;
    };
    struct Merged {
      Vec3 g{0.0};
      double atCentre = 0.0;
      int n = 0;
    };
    std::vector<Merged> merged;
    for (std::int64_t k = ck - 2; k <= ck + 3; ++k)
      for (std::int64_t j = cj - 2; j <= cj + 3; ++j)
        for (std::int64_t i = ci - 2; i <= ci + 3; ++i) {
          const Fit& fit = planeAt(i, j, k);
          if (!fit.ok || !keeps(fit.g, fit.a - glm::dot(fit.g, Vec3(i, j, k)))) continue;
          const double atCentre = fit.a + glm::dot(fit.g, centre - Vec3(i, j, k));
          auto same = std::find_if(merged.begin(), merged.end(), [&](const Merged& m) {
            const Vec3 dg = m.g / double(m.n) - fit.g;
            return std::max({std::abs(dg.x), std::abs(dg.y), std::abs(dg.z)}) < 0.03 &&
                   std::abs(m.atCentre / double(m.n) - atCentre) < p.mergeTol;
          });
          if (same == merged.end()) same = merged.insert(merged.end(), Merged{});
          same->g += fit.g, same->atCentre += atCentre, ++same->n;
        }
    if (merged.size() < 2 || merged.size() > 16) {
      continue;
    }
    std::vector<Plane> planes;
    for (const Merged& m : merged) {
      const Vec3 g = m.g / double(m.n);
      planes.push_back({m.atCentre / double(m.n) - glm::dot(g, centre), g});
    }
    // The envelope is exact on the solid's side of the surface (inside a
    // convex solid the distance is the largest of its faces'), and on the
    // other side it must stay there: a plane that no voxel gave (a face of a
    // corner whose voxels fitted none) would otherwise claim space for the
    // solid.
    bool consistent = true;
    for (std::int64_t k = ck - 1; k <= ck + 2 && consistent; ++k)
      for (std::int64_t j = cj - 1; j <= cj + 2 && consistent; ++j)
        for (std::int64_t i = ci - 1; i <= ci + 2 && consistent; ++i) {
          const double v = f.at(i, j, k);
          if (std::isnan(v)) continue;
          double env = lower ? 1e9 : -1e9;
          for (const Plane& pl : planes) {
            const double e = pl.a + glm::dot(pl.g, Vec3(i, j, k));
            env = lower ? std::min(env, e) : std::max(env, e);
          }
          const bool solidSide = lower ? v >= 0.0 : v <= 0.0;
          consistent = solidSide ? std::abs(env - v) <= p.envTol
                                 : (lower ? env < p.envTol : env > -p.envTol);
        }
    if (!consistent) {
      continue;
    }
    cells_.emplace(key, Cell{std::uint32_t(planes_.size()), std::uint16_t(planes.size()), lower});
    planes_.insert(planes_.end(), planes.begin(), planes.end());
    bits_[std::size_t(key / 64)] |= std::uint64_t(1) << (key % 64);
  }
}

bool CreaseModel::find(const Vec3& c, double* value, Vec3* gradient) const {
  if (cells_.empty()) return false;
  const Vec3 fl = glm::floor(c);
  const auto i = static_cast<std::int64_t>(fl.x), j = static_cast<std::int64_t>(fl.y),
             k = static_cast<std::int64_t>(fl.z);
  if (i < -1 || j < -1 || k < -1 || i > dims_[0] || j > dims_[1] || k > dims_[2]) return false;
  const std::int64_t key = cellKey(i, j, k);
  if (!(bits_[std::size_t(key / 64)] >> (key % 64) & 1)) return false;
  const Cell& cell = cells_.at(key);
  double best = cell.lower ? std::numeric_limits<double>::infinity()
                           : -std::numeric_limits<double>::infinity();
  const Plane* arg = nullptr;
  for (std::uint32_t q = cell.first; q < cell.first + cell.count; ++q) {
    const double v = planes_[q].a + glm::dot(planes_[q].g, c);
    if (cell.lower ? v < best : v > best) best = v, arg = &planes_[q];
  }
  *value = best;
  if (gradient) *gradient = arg->g;
  return true;
}

}  // namespace vs
