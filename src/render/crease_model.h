// Sharp edges of the distance reconstruction (reconstruction.cpp, docs/RENDER.md
// "Creases"): near a crease the inverted distance is an envelope of planes.
//
// Why: a convex edge of a solid is a kink of the signed distance s: inside,
// max(d1, d2) of its two face planes. Any smooth interpolant of its samples
// rounds the kink, and its 0 level retreats up to a few tenths of a voxel
// from the true edge. But the distance of a convex solid is a convex function,
// so each voxel's tangent plane is a lower bound of it and the largest of the
// nearby tangent planes is the edge itself; at a concave edge the smallest.
// The voxels stay a plain volume: everything here is read from the distances.
//
// What it does, once per volume. (1) Flags the voxels whose distance is not
// locally linear (a second difference along an axis above `kink`). (2) The
// cells whose 4^3 Catmull-Rom stencil holds a flagged voxel are crease cells.
// (3) Each voxel of their stencils gets a tangent plane: of the one-sided and
// central differences, the one that the most neighbours of its 3^3 agree with
// (within `fitTol` + `curvTol` |u - v|^2), refitted by least squares over the
// agreeing voxels of its 5^3 (which averages 8-bit rounding); a voxel that
// fewer than 8 neighbours agree with (the rounded side of the edge, noise) has
// none. (4) Per crease cell, the planes of its 4^3 are merged when they agree
// (gradient within 0.03, value at the cell within `mergeTol`) and the
// envelope is chosen: the minimum of the planes of the stored field v = -s
// (a convex solid; every plane lies above every voxel of the 4^3, within
// `envTol`), or the maximum (a concave edge: every plane below), or none (a
// saddle, a single plane, or more than 16 planes: a curved region) where the
// Catmull-Rom field stays.
//
// Contract. find(c) gives the envelope's value and gradient (d v / d index,
// that of the plane that attains it) at a fractional index c whose cell has
// one, and false elsewhere (outside the index box [-1, dims] too). Only
// valid voxels (|v| < `valid`, so never a clamped one) contribute. Memory: one
// bit per cell, and per crease cell an entry and its planes (about 100 bytes).
#pragma once

#include <oneapi/tbb/concurrent_unordered_map.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "volsample/core/math.h"

namespace vs {

namespace crease_detail {

// The padded distances with validity: what the crease model reads.
struct Field {
  const std::vector<float>* a = nullptr;
  std::int64_t px = 0, py = 0, pz = 0;
  int pad = 0;
  double valid = 0.0;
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

// A voxel's tangent plane: v(x) = a + g.(x - voxel).
struct Fit {
  bool ok = false;
  double a = 0.0;
  Vec3 g{0.0};
};

}  // namespace crease_detail

struct CreaseParams {
  double valid = 2.5;           // |v| below this: a voxel's distance is trusted
  double kink = 0.1;            // a second difference above this flags a voxel
  double fitTol = 0.01;         // a neighbour agrees with a plane within this ...
  double curvTol = 0.03;        // ... plus this times its squared distance
  double refitCurvTol = 0.005;  // the same for the refits
  double envTol = 0.02;         // an envelope's planes may cross a voxel by this
  double mergeTol = 0.02;
  // A signed distance has a unit gradient: |g * metric| within normTol of 1
  // (metric = voxel unit / spacing per axis), else the plane is a secant.
  Vec3 metric{1.0};
  double normTol = 0.02;
};

class CreaseModel {
 public:
  CreaseModel() = default;
  /// `v(i, j, k)` for i in [-pad, nx + pad) (and so on) is
  /// samples[(i + pad) + px ((j + pad) + py (k + pad))].
  CreaseModel(const std::vector<float>& samples, std::int64_t px, std::int64_t py, int pad,
              const std::int64_t dims[3], const CreaseParams& params);

  bool find(const Vec3& c, double* value, Vec3* gradient) const;

 private:
  struct Plane {
    double a;  // v(x) = a + g.x, x the absolute voxel index
    Vec3 g;
  };
  struct Entry {
    bool has = false;
    bool lower = false;  // the minimum of the planes (a convex solid), else the maximum
    std::vector<Plane> planes;
  };
  std::int64_t cellKey(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return (i + 1) + (dims_[0] + 2) * ((j + 1) + (dims_[1] + 2) * (k + 1));
  }
  // A crease cell's envelope and a voxel's tangent plane, computed on first
  // use and kept (concurrent maps: any thread may be first; the result is
  // the same).
  const Entry& entry(std::int64_t key) const;
  bool cellEnvelope(std::int64_t key, bool* lower, std::vector<Plane>* planes) const;
  bool envelopeOf(const double (&v6)[6][6][6], std::int64_t ci, std::int64_t cj, std::int64_t ck,
                  bool lower, int reach, std::vector<Plane>* planes) const;
  const crease_detail::Fit& fit(std::int64_t i, std::int64_t j, std::int64_t k) const;

  crease_detail::Field field_;  // borrows the reconstruction's distances
  CreaseParams params_;
  std::int64_t dims_[3] = {0, 0, 0};
  std::vector<std::uint64_t> bits_;  // per cell key: a crease cell
  mutable tbb::concurrent_unordered_map<std::int64_t, Entry> cells_;
  mutable tbb::concurrent_unordered_map<std::int64_t, crease_detail::Fit> fits_;
};

}  // namespace vs
