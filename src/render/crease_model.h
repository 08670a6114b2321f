// Sharp edges for the `creases` reconstruction (reconstruction.cpp,
// docs/RENDER.md "Creases"): near a crease the inverted distance is an
// envelope of the faces' patches.
//
// Why: a convex edge of a solid is a kink of the signed distance s: inside,
// max(d1, d2) of its two faces' distances. Any smooth interpolant of its
// samples rounds the kink, and its 0 level retreats up to a few tenths of a
// voxel from the true edge. But near the edge the stored field v = -s is the
// smaller of the faces' own smooth fields (the larger at a concave edge), so
// one patch per face, read from the voxels on that face's side, and their
// envelope reproduce it, kink and all. The voxels stay a plain volume:
// everything here is read from the distances.
//
// Once per volume (parallel slabs): (1) flags the voxels whose distance is
// not locally linear (a second difference along an axis above `kink`) unless
// the kink lies deeper than `kinkDepth` (a plate's mid-plane, not an edge);
// (2) the cells whose 4^3 Catmull-Rom stencil holds a flagged voxel, that the
// surface may pass (a corner within sqrt(3)/2 of it) and whose stencil has a
// kink, are crease cells (one bit each). On a cell's first query (find), and
// kept: (3) each voxel of its stencil gets its face's patch, once per voxel:
// the per-axis essentially non-oscillatory difference (central where the axis
// is straight, else the straighter side; the best of all 27 one-sided/central
// stencils when fewer than 8 of its 3^3 agree), refitted as a plane three
// times by least squares over the agreeing voxels of its 5^3 (within `fitTol`
// + `curvTol` |u - v|^2, then `refitCurvTol`), which averages 8-bit rounding,
// and as a quadratic over the same voxels; the quadratic is kept where the
// face is curved (`minCurvature` .. `maxCurvature`, `quadraticGain`), else the
// plane; either only with a unit gradient (a signed distance's; `normTol`).
// (4) The patches of the cell's 4^3 (else of its 6^3: a corner) are moved to
// the cell's centre and merged where they agree (gradient within 0.03, value
// within `mergeTol`), those that cross a voxel of the 4^3 to the wrong side by
// more than `envTol` dropped, and the envelope is kept if it reproduces the
// solid's side of the voxels and stays on the empty side elsewhere: the
// minimum of the patches where the kink is concave in v (a convex edge), else
// the maximum (a concave edge). (5) Where neither fits, a corner where a face
// cuts an edge of the other kind (a concave edge ending on a face: a CSG
// notch): one face's patch against the envelope of the others, min(face,
// max of the others) or max(face, min of the others), from one merged patch
// per face (the one reproducing most voxels; 3 to 8 faces, 3 of them over
// 37 degrees apart), kept if it reproduces the 4^3 where such a corner's
// distance is that expression. A cell without one (fewer than 2 or more than 16 patches,
// inconsistent) keeps the Catmull-Rom field.
//
// Contract. find(c) gives, at a fractional index c whose cell has an
// envelope, the distance field there and its gradient (d v / d index): on the
// solid's side the envelope and the gradient of the patch that attains it;
// off it the distance to the edge of the nearest two faces where c lies past
// both (the nearer face alone would read c too close), else the envelope. It
// returns false elsewhere (outside the index box [-1, dims] too); the same for
// any thread and any order of queries. Only valid voxels (|v| < `valid`, never
// a clamped one) contribute. The samples are borrowed. Memory: one bit per
// cell and per padded voxel, per queried crease cell an entry and its patches
// (92 bytes each, with its support), per voxel of their stencils a fit (88
// bytes), and two bytes per voxel while the model is built.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <vector>

#include "volsample/core/large_allocator.h"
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

// A voxel's face as a quadratic patch: v(x) = a + g.o + o.H.o / 2, o = x - voxel,
// h = (Hxx, Hyy, Hzz, Hxy, Hxz, Hyz).
struct Fit {
  bool ok = false;
  double a = 0.0;
  Vec3 g{0.0};
  double h[6] = {0, 0, 0, 0, 0, 0};
  double at(const Vec3& o) const {
    return a + glm::dot(g, o) + 0.5 * (h[0] * o.x * o.x + h[1] * o.y * o.y + h[2] * o.z * o.z) +
           h[3] * o.x * o.y + h[4] * o.x * o.z + h[5] * o.y * o.z;
  }
  Vec3 gradient(const Vec3& o) const {
    return g + Vec3(h[0] * o.x + h[3] * o.y + h[4] * o.z, h[3] * o.x + h[1] * o.y + h[5] * o.z,
                    h[4] * o.x + h[5] * o.y + h[2] * o.z);
  }
};

