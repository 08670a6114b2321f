// NIfTI-1 and NIfTI-2 input (.nii, .nii.gz; also .hdr/.img pairs).
#pragma once

#include <glm/mat4x4.hpp>
#include <string>

#include "volsample/volume.h"

namespace vs {

struct NiftiVolume {
  /// The samples as float32 (scl_slope/scl_inter applied when slope != 0).
  /// When the affine is axis-aligned, grid() places every voxel where the file
  /// says (axes with a negative step are flipped so spacing stays positive);
  /// when it is rotated, grid() has origin 0 and the affine's column lengths as
  /// spacing, and only worldFromIndex places the data. metadata() holds
  /// "nifti_transform" (= transformSource) and "nifti_descrip" when present.
  Volume volume;
  /// Maps an index (i, j, k, 1) of `volume` (after any flips) to world
  /// coordinates; equals the file's affine when no axis was flipped.
  glm::dmat4 worldFromIndex{1.0};
  /// Which affine the NIfTI standard picks: "sform" (sform_code > 0), else
  /// "qform" (qform_code > 0), else "pixdim" (scaling only).
  std::string transformSource;
};

/// Reads a 3D image (or 4D with one volume). The file is checked before
/// niftilib sees it (header size, magic, dimensions, data size), so a damaged
/// or truncated file throws vs::Error naming it instead of crashing.
NiftiVolume readNifti(const std::string& path);

}  // namespace vs
