// The registry's OpenVDB entry (io/volume_formats.h): .vdb read and written,
// one FloatGrid of densities built sparse while the voxelizer runs.
#include "volsample/io/vdb.h"
#include "volsample/io/volume_formats.h"

namespace vs {

namespace {

// Levels 1-3 ("fast") store the active values uncompressed; the rest,
// "default" and "best", use Blosc (vdb.h says why best is not zlib).
VdbCompression compressionOf(const VolumeWriteOptions& o) {
  return compressionLevel(o.format, {1, 5, 9}) <= 3 ? VdbCompression::Fast
                                                    : VdbCompression::Default;
}

}  // namespace

VolumeFormat vdbVolumeFormat() {
  VolumeFormat f;
  f.name = "OpenVDB";
  f.extensions = {".vdb"};
  f.read = readVdb;
  f.grid = [](const std::string& path) { return ReferenceGrid{readVdbGrid(path), {}}; };
  f.write = [](const Volume& v, const std::string& path, const VolumeWriteOptions& o) {
    outputFormat(path, o.content);  // densities only
    writeVdb(v, path, compressionOf(o));
  };
  f.sink = [](const std::string& path, const VolumeWriteOptions& o) {
    return std::unique_ptr<VoxelSink>(std::make_unique<VdbFileSink>(path, compressionOf(o)));
  };
  f.densityOnly = true;
  f.options = {compressionOption()};
  return f;
}

}  // namespace vs
