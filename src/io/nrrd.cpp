#include "volsample/io/nrrd.h"

#include <fmt/format.h>
#include <oneapi/tbb/task_group.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/large_allocator.h"
#include "volsample/core/strings.h"
#include "volsample/io/atomic_file.h"
#include "volsample/io/gzip_writer.h"
#include "volsample/io/sample_type.h"

namespace vs {

namespace {

constexpr std::size_t kChunkBytes = std::size_t(1) << 20;
// zlib counts in 32-bit uInt; feed it at most this much at once.
constexpr std::size_t kMaxZlibSpan = std::size_t(1) << 30;

// ---------------------------------------------------------------- sample types

// The spellings the NRRD format (teem) accepts, plus a few common ones.
std::optional<SampleType> parseSampleType(std::string_view s) {
  using K = SampleKind;
  struct Entry {
    std::string_view name;
    SampleType type;
  };
  static constexpr Entry kTypes[] = {
      {"char", {K::Signed, 1}},
      {"signed char", {K::Signed, 1}},
      {"int8", {K::Signed, 1}},
      {"int8_t", {K::Signed, 1}},
      {"uchar", {K::Unsigned, 1}},
      {"unsigned char", {K::Unsigned, 1}},
      {"uint8", {K::Unsigned, 1}},
      {"uint8_t", {K::Unsigned, 1}},
      {"short", {K::Signed, 2}},
      {"short int", {K::Signed, 2}},
      {"signed short", {K::Signed, 2}},
      {"signed short int", {K::Signed, 2}},
      {"int16", {K::Signed, 2}},
      {"int16_t", {K::Signed, 2}},
      {"ushort", {K::Unsigned, 2}},
      {"unsigned short", {K::Unsigned, 2}},
      {"unsigned short int", {K::Unsigned, 2}},
      {"uint16", {K::Unsigned, 2}},
      {"uint16_t", {K::Unsigned, 2}},
      {"int", {K::Signed, 4}},
      {"signed int", {K::Signed, 4}},
      {"int32", {K::Signed, 4}},
      {"int32_t", {K::Signed, 4}},
      {"uint", {K::Unsigned, 4}},
      {"unsigned int", {K::Unsigned, 4}},
      {"uint32", {K::Unsigned, 4}},
      {"uint32_t", {K::Unsigned, 4}},
      {"longlong", {K::Signed, 8}},
      {"long long", {K::Signed, 8}},
      {"long long int", {K::Signed, 8}},
      {"signed long long", {K::Signed, 8}},
      {"signed long long int", {K::Signed, 8}},
      {"int64", {K::Signed, 8}},
      {"int64_t", {K::Signed, 8}},
      {"ulonglong", {K::Unsigned, 8}},
      {"unsigned long long", {K::Unsigned, 8}},
      {"unsigned long long int", {K::Unsigned, 8}},
      {"uint64", {K::Unsigned, 8}},
      {"uint64_t", {K::Unsigned, 8}},
      {"float", {K::Float, 4}},
      {"double", {K::Float, 8}},
  };
  for (const Entry& e : kTypes)
    if (e.name == s) return e.type;
  return std::nullopt;
}

std::string_view nrrdTypeName(DType t) {
  switch (t) {
    case DType::UInt8:
      return "uint8";
    case DType::UInt16:
      return "uint16";
    case DType::Float32:
      return "float";
  }
  return "?";
}

// The dtype a file's samples are stored as in memory (spec: other types
// become float32 holding the raw values).
DType memoryDType(const SampleType& t) {
  if (t.kind == SampleKind::Unsigned && t.size == 1) return DType::UInt8;
  if (t.kind == SampleKind::Unsigned && t.size == 2) return DType::UInt16;
  return DType::Float32;
}

// ---------------------------------------------------------------- writing

// ---------------------------------------------------------------- reading

std::vector<std::string_view> splitWords(std::string_view s) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const std::size_t start = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > start) words.push_back(s.substr(start, i - start));
  }
  return words;
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// All header problems go through here so they name the file.
struct Context {
  const std::string& path;

  [[noreturn]] void fail(std::string_view message) const {
    throw Error(fmt::format("{}: {}", path, message));
  }

