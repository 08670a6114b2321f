// MRC2014 maps (io/mrc.h): the header field by field, the writer shared by
// writeMrc and the streaming sink, and the reader.
#include "volsample/io/mrc.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/io/atomic_file.h"
#include "volsample/io/sample_type.h"

namespace vs {

namespace {

constexpr std::size_t kHeaderBytes = 1024;
constexpr std::size_t kLabelBytes = 80;
constexpr std::size_t kLabelCount = 10;
constexpr std::int32_t kVersion = 20140;
constexpr std::int32_t kVolumeSpaceGroup = 1;  // one volume (0 would be an image stack)
constexpr std::string_view kExtType = "MRCO";
constexpr std::int32_t kImodStamp = 1146047817;  // "IMOD": its flags say whether mode 0 is unsigned
// ChimeraX takes |nstart| beyond 10 * the largest dimension as unset.
constexpr double kStartLimit = 10.0;
// Our extended header is a few KiB; a larger one is not read for metadata.
constexpr std::int64_t kMaxExtendedHeader = std::int64_t(1) << 26;
constexpr std::size_t kChunkSamples = std::size_t(1) << 20;

enum Mode : std::int32_t { Int8 = 0, Int16 = 1, Float32 = 2, UInt16 = 6, Float16 = 12 };

// Byte offsets of the MRC2014 header's fields.
namespace at {
constexpr std::size_t n = 0, mode = 12, start = 16, m = 28, cella = 40, cellb = 52, map = 64,
                      dmin = 76, dmax = 80, dmean = 84, ispg = 88, nsymbt = 92, exttyp = 104,
                      nversion = 108, imodStamp = 152, imodFlags = 156, origin = 196, mapId = 208,
                      machst = 212, rms = 216, nlabl = 220, labels = 224;
}

// ---------------------------------------------------------------- the header

struct MrcHeader {
  std::array<std::int32_t, 3> n{}, start{}, m{}, map{1, 2, 3};
  std::int32_t mode = Float32;
  std::array<float, 3> cella{}, cellb{90.f, 90.f, 90.f}, origin{};
  float dmin = 0, dmax = 0, dmean = 0, rms = 0;
  std::int32_t ispg = kVolumeSpaceGroup, nsymbt = 0, nversion = kVersion;
  std::int32_t imodStamp = 0, imodFlags = 0;
  std::string exttyp;                                    // 4 characters, or empty
  std::string mapId = "MAP ";                            // 4 characters
  std::array<std::uint8_t, 4> machst{0x44, 0x44, 0, 0};  // little-endian
  std::vector<std::string> labels;
};

void putU32(std::uint8_t* p, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) p[b] = std::uint8_t(v >> (8 * b));
}
void putI32(std::uint8_t* p, std::int32_t v) { putU32(p, std::uint32_t(v)); }
void putF32(std::uint8_t* p, float v) { putU32(p, std::bit_cast<std::uint32_t>(v)); }

// Little-endian, whatever the host.
std::array<std::uint8_t, kHeaderBytes> encodeHeader(const MrcHeader& h) {
  std::array<std::uint8_t, kHeaderBytes> b{};
  for (int a = 0; a < 3; ++a) {
    putI32(&b[at::n + 4 * a], h.n[a]);
    putI32(&b[at::start + 4 * a], h.start[a]);
    putI32(&b[at::m + 4 * a], h.m[a]);
    putF32(&b[at::cella + 4 * a], h.cella[a]);
    putF32(&b[at::cellb + 4 * a], h.cellb[a]);
    putI32(&b[at::map + 4 * a], h.map[a]);
    putF32(&b[at::origin + 4 * a], h.origin[a]);
  }
  putI32(&b[at::mode], h.mode);
  putF32(&b[at::dmin], h.dmin);
  putF32(&b[at::dmax], h.dmax);
  putF32(&b[at::dmean], h.dmean);
  putI32(&b[at::ispg], h.ispg);
  putI32(&b[at::nsymbt], h.nsymbt);
  std::memcpy(&b[at::exttyp], h.exttyp.data(), std::min<std::size_t>(4, h.exttyp.size()));
  putI32(&b[at::nversion], h.nversion);
  std::memcpy(&b[at::mapId], h.mapId.data(), 4);
  std::memcpy(&b[at::machst], h.machst.data(), 4);
  putF32(&b[at::rms], h.rms);
  const std::size_t labels = std::min(kLabelCount, h.labels.size());
  putI32(&b[at::nlabl], std::int32_t(labels));
  for (std::size_t l = 0; l < labels; ++l)
    std::memcpy(&b[at::labels + kLabelBytes * l], h.labels[l].data(),
                std::min(kLabelBytes, h.labels[l].size()));
  return b;
}

struct HeaderReader {
  const std::uint8_t* b;
  bool big;
  std::uint32_t u32(std::size_t o) const {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
      v |= std::uint32_t(b[o + std::size_t(i)]) << (8 * (big ? 3 - i : i));
    return v;
  }
  std::int32_t i32(std::size_t o) const { return std::int32_t(u32(o)); }
  float f32(std::size_t o) const { return std::bit_cast<float>(u32(o)); }
};

MrcHeader decodeHeader(const std::uint8_t* b, bool big) {
  const HeaderReader r{b, big};
  MrcHeader h;
  for (int a = 0; a < 3; ++a) {
    h.n[a] = r.i32(at::n + 4 * a);
    h.start[a] = r.i32(at::start + 4 * a);
    h.m[a] = r.i32(at::m + 4 * a);
    h.cella[a] = r.f32(at::cella + 4 * a);
    h.cellb[a] = r.f32(at::cellb + 4 * a);
    h.map[a] = r.i32(at::map + 4 * a);
    h.origin[a] = r.f32(at::origin + 4 * a);
  }
  h.mode = r.i32(at::mode);
  h.dmin = r.f32(at::dmin);
  h.dmax = r.f32(at::dmax);
  h.dmean = r.f32(at::dmean);
  h.ispg = r.i32(at::ispg);
  h.nsymbt = r.i32(at::nsymbt);
  h.exttyp.assign(reinterpret_cast<const char*>(b + at::exttyp), 4);
  h.nversion = r.i32(at::nversion);
  h.imodStamp = r.i32(at::imodStamp);
  h.imodFlags = r.i32(at::imodFlags);
  h.mapId.assign(reinterpret_cast<const char*>(b + at::mapId), 4);
  std::memcpy(h.machst.data(), b + at::machst, 4);
  h.rms = r.f32(at::rms);
  for (std::size_t l = 0; l < kLabelCount; ++l) {
    std::string label(reinterpret_cast<const char*>(b + at::labels + kLabelBytes * l), kLabelBytes);
    label.erase(std::find(label.begin(), label.end(), '\0'), label.end());
    while (!label.empty() && label.back() == ' ') label.pop_back();
    h.labels.push_back(std::move(label));
  }
  return h;
}

// ---------------------------------------------------------------- writing

// Running statistics of the stored values, chunk by chunk (Chan et al.'s
// pairwise update: no cancellation when the values are nearly constant).
// NaN is left out.
struct Statistics {
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  double mean = 0, m2 = 0;
  std::uint64_t count = 0;

