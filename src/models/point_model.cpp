// The point model: 0 or 1 at the voxel centre, the paper's baseline (point
// sampling). A set membership test, so a CSG node is tested as its combined
// set (closed, like Shape::contains), and nothing reaches past the surface.
#include "model_kernel.h"

namespace vs {
namespace {

constexpr int kMaxRow = ObjectDensity::kMaxRow;

struct PointModel final : ModelKernel {
  bool combinesDensities() const override { return false; }
  double supportRadius(double) const override { return 0.0; }

  void row(const Leaf& leaf, const Vec3& p0, const Vec3& step, int n, float* out) const override {
    float sd[kMaxRow];
    leaf.shape->signedDistanceRow(p0, step, n, sd);
    for (int i = 0; i < n; ++i) out[i] = sd[i] <= 0.0f ? 1.0f : 0.0f;
  }

  const InlinedLeaf* inlined(const Leaf& leaf) const override {
    return inlined::forLeaf<PointModel>(leaf);
  }
  double fillDepth(const Leaf&) const override { return 0.0; }  // inside the surface

  // row()'s arithmetic with the shape's sdf inlined, in lanes.
  template <class S>
  static void block(const Leaf&, const S& s, const double* x, double y, double z, int n,
                    float* out) {
    double sd[kMaxRow];
    lanes::sdfBlock(s, x, y, z, n, sd);
    for (int i = 0; i < n; ++i) out[i] = static_cast<float>(sd[i]) <= 0.0f ? 1.0f : 0.0f;
  }
  template <class S>
  static void pointsBlock(const Leaf&, const S&, const double* sd, const double*, const double*,
                          const double*, int m, float* o) {
    for (int i = 0; i < m; ++i) o[i] = static_cast<float>(sd[i]) <= 0.0f ? 1.0f : 0.0f;
  }
};

}  // namespace

const ModelKernel& pointModel() {
  static const PointModel model;
  return model;
}

}  // namespace vs