  double number(std::string_view text, std::string_view field) const {
    text = trim(text);
    double v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || end != text.data() + text.size() || text.empty())
      fail(fmt::format("'{}': invalid number '{}'", field, text));
    if (std::isnan(v)) fail(fmt::format("'{}': NaN is not allowed", field));
    if (!std::isfinite(v)) fail(fmt::format("'{}': infinite value '{}'", field, text));
    return v;
  }

  long long integer(std::string_view text, std::string_view field) const {
    text = trim(text);
    long long v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || end != text.data() + text.size() || text.empty())
      fail(fmt::format("'{}': invalid integer '{}'", field, text));
    return v;
  }

  // "(a,b,c)" with optional spaces.
  Vec3 vector(std::string_view text, std::string_view field) const {
    text = trim(text);
    if (text.size() < 2 || text.front() != '(' || text.back() != ')')
      fail(fmt::format("'{}': expected a vector like (1,0,0), got '{}'", field, text));
    text = text.substr(1, text.size() - 2);
    Vec3 v(0.0);
    int n = 0;
    while (true) {
      const std::size_t comma = text.find(',');
      if (n == 3) fail(fmt::format("'{}': vector has more than 3 components", field));
      v[n++] = number(text.substr(0, comma), field);
      if (comma == std::string_view::npos) break;
      text.remove_prefix(comma + 1);
    }
    if (n != 3)
      fail(fmt::format("'{}': vector has {} components, expected 3 (space dimension 3)", field, n));
    return v;
  }
};

struct NrrdHeader {
  std::optional<SampleType> type;
  std::string typeName;
  std::optional<long long> dimension;
  std::vector<long long> sizes;
  std::optional<std::vector<Vec3>> directions;
  std::optional<std::vector<double>> spacings;
  std::optional<std::vector<double>> axisMins;
  std::vector<std::string> centers;
  std::optional<Vec3> origin;
  std::optional<int> spaceDimension;
  std::optional<std::string> endian;
  std::optional<std::string> encoding;
  long long lineSkip = 0;
  long long byteSkip = 0;
  std::map<std::string, std::string> keyValues;
};

