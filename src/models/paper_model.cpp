// The paper model (Sec. 2, Fig. 3): identify the nearest entity (face, edge,
// vertex, sphere, tube), look the density up in that entity's Eq. 1 table,
// and normalize each entity table so that its surface value equals the
// object's own surface density (that of its first entity class: 0.5 for a
// solid face, less for a sphere). CSG nodes combine densities.
#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

#include "model_kernel.h"
#include "volsample/core/error.h"

namespace vs {

DensityTable normalizedTo(const DensityTable& t, double tau) {
  const double v0 = t(0.0);
  if (v0 <= 0.0 || v0 >= 1.0 || std::abs(v0 - tau) < 1e-12) return t;
  return t.mapped(
      [=](double v) { return v <= v0 ? v * tau / v0 : tau + (v - v0) * (1.0 - tau) / (1.0 - v0); },
      t.name() + fmt::format(" (normalized to {:.4f})", tau));
}

namespace {

constexpr int kMaxRow = ObjectDensity::kMaxRow;
using EntityLanes = Shape::EntityLanes;

bool isLengthParam(EntityKind k) {
  return k == EntityKind::Sphere || k == EntityKind::Tube || k == EntityKind::PlateFace ||
         k == EntityKind::PlateEdge || k == EntityKind::PlateVertex;
}

EntityClass toVoxelUnits(EntityClass c, double u) {
  if (isLengthParam(c.kind)) c.param /= u;
  return c;
}

// The nearest entities of the voxels (x[i], y, z), i < n, a block at a time,
// as the shape's kEntityLanes says: EntityHit {cls[i], dist[i]}.
template <class S>
void entityBlock(const S& s, const double* x, double y, double z, int n, int* cls, double* dist) {
  if constexpr (S::kEntityLanes == EntityLanes::Distance) {
    lanes::sdfBlock(s, x, y, z, n, dist);
    std::fill(cls, cls + n, 0);  // its one entity class
  } else if constexpr (S::kEntityLanes == EntityLanes::Offsets) {
    const auto put = [&](int i, const EntityHit& h) {
      cls[i] = h.classIndex, dist[i] = h.distance;
    };
    int i = 0;
#if defined(__SSE2__)
    // The rotation and offsets in lanes; the face/edge/corner choice per voxel.
    using lanes::D2;
    const D2 yy(y), zz(z);
    for (; i + 2 <= n; i += 2) {
      D2 q[3];
      s.offsetsLanes(D2::load(x + i), yy, zz, q);
      double qx[2], qy[2], qz[2];
      q[0].store(qx), q[1].store(qy), q[2].store(qz);
      put(i, S::entityFromOffsets(qx[0], qy[0], qz[0]));
      put(i + 1, S::entityFromOffsets(qx[1], qy[1], qz[1]));
    }
#endif
    for (; i < n; ++i) put(i, s.entity(Vec3(x[i], y, z)));
  } else {
    // The shape's own entity() per voxel (a capsule's tube / end-ball
    // choice), which still saves row()'s virtual calls.
    for (int i = 0; i < n; ++i) {
      const EntityHit h = s.entity(Vec3(x[i], y, z));
      cls[i] = h.classIndex, dist[i] = h.distance;
    }
  }
}

struct PaperModel final : ModelKernel {
  bool combinesDensities() const override { return true; }

  // The object's own surface density: its first entity's Eq. 1 surface value.
  double surfaceDensity(const Object& first, const Eq1Tables& tables, double unit) const override {
    const auto classes = first.shape->entityClasses();
    if (classes.empty()) throw Error("shape has no entity classes");
    return (*tables.entity(toVoxelUnits(classes.front(), unit)))(0.0);
  }

  // Normalized entity tables and their Lookups, shared by leaves with the
  // same entity classes and threshold.
  void prepare(Leaf& leaf, double tau) const override {
    const std::shared_ptr<Eq1Tables>& tables = leaf.tables;
    std::vector<EntityClass> classes;
    std::string key = fmt::format("paper {:a}", tau);
    for (const EntityClass& cls : leaf.shape->entityClasses()) {
      classes.push_back(toVoxelUnits(cls, leaf.u));
      key += fmt::format(" {} {:a} {:a}", int(classes.back().kind), classes.back().param,
                         classes.back().param2);
    }
    leaf.set = sharedTableSet(tables, key, [&] {
      TableSet t;
      for (const EntityClass& c : classes)
        t.entityTables.push_back(normalizedTo(*tables->entity(c), tau));
      for (const DensityTable& d : t.entityTables) {
        t.lookups.emplace_back(d);
        t.lookupsSame = t.lookupsSame && t.lookups.back().sameAs(d);
      }
      return t;
    });
  }

  void row(const Leaf& leaf, const Vec3& p0, const Vec3& step, int n, float* out) const override {
    EntityHit hits[kMaxRow];
    leaf.shape->nearestEntityRow(p0, step, n, hits);
    const double inv = 1.0 / leaf.u;
    for (int i = 0; i < n; ++i)
      out[i] = leaf.set->entityTables[hits[i].classIndex](hits[i].distance * inv);
  }

  const InlinedLeaf* inlined(const Leaf& leaf) const override {
    if (!(leaf.set && leaf.set->lookupsSame)) return nullptr;
    return inlined::forLeaf<PaperModel>(leaf);
  }
  double fillDepth(const Leaf& leaf) const override { return lookupFillDepth(leaf); }

  // row()'s arithmetic with the shape's entity() inlined: entities (in lanes
  // where the shape allows) and table lookups as separate loops.
  template <class S>
  static void block(const Leaf& leaf, const S& s, const double* x, double y, double z, int n,
                    float* out) {
    // Not EntityHit[]: its member initializers would zero the array on every call.
    int cls[kMaxRow];
    double dist[kMaxRow];
    entityBlock(s, x, y, z, n, cls, dist);
    const Lookup* t = leaf.set->lookups.data();
    const double inv = 1.0 / leaf.u;
    for (int i = 0; i < n; ++i) out[i] = t[cls[i]](dist[i] * inv);
  }
  template <class S>
  static void pointsBlock(const Leaf& leaf, const S& s, const double* sd, const double* x,
                          const double* y, const double* z, int m, float* o) {
    const double inv = 1.0 / leaf.u;
    if constexpr (S::kEntityLanes == EntityLanes::Distance) {
      const Lookup& t = leaf.set->lookups.front();  // entityBlock: class 0
      for (int i = 0; i < m; ++i) o[i] = t(sd[i] * inv);
    } else {
      // The entity per voxel, as entityBlock chooses it (a capsule's tube or an end ball).
      const Lookup* t = leaf.set->lookups.data();
      for (int i = 0; i < m; ++i) {
        const EntityHit h = s.entity(Vec3(x[i], y[i], z[i]));
        o[i] = t[h.classIndex](h.distance * inv);
      }
    }
  }
};

}  // namespace

const ModelKernel& paperModel() {
  static const PaperModel model;
  return model;
}

}  // namespace vs