  template <class T>
  void add(const T* p, std::size_t n) {
    double sum = 0, lo = min, hi = max;
    std::uint64_t c = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double v = double(p[i]);
      if (std::isnan(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      sum += v;
      ++c;
    }
    if (c == 0) return;
    const double chunkMean = sum / double(c);
    double chunkM2 = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double v = double(p[i]);
      if (!std::isnan(v)) chunkM2 += (v - chunkMean) * (v - chunkMean);
    }
    const double total = double(count + c);
    const double delta = chunkMean - mean;
    mean += delta * double(c) / total;
    m2 += chunkM2 + delta * delta * double(count) * double(c) / total;
    count += c;
    min = lo;
    max = hi;
  }
};

std::string labelOf(DType dtype) {
  switch (dtype) {
    case DType::UInt8:
      return "volsample: uint8 volume as mode 6, values 0..255 (density = value / 255)";
    case DType::UInt16:
      return "volsample: uint16 volume as mode 6 (density = value / 65535)";
    case DType::Float32:
      break;
  }
  return "volsample: float32 volume as mode 2";
}

// The header of a volume on grid g (statistics still zero), checked first.
MrcHeader headerFor(const Grid& g, DType dtype, std::int32_t nsymbt, const std::string& path) {
  if (!g.axisAligned())
    throw Error(fmt::format(
        "{}: MRC2014 maps are axis-aligned (a voxel size per x, y and z, no rotation), and this "
        "grid is oriented (its directions are not the identity); write .nrrd, .nii, .nii.gz or "
        ".vdb, which keep the directions",
        path));
  for (int a = 0; a < 3; ++a)
    if (g.dims[a] <= 0 || g.dims[a] > std::numeric_limits<std::int32_t>::max())
      throw Error(fmt::format("{}: cannot write a {}x{}x{} MRC map (each dimension 1 .. 2^31-1)",
                              path, g.dims[0], g.dims[1], g.dims[2]));
  if (!allFinite(g.origin) || !allFinite(g.spacing) || g.spacing.x <= 0 || g.spacing.y <= 0 ||
      g.spacing.z <= 0)
    throw Error(fmt::format("{}: grid origin and spacing must be finite, spacing > 0", path));
  MrcHeader h;
  h.mode = dtype == DType::Float32 ? Float32 : UInt16;
  // The origin as nstart when it is a whole number of voxels on every axis,
  // else in the origin field: never both, so every reader agrees (mrc.h).
  const double limit = kStartLimit * double(std::max({g.dims[0], g.dims[1], g.dims[2]}));
  bool whole = true;
  for (int a = 0; a < 3; ++a) {
    const double q = g.origin[a] / g.spacing[a];
    const double r = std::round(q);
    if (!(std::abs(q - r) <= 1e-9 * std::max(1.0, std::abs(r))) || std::abs(r) > limit)
      whole = false;
  }
  for (int a = 0; a < 3; ++a) {
    h.n[a] = h.m[a] = std::int32_t(g.dims[a]);
    h.cella[a] = float(double(g.dims[a]) * g.spacing[a]);
    if (whole)
      h.start[a] = std::int32_t(std::round(g.origin[a] / g.spacing[a]));
    else
      h.origin[a] = float(g.origin[a]);
  }
  h.nsymbt = nsymbt;
  if (nsymbt > 0) h.exttyp = std::string(kExtType);
  h.labels = {labelOf(dtype),
              "volsample: dtype, exact grid and metadata as JSON in the extended header"};
  return h;
}

// The extended header: one JSON object, padded with spaces to 4 bytes.
std::string extendedHeader(const Grid& g, DType dtype,
                           const std::map<std::string, std::string>& metadata) {
  nlohmann::json j;
  j["volsample"] = 1;
  j["dtype"] = std::string(dtypeName(dtype));
  j["dims"] = {g.dims[0], g.dims[1], g.dims[2]};
  j["origin"] = {g.origin.x, g.origin.y, g.origin.z};
  j["spacing"] = {g.spacing.x, g.spacing.y, g.spacing.z};
  j["metadata"] = nlohmann::json::object();
  for (const auto& [key, value] : metadata) j["metadata"][key] = value;
  std::string text = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  text.resize((text.size() + 3) / 4 * 4, ' ');
  return text;
}

// One MRC file being written: the headers first, the samples in order, the
// header again with the statistics at the end, then the rename.
class MrcWriter {
 public:
  MrcWriter(std::string path, const Grid& grid, DType dtype,
            const std::map<std::string, std::string>& metadata)
      : path_(std::move(path)), dtype_(dtype) {
    const std::string ext = extendedHeader(grid, dtype, metadata);
    if (ext.size() > std::size_t(std::numeric_limits<std::int32_t>::max()))
      throw Error(fmt::format("{}: metadata too large for an MRC extended header", path_));
    header_ = headerFor(grid, dtype, std::int32_t(ext.size()), path_);
    expected_ = std::uint64_t(grid.voxelCount());
    file_ = std::make_unique<AtomicFile>(path_);
    const auto bytes = encodeHeader(header_);
    file_->write(bytes.data(), bytes.size());
    file_->write(ext.data(), ext.size());
  }