// Reads one line (without the line break); false at end of file.
bool readLine(std::FILE* f, std::string& line, const Context& ctx) {
  line.clear();
  int c;
  while ((c = std::fgetc(f)) != EOF && c != '\n') {
    line += static_cast<char>(c);
    if (line.size() > (std::size_t(1) << 20)) ctx.fail("header line longer than 1 MiB");
  }
  if (c == EOF && line.empty()) return false;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

int spaceDimensionOf(const std::string& space, const Context& ctx) {
  static const char* k3[] = {"right-anterior-superior",
                             "ras",
                             "left-anterior-superior",
                             "las",
                             "left-posterior-superior",
                             "lps",
                             "scanner-xyz",
                             "3d-right-handed",
                             "3d-left-handed"};
  static const char* k4[] = {"right-anterior-superior-time",
                             "rast",
                             "left-anterior-superior-time",
                             "last",
                             "left-posterior-superior-time",
                             "lpst",
                             "scanner-xyz-time",
                             "3d-right-handed-time",
                             "3d-left-handed-time"};
  for (const char* s : k3)
    if (space == s) return 3;
  for (const char* s : k4)
    if (space == s) return 4;
  ctx.fail(fmt::format("unknown space '{}'", space));
}

void parseField(NrrdHeader& h, const std::string& field, std::string_view value,
                const Context& ctx) {
  if (field == "type") {
    h.typeName = lower(value);
    h.type = parseSampleType(h.typeName);
    if (!h.type) ctx.fail(fmt::format("unknown type '{}'", value));
  } else if (field == "dimension") {
    h.dimension = ctx.integer(value, field);
  } else if (field == "sizes") {
    h.sizes.clear();
    for (std::string_view w : splitWords(value)) h.sizes.push_back(ctx.integer(w, field));
  } else if (field == "space directions") {
    // Groups "(a,b,c)" separated by spaces; "none" marks a non-spatial axis.
    std::vector<Vec3> dirs;
    std::size_t i = 0;
    while (i < value.size()) {
      if (std::isspace(static_cast<unsigned char>(value[i]))) {
        ++i;
      } else if (value[i] == '(') {
        const std::size_t close = value.find(')', i);
        if (close == std::string_view::npos)
          ctx.fail(fmt::format("'space directions': missing ')' in '{}'", value));
        dirs.push_back(ctx.vector(value.substr(i, close - i + 1), field));
        i = close + 1;
      } else if (value.substr(i, 4) == "none") {
        ctx.fail("'space directions': 'none' (non-spatial axis) is not supported");
      } else {
        ctx.fail(fmt::format("'space directions': unexpected text '{}'", value.substr(i)));
      }
    }
    h.directions = std::move(dirs);
  } else if (field == "spacings") {
    std::vector<double> sp;
    for (std::string_view w : splitWords(value)) sp.push_back(ctx.number(w, field));
    h.spacings = std::move(sp);
  } else if (field == "axis mins" || field == "axismins") {
    std::vector<double> mins;
    for (std::string_view w : splitWords(value)) mins.push_back(ctx.number(w, field));
    h.axisMins = std::move(mins);
  } else if (field == "centers" || field == "centerings") {
    h.centers.clear();
    for (std::string_view w : splitWords(value)) h.centers.push_back(lower(w));
  } else if (field == "space origin") {
    h.origin = ctx.vector(value, field);
  } else if (field == "space") {
    h.spaceDimension = spaceDimensionOf(lower(value), ctx);
  } else if (field == "space dimension") {
    h.spaceDimension = static_cast<int>(ctx.integer(value, field));
  } else if (field == "endian") {
    h.endian = lower(value);
    if (*h.endian != "little" && *h.endian != "big")
      ctx.fail(fmt::format("invalid endian '{}' (expected little or big)", value));
  } else if (field == "encoding") {
    std::string e = lower(value);
    if (e == "gz") e = "gzip";
    if (e == "txt" || e == "text") e = "ascii";
    if (e != "raw" && e != "gzip" && e != "ascii")
      ctx.fail(fmt::format("unsupported encoding '{}' (supported: raw, gzip, ascii)", value));
    h.encoding = e;
  } else if (field == "line skip" || field == "lineskip") {
    h.lineSkip = ctx.integer(value, field);
    if (h.lineSkip < 0) ctx.fail("'line skip' must be >= 0");
  } else if (field == "byte skip" || field == "byteskip") {
    h.byteSkip = ctx.integer(value, field);
    if (h.byteSkip < -1) ctx.fail("'byte skip' must be >= -1");
  } else if (field == "data file" || field == "datafile") {
    ctx.fail("detached data ('data file') is not supported; use an attached header");
  }
  // Everything else (kinds, content, units, labels, thicknesses, measurement
  // frame, min/max, ...) does not affect the samples or their placement.
}

// Sequential reader of the sample bytes after the header.
class Source {
 public:
  virtual ~Source() = default;
  /// Fills up to n bytes; fewer only at the end of the data.
  virtual std::size_t read(std::uint8_t* dst, std::size_t n) = 0;
  /// Called after all expected bytes were read (verifies what follows).
  virtual void finish() {}
};

class RawSource final : public Source {
 public:
  RawSource(std::FILE* f, const Context& ctx) : f_(f), ctx_(ctx) {}
  std::size_t read(std::uint8_t* dst, std::size_t n) override {
    const std::size_t got = std::fread(dst, 1, n, f_);
    if (got < n && std::ferror(f_)) ctx_.fail(fmt::format("read error: {}", std::strerror(errno)));
    return got;
  }

 private:
  std::FILE* f_;
  const Context& ctx_;
};

class GzipSource final : public Source {
 public:
  GzipSource(std::FILE* f, const Context& ctx) : f_(f), ctx_(ctx), input_(std::size_t(1) << 18) {
    // 15 + 32: accept gzip and zlib wrappers (both appear in the wild).
    if (inflateInit2(&zs_, 15 + 32) != Z_OK) ctx.fail("cannot initialise zlib");
  }
  ~GzipSource() override { inflateEnd(&zs_); }

  std::size_t read(std::uint8_t* dst, std::size_t n) override {
    std::size_t produced = 0;
    while (produced < n && !ended_) {
      const std::size_t want = std::min(n - produced, kMaxZlibSpan);
      zs_.next_out = dst + produced;
      zs_.avail_out = static_cast<uInt>(want);
      step();
      produced += want - zs_.avail_out;
    }
    return produced;
  }

  // Drain to the end of the stream so the CRC and length trailer are checked:
  // a damaged or cut-off trailer is an error even when all samples decoded.
  void finish() override {
    std::uint8_t scratch[4096];
    while (!ended_) {
      zs_.next_out = scratch;
      zs_.avail_out = sizeof scratch;
      step();
    }
    if (truncated_) ctx_.fail("truncated gzip data: the stream ends before its end marker");
  }

  bool truncated() const { return truncated_; }

 private:
  // One inflate call, reading more input first when needed. End of file
  // before the stream's end marker marks the data truncated.
  void step() {
    if (zs_.avail_in == 0 && !refill()) {
      truncated_ = true;
      ended_ = true;
      return;
    }
    const int rc = inflate(&zs_, Z_NO_FLUSH);
    if (rc == Z_STREAM_END) {
      // Concatenated gzip members are one stream (as gunzip treats them).
      if (zs_.avail_in == 0) refill();
      if (zs_.avail_in >= 2 && zs_.next_in[0] == 0x1f && zs_.next_in[1] == 0x8b)
        inflateReset(&zs_);
      else
        ended_ = true;
    } else if (rc == Z_DATA_ERROR || rc == Z_NEED_DICT) {
      ctx_.fail(fmt::format("corrupt gzip data: {}", zs_.msg ? zs_.msg : "invalid stream"));
    } else if (rc == Z_MEM_ERROR) {
      ctx_.fail("out of memory while decompressing");
    } else if (rc != Z_OK && rc != Z_BUF_ERROR) {
      ctx_.fail(fmt::format("zlib error {} while decompressing", rc));
    }
  }

  bool refill() {
    const std::size_t got = std::fread(input_.data(), 1, input_.size(), f_);
    if (got == 0 && std::ferror(f_)) ctx_.fail(fmt::format("read error: {}", std::strerror(errno)));
    zs_.next_in = input_.data();
    zs_.avail_in = static_cast<uInt>(got);
    return got > 0;
  }

  std::FILE* f_;
  const Context& ctx_;
  std::vector<std::uint8_t> input_;
  z_stream zs_{};
  bool ended_ = false;
  bool truncated_ = false;
};

}  // namespace

