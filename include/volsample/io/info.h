// Human-readable summaries of volumes.
#pragma once

#include <string>

#include "volsample/core/volume.h"

namespace vs {

/// A few lines: dimensions, spacing, origin, extent, the sample type the file
/// stores (and what it was read as, when that differs), the value range
/// (min/max/mean), metadata. Volumes of densities (volsample's outputs, with
/// volsample_* keys, and volumes made in memory) also get the density range
/// and the voxels strictly between 0 and 1; other files' values are "raw"
/// (a scan is not a density until it is windowed).
std::string describeVolume(const Volume& volume);

}  // namespace vs
