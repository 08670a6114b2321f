// The registry of volume formats (io/volume_formats.h): one entry per format,
// in the order error messages list them.
#include "volsample/io/volume_formats.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "volsample/core/error.h"
#include "volsample/io/nifti.h"
#include "volsample/io/vdb.h"

namespace vs {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool endsWith(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// "a, b or c".
std::string listOf(const std::vector<std::string>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += i + 1 == items.size() ? " or " : ", ";
    out += items[i];
  }
  return out;
}

std::vector<std::string> extensionsOf(bool writableOnly) {
  std::vector<std::string> out;
  for (const VolumeFormat& f : volumeFormats())
    if (!writableOnly || f.write)
      for (const std::string& e : f.extensions) out.push_back(e);
  return out;
}

NiftiWriteOptions niftiOptions(const VolumeWriteOptions& o) {
  NiftiWriteOptions n;
  if (o.niftiSformCode) n.sformCode = *o.niftiSformCode;
  if (o.niftiQformCode) n.qformCode = *o.niftiQformCode;
  n.labels = o.content == VolumeContent::Labels;
  n.frames = o.frames;
  return n;
}

// A NIfTI file volsample wrote reads back with its own dtype and bytes.
Volume readNiftiVolume(const std::string& path) {
  return readNifti(path, {.keepDensityDType = true}).volume;
}

/// The dense fallback sink: voxelize into memory, write the file in finish().
class WriteOnFinishSink : public DenseSink {
 public:
  WriteOnFinishSink(const VolumeFormat& format, std::string path, VolumeWriteOptions options)
      : format_(format), path_(std::move(path)), options_(std::move(options)) {}
  void finish() override { format_.write(volume(), path_, options_); }

 private:
  const VolumeFormat& format_;
  std::string path_;
  VolumeWriteOptions options_;
};

ReferenceGrid niftiGrid(const std::string& path) {
  const NiftiGrid n = readNiftiGrid(path);
  return {n.grid, n.sformCode, n.qformCode};
}

}  // namespace

const std::vector<VolumeFormat>& volumeFormats() {
  static const std::vector<VolumeFormat> formats = [] {
    std::vector<VolumeFormat> f;
    f.push_back({"NRRD",
                 {".nrrd"},
                 readNrrd,
                 [](const std::string& path) { return ReferenceGrid{readNrrdGrid(path)}; },
                 [](const Volume& v, const std::string& path, const VolumeWriteOptions& o) {
                   writeNrrd(v, path, o.nrrdEncoding, o.frames);
                 },
                 [](const std::string& path, const VolumeWriteOptions& o) {
                   return nrrdSink(path, o.nrrdEncoding);  // streamed slab by slab
                 }});
    f.push_back({"NIfTI-1",
                 {".nii", ".nii.gz"},
                 readNiftiVolume,
                 niftiGrid,
                 [](const Volume& v, const std::string& path, const VolumeWriteOptions& o) {
                   writeNifti(v, path, niftiOptions(o));
                 },
                 nullptr});
    f.push_back({"NIfTI-1 header/image pair",
                 {".hdr", ".hdr.gz"},
                 readNiftiVolume,
                 niftiGrid,
                 nullptr,
                 nullptr});
    f.push_back({"OpenVDB",
                 {".vdb"},
                 readVdb,
                 [](const std::string& path) { return ReferenceGrid{readVdbGrid(path)}; },
                 [](const Volume& v, const std::string& path, const VolumeWriteOptions& o) {
                   outputFormat(path, o.content);  // densities only
                   writeVdb(v, path);
                 },
                 [](const std::string& path, const VolumeWriteOptions&) {
                   return std::unique_ptr<VoxelSink>(std::make_unique<VdbFileSink>(path));
                 },
                 /*densityOnly=*/true});
    return f;
  }();
  return formats;
}

const VolumeFormat* findVolumeFormat(const std::string& path) {
  const std::string name = lower(path);
  const VolumeFormat* best = nullptr;
  std::size_t bestLength = 0;
  for (const VolumeFormat& f : volumeFormats())
    for (const std::string& e : f.extensions)
      if (e.size() > bestLength && endsWith(name, e)) {
        best = &f;
        bestLength = e.size();
      }
  return best;
}

const VolumeFormat& outputFormat(const std::string& path) {
  const VolumeFormat* f = findVolumeFormat(path);
  if (f && f->write) return *f;
  throw Error(fmt::format("{}: {} (expected {})", path,
                          f ? fmt::format("{} is read-only", f->name) : "unknown output format",
                          listOf(extensionsOf(true))));
}

const VolumeFormat& outputFormat(const std::string& path, VolumeContent content) {
  const VolumeFormat& f = outputFormat(path);
  if (f.densityOnly && content != VolumeContent::Density) {
    std::vector<std::string> can;
    for (const VolumeFormat& g : volumeFormats())
      if (g.write && !g.densityOnly)
        for (const std::string& e : g.extensions) can.push_back(e);
    throw Error(fmt::format("{}: {} holds one 3D grid of densities, not {} (use {})", path, f.name,
                            content == VolumeContent::Labels ? "labels" : "per-object fractions",
                            listOf(can)));
  }
  return f;
}

Volume readVolume(const std::string& path) {
  if (const VolumeFormat* f = findVolumeFormat(path)) return f->read(path);
  if (endsWith(lower(path), ".nhdr"))
    throw Error(
        fmt::format("{}: detached NRRD headers (.nhdr) are not supported; use .nrrd", path));
  throw Error(
      fmt::format("{}: unknown volume format (expected {})", path, listOf(extensionsOf(false))));
}

ReferenceGrid readVolumeGrid(const std::string& path) {
  const VolumeFormat* f = findVolumeFormat(path);
  if (!f) readVolume(path);  // throws the unknown-format message
  // A missing file is named as such, not as a damaged header.
  if (std::FILE* probe = std::fopen(path.c_str(), "rb"))
    std::fclose(probe);
  else
    throw Error(fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
  ReferenceGrid r = f->grid ? f->grid(path) : ReferenceGrid{f->read(path).grid()};
  for (int a = 0; a < 3; ++a)
    if (r.grid.dims[a] < 2)
      throw Error(
          fmt::format("{}: a {}x{}x{} image is not 3D: a grid needs at least 2 voxels along "
                      "each axis",
                      path, r.grid.dims[0], r.grid.dims[1], r.grid.dims[2]));
  return r;
}

void writeVolume(const Volume& volume, const std::string& path, const VolumeWriteOptions& options) {
  outputFormat(path).write(volume, path, options);
}

std::unique_ptr<VoxelSink> outputSink(const std::string& path, const VolumeWriteOptions& options) {
  const VolumeFormat& f = outputFormat(path);
  if (f.sink) return f.sink(path, options);
  return std::make_unique<WriteOnFinishSink>(f, path, options);
}

}  // namespace vs