// Values computed on first use, one slot per set bit of a bitset over keys:
// a key's slot is its rank, so a lookup is a bit test and a popcount (a
// concurrent hash map was a fifth of a crease render). Any thread may
// compute a slot's value; the first to finish stores it, and every thread
// returns the same value (compute is a pure function of the key).
template <class T>
class LazySlots {
 public:
  LazySlots() = default;
  LazySlots(const LazySlots&) = delete;
  LazySlots& operator=(const LazySlots&) = delete;
  ~LazySlots() { release(); }
  /// Takes the bitset (bit `key` set: `key` has a slot).
  void assign(std::vector<std::uint64_t> bits) {
    release();
    bits_ = std::move(bits);
    rank_.resize(bits_.size());
    std::uint32_t n = 0;
    for (std::size_t w = 0; w < bits_.size(); ++w)
      rank_[w] = n, n += std::uint32_t(__builtin_popcountll(bits_[w]));
    // Uninitialised until stored: most slots a render never reads, and
    // constructing them all (first touches of fresh pages) was half the
    // set-up's time.
    size_ = n;
    values_ = LargeAllocator<T>().allocate(std::max<std::size_t>(size_, 1));
    state_ = std::vector<std::atomic<std::uint8_t>>(size_);
  }
  bool has(std::int64_t key) const { return bits_[std::size_t(key / 64)] >> (key % 64) & 1; }
  /// The value of `key` (has(key) must hold), computed by `compute(key)` the first time.
  template <class F>
  const T& get(std::int64_t key, F&& compute, T* scratch) const {
    const std::size_t w = std::size_t(key / 64);
    const std::uint64_t below = (std::uint64_t(1) << (key % 64)) - 1;
    const std::size_t slot = rank_[w] + std::size_t(__builtin_popcountll(bits_[w] & below));
    if (state_[slot].load(std::memory_order_acquire) == 2) return values_[slot];
    *scratch = compute(key);
    std::uint8_t expected = 0;
    if (state_[slot].compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) {
      new (&values_[slot]) T(*scratch);
      state_[slot].store(2, std::memory_order_release);
    }
    return *scratch;  // the same value whichever thread stored it
  }

 private:
  void release() {
    if (!values_) return;
    for (std::size_t q = 0; q < size_; ++q)
      if (state_[q].load(std::memory_order_relaxed) == 2) values_[q].~T();
    LargeAllocator<T>().deallocate(values_, std::max<std::size_t>(size_, 1));
    values_ = nullptr;
  }
  std::vector<std::uint64_t> bits_;
  std::vector<std::uint32_t> rank_;  // set bits before each word
  std::size_t size_ = 0;
  T* values_ = nullptr;                                   // stored where state_ is 2
  mutable std::vector<std::atomic<std::uint8_t>> state_;  // 0 empty, 1 being stored, 2 stored
};

}  // namespace crease_detail

struct CreaseParams {
  double valid = 2.5;           // |v| below this: a voxel's distance is trusted
  double kink = 0.1;            // a second difference above this flags a voxel
  double fitTol = 0.01;         // a neighbour agrees with a plane within this ...
  double curvTol = 0.03;        // ... plus this times its squared distance
  double refitCurvTol = 0.005;  // the same for the refits
  double envTol = 0.02;         // an envelope's patches may cross a voxel by this
  double mergeTol = 0.02;
  // Only kinks within this distance of the surface mark cells (where the
  // lines through the two voxels either side of a flagged one meet): deeper
  // ones are where the faces of a thin plate meet, and the plate's surface
  // cells are single faces that Catmull-Rom traces (a floor 3 voxels thick
  // made two thirds of Figure 5's crease cells).
  double kinkDepth = 1.2;
  // A face is curved (a quadratic patch) when its fitted curvature (the
  // Frobenius norm of the Hessian, voxel units) is at least minCurvature and
  // below maxCurvature (the rounded distance outside an edge curves more);
  // else its plane is kept.
  double minCurvature = 0.01;
  double maxCurvature = 0.1;
  // Where the plane fitted too, the quadratic must keep this many times its
  // voxels (0: the curvature decides alone).
  double quadraticGain = 0.0;
  // Whether voxels off the solid's side keep their curvature (exact ones:
  // a curved face continues there; measured, rounded ones left the
  // cylinder study's rims 0.13 voxel off with it, 0.085 without).
  bool curvedOffSide = true;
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

