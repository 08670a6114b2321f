// The registry of volume formats (io/volume_formats.h): one entry per format,
// in the order error messages list them.
#include "volsample/io/volume_formats.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>

#include "volsample/core/error.h"
#include "volsample/core/strings.h"

namespace vs {

// Each format's entry, defined in its own file (src/io/<format>_format.cpp).
VolumeFormat nrrdVolumeFormat();
VolumeFormat niftiVolumeFormat();
VolumeFormat niftiPairVolumeFormat();
VolumeFormat vdbVolumeFormat();
VolumeFormat mrcVolumeFormat();
VolumeFormat zarrVolumeFormat();

const std::vector<VolumeFormat>& volumeFormats() {
  // The order error messages list them in.
  static const std::vector<VolumeFormat> formats{nrrdVolumeFormat(),      niftiVolumeFormat(),
                                                 niftiPairVolumeFormat(), vdbVolumeFormat(),
                                                 mrcVolumeFormat(),       zarrVolumeFormat()};
  return formats;
}

namespace {

std::vector<std::string> extensionsOf(bool writableOnly) {
  std::vector<std::string> out;
  for (const VolumeFormat& f : volumeFormats())
    if (!writableOnly || f.write)
      for (const std::string& e : f.extensions) out.push_back(e);
  return out;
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

std::optional<int> parseInt(std::string_view text) {
  int v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || text.empty())
    return std::nullopt;
  return v;
}

std::string quoted(const std::string& s) { return fmt::format("\"{}\"", s); }

}  // namespace

std::optional<int> intOption(const FormatOptions& options, std::string_view key) {
  const auto it = options.find(std::string(key));
  if (it == options.end()) return std::nullopt;
  const std::optional<int> v = parseInt(it->second);
  if (!v) throw Error(fmt::format("{} must be an integer (got \"{}\")", key, it->second));
  return v;
}

std::string textOption(const FormatOptions& options, std::string_view key,
                       std::string_view fallback) {
  const auto it = options.find(std::string(key));
  return it == options.end() ? std::string(fallback) : it->second;
}

FormatOption compressionOption() {
  return {"compression",
          "how hard compressed formats compress: fast, default, best, or a level 1-9",
          {"fast", "default", "best", "1", "2", "3", "4", "5", "6", "7", "8", "9"},
          "default"};
}

int compressionLevel(const FormatOptions& options, const CompressionLevels& levels) {
  const std::string value = textOption(options, "compression", "default");
  if (value == "fast") return levels.fast;
  if (value == "best") return levels.best;
  if (value == "default") return levels.standard;
  if (const std::optional<int> level = parseInt(value); level && *level >= 1 && *level <= 9)
    return *level;
  throw Error(
      fmt::format("compression must be fast, default, best or a level 1-9 (got \"{}\")", value));
}

std::vector<FormatOption> formatOptions() {
  std::vector<FormatOption> out;
  for (const VolumeFormat& f : volumeFormats())
    for (const FormatOption& o : f.options)
      if (std::none_of(out.begin(), out.end(),
                       [&](const FormatOption& seen) { return seen.key == o.key; }))
        out.push_back(o);
  return out;
}

std::vector<std::string> formatsWithOption(std::string_view key) {
  std::vector<std::string> names;
  for (const VolumeFormat& f : volumeFormats())
    if (std::any_of(f.options.begin(), f.options.end(),
                    [&](const FormatOption& o) { return o.key == key; }))
      names.push_back(f.name);
  return names;
}

void checkFormatOptions(const FormatOptions& options) {
  const std::vector<FormatOption> known = formatOptions();
  for (const auto& entry : options) {
    // (No structured binding: clang 14 cannot capture one in the lambda.)
    const std::string& key = entry.first;
    const std::string& value = entry.second;
    const auto it = std::find_if(known.begin(), known.end(),
                                 [&](const FormatOption& o) { return o.key == key; });
    if (it == known.end()) {
      std::vector<std::string> keys;
      for (const FormatOption& o : known) keys.push_back(o.key);
      throw Error(
          fmt::format("unknown volume format option \"{}\" (expected {})", key, joinOr(keys)));
    }
    if (it->values.empty()) {
      intOption(options, key);  // throws when not an integer
    } else if (std::find(it->values.begin(), it->values.end(), value) == it->values.end()) {
      std::vector<std::string> values;
      for (const std::string& v : it->values) values.push_back(quoted(v));
      throw Error(fmt::format("{} must be {} (got {})", key, joinOr(values), quoted(value)));
    }
  }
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
                          joinOr(extensionsOf(true))));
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
                            joinOr(can)));
  }
  return f;
}

Volume readVolume(const std::string& path) {
  if (const VolumeFormat* f = findVolumeFormat(path)) return f->read(path);
  if (endsWith(lower(path), ".nhdr"))
    throw Error(
        fmt::format("{}: detached NRRD headers (.nhdr) are not supported; use .nrrd", path));
  throw Error(
      fmt::format("{}: unknown volume format (expected {})", path, joinOr(extensionsOf(false))));
}

Volume cutVolume(const Volume& volume, const IndexBox& box, const std::string& path) {
  const Grid& g = volume.grid();
  if (box.empty() || !g.box().contains(box))
    throw Error(fmt::format(
        "{}: the block [{}, {}, {}] .. [{}, {}, {}] is outside its {}x{}x{} grid", path, box.lo[0],
        box.lo[1], box.lo[2], box.hi[0], box.hi[1], box.hi[2], g.dims[0], g.dims[1], g.dims[2]));
  Volume out(g.subGrid(box), volume.dtype());
  const std::size_t es = dtypeSize(volume.dtype());
  const std::size_t row = std::size_t(box.size(0)) * es;
  std::uint8_t* to = out.data();
  for (std::int64_t k = box.lo[2]; k < box.hi[2]; ++k)
    for (std::int64_t j = box.lo[1]; j < box.hi[1]; ++j, to += row)
      std::memcpy(to, volume.data() + std::size_t(g.linear(box.lo[0], j, k)) * es, row);
  out.metadata() = volume.metadata();
  out.setStoredType(volume.storedType());
  return out;
}

Volume readVolumeRegion(const std::string& path, const IndexBox& box) {
  const VolumeFormat* f = findVolumeFormat(path);
  if (f && f->readRegion) return f->readRegion(path, box);
  return cutVolume(readVolume(path), box, path);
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
  const VolumeFormat& f = outputFormat(path);
  checkFormatOptions(options.format);
  f.write(volume, path, options);
}

std::unique_ptr<VoxelSink> outputSink(const std::string& path, const VolumeWriteOptions& options) {
  const VolumeFormat& f = outputFormat(path);
  checkFormatOptions(options.format);
  if (f.sink) return f.sink(path, options);
  return std::make_unique<WriteOnFinishSink>(f, path, options);
}

}  // namespace vs
