// The one interface every density model (--model) implements, and the leaf it
// evaluates. density_model.cpp builds the evaluation tree (the CSG
// combination, csg_combine.h; sampled leaves) and asks the leaf's model,
// found in the models' registry (model.cpp), for everything model-specific:
// one file per model (point_model.cpp, distance_model.cpp, paper_model.cpp,
// exact_model.cpp). A model's inlined loops are templates over the kernel
// members of the shapes in shapes/inlined.h, resolved once per leaf into an
// InlinedLeaf, so runAt() and pointsAt() make one indirect call per run.
#pragma once

#include <algorithm>
#include <memory>

#include "lanes.h"
#include "table_lookup.h"
#include "volsample/models/density_model.h"
#include "volsample/shapes/inlined.h"

namespace vs {

class ModelKernel;

/// State a model keeps per leaf beyond the shared tables (the exact model's
/// table cache); allocated only by the models that need one.
struct LeafState {
  virtual ~LeafState() = default;
};

/// A shape leaf of the evaluation tree, as its model sees it.
struct Leaf {
  const ModelKernel* model = nullptr;
  const Shape* shape = nullptr;
  std::shared_ptr<Eq1Tables> tables;
  double u = 1.0;                       // voxel unit (world length)
  double Rw = 3.0;                      // the filter radius (world units)
  std::shared_ptr<const TableSet> set;  // the tables the model reads (paper: normalized)
  std::unique_ptr<LeafState> state;
};

/// A model's inlined loops for one shape type (ObjectDensity::runAt,
/// pointsAt, distancesAt): the same values as the model's row() bit for bit.
struct InlinedLeaf {
  void (*run)(const Leaf&, const double* x, double y, double z, int n, float* out);
  /// Round shapes only (null otherwise): at points of their own y and z.
  void (*points)(const Leaf&, const double* x, const double* y, const double* z, int n, float* out);
  void (*distances)(const Leaf&, const double* x, double y, double z, int n, double* out);
};

class ModelKernel {
 public:
  virtual ~ModelKernel() = default;

  /// Whether a CSG node's children are evaluated apart and their densities
  /// combined (fractional CSG), rather than the node's combined set as one leaf.
  virtual bool combinesDensities() const = 0;
  /// Whether a plate of thickness 0 means anything (else the object is refused).
  virtual bool allowsFlatPlates() const { return false; }
  /// How far outside the surface densities can be non-zero, for the filter radius Rw.
  virtual double supportRadius(double Rw) const { return Rw; }
  /// The density of the surface of an object whose first leaf is `first`.
  virtual double surfaceDensity(const Object& /*first*/, const Eq1Tables& /*tables*/,
                                double /*unit*/) const {
    return 0.5;
  }
  /// Fills a shape leaf's tables and state; tau is its surface density.
  virtual void prepare(Leaf& /*leaf*/, double /*tau*/) const {}
  /// out[i] = density at p0 + step * i, i < n <= ObjectDensity::kMaxRow.
  virtual void row(const Leaf& leaf, const Vec3& p0, const Vec3& step, int n, float* out) const = 0;
  /// The inlined loops for the leaf's shape, or null (shape not in
  /// shapes/inlined.h, or the model cannot inline it).
  virtual const InlinedLeaf* inlined(const Leaf& /*leaf*/) const { return nullptr; }
  /// Inside an inlined round leaf, how deep below the surface (world units)
  /// every density is exactly 1; < 0: nowhere known.
  virtual double fillDepth(const Leaf& /*leaf*/) const { return -1.0; }
};

/// The registry's models (model.cpp), one file each.
const ModelKernel& pointModel();
const ModelKernel& distanceModel();
const ModelKernel& paperModel();
const ModelKernel& exactModel();
/// The kernel of `model`, from the registry.
const ModelKernel& modelKernel(Model model);

/// Inside a round leaf whose model reads the leaf's Lookups (distance,
/// paper): every density is exactly 1 where every table is 1 below its first
/// sample; the margin covers the float rounding of sd / u before the lookup.
inline double lookupFillDepth(const Leaf& leaf) {
  double depth = -1.0;
  // Every entity table (paper: a capsule's tube and end balls) must be 1 there.
  for (const Lookup& t : leaf.set->lookups) {
    if (!(t.first() == 1.0f && t.x0() <= 0.0)) {
      depth = -1.0;
      break;
    }
    depth = std::max(depth, -t.x0() * leaf.u * (1.0 + 1e-6));
  }
  return depth;
}

namespace inlined {

constexpr int kMaxRow = ObjectDensity::kMaxRow;

// Model M's run for shape type S: blocks of kMaxRow voxels, each M::block().
template <class M, class S>
void run(const Leaf& leaf, const double* x, double y, double z, int n, float* out) {
  const S& s = static_cast<const S&>(*leaf.shape);
  for (int b = 0; b < n; b += kMaxRow)
    M::block(leaf, s, x + b, y, z, std::min(kMaxRow, n - b), out + b);
}

// At points of their own y and z: the signed distances in lanes, then
// M::pointsBlock() (which may ignore them, e.g. for the entities).
template <class M, class S>
void points(const Leaf& leaf, const double* x, const double* y, const double* z, int n,
            float* out) {
  const S& s = static_cast<const S&>(*leaf.shape);
  for (int b = 0; b < n; b += kMaxRow) {
    const int m = std::min(kMaxRow, n - b);
    double sd[kMaxRow];
    lanes::sdfPoints(s, x + b, y + b, z + b, m, sd);
    M::pointsBlock(leaf, s, sd, x + b, y + b, z + b, m, out + b);
  }
}

// The signed distances of a row (brick culling), any model.
template <class S>
void distances(const Leaf& leaf, const double* x, double y, double z, int n, double* out) {
  const S& s = static_cast<const S&>(*leaf.shape);
  for (int b = 0; b < n; b += kMaxRow)
    lanes::sdfBlock(s, x + b, y, z, std::min(kMaxRow, n - b), out + b);
}

template <class M, class S>
constexpr InlinedLeaf entry() {
  if constexpr (isRound<S>)
    return {&run<M, S>, &points<M, S>, &distances<S>};
  else
    return {&run<M, S>, nullptr, &distances<S>};
}

/// Model M's inlined loops for the leaf's shape (null when it has none).
template <class M>
const InlinedLeaf* forLeaf(const Leaf& leaf) {
  return [&]<class... S>(ShapeList<S...>) -> const InlinedLeaf* {
    static constexpr InlinedLeaf table[] = {entry<M, S>()...};
    const int index = leaf.shape->inlinedKernel();
    return index >= 0 && index < int(sizeof...(S)) ? &table[index] : nullptr;
  }(InlinedShapes{});
}

}  // namespace inlined
}  // namespace vs
