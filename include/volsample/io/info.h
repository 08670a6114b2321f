// Human-readable summaries of volumes.
#pragma once

#include <string>

#include "volsample/core/volume.h"

namespace vs {

/// A few lines: dimensions, spacing, origin, extent, dtype, stored value and
/// density range (min/max/mean), voxels strictly between 0 and 1, metadata.
std::string describeVolume(const Volume& volume);

}  // namespace vs
