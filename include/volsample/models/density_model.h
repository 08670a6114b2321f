// The density models (--model): how a voxel's density is computed from a
// shape. All of them answer along rows of voxels so the voxelizer's inner
// loop makes one virtual call per row, not per voxel; the shapes with an
// inlined kernel (shapes/inlined.h: spheres, boxes, capsules, the commonest
// primitives) are evaluated with none at all (runAt). The models' registry is
// models/model.h; each model is one file in src/models/ behind one interface
// (src/models/model_kernel.h):
//
//   point     0/1 at the voxel centre (the paper's baseline).
//   distance  D = H(sd): the filtered half-space profile of the signed
//             distance, so the surface is the 0.5 level for every entity
//             (the paper's future work; Sramek & Kaufman).
//   paper     the paper's scheme (Sec. 2, Fig. 3): identify the nearest entity
//             (face, edge, vertex, sphere, tube), look the density up in that
//             entity's Eq. 1 table, and normalize each entity table so that its
//             surface value equals the object's own surface density (that of
//             its first entity class: 0.5 for a solid face, less for a sphere).
//   exact     Eq. 1 itself: the table of whatever the filter ball sees (plane,
//             slab, sphere, tube, wedge, corner), or numerical integration
//             otherwise.
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include "volsample/filters/density_table.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/models/model.h"
#include "volsample/models/object.h"
#include "volsample/models/row_spans.h"

namespace vs {

/// The paper's normalization (Sec. 3): a monotone piecewise-linear remap of an
/// entity table that sends its own surface value v0 = t(0) to the object's
/// threshold tau and keeps 0 -> 0 and 1 -> 1, so one threshold finds every
/// entity's surface.
DensityTable normalizedTo(const DensityTable& t, double tau);

/// Densities of one object (a shape or a CSG tree) under one model.
class ObjectDensity {
 public:
  ObjectDensity(const Object& object, Model model, std::shared_ptr<Eq1Tables> tables,
                double voxelUnit);
  /// Another object's densities under the same model, tables and voxel unit
  /// (the voxelizer's copy of an object moved into an oriented grid's frame).
  ObjectDensity(const ObjectDensity& like, const Object& object)
      : ObjectDensity(object, like.model_, like.tables_, like.unit_) {}
  ~ObjectDensity();

  /// out[i] = density at p0 + step * i, i < n (n <= kMaxRow).
  void row(const Vec3& p0, const Vec3& step, int n, float* out) const;
  /// The voxelizer's band query along one grid row: out[i] = density at
  /// (x[i], y, z), i < n (any n). The run is made of segments of `segment`
  /// (<= kMaxRow) voxels; x[i] must equal x[s] + dx * (i - s) evaluated in
  /// double, s the start of i's segment, which is where row(Vec3(x[s], y, z),
  /// Vec3(dx, 0, 0), ...) places the voxels. A shape with an inlined kernel
  /// under the point, distance or paper model is evaluated in one inlined loop over x[] (no
  /// virtual call per voxel or per segment); anything else goes through row()
  /// segment by segment. Both give row()'s values bit for bit.
  void runAt(const double* x, double y, double z, double dx, int segment, int n, float* out) const;
  /// out[i] = density at (x[i], y[i], z[i]), i < n: for the leaves with
  /// rowSpans(), runAt()'s values bit for bit at any points (the many-object
  /// pass gathers the short rows of thin objects into long runs); at() for others.
  void pointsAt(const double* x, const double* y, const double* z, int n, float* out) const;
  /// out[i] = shape().signedDistance((x[i], y, z)), i < n: the voxelizer's brick
  /// culling, inlined for the shapes with an inlined kernel.
  void distancesAt(const double* x, double y, double z, int n, double* out) const;
  /// The x range of the voxel row (., y, z) where densities can be non-zero
  /// (within supportRadius() of a sphere or capsule, padded for rounding),
  /// so the voxelizer evaluates only that part of a band run: true with
  /// [x0, x1] (x0 > x1: none of the row), or false when the shape has no such
  /// bound (anything but a round leaf: a sphere or a capsule, shapes/inlined.h).
  bool rowReach(double y, double z, double& x0, double& x1) const;
  /// A sphere or capsule leaf whose runAt() is inlined: its rows' support
  /// (as rowReach) and the ranges where every density is exactly 1, for the
  /// many-object pass, which needs no brick classification; null otherwise.
  const RowSpans* rowSpans() const;
  /// Density at one point.
  double at(const Vec3& p) const;

  /// The density of the object's surface: the threshold that finds it (0.5
  /// except for the paper model, where it is the first entity's surface value).
  double surfaceDensity() const { return surface_; }
  /// How far outside the surface (world units) densities can be non-zero.
  double supportRadius() const { return support_; }
  /// The paper model's normalized entity tables of a single shape (not a CSG
  /// tree), indexed like shape().entityClasses(); empty otherwise.
  const std::vector<DensityTable>& entityTables() const;
  const Shape& shape() const { return *object_.shape; }
  const Object& object() const { return object_; }

  static constexpr int kMaxRow = 64;

  struct Node;  // opaque evaluation tree (density_model.cpp)

 private:
  const Object& object_;
  Model model_;
  std::shared_ptr<Eq1Tables> tables_;
  double unit_;
  std::unique_ptr<Node> root_;
  double surface_ = 0.5;
  double support_ = 0.0;
};

}  // namespace vs
