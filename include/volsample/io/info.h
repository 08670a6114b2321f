// Human-readable summaries of volumes, and reading any supported volume file.
#pragma once

#include <string>

#include "volsample/volume.h"

namespace vs {

/// A few lines: dimensions, spacing, origin, extent, dtype, stored value and
/// density range (min/max/mean), voxels strictly between 0 and 1, metadata.
std::string describeVolume(const Volume& volume);

/// Reads .nrrd (readNrrd) or .nii / .nii.gz / .hdr (readNifti; a rotated
/// NIfTI affine is kept only in the "nifti_world_from_index" metadata).
/// Throws vs::Error for other extensions.
Volume readVolume(const std::string& path);

}  // namespace vs