// ==================================================================== write

namespace {

// The attached header of a volume on grid g, checked first.
std::string nrrdHeader(const Grid& g, DType dtype, const std::map<std::string, std::string>& md,
                       NrrdEncoding encoding, const std::string& path, std::int64_t frames = 1) {
  for (int a = 0; a < 3; ++a)
    if (g.dims[a] <= 0) throw Error(fmt::format("{}: cannot write an empty volume", path));
  if (!allFinite(g.origin) || !allFinite(g.spacing) || g.spacing.x <= 0 || g.spacing.y <= 0 ||
      g.spacing.z <= 0)
    throw Error(fmt::format("{}: grid origin and spacing must be finite, spacing > 0", path));
  std::string header =
      "NRRD0004\n"
      "# Complete NRRD file format specification at:\n"
      "# http://teem.sourceforge.net/nrrd/format.html\n";
  auto out = std::back_inserter(header);
  fmt::format_to(out, "type: {}\n", nrrdTypeName(dtype));
  // A 4th, non-spatial axis holds `frames` volumes (`--fractions`).
  const std::string list = frames > 1 ? " none" : "";
  fmt::format_to(out, "dimension: {}\nspace dimension: 3\n", frames > 1 ? 4 : 3);
  fmt::format_to(out, "sizes: {} {} {}{}\n", g.dims[0], g.dims[1], g.dims[2],
                 frames > 1 ? fmt::format(" {}", frames) : "");
  // Voxel centres at origin + spacing * index: exactly NRRD's cell-independent
  // "space origin" (centre of the first sample) and "space directions".
  if (g.axisAligned()) {
    fmt::format_to(out, "space directions: ({},0,0) (0,{},0) (0,0,{}){}\n", g.spacing.x,
                   g.spacing.y, g.spacing.z, list);
  } else {
    // Each axis' step: its unit direction times its spacing (grid.h).
    const glm::dmat4 m = g.worldFromIndexMatrix();
    fmt::format_to(out, "space directions: ({},{},{}) ({},{},{}) ({},{},{}){}\n", m[0][0], m[0][1],
                   m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2], list);
  }
  fmt::format_to(out, "kinds: domain domain domain{}\n", frames > 1 ? " list" : "");
  fmt::format_to(out, "endian: little\n");
  fmt::format_to(out, "encoding: {}\n", encoding == NrrdEncoding::Gzip ? "gzip" : "raw");
  fmt::format_to(out, "space origin: ({},{},{})\n", g.origin.x, g.origin.y, g.origin.z);
  for (const auto& [key, value] : md) {  // std::map: sorted
    if (key.empty() || key.find(":=") != std::string::npos ||
        key.find_first_of("\r\n") != std::string::npos)
      throw Error(
          fmt::format("{}: invalid metadata key '{}' (must be non-empty, without ':=' or "
                      "line breaks)",
                      path, escapeLineBreaks(key)));
    fmt::format_to(out, "{}:={}\n", escapeLineBreaks(key), escapeLineBreaks(value));
  }
  header += '\n';
  return header;
}

