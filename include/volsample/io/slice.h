// Axis-aligned slices of a volume as images, for quick looks and comparisons.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "volsample/core/volume.h"
#include "volsample/io/png.h"

namespace vs {

struct SliceOptions {
  /// Axis the slice is perpendicular to: 0 = x (columns y, rows z), 1 = y
  /// (columns x, rows z), 2 = z (columns x, rows y).
  int axis = 2;
  /// Slice index along `axis`; -1 takes the middle one.
  std::int64_t index = -1;
  /// Values (Volume::density: densities for uint8/uint16, raw float32 values)
  /// mapped to black and white. NaN: [0, 1] for density volumes (uint8/uint16,
  /// or float32 within [0, 1]), else the volume's min..max.
  double windowLow = std::numeric_limits<double>::quiet_NaN();
  double windowHigh = std::numeric_limits<double>::quiet_NaN();
  /// Nearest-neighbour magnification (each voxel becomes scale x scale pixels).
  int scale = 1;
  /// RGB through the perceptual viridis colormap instead of gray.
  bool colormap = false;
};

/// The slice as an image, oriented so that increasing second in-plane axis
/// (world "up") is at the top. Throws vs::Error for a bad axis, index or scale.
Image sliceImage(const Volume& volume, const SliceOptions& options = {});

/// Images left to right, top-aligned on black with `gap` pixels between them;
/// RGB if any input has colour, else gray (alpha is dropped).
Image sideBySide(const std::vector<Image>& images, int gap = 4);

}  // namespace vs