  /// `count` samples of the dtype, x fastest, continuing the last call.
  void append(const std::uint8_t* samples, std::size_t count) {
    for (std::size_t done = 0; done < count; done += kChunkSamples) {
      const std::size_t n = std::min(kChunkSamples, count - done);
      withSampleType(dtype_, [&](auto t) {
        using T = decltype(t);
        const T* p = reinterpret_cast<const T*>(samples) + done;
        stats_.add(p, n);
        if constexpr (std::is_same_v<T, std::uint8_t>) {
          // Mode 6 holding the same integers (mrc.h).
          wide_.assign(p, p + n);
          writeSamples(reinterpret_cast<const std::uint8_t*>(wide_.data()), n, 2);
        } else {
          writeSamples(reinterpret_cast<const std::uint8_t*>(p), n, sizeof(T));
        }
      });
    }
    written_ += count;
  }

  void finish() {
    if (written_ != expected_)
      throw Error(fmt::format("{}: {} of {} samples written", path_, written_, expected_));
    if (stats_.count > 0) {
      header_.dmin = float(stats_.min);
      header_.dmax = float(stats_.max);
      header_.dmean = float(stats_.mean);
      header_.rms = float(std::sqrt(stats_.m2 / double(stats_.count)));
    }
    const auto bytes = encodeHeader(header_);
    std::FILE* f = file_->file();
    if (std::fflush(f) != 0 || std::fseek(f, 0, SEEK_SET) != 0)
      throw Error(fmt::format("{}: cannot rewrite the header: {}", path_, std::strerror(errno)));
    file_->write(bytes.data(), bytes.size());
    file_->commit();
  }

