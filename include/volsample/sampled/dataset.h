// Reading a scan for a "volume" object: NIfTI-1/2 (.nii, .nii.gz, .hdr) or
// NRRD (.nrrd), its raw samples and where the file puts them.
#pragma once

#include <array>
#include <cstdint>
#include <glm/mat4x4.hpp>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "volsample/core/math.h"

namespace vs {

struct Dataset {
  std::string path;
  std::array<std::int64_t, 3> dims{0, 0, 0};
  /// Raw values as stored (NIfTI: after scl_slope / scl_inter), i fastest.
  std::vector<float> values;
  /// Index (i, j, k, 1) -> world, as the file says: NIfTI's sform, else qform,
  /// else pixdim (the standard's order); the grid of any other volume format.
  glm::dmat4 worldFromIndex{1.0};
  /// "sform", "qform", "pixdim" (NIfTI), "nrrd", "vdb" or "xyz" (simulated atoms).
  std::string transformSource;
  /// The value range of the stored integer type for uint8 / uint16 data
  /// (volsample's own density volumes): the automatic window maps it to [0, 1].
  std::optional<std::pair<double, double>> storedRange;
};

/// Reads by extension. Throws vs::Error naming the file: unknown extension,
/// damaged or truncated file (the readers' checks), or a NaN or infinite
/// sample (named by its voxel index).
Dataset loadDataset(const std::string& path);

/// Datasets already read, by path: a scene that uses one scan twice (or
/// takes its grid from it) reads it once.
class DatasetCache {
 public:
  std::shared_ptr<const Dataset> get(const std::string& path);

 private:
  std::vector<std::shared_ptr<const Dataset>> loaded_;
};

}  // namespace vs
