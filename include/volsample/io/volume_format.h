// One volume file format: its registry entry (io/volume_formats.h lists them)
// and the types every format shares. A format owns its write options: it
// declares their keys (VolumeFormat::options) and parses the values into its
// own settings (NrrdEncoding, NiftiWriteOptions), so adding a format or an
// option edits no shared struct.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "volsample/core/volume.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

/// Write options by key, values as text: {"encoding": "raw"} (NRRD),
/// {"sform_code": "1"} (NIfTI). A format reads the keys it declares and
/// ignores the others (`--encoding` matters to .nrrd only); writeVolume and
/// outputSink refuse a key that no format declares or a value that the
/// declaring format does not take.
using FormatOptions = std::map<std::string, std::string>;

/// One key a format reads.
struct FormatOption {
  std::string key;                  // "encoding"
  std::string help;                 // one line: "NRRD data encoding"
  std::vector<std::string> values;  // the values it takes; empty: an integer
  std::string defaultValue;         // "" when the format picks it otherwise
};

/// What a volume file holds, for formats that can say it.
enum class VolumeContent {
  Density,    // D in [0, 1] (the default)
  Labels,     // integer labels (`--labels`): NIfTI without density scaling
  Fractions,  // `frames` densities along a 4th axis (`--fractions`)
};

struct VolumeWriteOptions {
  VolumeContent content = VolumeContent::Density;
  /// Fractions: how many volumes the Volume holds along z.
  std::int64_t frames = 1;
  /// The formats' own options (FormatOptions).
  FormatOptions format;
};

/// The grid of a volume file without its samples (`--like`, `"grid":
/// {"like": FILE}`), and the write options an output needs to lie on it in
/// viewers (a NIfTI reference: its sform_code and qform_code).
struct ReferenceGrid {
  Grid grid;
  FormatOptions writeOptions;
};

struct VolumeFormat {
  std::string name;                     // "NRRD", "NIfTI-1", "OpenVDB"
  std::vector<std::string> extensions;  // lower case, with the dot: ".nii.gz"
  std::function<Volume(const std::string& path)> read;
  /// The header's grid only (null: the data are read to find it).
  std::function<ReferenceGrid(const std::string& path)> grid;
  /// Voxels `box` only, reading only what they need (a Zarr array's chunks);
  /// a Volume on grid().subGrid(box). Null: read whole, then cut.
  std::function<Volume(const std::string& path, const IndexBox& box)> readRegion;
  /// Null for read-only formats. The options are checked (checkFormatOptions).
  std::function<void(const Volume&, const std::string& path, const VolumeWriteOptions&)> write;
  /// A sink that writes the file while the voxelizer runs, without the dense
  /// grid. Null: the output is voxelized densely, then written.
  std::function<std::unique_ptr<VoxelSink>(const std::string& path, const VolumeWriteOptions&)>
      sink;
  /// Holds densities only: no labels, no fractions (OpenVDB's one FloatGrid).
  bool densityOnly = false;
  /// The write options it reads.
  std::vector<FormatOption> options;
};

/// The "compression" option that every compressed format declares
/// (`--compression`, Python `compression=`): "fast", "default", "best", or a
/// codec level "1" ... "9" taken as is. Each format maps the three names to its
/// own codec's levels (CompressionLevels), chosen by measurement.
FormatOption compressionOption();

/// A format's codec levels for "fast", "default" and "best".
struct CompressionLevels {
  int fast = 1;
  int standard = 6;
  int best = 9;
};

/// The codec level the options ask for (`levels.standard` when absent).
int compressionLevel(const FormatOptions& options, const CompressionLevels& levels);

/// An integer option (FormatOption::values empty), or nullopt when absent.
/// Throws vs::Error when the value is not an integer.
std::optional<int> intOption(const FormatOptions& options, std::string_view key);

/// The value of an option with a list of values, or `fallback` when absent.
std::string textOption(const FormatOptions& options, std::string_view key,
                       std::string_view fallback);

}  // namespace vs
