// The continuous field the discrete tracer thresholds, reconstructed from the
// voxels (render key "reconstruction", docs/RENDER.md "Reconstructions").
//
//   trilinear  the paper's (Fig. 4): trilinear density; normals by the
//              render's gradient estimator ("normals").
//   cubic      the interpolating cubic B-spline of the density: a prefilter
//              (Unser 1999, computed once per volume, float) turns the voxel
//              values into B-spline coefficients, so the field still passes
//              through every voxel value; C2, exact for cubics.
//   distance   the distance model stores D = H(s), the filter's half-space
//              profile of the signed distance s (eq1_tables.h). Each voxel's D
//              is inverted to s = H^-1(D) (clamped to the profile's support
//              where D is 0 or 1), and the distance field is reconstructed by
//              Catmull-Rom (interpolating, third order, local: it reads only
//              voxels within 2 of the sample, so the clamped tails never reach
//              a surface sample; a global spline would spread them): a nearly
//              linear field near the surface, where the density's trilinear
//              interpolant is biased by h^2/8 times its Laplacian. Densities
//              are H(field). Needs the profile: the tracer falls back to
//              `cubic` without one (render.h: distanceProfile()).
//   creases    distance, and near sharp edges the envelope of the voxels'
//              tangent planes (crease_model.h): edges within 0.1 voxel.
//              Falls back like distance.
//
// Contract. value(ijk) is the reconstructed field, rising inwards (density,
// or minus the distance), at a fractional voxel index; level(tau) is the value
// of the surface of density threshold tau; density(ijk) is the density the
// field stands for (H(-value) for distance). marchDensity(ijk) (distance only)
// is H of the trilinear distance, a cheap stand-in for density() whose value
// never exceeds the cell's largest voxel density, so the skip grid's bricks
// stay valid (in crease cells it is H of the envelope, which can exceed them,
// as value() can near an edge: the tracer's bricks allow for it,
// discrete_tracer.cpp); the tracer marches on it (on the trilinear density for cubic)
// and refines each crossing on value(). gradient(ijk) is d value / d index:
// the interpolant's own for float32 voxels; for uint16 the distance's B-spline
// approximant's, which averages the rounding; for uint8 (rounding 256 times
// coarser) a robust plane fit over 5^3 voxels (robust_gradient.h).
// Outside the index box [-1, dims] the field is the empty outside (density 0).
// Memory: one float per voxel, padded by kPad a side.
#pragma once

#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/core/volume.h"
#include "volsample/filters/density_table.h"

namespace vs {

class CreaseModel;
struct CreaseParams;

enum class Reconstruction { Trilinear, Cubic, Distance, Creases };

/// One entry of the reconstruction registry: what the CLI, Python and the
/// docs call it.
struct ReconstructionInfo {
  Reconstruction kind;
  std::string_view name;  // as in --reconstruction and the scene's render block
};

/// Every reconstruction, in registry order.
std::span<const ReconstructionInfo> reconstructionInfos();

std::string_view reconstructionName(Reconstruction r);
Reconstruction parseReconstruction(std::string_view name);  // throws vs::Error

class ReconstructedField {
 public:
  /// `profile` (the half-space profile H, voxel units) is needed for
  /// Distance and borrowed; Trilinear builds nothing.
  ReconstructedField(const Volume& volume, Reconstruction kind,
                     const DensityTable* profile = nullptr);
  // Not copyable: the crease model borrows this object's distances.
  ReconstructedField(const ReconstructedField&) = delete;
  ReconstructedField& operator=(const ReconstructedField&) = delete;

  Reconstruction kind() const { return kind_; }
  double value(const Vec3& ijk) const;
  Vec3 gradient(const Vec3& ijk) const;
  double level(double tau) const;
  double density(const Vec3& ijk) const { return densityOf(value(ijk)); }
  /// The density a value of the field stands for (H(-value) for distance).
  double densityOf(double value) const {
    return kind_ == Reconstruction::Distance ? profileAt(-value) : value;
  }
  // Distance only; creases = false leaves out the crease model (shadow rays).
  double marchDensity(const Vec3& ijk, bool creases = true) const;
  /// Creases only: the sharp edge nearest ijk (CreaseModel::edgeAt), index space.
  bool creaseEdge(const Vec3& ijk, Vec3* point, Vec3* direction,
                  Vec3* faceGradients = nullptr) const;

 private:
  // Padded float arrays: index i of the volume is i + kPad here.
  static constexpr int kPad = 3;
  float raw(const std::vector<float>& a, std::int64_t i, std::int64_t j, std::int64_t k) const;
  double profileAt(double s) const { return (*H_)(s); }
  CreaseParams creaseParams(DType dtype) const;

  const Volume* volume_;
  Reconstruction kind_;
  const DensityTable* H_ = nullptr;
  std::int64_t px_ = 0, py_ = 0, pz_ = 0;      // padded dims
  float outside_ = 0.0f;                       // the field beyond the grid
  bool smoothNormals_ = false;                 // distance, rounded voxels: B-spline gradient
  bool fitNormals_ = false;                    // distance, uint8: robust plane fit (5^3)
  std::vector<float> samples_;                 // distance: -s per voxel (padded)
  std::vector<float> coef_;                    // B-spline coefficients (padded)
  double sMax_ = 0.0;                          // the profile's support: |s| clamp
  std::vector<float> inverse_;                 // D -> -s table (distance)
  std::shared_ptr<const CreaseModel> crease_;  // distance: sharp edges (crease_model.h)
};

}  // namespace vs
