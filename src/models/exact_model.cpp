// The exact model: Eq. 1 itself. The table of whatever the filter ball sees
// (Shape::localShape: plane, slab, sphere, tube, wedge, corner), or numerical
// integration otherwise. A CSG node integrates its combined set, so the
// model never combines densities (sampled data aside).
#include <array>
#include <atomic>
#include <mutex>
#include <vector>

#include "model_kernel.h"
#include "volsample/filters/eq1_integrator.h"

namespace vs {
namespace {

// Tables chosen per voxel by what the filter ball sees. They are looked up
// for every voxel from every thread, so finding one takes no lock: entries
// are only appended, under the mutex, and published by the release store of
// `count` (a shape asks for a handful of tables; any beyond the slots go to a
// list searched under the lock). Allocated for exact-model leaves only: it is
// 0.6 KiB, and other models have 10^6 leaves.
struct ExactEntry {
  LocalShape::Kind kind;
  double b;
  Eq1Tables::TablePtr table;
};
struct ExactCache final : LeafState {
  static constexpr int kSlots = 16;
  std::array<ExactEntry, kSlots> slots;
  std::atomic<int> count{0};
  std::mutex mutex;
  std::vector<ExactEntry> overflow;
};

const DensityTable& exactTable(const Leaf& leaf, LocalShape::Kind kind, double b) {
  ExactCache& c = static_cast<ExactCache&>(*leaf.state);
  const int published = c.count.load(std::memory_order_acquire);
  for (int i = 0; i < published; ++i)
    if (c.slots[i].kind == kind && c.slots[i].b == b) return *c.slots[i].table;
  std::lock_guard lock(c.mutex);
  const int count = c.count.load(std::memory_order_relaxed);
  for (int i = published; i < count; ++i)
    if (c.slots[i].kind == kind && c.slots[i].b == b) return *c.slots[i].table;
  for (const ExactEntry& e : c.overflow)
    if (e.kind == kind && e.b == b) return *e.table;
  const double u = leaf.u;
  const Eq1Tables& tables = *leaf.tables;
  Eq1Tables::TablePtr t = kind == LocalShape::Kind::Slab     ? tables.slab(b / u)
                          : kind == LocalShape::Kind::Sphere ? tables.sphere(b / u)
                                                             : tables.tube(b / u);
  if (count < ExactCache::kSlots) {
    c.slots[count] = {kind, b, t};
    c.count.store(count + 1, std::memory_order_release);
  } else {
    c.overflow.push_back({kind, b, t});
  }
  return *t;
}

double exactAt(const Leaf& leaf, const Vec3& p) {
  const Shape& shape = *leaf.shape;
  const double u = leaf.u;
  const Eq1Tables& tables = *leaf.tables;
  const LocalShape ls = shape.localShape(p, leaf.Rw);
  switch (ls.kind) {
    case LocalShape::Kind::Outside:
      return 0.0;
    case LocalShape::Kind::Inside:
      return 1.0;
    case LocalShape::Kind::Plane:
      return tables.halfSpace()(ls.a / u);
    case LocalShape::Kind::Slab:
      return exactTable(leaf, ls.kind, ls.b)(ls.a / u);
    case LocalShape::Kind::Sphere:
    case LocalShape::Kind::Tube:
      return exactTable(leaf, ls.kind, ls.b)((ls.a - ls.b) / u);
    case LocalShape::Kind::Wedge:
      return tables.quadrant()(ls.a / u, ls.b / u);
    case LocalShape::Kind::Corner:
      return tables.octantDirect(ls.a / u, ls.b / u, ls.c / u);
    case LocalShape::Kind::Complex:
      break;
  }
  return tables.integrator().density(shape, p, u);
}

struct ExactModel final : ModelKernel {
  // Eq. 1 over the CSG node's combined set.
  bool combinesDensities() const override { return false; }
  void prepare(Leaf& leaf, double) const override { leaf.state = std::make_unique<ExactCache>(); }
  void row(const Leaf& leaf, const Vec3& p0, const Vec3& step, int n, float* out) const override {
    for (int i = 0; i < n; ++i) out[i] = static_cast<float>(exactAt(leaf, p0 + step * double(i)));
  }
  // Never inlined: the model asks localShape() per voxel, so inlining the sdf gains nothing.
};

}  // namespace

const ModelKernel& exactModel() {
  static const ExactModel model;
  return model;
}

}  // namespace vs
