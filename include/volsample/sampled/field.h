// A sampled dataset placed in the world: densities in [0, 1] on the dataset's
// own lattice, reconstructed anywhere by interpolation.
//
// This is the sampled half of the paper's intermixing (Sec. 3, Figs. 7, 8):
// a scan is already a band-limited sampling of its object, so resampling it
// onto the scene grid (or voxelizing the primitives straight onto its grid)
// puts scan and volume sampled primitives into one representation.
//
// Placement is a general affine map index (i, j, k) -> world (NIfTI's sform or
// qform, NRRD's space directions, or the scene's override and transform).
// Outside the lattice the samples are taken as 0 (empty space), so the field
// has compact support: bounds() is the box outside which it is exactly 0.
#pragma once

#include <array>
#include <cstdint>
#include <glm/mat4x4.hpp>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/core/math.h"
#include "volsample/models/density_field.h"

namespace vs {

enum class Interpolation {
  Nearest,     // the nearest sample (blocky; for checking placement)
  Trilinear,   // the paper's reconstruction (Fig. 4); reproduces linear fields exactly
  CatmullRom,  // tricubic Catmull-Rom: interpolating, C1, reproduces quadratics per axis
};

std::string_view interpolationName(Interpolation i);      // "nearest", "trilinear", "cubic"
Interpolation parseInterpolation(std::string_view name);  // throws vs::Error

class SampledField final : public DensityField {
 public:
  /// `values`: dims[0] * dims[1] * dims[2] densities, i fastest. Throws
  /// vs::Error when the sizes disagree or the affine is singular or not finite.
  SampledField(std::array<std::int64_t, 3> dims, std::shared_ptr<const std::vector<float>> values,
               const glm::dmat4& worldFromIndex, Interpolation interpolation,
               std::string source = {});

  /// The same samples under another placement (shares the data).
  SampledField placed(const glm::dmat4& worldFromIndex) const;

  const std::array<std::int64_t, 3>& dims() const { return dims_; }
  const std::vector<float>& values() const { return *values_; }
  const glm::dmat4& worldFromIndex() const { return worldFromIndex_; }
  const glm::dmat4& indexFromWorld() const { return indexFromWorld_; }
  Interpolation interpolation() const { return interp_; }
  const std::string& source() const { return source_; }

  /// The sample at integer index (i, j, k); 0 outside the lattice.
  float sample(std::int64_t i, std::int64_t j, std::int64_t k) const;
  /// The reconstruction at a fractional index, in [0, 1]. Indices within 1e-7
  /// of an integer are snapped to it, so sampling on the lattice returns the
  /// samples themselves bit for bit.
  float atIndex(const Vec3& ijk) const;
  /// The reconstruction at a world position.
  float at(const Vec3& world) const;
  /// out[i] = at(p0 + step * i), i < n.
  void row(const Vec3& p0, const Vec3& step, int n, float* out) const override;
  /// The same samples placed by motion * worldFromIndex(), and their SampledShape.
  Moved moved(const Mat3& rotation, const Vec3& translation) const override;

  /// World box outside which the field is 0 (the lattice plus the
  /// interpolation kernel's reach, mapped by the affine).
  const Aabb& bounds() const { return bounds_; }

  /// The Grid whose voxel centres are exactly the samples (an oblique or
  /// flipped placement gives an oriented grid); nullopt for a sheared one.
  std::optional<Grid> lattice() const;

 private:
  std::array<std::int64_t, 3> dims_;
  std::shared_ptr<const std::vector<float>> values_;
  glm::dmat4 worldFromIndex_, indexFromWorld_;
  Interpolation interp_;
  std::string source_;
  Aabb bounds_;
};

using SampledFieldPtr = std::shared_ptr<const SampledField>;

}  // namespace vs