// The streaming NRRD sink: the header first, then each slab as it completes,
// through two reused buffers (no page-in of a dense grid) and the streaming
// parallel gzip writer, whose bytes equal writeGzip's: the file is the one
// writeNrrd writes for the same volume. A slab is compressed and written in
// a background task while the voxelizer fills the other buffer, so the
// deflate's serial parts (its copy, its last block, the file write) overlap
// the next slab's voxels; one task at a time, so the stream's order holds.
class NrrdStreamSink final : public VoxelSink {
 public:
  NrrdStreamSink(std::string path, NrrdEncoding encoding, GzipLevel gzipLevel)
      : path_(std::move(path)), encoding_(encoding), gzipLevel_(gzipLevel) {}
  ~NrrdStreamSink() noexcept override {
    // A voxelizer that failed leaves the last task running: let it end (its
    // error, if any, is of no interest now; the file is never committed).
    try {
      writing_.wait();
    } catch (...) {
    }
  }

  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override {
    const Grid sub = grid.subGrid(region);
    const std::string header = nrrdHeader(sub, dtype, metadata, encoding_, path_);
    dtype_ = dtype;
    // About 8 MiB a slab: big enough for parallel work, small enough to stay
    // in the reused buffers' warm pages and to give the writing task a slab
    // to overlap with the next.
    const double plane = double(sub.dims[0]) * double(sub.dims[1]) * double(dtypeSize(dtype));
    depth_ = std::clamp<std::int64_t>(std::int64_t(8.0 * (1 << 20) / plane), 1, 64);
    file_ = std::make_unique<AtomicFile>(path_);
    file_->write(header.data(), header.size());
    if (encoding_ == NrrdEncoding::Gzip) gzip_ = std::make_unique<GzipWriter>(*file_, gzipLevel_);
  }
  std::int64_t slabDepth() const override { return depth_; }
  SlabView acquire(const IndexBox& box) override {
    // The buffer the task before last wrote from: that task has finished
    // (commit waits for each task before it starts the next).
    Buffer& slab = slabs_[next_];
    slab.assign(std::size_t(box.voxelCount()) * dtypeSize(dtype_), 0);
    return {box, dtype_, slab.data()};
  }
  void commit(const SlabView& slab) override {
    writing_.wait();  // the previous slab's task (rethrows its error)
    std::uint8_t* const data = slab.data;
    const std::size_t n = std::size_t(slab.box.voxelCount()) * dtypeSize(dtype_);
    writing_.run([this, data, n] {
      const std::size_t es = dtypeSize(dtype_);
      if (std::endian::native == std::endian::big && es > 1) swapSampleBytes(data, n / es, es);
      if (gzip_)
        gzip_->append(data, n);
      else
        file_->write(data, n);
    });
    next_ ^= 1;
  }
  void finish() override {
    writing_.wait();
    if (gzip_) gzip_->finish();
    file_->commit();
    slabs_[0] = {};
    slabs_[1] = {};
  }

 private:
  using Buffer = std::vector<std::uint8_t, LargeAllocator<std::uint8_t>>;  // huge pages
  std::string path_;
  NrrdEncoding encoding_;
  GzipLevel gzipLevel_;
  DType dtype_ = DType::UInt8;
  std::int64_t depth_ = 1;
  std::unique_ptr<AtomicFile> file_;
  std::unique_ptr<GzipWriter> gzip_;
  Buffer slabs_[2];
  int next_ = 0;
  tbb::task_group writing_;  // declared last: destroyed (and waited for) first
};

}  // namespace

std::unique_ptr<VoxelSink> nrrdSink(const std::string& path, NrrdEncoding encoding,
                                    GzipLevel gzipLevel) {
  return std::make_unique<NrrdStreamSink>(path, encoding, gzipLevel);
}

