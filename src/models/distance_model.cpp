// The distance model: D = H(sd), the filtered half-space profile of the
// signed distance, so the surface is the 0.5 level for every entity (the
// paper's future work; Sramek & Kaufman). CSG nodes combine densities.
#include "model_kernel.h"

namespace vs {
namespace {

constexpr int kMaxRow = ObjectDensity::kMaxRow;

struct DistanceModel final : ModelKernel {
  bool combinesDensities() const override { return true; }
  // A plate of thickness 0 peaks at exactly 0.5 on the plate: its surface is the plate.
  bool allowsFlatPlates() const override { return true; }

  void prepare(Leaf& leaf, double) const override {
    const std::shared_ptr<Eq1Tables>& tables = leaf.tables;
    leaf.set = sharedTableSet(tables, "half-space", [&] {
      TableSet t;
      t.lookups.emplace_back(tables->halfSpace());
      t.lookupsSame = t.lookups.back().sameAs(tables->halfSpace());
      return t;
    });
  }

  void row(const Leaf& leaf, const Vec3& p0, const Vec3& step, int n, float* out) const override {
    float sd[kMaxRow];
    leaf.shape->signedDistanceRow(p0, step, n, sd);
    const DensityTable& H = leaf.tables->halfSpace();
    const float inv = static_cast<float>(1.0 / leaf.u);
    for (int i = 0; i < n; ++i) out[i] = H(sd[i] * inv);
  }

  const InlinedLeaf* inlined(const Leaf& leaf) const override {
    if (!(leaf.set && leaf.set->lookupsSame)) return nullptr;
    return inlined::forLeaf<DistanceModel>(leaf);
  }
  double fillDepth(const Leaf& leaf) const override { return lookupFillDepth(leaf); }

  // row()'s arithmetic with the shape's sdf inlined: geometry (in lanes) and
  // table lookups as separate loops, since fused, one voxel's dependency
  // chain (sqrt, float/double conversions, the lookup) is longer than the
  // out-of-order window can overlap.
  template <class S>
  static void block(const Leaf& leaf, const S& s, const double* x, double y, double z, int n,
                    float* out) {
    double sd[kMaxRow];
    lanes::sdfBlock(s, x, y, z, n, sd);
    leaf.set->lookups.front().scaledRun(sd, static_cast<float>(1.0 / leaf.u), n, out);
  }
  template <class S>
  static void pointsBlock(const Leaf& leaf, const S&, const double* sd, const double*,
                          const double*, const double*, int m, float* o) {
    leaf.set->lookups.front().scaledRun(sd, static_cast<float>(1.0 / leaf.u), m, o);
  }
};

}  // namespace

const ModelKernel& distanceModel() {
  static const DistanceModel model;
  return model;
}

}  // namespace vs