 private:
  void writeSamples(const std::uint8_t* p, std::size_t n, std::size_t size) {
    if constexpr (std::endian::native == std::endian::big) {
      if (size > 1) {
        swapped_.assign(p, p + n * size);
        swapSampleBytes(swapped_.data(), n, size);
        p = swapped_.data();
      }
    }
    file_->write(p, n * size);
  }

  std::string path_;
  DType dtype_;
  MrcHeader header_;
  std::unique_ptr<AtomicFile> file_;
  Statistics stats_;
  std::uint64_t expected_ = 0, written_ = 0;
  std::vector<std::uint16_t> wide_;
  std::vector<std::uint8_t> swapped_;
};

// The streaming sink: slabs through one reused buffer into an MrcWriter.
class MrcStreamSink final : public VoxelSink {
 public:
  explicit MrcStreamSink(std::string path) : path_(std::move(path)) {}

  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override {
    const Grid sub = grid.subGrid(region);
    dtype_ = dtype;
    const double plane = double(sub.dims[0]) * double(sub.dims[1]) * double(dtypeSize(dtype));
    depth_ = std::clamp<std::int64_t>(std::int64_t(16.0 * (1 << 20) / plane), 1, 64);
    writer_ = std::make_unique<MrcWriter>(path_, sub, dtype, metadata);
  }
  std::int64_t slabDepth() const override { return depth_; }
  SlabView acquire(const IndexBox& box) override {
    slab_.assign(std::size_t(box.voxelCount()) * dtypeSize(dtype_), 0);
    return {box, dtype_, slab_.data()};
  }
  void commit(const SlabView& slab) override {
    writer_->append(slab.data, std::size_t(slab.box.voxelCount()));
  }
  void finish() override {
    writer_->finish();
    slab_ = {};
  }