  bool find(const Vec3& c, double* value, Vec3* gradient) const {
    // Inline: most queries (every march sample) are outside crease cells.
    std::int64_t key;
    return cellKeyAt(c, &key) && cells_.has(key) && envelopeAt(key, c, value, gradient);
  }
  /// The sharp edge nearest c in a cell with an envelope: where the tangent
  /// planes at c of the patch that attains the envelope and of the nearest
  /// patch of another face meet (a point and a direction, index space), and
  /// the two faces' gradients there (d v / d index, if asked for); false
  /// elsewhere (no envelope, a mixed corner, parallel faces).
  bool edgeAt(const Vec3& c, Vec3* point, Vec3* direction, Vec3* faceGradients = nullptr) const;
  /// find() for a c whose floor (i, j, k) the caller has, inside [-1, dims].
  bool findInCell(std::int64_t i, std::int64_t j, std::int64_t k, const Vec3& c, double* value,
                  Vec3* gradient) const {
    const std::int64_t key = cellKey(i, j, k);
    return cells_.has(key) && envelopeAt(key, c, value, gradient);
  }

 private:
  // A face near the cell: the quadratic patch about the cell's centre.
  using Patch = crease_detail::Fit;
  struct Entry {
    bool has = false;
    bool lower = false;  // the minimum of the patches (a convex solid), else the maximum
    // A mixed corner: patches[split] against the others, min(split, max of
    // the others) when lower, else max(split, min of the others); -1: none.
    int split = -1;
    Vec3 centre{0.0};
    std::vector<Patch> patches;
    std::vector<int> support;  // per patch: voxels of the 4^3 it reproduces (within envTol)
  };
  std::int64_t cellKey(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return (i + 1) + (dims_[0] + 2) * ((j + 1) + (dims_[1] + 2) * (k + 1));
  }
  // The key of the cell holding c; false outside the index box [-1, dims].
  bool cellKeyAt(const Vec3& c, std::int64_t* key) const {
    const double fx = std::floor(c.x), fy = std::floor(c.y), fz = std::floor(c.z);
    if (!(fx >= -1.0 && fy >= -1.0 && fz >= -1.0 && fx <= double(dims_[0]) &&
          fy <= double(dims_[1]) && fz <= double(dims_[2])))
      return false;
    *key = cellKey(std::int64_t(fx), std::int64_t(fy), std::int64_t(fz));
    return true;
  }
  // The cell (i, j, k) of a key: cellKey's inverse.
  std::array<std::int64_t, 3> cellOf(std::int64_t key) const {
    const std::int64_t sx = dims_[0] + 2, sy = dims_[1] + 2;
    return {key % sx - 1, (key / sx) % sy - 1, key / (sx * sy) - 1};
  }
  // A crease cell's envelope and a voxel's tangent plane, computed on first
  // use and kept (concurrent maps: any thread may be first; the result is
  // the same).
  const Entry& entry(std::int64_t key, Entry* scratch) const;
  bool envelopeAt(std::int64_t key, const Vec3& c, double* value, Vec3* gradient) const;
  // Fills e's envelope (has, lower, split, patches, support) from the voxels.
  void cellEnvelope(std::int64_t key, Entry* e) const;
  bool envelopeOf(const double (&v6)[6][6][6], std::int64_t ci, std::int64_t cj, std::int64_t ck,
                  bool lower, int reach, std::vector<Patch>* patches,
                  std::vector<Patch>* means) const;
  bool mixedCorner(const double (&v6)[6][6][6], const std::vector<Patch>& means, Entry* e) const;
  bool pureEnvelopeFits(const double (&v6)[6][6][6], const std::vector<Patch>& patches,
                        bool lower) const;
  bool mixedCornerFits(const double (&v6)[6][6][6], const std::vector<Patch>& patches,
                       std::size_t split, double sign) const;
  crease_detail::Fit fit(std::int64_t i, std::int64_t j, std::int64_t k) const;

  crease_detail::Field field_;  // borrows the reconstruction's distances
  CreaseParams params_;
  std::int64_t dims_[3] = {0, 0, 0};
  // Per crease cell (by cell key) its envelope; per voxel of their 6^3 (by
  // padded index) its fit.
  crease_detail::LazySlots<Entry> cells_;
  crease_detail::LazySlots<crease_detail::Fit> fits_;
};

}  // namespace vs
