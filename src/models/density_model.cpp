#include "volsample/models/density_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <type_traits>

#include "volsample/core/error.h"
#include "volsample/filters/eq1_integrator.h"
#include "volsample/models/row_spans.h"
#include "volsample/shapes/box.h"
#include "volsample/shapes/capsule.h"
#include "volsample/shapes/sphere.h"
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vs {

DensityTable normalizedTo(const DensityTable& t, double tau) {
  const double v0 = t(0.0);
  if (v0 <= 0.0 || v0 >= 1.0 || std::abs(v0 - tau) < 1e-12) return t;
  return t.mapped(
      [=](double v) { return v <= v0 ? v * tau / v0 : tau + (v - v0) * (1.0 - tau) / (1.0 - v0); },
      t.name() + fmt::format(" (normalized to {:.4f})", tau));
}

namespace {

bool isLengthParam(EntityKind k) {
  return k == EntityKind::Sphere || k == EntityKind::Tube || k == EntityKind::PlateFace ||
         k == EntityKind::PlateEdge || k == EntityKind::PlateVertex;
}

EntityClass toVoxelUnits(EntityClass c, double u) {
  if (isLengthParam(c.kind)) c.param /= u;
  return c;
}

const Object& firstLeaf(const Object& o) {
  return o.isCsg() && !o.children().empty() ? firstLeaf(o.children().front()) : o;
}

// DensityTable::operator() without its two early returns, for the inlined
// band loops: the argument is clamped to the table instead, and a copy of the
// last sample pads the last interval, so the loop has no data-dependent
// branch (a band row crosses the table's range twice, which mispredicts).
// Clamping gives the end values exactly (the interpolation weight is then 0),
// so the values are DensityTable's bit for bit; sameAs() checks that at build
// time, and a table that differs (if DensityTable's lookup ever changes) is
// simply not used (see buildNode).
class Lookup {
 public:
  explicit Lookup(const DensityTable& t)
      : x0_(t.x0()), invDx_(1.0 / ((t.x1() - t.x0()) / (t.size() - 1))), last_(t.size() - 1) {
    v_ = t.values();
    v_.push_back(v_.back());
  }

  float operator()(double x) const {
    double u = (x - x0_) * invDx_;
    u = u > 0.0 ? u : 0.0;
    u = u < last_ ? u : last_;
    const int i = static_cast<int>(u);
    const float t = static_cast<float>(u - i);
    return v_[i] + t * (v_[i + 1] - v_[i]);
  }

  /// out[i] = (*this)(static_cast<float>(sd[i]) * inv), i < n: the distance
  /// model's lookups, two per instruction where SSE2 is available, each lane
  /// the scalar expression's operations (maxpd / minpd are the two ?: clamps,
  /// NaN included), so the values are the same.
  void scaledRun(const double* sd, float inv, int n, float* out) const {
    int i = 0;
#if defined(__SSE2__)
    const __m128 invv = _mm_set1_ps(inv);
    const __m128d x0 = _mm_set1_pd(x0_), invDx = _mm_set1_pd(invDx_), last = _mm_set1_pd(last_),
                  zero = _mm_setzero_pd();
    const float* v = v_.data();
    for (; i + 2 <= n; i += 2) {
      const __m128 f = _mm_mul_ps(_mm_cvtpd_ps(_mm_loadu_pd(sd + i)), invv);
      __m128d u = _mm_mul_pd(_mm_sub_pd(_mm_cvtps_pd(f), x0), invDx);
      u = _mm_min_pd(_mm_max_pd(u, zero), last);
      const __m128i k = _mm_cvttpd_epi32(u);
      const __m128 t = _mm_cvtpd_ps(_mm_sub_pd(u, _mm_cvtepi32_pd(k)));
      const int k0 = _mm_cvtsi128_si32(k), k1 = _mm_cvtsi128_si32(_mm_srli_si128(k, 4));
      const __m128 a = _mm_setr_ps(v[k0], v[k1], 0.0f, 0.0f);
      const __m128 b = _mm_setr_ps(v[k0 + 1], v[k1 + 1], 0.0f, 0.0f);
      const __m128 r = _mm_add_ps(a, _mm_mul_ps(t, _mm_sub_ps(b, a)));
      _mm_storel_pi(reinterpret_cast<__m64*>(out + i), r);
    }
#endif
    for (; i < n; ++i) out[i] = (*this)(static_cast<float>(sd[i]) * inv);
  }

  /// The value at and below the table's start (the lookup clamps there).
  float first() const { return v_.front(); }
  double x0() const { return x0_; }

  /// Bitwise equal to `t` at every sample, between samples and beyond both ends.
  bool sameAs(const DensityTable& t) const {
    const double dx = (t.x1() - t.x0()) / (t.size() - 1);
    for (int i = -2; i <= t.size() + 1; ++i) {
      for (double f : {0.0, 0.25, 0.5, 0.999}) {
        const double x = t.x0() + dx * (i + f);
        const float a = (*this)(x), b = t(x);
        if (std::memcmp(&a, &b, sizeof a) != 0) return false;
      }
    }
    return true;
  }

 private:
  double x0_, invDx_, last_;
  std::vector<float> v_;
};

// The tables a leaf reads, shared by every leaf with the same ones: a scene
// of 10^5 spheres of a few radii has a few sets, not 10^5 copies (each table
// and its Lookup is 16 KB, and checking a Lookup takes ~0.1 ms).
struct TableSet {
  std::vector<DensityTable> entityTables;  // paper model, normalized
  std::vector<Lookup> lookups;             // branch-free copies (entityTables or half-space)
  bool lookupsSame = true;                 // every Lookup equals its table (Lookup::sameAs)
};

// The shared set for one Eq1Tables and one key, built by `make` the first
// time (weak pointers: a set lives as long as a leaf uses it; the tables'
// owner is checked too, so a freed Eq1Tables at a reused address is no match).
std::shared_ptr<const TableSet> sharedTableSet(const std::shared_ptr<Eq1Tables>& tables,
                                               const std::string& key,
                                               const std::function<TableSet()>& make) {
  struct Entry {
    std::weak_ptr<Eq1Tables> owner;
    std::weak_ptr<const TableSet> set;
  };
  static std::mutex mutex;
  static std::map<std::pair<const Eq1Tables*, std::string>, Entry> cache;
  const auto k = std::make_pair(tables.get(), key);
  {
    std::lock_guard lock(mutex);
    if (auto it = cache.find(k); it != cache.end()) {
      if (it->second.owner.lock() == tables)
        if (auto set = it->second.set.lock()) return set;
    }
  }
  auto set = std::make_shared<const TableSet>(make());
  std::lock_guard lock(mutex);
  if (cache.size() > 4096)
    std::erase_if(cache, [](const auto& e) { return e.second.set.expired(); });
  cache[k] = Entry{tables, set};
  return set;
}

#if defined(__SSE2__)
// Two doubles in one SSE2 register, for the shapes' sdfLanes() templates.
// Each operation is the IEEE operation of the scalar code, lane by lane
// (SSE2 is part of x86-64, so no run-time dispatch is needed).
struct D2 {
  __m128d v;
  D2() = default;
  D2(__m128d r) : v(r) {}
  explicit D2(double a) : v(_mm_set1_pd(a)) {}
  static D2 load(const double* p) { return {_mm_loadu_pd(p)}; }
  void store(double* p) const { _mm_storeu_pd(p, v); }
};
inline D2 operator+(D2 a, D2 b) { return {_mm_add_pd(a.v, b.v)}; }
inline D2 operator-(D2 a, D2 b) { return {_mm_sub_pd(a.v, b.v)}; }
inline D2 operator*(D2 a, D2 b) { return {_mm_mul_pd(a.v, b.v)}; }
inline D2 sqrt(D2 a) { return {_mm_sqrt_pd(a.v)}; }
inline D2 abs(D2 a) { return {_mm_andnot_pd(_mm_set1_pd(-0.0), a.v)}; }  // std::abs (fabs)
// maxpd(x, y) is x > y ? x : y, so these are std::max / std::min exactly, NaNs included.
inline D2 max(D2 a, D2 b) { return {_mm_max_pd(b.v, a.v)}; }
inline D2 min(D2 a, D2 b) { return {_mm_min_pd(b.v, a.v)}; }
#endif

#if defined(__GNUC__) && defined(__x86_64__)
// Four doubles per instruction where the CPU has AVX2 (checked once, at run
// time: the build targets baseline x86-64). The compiler vectorizes these
// scalar loops with the IEEE operations of the scalar code lane by lane, and
// the avx2 target does not enable FMA, so the values are the SSE2 path's on
// every machine.
#define VS_AVX2_KERNELS 1
bool hasAvx2() {
  static const bool yes = (__builtin_cpu_init(), __builtin_cpu_supports("avx2"));
  return yes;
}
template <class S>
[[gnu::target("avx2")]] void sdfBlockAvx2(const S& s, const double* x, double y, double z, int n,
                                          double* out) {
  for (int i = 0; i < n; ++i) out[i] = s.sdfLanes(x[i], y, z);
}
template <class S>
[[gnu::target("avx2")]] void sdfPointsAvx2(const S& s, const double* x, const double* y,
                                           const double* z, int n, double* out) {
  for (int i = 0; i < n; ++i) out[i] = s.sdfLanes(x[i], y[i], z[i]);
}
#endif

// Signed distances of the voxels (x[i], y, z), i < n, two per instruction
// where SSE2 is available (four with AVX2); the same values as s.sdf().
template <class S>
void sdfBlock(const S& s, const double* x, double y, double z, int n, double* out) {
#if defined(VS_AVX2_KERNELS)
  if (hasAvx2()) return sdfBlockAvx2(s, x, y, z, n, out);
#endif
  int i = 0;
#if defined(__SSE2__)
  const D2 yy(y), zz(z);
  for (; i + 2 <= n; i += 2) s.sdfLanes(D2::load(x + i), yy, zz).store(out + i);
#endif
  for (; i < n; ++i) out[i] = s.sdfLanes(x[i], y, z);
}

// sdfBlock at points of their own y and z: (x[i], y[i], z[i]).
template <class S>
void sdfPoints(const S& s, const double* x, const double* y, const double* z, int n, double* out) {
#if defined(VS_AVX2_KERNELS)
  if (hasAvx2()) return sdfPointsAvx2(s, x, y, z, n, out);
#endif
  int i = 0;
#if defined(__SSE2__)
  for (; i + 2 <= n; i += 2)
    s.sdfLanes(D2::load(x + i), D2::load(y + i), D2::load(z + i)).store(out + i);
#endif
  for (; i < n; ++i) out[i] = s.sdfLanes(x[i], y[i], z[i]);
}

// Nearest entities (paper model), likewise: EntityHit {cls[i], dist[i]}.
void entityBlock(const Sphere& s, const double* x, double y, double z, int n, int* cls,
                 double* dist) {
  sdfBlock(s, x, y, z, n, dist);
  std::fill(cls, cls + n, 0);  // Sphere::entity
}
void entityBlock(const Box& b, const double* x, double y, double z, int n, int* cls, double* dist) {
  const auto put = [&](int i, const EntityHit& h) { cls[i] = h.classIndex, dist[i] = h.distance; };
  int i = 0;
#if defined(__SSE2__)
  // The rotation and offsets in lanes; the face/edge/corner choice per voxel.
  const D2 yy(y), zz(z);
  for (; i + 2 <= n; i += 2) {
    D2 q[3];
    b.offsetsLanes(D2::load(x + i), yy, zz, q);
    double qx[2], qy[2], qz[2];
    q[0].store(qx), q[1].store(qy), q[2].store(qz);
    put(i, Box::entityFromOffsets(qx[0], qy[0], qz[0]));
    put(i + 1, Box::entityFromOffsets(qx[1], qy[1], qz[1]));
  }
#endif
  for (; i < n; ++i) put(i, b.entity(Vec3(x[i], y, z)));
}

// Capsules are inlined only where no entity is needed (buildNode); this is
// inlineBlock's paper case for them, the shape's own entity().
void entityBlock(const Capsule& c, const double* x, double y, double z, int n, int* cls,
                 double* dist) {
  for (int i = 0; i < n; ++i) {
    const EntityHit h = c.entity(Vec3(x[i], y, z));
    cls[i] = h.classIndex, dist[i] = h.distance;
  }
}

}  // namespace

struct ObjectDensity::Node {
  Model model;
  const Shape* shape = nullptr;
  const DensityField* sampled = nullptr;  // a "volume" leaf: densities come from the data
  bool isCsg = false;
  bool product = false;  // product matte algebra instead of min/max
  CsgOp op = CsgOp::Union;
  std::vector<std::unique_ptr<Node>> children;
  std::shared_ptr<Eq1Tables> tables;
  double u = 1.0;  // voxel unit (world length)
  double Rw = 3.0;
  std::shared_ptr<const TableSet> set;  // the leaf's tables (paper: normalized entity tables)
  const std::vector<DensityTable>& entityTables() const {
    static const std::vector<DensityTable> none;
    return set ? set->entityTables : none;
  }
  // Leaves whose shape has an inlined kernel for runAt() (see inlineRun), with
  // branch-free copies of their tables: entityTables (paper) or the half-space
  // table (distance).
  enum class Inlined { None, Sphere, Box, Capsule };
  Inlined inlined = Inlined::None;
  // Spheres and capsules: their rows' reach (ObjectDensity::rowReach, rowSpans).
  bool round = false;
  RowSpans spans;

  // Exact model: tables chosen per voxel by what the filter ball sees. They
  // are looked up for every voxel from every thread, so finding one takes no
  // lock: entries are only appended, under the mutex, and published by the
  // release store of `count` (a shape asks for a handful of tables; any
  // beyond the slots go to a list searched under the lock). Allocated for
  // exact-model leaves only: it is 0.6 KiB, and other models have 10^6 leaves.
  struct ExactEntry {
    LocalShape::Kind kind;
    double b;
    Eq1Tables::TablePtr table;
  };
  struct ExactCache {
    static constexpr int kSlots = 16;
    std::array<ExactEntry, kSlots> slots;
    std::atomic<int> count{0};
    std::mutex mutex;
    std::vector<ExactEntry> overflow;
  };
  std::unique_ptr<ExactCache> exact;

  const DensityTable& exactTable(LocalShape::Kind kind, double b) const {
    ExactCache& c = *exact;
    const int published = c.count.load(std::memory_order_acquire);
    for (int i = 0; i < published; ++i)
      if (c.slots[i].kind == kind && c.slots[i].b == b) return *c.slots[i].table;
    std::lock_guard lock(c.mutex);
    const int count = c.count.load(std::memory_order_relaxed);
    for (int i = published; i < count; ++i)
      if (c.slots[i].kind == kind && c.slots[i].b == b) return *c.slots[i].table;
    for (const ExactEntry& e : c.overflow)
      if (e.kind == kind && e.b == b) return *e.table;
    Eq1Tables::TablePtr t = kind == LocalShape::Kind::Slab     ? tables->slab(b / u)
                            : kind == LocalShape::Kind::Sphere ? tables->sphere(b / u)
                                                               : tables->tube(b / u);
    if (count < ExactCache::kSlots) {
      c.slots[count] = {kind, b, t};
      c.count.store(count + 1, std::memory_order_release);
    } else {
      c.overflow.push_back({kind, b, t});
    }
    return *t;
  }

  double exactAt(const Vec3& p) const {
    const LocalShape ls = shape->localShape(p, Rw);
    switch (ls.kind) {
      case LocalShape::Kind::Outside:
        return 0.0;
      case LocalShape::Kind::Inside:
        return 1.0;
      case LocalShape::Kind::Plane:
        return tables->halfSpace()(ls.a / u);
      case LocalShape::Kind::Slab:
        return exactTable(ls.kind, ls.b)(ls.a / u);
      case LocalShape::Kind::Sphere:
      case LocalShape::Kind::Tube:
        return exactTable(ls.kind, ls.b)((ls.a - ls.b) / u);
      case LocalShape::Kind::Wedge:
        return tables->quadrant()(ls.a / u, ls.b / u);
      case LocalShape::Kind::Corner:
        return tables->octantDirect(ls.a / u, ls.b / u, ls.c / u);
      case LocalShape::Kind::Complex:
        break;
    }
    return tables->integrator().density(*shape, p, u);
  }

  void row(const Vec3& p0, const Vec3& step, int n, float* out) const {
    if (isCsg) {
      float tmp[kMaxRow];
      children[0]->row(p0, step, n, out);
      for (std::size_t c = 1; c < children.size(); ++c) {
        children[c]->row(p0, step, n, tmp);
        if (product) {
          // The product algebra (docs/SAMPLED.md): a + b - ab, ab, a(1 - b);
          // the same as min/max where either operand is 0 or 1.
          switch (op) {
            case CsgOp::Union:
              for (int i = 0; i < n; ++i) out[i] = out[i] + tmp[i] - out[i] * tmp[i];
              break;
            case CsgOp::Intersection:
              for (int i = 0; i < n; ++i) out[i] = out[i] * tmp[i];
              break;
            case CsgOp::Difference:
              for (int i = 0; i < n; ++i) out[i] = out[i] * (1.0f - tmp[i]);
              break;
          }
          continue;
        }
        // Fractional CSG on densities (matte volumes): max, min, min(a, 1 - b).
        switch (op) {
          case CsgOp::Union:
            for (int i = 0; i < n; ++i) out[i] = std::max(out[i], tmp[i]);
            break;
          case CsgOp::Intersection:
            for (int i = 0; i < n; ++i) out[i] = std::min(out[i], tmp[i]);
            break;
          case CsgOp::Difference:
            for (int i = 0; i < n; ++i) out[i] = std::min(out[i], 1.0f - tmp[i]);
            break;
        }
      }
      return;
    }
    if (sampled) return sampled->row(p0, step, n, out);  // sampled already, under any model
    switch (model) {
      case Model::Point: {
        float sd[kMaxRow];
        shape->signedDistanceRow(p0, step, n, sd);
        for (int i = 0; i < n; ++i) out[i] = sd[i] <= 0.0f ? 1.0f : 0.0f;
        return;
      }
      case Model::Distance: {
        float sd[kMaxRow];
        shape->signedDistanceRow(p0, step, n, sd);
        const DensityTable& H = tables->halfSpace();
        const float inv = static_cast<float>(1.0 / u);
        for (int i = 0; i < n; ++i) out[i] = H(sd[i] * inv);
        return;
      }
      case Model::Paper: {
        EntityHit hits[kMaxRow];
        shape->nearestEntityRow(p0, step, n, hits);
        const double inv = 1.0 / u;
        for (int i = 0; i < n; ++i)
          out[i] = set->entityTables[hits[i].classIndex](hits[i].distance * inv);
        return;
      }
      case Model::Exact:
        for (int i = 0; i < n; ++i) out[i] = static_cast<float>(exactAt(p0 + step * double(i)));
        return;
    }
  }

  // row()'s arithmetic for a leaf of final shape type S, but at given points
  // and with S::sdf / S::entity inlined: the voxelizer's hot loop for the
  // commonest primitives. Each expression is row()'s own (same operations in
  // the same order and precision), so the values are identical.
  template <class S>
  void inlineRun(const S& s, const double* x, double y, double z, int n, float* out) const {
    for (int b = 0; b < n; b += kMaxRow)
      inlineBlock(s, x + b, y, z, std::min(kMaxRow, n - b), out + b);
  }

  // inlineBlock's values at points of their own y and z, for the round leaves
  // (Sphere: its one entity under the paper model; Capsule: distance, point).
  template <class S>
  void inlinePoints(const S& s, const double* x, const double* y, const double* z, int n,
                    float* out) const {
    for (int b = 0; b < n; b += kMaxRow) {
      const int m = std::min(kMaxRow, n - b);
      double sd[kMaxRow];
      sdfPoints(s, x + b, y + b, z + b, m, sd);
      float* const o = out + b;
      switch (model) {
        case Model::Point:
          for (int i = 0; i < m; ++i) o[i] = static_cast<float>(sd[i]) <= 0.0f ? 1.0f : 0.0f;
          break;
        case Model::Distance: {
          set->lookups.front().scaledRun(sd, static_cast<float>(1.0 / u), m, o);
          break;
        }
        case Model::Paper: {
          const double inv = 1.0 / u;
          if constexpr (std::is_same_v<S, Capsule>) {
            // The tube or an end ball, as entityBlock(Capsule) chooses.
            const Lookup* t = set->lookups.data();
            for (int i = 0; i < m; ++i) {
              const EntityHit h = s.entity(Vec3(x[b + i], y[b + i], z[b + i]));
              o[i] = t[h.classIndex](h.distance * inv);
            }
          } else {
            const Lookup& t = set->lookups.front();  // entityBlock(Sphere): class 0
            for (int i = 0; i < m; ++i) o[i] = t(sd[i] * inv);
          }
          break;
        }
        case Model::Exact:
          break;  // never inlined (buildNode)
      }
    }
  }

  // Geometry (in SIMD lanes) and table lookups run as separate loops: fused,
  // one voxel's dependency chain (sqrt, float/double conversions, the lookup)
  // is longer than the out-of-order window can overlap.
  template <class S>
  void inlineBlock(const S& s, const double* x, double y, double z, int n, float* out) const {
    switch (model) {
      case Model::Point: {
        double sd[kMaxRow];
        sdfBlock(s, x, y, z, n, sd);
        for (int i = 0; i < n; ++i) out[i] = static_cast<float>(sd[i]) <= 0.0f ? 1.0f : 0.0f;
        return;
      }
      case Model::Distance: {
        double sd[kMaxRow];
        sdfBlock(s, x, y, z, n, sd);
        set->lookups.front().scaledRun(sd, static_cast<float>(1.0 / u), n, out);
        return;
      }
      case Model::Paper: {
        // Not EntityHit[]: its member initializers would zero the array on every call.
        int cls[kMaxRow];
        double dist[kMaxRow];
        entityBlock(s, x, y, z, n, cls, dist);
        const Lookup* t = set->lookups.data();
        const double inv = 1.0 / u;
        for (int i = 0; i < n; ++i) out[i] = t[cls[i]](dist[i] * inv);
        return;
      }
      case Model::Exact:
        break;  // never inlined (buildNode)
    }
  }
};

namespace {
std::unique_ptr<ObjectDensity::Node> buildNode(const Object& o, Model model,
                                               const std::shared_ptr<Eq1Tables>& tables, double u,
                                               double tau);
}

ObjectDensity::ObjectDensity(const Object& object, Model model, std::shared_ptr<Eq1Tables> tables,
                             double voxelUnit)
    : object_(object), model_(model), tables_(tables), unit_(voxelUnit) {
  if (!object.shape) throw Error("object has no shape");
  // A plate of thickness 0 has no volume: Eq. 1 and point sampling give 0
  // everywhere. Only the distance model gives it meaning (its density peaks at
  // exactly 0.5 on the plate: the surface is the plate itself).
  if (model != Model::Distance) {
    for (const EntityClass& c : object.shape->entityClasses())
      if ((c.kind == EntityKind::PlateFace) && c.param <= 0.0)
        throw Error(fmt::format(
            "thickness 0 has no volume under the {} model; give a positive thickness or use "
            "--model distance",
            modelName(model)));
  }
  const double Rw = tables->filter().radius() * voxelUnit;
  support_ = model == Model::Point ? 0.0 : Rw;
  if (model == Model::Paper) {
    // The object's own surface density: its first entity's Eq. 1 surface value.
    const Object& leaf = firstLeaf(object);
    const auto classes = leaf.shape->entityClasses();
    if (classes.empty()) throw Error("shape has no entity classes");
    surface_ = (*tables->entity(toVoxelUnits(classes.front(), voxelUnit)))(0.0);
  }
  root_ = buildNode(object, model, tables, voxelUnit, surface_);
}

ObjectDensity::~ObjectDensity() = default;

namespace {
std::unique_ptr<ObjectDensity::Node> buildNode(const Object& o, Model model,
                                               const std::shared_ptr<Eq1Tables>& tables, double u,
                                               double tau) {
  auto node = std::make_unique<ObjectDensity::Node>();
  node->model = model;
  node->shape = o.shape.get();
  node->tables = tables;
  node->u = u;
  node->Rw = tables->filter().radius() * u;
  // The exact model integrates Eq. 1 over the CSG node's combined set; the
  // others combine the children's densities.
  // Point sampling is a set membership test, so it too uses the combined set
  // (closed, like Shape::contains); the others combine densities.
  // A tree with sampled data has no set to integrate or test: it always
  // combines densities, its primitives each under the model (docs/SAMPLED.md).
  node->isCsg =
      o.isCsg() && ((model != Model::Exact && model != Model::Point) || containsSampledData(o));
  node->op = o.op();
  node->product = o.productMatte();
  node->sampled = o.sampled();
  if (model == Model::Exact) node->exact = std::make_unique<ObjectDensity::Node::ExactCache>();
  if (node->isCsg) {
    for (std::size_t c = 0; c < o.children().size(); ++c) {
      // A subtracted child enters as 1 - D, so its surface must sit at 1 - tau.
      const bool subtracted = o.op() == CsgOp::Difference && c > 0;
      node->children.push_back(
          buildNode(o.children()[c], model, tables, u, subtracted ? 1 - tau : tau));
    }
    if (node->children.empty()) throw Error("csg node has no children");
  } else if (model == Model::Paper && !node->sampled) {
    // Normalized entity tables and their Lookups, shared by leaves with the
    // same entity classes and threshold.
    std::vector<EntityClass> classes;
    std::string key = fmt::format("paper {:a}", tau);
    for (const EntityClass& cls : o.shape->entityClasses()) {
      classes.push_back(toVoxelUnits(cls, u));
      key += fmt::format(" {} {:a} {:a}", int(classes.back().kind), classes.back().param,
                         classes.back().param2);
    }
    node->set = sharedTableSet(tables, key, [&] {
      TableSet t;
      for (const EntityClass& c : classes)
        t.entityTables.push_back(normalizedTo(*tables->entity(c), tau));
      for (const DensityTable& d : t.entityTables) {
        t.lookups.emplace_back(d);
        t.lookupsSame = t.lookupsSame && t.lookups.back().sameAs(d);
      }
      return t;
    });
  } else if (model == Model::Distance && !node->isCsg && !node->sampled) {
    node->set = sharedTableSet(tables, "half-space", [&] {
      TableSet t;
      t.lookups.emplace_back(tables->halfSpace());
      t.lookupsSame = t.lookups.back().sameAs(tables->halfSpace());
      return t;
    });
  }
  if (!node->isCsg && !node->sampled && node->shape) {
    // The support's reach, padded: the densities at its ends are 0.
    const double support = model == Model::Point ? 0.0 : node->Rw;
    node->spans.pad = 1e-7 * (1.0 + support);
    if (const auto* s = dynamic_cast<const Sphere*>(node->shape)) {
      node->round = true;
      node->spans.solid = RoundSolid::sphere(s->center(), s->radius());
    } else if (const auto* c = dynamic_cast<const Capsule*>(node->shape)) {
      node->round = true;
      node->spans.solid = RoundSolid::segment(c->a(), c->b(), c->axis(), c->length(), c->radius());
    }
    node->spans.support = node->spans.solid.radius + support + node->spans.pad;
  }
  // The exact model asks localShape() per voxel, so inlining the sdf gains nothing there.
  using Inlined = ObjectDensity::Node::Inlined;
  if (!node->isCsg && model != Model::Exact && !node->sampled) {
    if (dynamic_cast<const Sphere*>(node->shape)) node->inlined = Inlined::Sphere;
    if (dynamic_cast<const Box*>(node->shape)) node->inlined = Inlined::Box;
    // Capsules (struts): lanes for the distance and point models; under the
    // paper model the tube / end-ball choice is the shape's own entity(), per
    // voxel (entityBlock), which still saves row()'s virtual calls.
    if (dynamic_cast<const Capsule*>(node->shape)) node->inlined = Inlined::Capsule;
    if (model != Model::Point && !(node->set && node->set->lookupsSame))
      node->inlined = Inlined::None;
  }
  // Deep inside an inlined round leaf every density is exactly 1 (the fill of
  // ObjectDensity::rowSpans): point sampling inside the surface, the tables
  // below their first sample where that sample is 1. The margin covers the
  // float rounding of sd / u before the lookup.
  if (node->round && node->inlined != Inlined::None) {
    double depth = -1.0;
    if (model == Model::Point) {
      depth = 0.0;
    } else {
      // Every entity table (paper: a capsule's tube and end balls) must be 1 there.
      for (const Lookup& t : node->set->lookups) {
        if (!(t.first() == 1.0f && t.x0() <= 0.0)) {
          depth = -1.0;
          break;
        }
        depth = std::max(depth, -t.x0() * u * (1.0 + 1e-6));
      }
    }
    if (depth >= 0.0) node->spans.fill = node->spans.solid.radius - depth - node->spans.pad;
  }
  return node;
}
}  // namespace

void ObjectDensity::row(const Vec3& p0, const Vec3& step, int n, float* out) const {
  for (int start = 0; start < n; start += kMaxRow) {
    const int len = std::min(kMaxRow, n - start);
    root_->row(p0 + step * double(start), step, len, out + start);
  }
}

void ObjectDensity::runAt(const double* x, double y, double z, double dx, int segment, int n,
                          float* out) const {
  const Node& r = *root_;
  switch (r.inlined) {
    case Node::Inlined::Sphere:
      return r.inlineRun(static_cast<const Sphere&>(*r.shape), x, y, z, n, out);
    case Node::Inlined::Box:
      return r.inlineRun(static_cast<const Box&>(*r.shape), x, y, z, n, out);
    case Node::Inlined::Capsule:
      return r.inlineRun(static_cast<const Capsule&>(*r.shape), x, y, z, n, out);
    case Node::Inlined::None:
      break;
  }
  // One virtual row() per segment, placed exactly as the caller's x[] says.
  const Vec3 step(dx, 0.0, 0.0);
  for (int s = 0; s < n; s += segment)
    r.row(Vec3(x[s], y, z), step, std::min(segment, n - s), out + s);
}

void ObjectDensity::pointsAt(const double* x, const double* y, const double* z, int n,
                             float* out) const {
  const Node& r = *root_;
  if (r.inlined == Node::Inlined::Sphere)
    return r.inlinePoints(static_cast<const Sphere&>(*r.shape), x, y, z, n, out);
  if (r.inlined == Node::Inlined::Capsule)
    return r.inlinePoints(static_cast<const Capsule&>(*r.shape), x, y, z, n, out);
  for (int i = 0; i < n; ++i) out[i] = static_cast<float>(at(Vec3(x[i], y[i], z[i])));
}

void ObjectDensity::distancesAt(const double* x, double y, double z, int n, double* out) const {
  const Node& r = *root_;
  const auto blocks = [&](const auto& s) {
    for (int b = 0; b < n; b += kMaxRow)
      sdfBlock(s, x + b, y, z, std::min(kMaxRow, n - b), out + b);
  };
  switch (r.inlined) {
    case Node::Inlined::Sphere:
      return blocks(static_cast<const Sphere&>(*r.shape));
    case Node::Inlined::Box:
      return blocks(static_cast<const Box&>(*r.shape));
    case Node::Inlined::Capsule:
      return blocks(static_cast<const Capsule&>(*r.shape));
    case Node::Inlined::None:
      break;
  }
  const Shape& s = *object_.shape;
  for (int i = 0; i < n; ++i) out[i] = s.signedDistance(Vec3(x[i], y, z));
}

const std::vector<DensityTable>& ObjectDensity::entityTables() const {
  return root_->entityTables();
}

bool ObjectDensity::rowReach(double y, double z, double& x0, double& x1) const {
  const Node& r = *root_;
  if (!r.round) return false;
  if (!RowSpans::Plane(r.spans, z).support(y, x0, x1)) x0 = 1.0, x1 = 0.0;
  return true;
}

const RowSpans* ObjectDensity::rowSpans() const {
  const Node& r = *root_;
  return r.round && r.inlined != Node::Inlined::None ? &r.spans : nullptr;
}

double ObjectDensity::at(const Vec3& p) const {
  float v = 0.0f;
  root_->row(p, Vec3(0.0), 1, &v);
  return v;
}

}  // namespace vs