 private:
  std::string path_;
  DType dtype_ = DType::UInt8;
  std::int64_t depth_ = 1;
  std::unique_ptr<MrcWriter> writer_;
  std::vector<std::uint8_t> slab_;
};

}  // namespace

void writeMrc(const Volume& volume, const std::string& path) {
  if (volume.byteSize() != std::size_t(volume.grid().voxelCount()) * dtypeSize(volume.dtype()))
    throw Error(fmt::format("{}: volume data size does not match its grid", path));
  MrcWriter writer(path, volume.grid(), volume.dtype(), volume.metadata());
  writer.append(volume.data(), std::size_t(volume.grid().voxelCount()));
  writer.finish();
}

std::unique_ptr<VoxelSink> mrcSink(const std::string& path) {
  return std::make_unique<MrcStreamSink>(path);
}

// ===================================================================== read

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

[[noreturn]] void fail(const std::string& path, std::string_view message) {
  throw Error(fmt::format("{}: {}", path, message));
}

// What the header says, checked against the file.
struct MrcLayout {
  MrcHeader h;
  bool big = false;
  SampleType type{SampleKind::Float, 4};
  std::array<int, 3> axisOf{0, 1, 2};  // world axis of the file's column, row, section axes
  std::uint64_t dataOffset = 0;
  Grid grid;
  DType dtype = DType::Float32;  // in memory
  bool ours = false;             // volsample wrote it (its extended header)
  bool narrow = false;           // its uint8 volume as mode 6: read back as uint8
  std::map<std::string, std::string> metadata;
};

bool plausible(const std::uint8_t* b, bool big) {
  const HeaderReader r{b, big};
  const std::int32_t nx = r.i32(at::n), mode = r.i32(at::mode);
  return nx > 0 && nx < (1 << 24) && mode >= 0 && mode < 256;
}

SampleType sampleTypeOf(const MrcHeader& h, const std::string& path) {
  switch (h.mode) {
    case Int8:
      // MRC2014: signed. IMOD marks its unsigned bytes with flag bit 0 clear.
      if (h.imodStamp == kImodStamp && (h.imodFlags & 1) == 0) return {SampleKind::Unsigned, 1};
      return {SampleKind::Signed, 1};
    case Int16:
      return {SampleKind::Signed, 2};
    case Float32:
      return {SampleKind::Float, 4};
    case UInt16:
      return {SampleKind::Unsigned, 2};
    case Float16:
      return {SampleKind::Float, 2};
    case 3:
    case 4:
      fail(path, fmt::format("mode {} (a complex Fourier transform) is not supported: volsample "
                             "reads real maps (modes 0, 1, 2, 6 and 12)",
                             h.mode));
    default:
      fail(path, fmt::format("unknown or unsupported mode {} (expected 0, 1, 2, 6 or 12)", h.mode));
  }
}

// ChimeraX's test: angles outside these bounds are unset, not a skewed cell.
bool validCellAngles(const std::array<float, 3>& c) {
  for (float a : c)
    if (!(a > 0 && a < 180)) return false;
  const double sum = double(c[0]) + c[1] + c[2];
  return sum < 360 && std::max({c[0], c[1], c[2]}) < 0.5 * sum;
}

