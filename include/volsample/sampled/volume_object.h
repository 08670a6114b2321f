// A scene's "volume" object: a dataset windowed to densities and placed.
#pragma once

#include <optional>
#include <string>

#include "volsample/sampled/dataset.h"
#include "volsample/sampled/field.h"
#include "volsample/sampled/window.h"

namespace vs {

struct VolumeSpec {
  WindowSpec window;
  Interpolation interpolation = Interpolation::Trilinear;
  /// Scene override of the file's geometry: voxel (i, j, k) of the stored
  /// order at origin + spacing * (i, j, k), axis-aligned. Either one alone
  /// keeps the file's value of the other (the lengths of its axes, or where
  /// it puts voxel (0, 0, 0)).
  std::optional<Vec3> origin, spacing;
};

/// The dataset's samples windowed to [0, 1] (window.h) and placed by the file
/// or the override. Throws vs::Error (without location) for a bad window.
SampledFieldPtr makeVolumeField(const Dataset& data, const VolumeSpec& spec);

}  // namespace vs