void writeNrrd(const Volume& volume, const std::string& path, NrrdEncoding encoding,
               std::int64_t frames, GzipLevel gzipLevel) {
  if (frames < 1 || volume.grid().dims[2] % frames != 0)
    throw Error(fmt::format("{}: {} frames do not divide the volume's {} slices", path, frames,
                            volume.grid().dims[2]));
  Grid g = volume.grid();
  g.dims[2] /= frames;
  const std::string header =
      nrrdHeader(g, volume.dtype(), volume.metadata(), encoding, path, frames);
  if (volume.byteSize() != std::size_t(g.voxelCount() * frames) * dtypeSize(volume.dtype()))
    throw Error(fmt::format("{}: volume data size does not match its grid", path));

  AtomicFile file(path);
  file.write(header.data(), header.size());

  const std::size_t es = dtypeSize(volume.dtype());
  const bool swap = std::endian::native == std::endian::big && es > 1;
  // Stream bytes [pos, pos + n): little-endian samples (pos and n are multiples
  // of the sample size; a big-endian host swaps a copy, never the volume).
  auto bytes = [&](std::size_t pos, std::size_t n, std::vector<std::uint8_t>& scratch) {
    if (!swap) return static_cast<const std::uint8_t*>(volume.data() + pos);
    scratch.assign(volume.data() + pos, volume.data() + pos + n);
    swapSampleBytes(scratch.data(), n / es, es);
    return static_cast<const std::uint8_t*>(scratch.data());
  };
  if (encoding == NrrdEncoding::Gzip) {
    writeGzip(file, volume.byteSize(), bytes, gzipLevel);
  } else if (!swap) {
    file.write(volume.data(), volume.byteSize());
  } else {
    std::vector<std::uint8_t> chunk;
    for (std::size_t pos = 0; pos < volume.byteSize(); pos += kChunkBytes) {
      const std::size_t n = std::min(kChunkBytes, volume.byteSize() - pos);
      file.write(bytes(pos, n, chunk), n);
    }
  }
  file.commit();
}

// ===================================================================== read

namespace {

// readNrrd, or with `headerOnly` just the header's grid (readNrrdGrid).
Volume readNrrdFile(const std::string& path, Grid* headerOnly) {
  const Context ctx{path};
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) ctx.fail(fmt::format("cannot open: {}", std::strerror(errno)));
  std::FILE* f = file.get();

  // --- header
  char magic[8] = {};
  if (std::fread(magic, 1, 8, f) != 8 || std::memcmp(magic, "NRRD000", 7) != 0 || magic[7] < '1' ||
      magic[7] > '5')
    ctx.fail("not a NRRD file (missing NRRD000x magic)");
  std::string line;
  if (!readLine(f, line, ctx) || !trim(line).empty()) ctx.fail("not a NRRD file (bad magic line)");

  NrrdHeader h;
  long long lineNo = 1;
  while (readLine(f, line, ctx)) {
    ++lineNo;
    if (line.empty()) break;  // end of header; the data follows
    if (line[0] == '#') continue;
    const std::size_t kv = line.find(":=");
    const std::size_t colon = line.find(": ");
    if (kv != std::string::npos && (colon == std::string::npos || kv < colon)) {
      h.keyValues[unescapeLineBreaks(line.substr(0, kv))] = unescapeLineBreaks(line.substr(kv + 2));
      continue;
    }
    if (colon == std::string::npos)
      ctx.fail(fmt::format("header line {}: expected 'field: value', got '{}'", lineNo, line));
    parseField(h, lower(trim(std::string_view(line).substr(0, colon))),
               trim(std::string_view(line).substr(colon + 2)), ctx);
  }

  // --- validate
  if (!h.type) ctx.fail("missing field 'type'");
  if (!h.dimension) ctx.fail("missing field 'dimension'");
  if (*h.dimension != 3)
    ctx.fail(
        fmt::format("dimension is {}; only 3-dimensional volumes are supported", *h.dimension));
  if (h.sizes.size() != 3)
    ctx.fail(fmt::format("'sizes' has {} entries, expected 3", h.sizes.size()));
  for (long long s : h.sizes)
    if (s <= 0)
      ctx.fail(fmt::format("invalid sizes '{} {} {}': each must be positive", h.sizes[0],
                           h.sizes[1], h.sizes[2]));
  if (!h.encoding) ctx.fail("missing field 'encoding'");
  const SampleType type = *h.type;
  if (!h.endian && type.size > 1 && *h.encoding != "ascii")
    ctx.fail(fmt::format("missing field 'endian' (required for type '{}')", h.typeName));
  if (h.spaceDimension && *h.spaceDimension != 3)
    ctx.fail(fmt::format("space dimension is {}; only 3 is supported", *h.spaceDimension));