// volsample's extended header, when it is one (else nothing is taken from it).
void readOurExtension(std::FILE* f, MrcLayout& L) {
  if (L.h.nsymbt <= 0 || L.h.nsymbt > kMaxExtendedHeader || L.h.exttyp != kExtType) return;
  std::string text(std::size_t(L.h.nsymbt), '\0');
  if (std::fseek(f, long(kHeaderBytes), SEEK_SET) != 0 ||
      std::fread(text.data(), 1, text.size(), f) != text.size())
    return;
  while (!text.empty() && (text.back() == ' ' || text.back() == '\0')) text.pop_back();
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  // (Every access checks the type first: json::value() throws on a wrong one.)
  if (!j.is_object()) return;
  const auto marker = j.find("volsample");
  if (marker == j.end() || !marker->is_number_integer() || marker->get<std::int64_t>() != 1) return;
  L.ours = true;
  if (const auto md = j.find("metadata"); md != j.end() && md->is_object())
    for (const auto& [key, value] : md->items())
      if (value.is_string()) L.metadata[key] = value.get<std::string>();
  const auto dtype = j.find("dtype");
  L.narrow = dtype != j.end() && dtype->is_string() && dtype->get<std::string>() == "uint8" &&
             L.h.mode == UInt16;  // narrowed after reading
  // The exact grid, while it agrees with the header's float32 fields
  // (another tool may have moved the map).
  auto triple = [&](const char* key) -> std::optional<Vec3> {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_array() || it->size() != 3) return std::nullopt;
    Vec3 v;
    for (int a = 0; a < 3; ++a) {
      if (!(*it)[std::size_t(a)].is_number()) return std::nullopt;
      v[a] = (*it)[std::size_t(a)].get<double>();
    }
    return allFinite(v) ? std::optional<Vec3>(v) : std::nullopt;
  };
  const std::optional<Vec3> dims = triple("dims"), origin = triple("origin"),
                            spacing = triple("spacing");
  if (!dims || !origin || !spacing) return;
  for (int a = 0; a < 3; ++a) {
    const double h = L.grid.spacing[a];
    if ((*dims)[a] != double(L.grid.dims[a]) || !((*spacing)[a] > 0) ||
        std::abs((*spacing)[a] - h) > 1e-6 * (*spacing)[a] ||
        std::abs((*origin)[a] - L.grid.origin[a]) >
            1e-6 * (std::abs((*origin)[a]) + std::abs(L.grid.origin[a]) + h))
      return;
  }
  L.grid.origin = *origin;
  L.grid.spacing = *spacing;
}

