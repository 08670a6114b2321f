// The registry's OpenVDB entry (io/volume_formats.h): .vdb read and written,
// one FloatGrid of densities built sparse while the voxelizer runs.
#include "volsample/io/vdb.h"
#include "volsample/io/volume_formats.h"

namespace vs {

VolumeFormat vdbVolumeFormat() {
  VolumeFormat f;
  f.name = "OpenVDB";
  f.extensions = {".vdb"};
  f.read = readVdb;
  f.grid = [](const std::string& path) { return ReferenceGrid{readVdbGrid(path), {}}; };
  f.write = [](const Volume& v, const std::string& path, const VolumeWriteOptions& o) {
    outputFormat(path, o.content);  // densities only
    writeVdb(v, path);
  };
  f.sink = [](const std::string& path, const VolumeWriteOptions&) {
    return std::unique_ptr<VoxelSink>(std::make_unique<VdbFileSink>(path));
  };
  f.densityOnly = true;
  return f;
}

}  // namespace vs