  Grid grid;
  for (int a = 0; a < 3; ++a) grid.dims[a] = h.sizes[a];
  // Axis a's world step: its space direction (any orthogonal set: rotated
  // and flipped axes keep their directions, voxels their file order), else
  // its spacing along world axis a.
  Mat3 axes(1.0);
  if (h.directions) {
    if (h.directions->size() != 3)
      ctx.fail(fmt::format("'space directions' has {} vectors, expected 3", h.directions->size()));
    for (int a = 0; a < 3; ++a) {
      axes[a] = (*h.directions)[a];
      if (glm::length(axes[a]) == 0)
        ctx.fail(fmt::format("'space directions': axis {} has zero length", a));
    }
  } else if (h.spacings) {
    if (h.spacings->size() != 3)
      ctx.fail(fmt::format("'spacings' has {} entries, expected 3", h.spacings->size()));
    for (int a = 0; a < 3; ++a) {
      axes[a][a] = (*h.spacings)[a];
      if (axes[a][a] == 0) ctx.fail("'spacings' must be non-zero");
    }
  }
  Vec3 origin(0.0);
  if (h.origin) {
    origin = *h.origin;
  } else if (h.axisMins) {
    if (h.axisMins->size() != 3)
      ctx.fail(fmt::format("'axis mins' has {} entries, expected 3", h.axisMins->size()));
    for (int a = 0; a < 3; ++a) {
      // A cell-centred axis starts half a sample before its first centre.
      const bool cell = std::size_t(a) < h.centers.size() && h.centers[a] == "cell";
      origin[a] = (*h.axisMins)[a] + (cell ? 0.5 * axes[a][a] : 0.0);
    }
  }
  bool diagonalPositive = true;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (r == c ? !(axes[c][r] > 0) : axes[c][r] != 0) diagonalPositive = false;
  if (diagonalPositive) {
    // The steps themselves (no normalization, so a written grid reads back exactly).
    grid.origin = origin;
    grid.spacing = Vec3(axes[0][0], axes[1][1], axes[2][2]);
  } else {
    glm::dmat4 m(1.0);
    for (int a = 0; a < 3; ++a) m[a] = glm::dvec4(axes[a], 0.0);
    m[3] = glm::dvec4(origin, 1.0);
    if (const std::string why = gridFromMatrix(grid.dims, m, grid); !why.empty())
      ctx.fail(fmt::format("'space directions': {}", why));
  }
  if (headerOnly) {
    *headerOnly = grid;
    return {};
  }

  const double countD = double(grid.dims[0]) * double(grid.dims[1]) * double(grid.dims[2]);
  if (countD * 8 > 9e18)
    ctx.fail(
        fmt::format("sizes {} {} {} are absurdly large", grid.dims[0], grid.dims[1], grid.dims[2]));
  const std::size_t count = std::size_t(grid.voxelCount());
  const std::size_t fileBytes = count * std::size_t(type.size);
  const DType dtype = memoryDType(type);

  // --- position at the data
  for (long long i = 0; i < h.lineSkip; ++i)
    if (!readLine(f, line, ctx)) ctx.fail("'line skip' goes past the end of the file");
  const std::string& encoding = *h.encoding;
  // Compare what the header asks for with what the file holds before
  // allocating: a short file, or a header claiming terabytes, must not cost a
  // huge buffer.
  const long here = std::ftell(f);
  std::fseek(f, 0, SEEK_END);
  const long fileEnd = std::ftell(f);
  std::fseek(f, here, SEEK_SET);
  const std::uint64_t remaining = std::uint64_t(std::max<long>(0, fileEnd - here));
  if (encoding == "raw") {
    std::uint64_t skip = std::uint64_t(std::max<long long>(0, h.byteSkip));
    if (h.byteSkip == -1) skip = remaining >= fileBytes ? remaining - fileBytes : 0;
    if (skip > remaining || remaining - skip < fileBytes)
      ctx.fail(fmt::format("truncated data: expected {} bytes, got {}", fileBytes,
                           skip > remaining ? 0 : remaining - skip));
    std::fseek(f, here + long(skip), SEEK_SET);
  } else if (h.byteSkip == -1) {
    ctx.fail("'byte skip: -1' is only valid with raw encoding");
  } else if (encoding == "gzip") {
    // Deflate expands at most 1032:1 (zlib's technical details), so the file
    // size bounds the data it can hold.
    const double most = 1032.0 * double(remaining) + 1024.0;
    if (double(fileBytes) + double(h.byteSkip) > most)
      ctx.fail(
          fmt::format("the header asks for {:.0f} bytes of data, but {} bytes of gzip data can "
                      "hold at most {:.0f} (deflate expands at most 1032:1)",
                      double(fileBytes) + double(h.byteSkip), remaining, most));
  } else if (encoding == "ascii") {
    // Every value needs a digit and a separator (but the last).
    if (double(count) > 0.5 * (double(remaining) + 1.0))
      ctx.fail(
          fmt::format("truncated data: the header asks for {} values, but {} bytes of ascii "
                      "data hold at most {}",
                      count, remaining, (remaining + 1) / 2));
  }