MrcLayout readLayout(std::FILE* f, const std::string& path) {
  std::array<std::uint8_t, kHeaderBytes> b{};
  std::fseek(f, 0, SEEK_END);
  const long fileSize = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  const std::size_t got = std::fread(b.data(), 1, b.size(), f);
  if (got < kHeaderBytes)
    fail(path, fmt::format("truncated header: {} bytes, an MRC header has {}", got, kHeaderBytes));

  MrcLayout L;
  // The machine stamp says the byte order; without one, the order in which
  // nx and the mode make sense (as ChimeraX infers it).
  if (b[at::machst] == 0x44)
    L.big = false;
  else if (b[at::machst] == 0x11)
    L.big = true;
  else
    L.big = !plausible(b.data(), false) && plausible(b.data(), true);
  L.h = decodeHeader(b.data(), L.big);
  const MrcHeader& h = L.h;
  if (h.mapId != "MAP " && h.mapId != std::string("MAP\0", 4)) {
    std::string shown;
    for (char c : h.mapId) shown += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
    fail(path, fmt::format("not an MRC2014 map: the map field (bytes 209-212) is '{}', not 'MAP '",
                           shown));
  }
  L.type = sampleTypeOf(h, path);
  if (h.n[0] < 1 || h.n[1] < 1 || h.n[2] < 1)
    fail(path, fmt::format("invalid dimensions {} x {} x {} (each must be at least 1)", h.n[0],
                           h.n[1], h.n[2]));

  // mapc, mapr, maps: the world axis (1, 2, 3 = x, y, z) of the file's
  // columns, rows and sections; all zero (unset) is the standard order.
  if (h.map != std::array<std::int32_t, 3>{0, 0, 0}) {
    std::array<std::int32_t, 3> sorted = h.map;
    std::sort(sorted.begin(), sorted.end());
    if (sorted != std::array<std::int32_t, 3>{1, 2, 3})
      fail(path, fmt::format("invalid axis mapping mapc, mapr, maps = {}, {}, {} (expected a "
                             "permutation of 1, 2, 3)",
                             h.map[0], h.map[1], h.map[2]));
    for (int c = 0; c < 3; ++c) L.axisOf[c] = h.map[c] - 1;
  }

  const double count = double(h.n[0]) * double(h.n[1]) * double(h.n[2]);
  const double dataBytes = count * double(L.type.size);
  if (h.nsymbt < 0 || double(kHeaderBytes) + double(h.nsymbt) > double(fileSize))
    fail(path, fmt::format("extended header size nsymbt = {} goes past the end of the file ({} "
                           "bytes)",
                           h.nsymbt, fileSize));
  L.dataOffset = kHeaderBytes + std::uint64_t(h.nsymbt);
  const double have = double(fileSize) - double(L.dataOffset);
  if (dataBytes > have)
    fail(path, fmt::format("truncated data: {} x {} x {} samples of mode {} need {:.0f} bytes, the "
                           "file has {:.0f} after its headers",
                           h.n[0], h.n[1], h.n[2], h.mode, dataBytes, have));

  // Orthogonal cells only; unset angles (0, or not a cell) count as 90.
  if (validCellAngles(h.cellb))
    for (float angle : h.cellb)
      if (std::abs(double(angle) - 90.0) > 1e-3)
        fail(path, fmt::format("skewed unit cell (angles {}, {}, {}): volsample reads orthogonal "
                               "maps only",
                               h.cellb[0], h.cellb[1], h.cellb[2]));

  Grid& g = L.grid;
  std::array<double, 3> start{};
  for (int c = 0; c < 3; ++c) {
    g.dims[L.axisOf[c]] = h.n[c];
    start[L.axisOf[c]] = double(h.start[c]);
  }
  for (int a = 0; a < 3; ++a) {
    const double step = double(h.cella[a]) / double(h.m[a]);
    g.spacing[a] = h.m[a] > 0 && h.cella[a] > 0 && std::isfinite(step) && step > 0 ? step : 1.0;
  }
  // The origin as ChimeraX reads it: the origin field when it is set (and
  // distinguishes grid points), else nstart voxels.
  bool useOrigin = false;
  for (int a = 0; a < 3; ++a) useOrigin = useOrigin || h.origin[a] != 0;
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(h.origin[a]) || double(h.origin[a]) + g.spacing[a] == double(h.origin[a]))
      useOrigin = false;
  const double limit =
      kStartLimit * std::max({double(h.m[0]), double(h.m[1]), double(h.m[2]), double(g.dims[0]),
                              double(g.dims[1]), double(g.dims[2])});
  const bool startSet =
      std::abs(start[0]) <= limit && std::abs(start[1]) <= limit && std::abs(start[2]) <= limit;
  for (int a = 0; a < 3; ++a)
    g.origin[a] = useOrigin ? double(h.origin[a]) : startSet ? start[a] * g.spacing[a] : 0.0;

  // uint8 and uint16 keep their type (as NRRD's reader does), the rest is float32.
  if (L.type.kind == SampleKind::Unsigned)
    L.dtype = L.type.size == 1 ? DType::UInt8 : DType::UInt16;
  readOurExtension(f, L);
  if (!L.ours)
    for (std::size_t l = 0; l < h.labels.size(); ++l)
      if (!h.labels[l].empty()) L.metadata[fmt::format("mrc_label{}", l)] = h.labels[l];
  return L;
}

float halfToFloat(std::uint16_t h) {
  const std::uint32_t sign = std::uint32_t(h & 0x8000u) << 16;
  const std::uint32_t exponent = (h >> 10) & 0x1fu;
  std::uint32_t mantissa = h & 0x3ffu;
  if (exponent == 0x1f) return std::bit_cast<float>(sign | 0x7f800000u | (mantissa << 13));
  if (exponent == 0) {
    // Zero or subnormal: mantissa * 2^-24.
    const float v = float(mantissa) * 0x1p-24f;
    return sign ? -v : v;
  }
  return std::bit_cast<float>(sign | ((exponent + 112) << 23) | (mantissa << 13));
}

// The samples in file order into `dst` (the memory dtype), byte order fixed.
void readSamples(std::FILE* f, const MrcLayout& L, DType dtype, std::uint8_t* dst,
                 std::size_t count, const std::string& path) {
  if (std::fseek(f, long(L.dataOffset), SEEK_SET) != 0)
    fail(path, fmt::format("cannot seek to the data: {}", std::strerror(errno)));
  const std::size_t es = std::size_t(L.type.size);
  const bool swap = es > 1 && L.big != (std::endian::native == std::endian::big);
  const bool same = dtypeSize(dtype) == es;  // float32 as float32, uint16 as uint16
  std::vector<std::uint8_t> chunk(same ? 0 : kChunkSamples * es);
  for (std::size_t done = 0; done < count;) {
    const std::size_t n = std::min(kChunkSamples, count - done);
    std::uint8_t* into = same ? dst + done * es : chunk.data();
    if (std::fread(into, es, n, f) != n)
      fail(path, fmt::format("truncated data: the file ends within sample {} of {}", done, count));
    if (swap) swapSampleBytes(into, n, es);
    float* out = reinterpret_cast<float*>(dst) + done;
    if (same) {
    } else if (L.type.kind == SampleKind::Float && es == 2) {
      for (std::size_t i = 0; i < n; ++i) {
        std::uint16_t v;
        std::memcpy(&v, into + 2 * i, 2);
        out[i] = halfToFloat(v);
      }
    } else {
      samplesToFloat(into, n, L.type, out);
    }
    done += n;
  }
}

}  // namespace

Volume readMrc(const std::string& path) {
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) fail(path, fmt::format("cannot open: {}", std::strerror(errno)));
  const MrcLayout L = readLayout(file.get(), path);
  const Grid& g = L.grid;
  const std::size_t count = std::size_t(g.voxelCount());
  const DType fileDType = L.dtype;
  checkAllocation(std::uint64_t(count) * dtypeSize(fileDType),
                  fmt::format("{}: a {}x{}x{} {} volume", path, g.dims[0], g.dims[1], g.dims[2],
                              dtypeName(fileDType)));
  const bool permuted = L.axisOf != std::array<int, 3>{0, 1, 2};
  Grid fileGrid = g;
  for (int c = 0; c < 3; ++c) fileGrid.dims[c] = L.h.n[c];
  Volume volume(fileGrid, fileDType);
  readSamples(file.get(), L, fileDType, volume.data(), count, path);
  if (permuted) {
    // Columns, rows, sections to x fastest.
    Volume xyz(g, fileDType);
    const std::size_t es = dtypeSize(fileDType);
    const std::uint8_t* src = volume.data();
    std::array<std::int64_t, 3> ijk{};
    for (std::int64_t s = 0; s < L.h.n[2]; ++s)
      for (std::int64_t r = 0; r < L.h.n[1]; ++r)
        for (std::int64_t c = 0; c < L.h.n[0]; ++c, src += es) {
          ijk[L.axisOf[0]] = c;
          ijk[L.axisOf[1]] = r;
          ijk[L.axisOf[2]] = s;
          std::memcpy(xyz.data() + g.linear(ijk[0], ijk[1], ijk[2]) * es, src, es);
        }
    volume = std::move(xyz);
  }
  if (L.narrow) {
    // volsample's uint8 as mode 6 (mrc.h): narrowed when every value fits.
    const std::uint16_t* p = volume.as<std::uint16_t>();
    if (std::all_of(p, p + count, [](std::uint16_t v) { return v <= 255; })) {
      Volume narrow(g, DType::UInt8);
      std::copy(p, p + count, narrow.data());
      volume = std::move(narrow);
    }
  }
  volume.metadata() = L.metadata;
  volume.setStoredType(sampleTypeName(L.type));  // info reports what the file holds
  return volume;
}

Grid readMrcGrid(const std::string& path) {
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) fail(path, fmt::format("cannot open: {}", std::strerror(errno)));
  return readLayout(file.get(), path).grid;
}

}  // namespace vs