  checkAllocation(std::uint64_t(count) * dtypeSize(dtype),
                  fmt::format("{}: a {}x{}x{} {} volume", path, grid.dims[0], grid.dims[1],
                              grid.dims[2], dtypeName(dtype)));
  Volume volume(grid, dtype);
  volume.metadata() = std::move(h.keyValues);
  volume.setStoredType(sampleTypeName(type));  // info reports what the file holds

  if (encoding == "ascii") {
    // Text data: whitespace (or comma) separated numbers, small by nature.
    std::string text;
    char buf[65536];
    std::size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, got);
    std::size_t pos = 0, n = 0;
    auto isSep = [](char c) { return std::isspace(static_cast<unsigned char>(c)) || c == ','; };
    while (n < count) {
      while (pos < text.size() && isSep(text[pos])) ++pos;
      if (pos >= text.size()) break;
      std::size_t end = pos;
      while (end < text.size() && !isSep(text[end])) ++end;
      const double v = ctx.number(std::string_view(text).substr(pos, end - pos), "ascii data");
      switch (dtype) {
        case DType::UInt8:
          volume.data()[n] = std::uint8_t(std::clamp(v, 0.0, 255.0));
          break;
        case DType::UInt16:
          volume.as<std::uint16_t>()[n] = std::uint16_t(std::clamp(v, 0.0, 65535.0));
          break;
        case DType::Float32:
          volume.as<float>()[n] = float(v);
          break;
      }
      ++n;
      pos = end;
    }
    if (n < count) ctx.fail(fmt::format("truncated data: expected {} values, got {}", count, n));
  } else {
    std::unique_ptr<Source> src;
    GzipSource* gz = nullptr;
    if (encoding == "gzip") {
      auto g = std::make_unique<GzipSource>(f, ctx);
      gz = g.get();
      src = std::move(g);
      // Byte skip for compressed data counts decompressed bytes.
      std::vector<std::uint8_t> skip(std::size_t(std::min<long long>(h.byteSkip, 1 << 16)));
      for (long long left = h.byteSkip; left > 0;) {
        const std::size_t n = std::size_t(std::min<long long>(left, 1 << 16));
        if (src->read(skip.data(), n) != n) ctx.fail("'byte skip' goes past the end of the data");
        left -= (long long)n;
      }
    } else {
      src = std::make_unique<RawSource>(f, ctx);
    }
    const bool swap =
        type.size > 1 && (*h.endian == "big") != (std::endian::native == std::endian::big);
    auto truncated = [&](std::size_t got) {
      const char* what = !gz               ? "truncated data"
                         : gz->truncated() ? "truncated gzip data"
                                           : "gzip data too short";
      ctx.fail(fmt::format("{}: expected {} bytes, got {}", what, fileBytes, got));
    };
    const bool sameType = int(dtypeSize(dtype)) == type.size &&
                          (type.kind == SampleKind::Float) == (dtype == DType::Float32);
    if (sameType) {
      // Decode straight into the volume: no second copy of the data.
      for (std::size_t pos = 0; pos < fileBytes;) {
        const std::size_t want = std::min(fileBytes - pos, kMaxZlibSpan);
        const std::size_t got = src->read(volume.data() + pos, want);
        pos += got;
        if (got < want) truncated(pos);
      }
      if (swap) swapSampleBytes(volume.data(), count, std::size_t(type.size));
    } else {
      // Convert a chunk at a time into float32.
      const std::size_t perChunk = kChunkBytes / std::size_t(type.size);
      std::vector<std::uint8_t> chunk(perChunk * std::size_t(type.size));
      float* dst = volume.as<float>();
      for (std::size_t done = 0; done < count;) {
        const std::size_t n = std::min(perChunk, count - done);
        const std::size_t want = n * std::size_t(type.size);
        const std::size_t got = src->read(chunk.data(), want);
        if (got < want) truncated(done * std::size_t(type.size) + got);
        if (swap) swapSampleBytes(chunk.data(), n, std::size_t(type.size));
        samplesToFloat(chunk.data(), n, type, dst + done);
        done += n;
      }
    }
    src->finish();
  }

  return volume;
}

}  // namespace

Volume readNrrd(const std::string& path) { return readNrrdFile(path, nullptr); }

Grid readNrrdGrid(const std::string& path) {
  Grid g;
  readNrrdFile(path, &g);
  return g;
}

}  // namespace vs
