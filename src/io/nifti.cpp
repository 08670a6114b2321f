#include "volsample/io/nifti.h"

#include <fmt/format.h>
#include <nifti1_io.h>
#include <nifti2.h>
#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string_view>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/strings.h"
#include "volsample/io/atomic_file.h"
#include "volsample/io/gzip_writer.h"
#include "volsample/io/sample_type.h"

namespace vs {

namespace {

constexpr std::size_t kChunkBytes = std::size_t(1) << 20;

struct GzCloser {
  void operator()(gzFile_s* f) const { gzclose(f); }
};
using GzPtr = std::unique_ptr<gzFile_s, GzCloser>;

struct NiftiImageFree {
  void operator()(nifti_image* p) const { nifti_image_free(p); }
};

[[noreturn]] void fail(const std::string& path, std::string_view message) {
  throw Error(fmt::format("{}: {}", path, message));
}

// niftilib reports problems on stderr; our own checks give the messages.
void quietNiftilib() {
  static std::once_flag once;
  std::call_once(once, [] { nifti_set_debug_level(0); });
}

// zlib's gz* functions read gzip and plain files alike, so .nii and .nii.gz
// share one path; only the error wording differs.
class Input {
 public:
  explicit Input(std::string path) : path_(std::move(path)) {
    struct stat st {};
    if (::stat(path_.c_str(), &st) != 0)
      fail(path_, fmt::format("cannot open: {}", std::strerror(errno)));
    if (!S_ISREG(st.st_mode)) fail(path_, "not a regular file");
    fileSize_ = std::uint64_t(st.st_size);
    file_.reset(gzopen(path_.c_str(), "rb"));
    if (!file_) fail(path_, fmt::format("cannot open: {}", std::strerror(errno)));
    gzbuffer(file_.get(), 1u << 17);
  }

  const std::string& path() const { return path_; }
  std::uint64_t fileSize() const { return fileSize_; }
  /// True for a plain (not gzip-compressed) file; valid after the first read.
  bool plain() { return gzdirect(file_.get()) == 1; }

  /// Reads up to n bytes; fewer only at the end of the file. Corrupt gzip
  /// data throws; a cut-off gzip stream sets truncatedStream().
  std::size_t read(void* dst, std::size_t n) {
    auto* out = static_cast<std::uint8_t*>(dst);
    std::size_t done = 0;
    while (done < n) {
      const unsigned want = unsigned(std::min<std::size_t>(n - done, 1u << 30));
      const int got = gzread(file_.get(), out + done, want);
      if (got < 0) failStream();
      if (got == 0) break;
      done += std::size_t(got);
    }
    if (done < n) {
      int err = Z_OK;
      gzerror(file_.get(), &err);
      if (err == Z_BUF_ERROR)
        truncatedStream_ = true;
      else if (err != Z_OK)
        failStream();
    }
    return done;
  }

  void skip(std::uint64_t n, std::string_view what) {
    std::vector<std::uint8_t> buf(std::size_t(std::min<std::uint64_t>(n, kChunkBytes)));
    while (n > 0) {
      const std::size_t want = std::size_t(std::min<std::uint64_t>(n, buf.size()));
      if (read(buf.data(), want) != want) fail(path_, fmt::format("truncated {}", what));
      n -= want;
    }
  }

  /// Reads on past the samples so zlib checks the gzip trailer (CRC, length).
  void checkTrailer() {
    std::uint8_t scratch[4096];
    while (read(scratch, sizeof scratch) == sizeof scratch) {
    }
    if (truncatedStream_) fail(path_, "truncated gzip data: the stream ends before its end marker");
  }

  bool truncatedStream() const { return truncatedStream_; }

 private:
  [[noreturn]] void failStream() {
    int err = Z_OK;
    const char* msg = gzerror(file_.get(), &err);
    if (err == Z_ERRNO) fail(path_, fmt::format("read error: {}", std::strerror(errno)));
    fail(path_, fmt::format("corrupt gzip data: {}", msg ? msg : "invalid stream"));
  }

  std::string path_;
  std::uint64_t fileSize_ = 0;
  GzPtr file_;
  bool truncatedStream_ = false;
};

// Byte-order-aware access to the raw header: fields are read before niftilib
// sees the header, so bad values get our messages.
class HeaderBytes {
 public:
  HeaderBytes(const std::uint8_t* p, bool swap) : p_(p), swap_(swap) {}
  template <class T>
  T get(std::size_t offset) const {
    T v;
    std::memcpy(&v, p_ + offset, sizeof(T));
    if (swap_ && sizeof(T) > 1) nifti_swap_Nbytes(1, int(sizeof(T)), &v);
    return v;
  }

 private:
  const std::uint8_t* p_;
  bool swap_;
};

std::optional<SampleType> sampleType(int datatype) {
  switch (datatype) {
    case DT_UINT8:
      return SampleType{SampleKind::Unsigned, 1};
    case DT_INT8:
      return SampleType{SampleKind::Signed, 1};
    case DT_UINT16:
      return SampleType{SampleKind::Unsigned, 2};
    case DT_INT16:
      return SampleType{SampleKind::Signed, 2};
    case DT_UINT32:
      return SampleType{SampleKind::Unsigned, 4};
    case DT_INT32:
      return SampleType{SampleKind::Signed, 4};
    case DT_UINT64:
      return SampleType{SampleKind::Unsigned, 8};
    case DT_INT64:
      return SampleType{SampleKind::Signed, 8};
    case DT_FLOAT32:
      return SampleType{SampleKind::Float, 4};
    case DT_FLOAT64:
      return SampleType{SampleKind::Float, 8};
    default:
      return std::nullopt;
  }
}

glm::dmat4 fromMat44(const mat44& m) {
  glm::dmat4 r(1.0);
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) r[col][row] = m.m[row][col];
  return r;
}

// What the rest of the reader needs, in host byte order, from either version.
struct Fields {
  int version = 1;
  bool onefile = true;
  std::int64_t dim[8] = {};
  int datatype = 0;
  double voxOffset = 0;
  double pixdim[8] = {};
  double slope = 0, inter = 0;
  int qformCode = 0, sformCode = 0;
  glm::dmat4 qform{1.0}, sform{1.0};
  std::string descrip;
};

Fields parseNifti1(const std::uint8_t* raw, bool swap, const std::string& path) {
  const HeaderBytes h(raw, swap);
  Fields f;
  f.version = 1;
  const char* magic = reinterpret_cast<const char*>(raw + offsetof(nifti_1_header, magic));
  if (std::memcmp(magic, "n+1\0", 4) == 0)
    f.onefile = true;
  else if (std::memcmp(magic, "ni1\0", 4) == 0)
    f.onefile = false;
  else
    fail(path, "not a NIfTI-1 file (no n+1/ni1 magic; plain ANALYZE 7.5 is not supported)");
  for (int i = 0; i < 8; ++i)
    f.dim[i] = h.get<std::int16_t>(offsetof(nifti_1_header, dim) + 2 * std::size_t(i));
  f.datatype = h.get<std::int16_t>(offsetof(nifti_1_header, datatype));
  f.voxOffset = h.get<float>(offsetof(nifti_1_header, vox_offset));
  for (int i = 0; i < 8; ++i)
    f.pixdim[i] = h.get<float>(offsetof(nifti_1_header, pixdim) + 4 * std::size_t(i));
  if (f.dim[0] < 1 || f.dim[0] > 7)
    fail(path, fmt::format("invalid header: dim[0] = {} (must be 1..7)", f.dim[0]));

  // niftilib turns the header into transforms (quaternion -> matrix, sform
  // rows, scaling); it swaps its own copy when needed.
  nifti_1_header hdr;
  std::memcpy(&hdr, raw, sizeof hdr);
  std::unique_ptr<nifti_image, NiftiImageFree> nim(nifti_convert_nhdr2nim(hdr, nullptr));
  if (!nim) fail(path, "invalid NIfTI-1 header (rejected by niftilib)");
  f.slope = nim->scl_slope;
  f.inter = nim->scl_inter;
  f.qformCode = nim->qform_code;
  f.sformCode = nim->sform_code;
  f.qform = fromMat44(nim->qto_xyz);
  f.sform = fromMat44(nim->sto_xyz);
  f.descrip.assign(nim->descrip, strnlen(nim->descrip, sizeof nim->descrip));
  return f;
}

// NIfTI-2 is not in the niftiio library volsample links (libnifti2 exports the
// same symbol names), so its fields are read here; the quaternion still goes
// through niftilib.
Fields parseNifti2(const std::uint8_t* raw, bool swap, const std::string& path) {
  const HeaderBytes h(raw, swap);
  Fields f;
  f.version = 2;
  const char* magic = reinterpret_cast<const char*>(raw + offsetof(nifti_2_header, magic));
  if (std::memcmp(magic, "n+2\0", 4) == 0)
    f.onefile = true;
  else if (std::memcmp(magic, "ni2\0", 4) == 0)
    f.onefile = false;
  else
    fail(path, "not a NIfTI-2 file (no n+2/ni2 magic)");
  for (int i = 0; i < 8; ++i)
    f.dim[i] = h.get<std::int64_t>(offsetof(nifti_2_header, dim) + 8 * std::size_t(i));
  f.datatype = h.get<std::int16_t>(offsetof(nifti_2_header, datatype));
  f.voxOffset = double(h.get<std::int64_t>(offsetof(nifti_2_header, vox_offset)));
  for (int i = 0; i < 8; ++i)
    f.pixdim[i] = h.get<double>(offsetof(nifti_2_header, pixdim) + 8 * std::size_t(i));
  if (f.dim[0] < 1 || f.dim[0] > 7)
    fail(path, fmt::format("invalid header: dim[0] = {} (must be 1..7)", f.dim[0]));
  f.slope = h.get<double>(offsetof(nifti_2_header, scl_slope));
  f.inter = h.get<double>(offsetof(nifti_2_header, scl_inter));
  f.qformCode = h.get<std::int32_t>(offsetof(nifti_2_header, qform_code));
  f.sformCode = h.get<std::int32_t>(offsetof(nifti_2_header, sform_code));

  const auto d = [&](std::size_t off) { return h.get<double>(off); };
  const double qfac = f.pixdim[0] < 0 ? -1.0 : 1.0;
  f.qform = fromMat44(nifti_quatern_to_mat44(
      float(d(offsetof(nifti_2_header, quatern_b))), float(d(offsetof(nifti_2_header, quatern_c))),
      float(d(offsetof(nifti_2_header, quatern_d))), 0.f, 0.f, 0.f, float(f.pixdim[1]),
      float(f.pixdim[2]), float(f.pixdim[3]), float(qfac)));
  // Offsets in full double precision.
  f.qform[3] =
      glm::dvec4(d(offsetof(nifti_2_header, qoffset_x)), d(offsetof(nifti_2_header, qoffset_y)),
                 d(offsetof(nifti_2_header, qoffset_z)), 1.0);
  const std::size_t rows[3] = {offsetof(nifti_2_header, srow_x), offsetof(nifti_2_header, srow_y),
                               offsetof(nifti_2_header, srow_z)};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) f.sform[c][r] = d(rows[r] + 8 * std::size_t(c));
  const char* descrip = reinterpret_cast<const char*>(raw + offsetof(nifti_2_header, descrip));
  f.descrip.assign(descrip, strnlen(descrip, 80));
  return f;
}

// The image file of a .hdr/.img pair.
std::string imageFileOf(const std::string& path) {
  std::string stem;
  if (endsWith(path, ".hdr.gz"))
    stem = path.substr(0, path.size() - 7);
  else if (endsWith(path, ".hdr"))
    stem = path.substr(0, path.size() - 4);
  else
    fail(path, "header of a .hdr/.img pair (ni1 magic) but the name does not end in .hdr");
  for (const char* ext : {".img", ".img.gz"}) {
    struct stat st {};
    if (::stat((stem + ext).c_str(), &st) == 0) return stem + ext;
  }
  fail(path, fmt::format("image file {}.img not found", stem));
}

// ---------------------------------------------------------------- volsample's extension

// The first line of the NIFTI_ECODE_COMMENT extension volsample writes; the
// affine line follows, then the metadata (nifti.h).
constexpr std::string_view kOurMarker = "# volsample";
constexpr std::string_view kAffineLine = "# world_from_index:";
// Extensions larger than this are skipped unread: ours is a few KiB.
constexpr std::uint64_t kMaxExtensionText = std::uint64_t(1) << 24;

// What volsample's extension holds.
struct OurExtension {
  std::optional<glm::dmat4> worldFromIndex;  // full precision; may be absent
  std::map<std::string, std::string> metadata;
};

std::optional<OurExtension> parseOurExtension(std::string_view text) {
  while (!text.empty() && text.back() == '\0') text.remove_suffix(1);  // padding
  if (text.substr(0, kOurMarker.size()) != kOurMarker) return std::nullopt;
  OurExtension ext;
  while (!text.empty()) {
    const std::size_t eol = text.find('\n');
    const std::string_view line = text.substr(0, eol);
    text.remove_prefix(eol == std::string_view::npos ? text.size() : eol + 1);
    if (line.substr(0, kAffineLine.size()) == kAffineLine) {
      // Twelve numbers, row by row: a bad line only loses the precision.
      std::string_view rest = line.substr(kAffineLine.size());
      glm::dmat4 m(1.0);
      int got = 0;
      for (; got < 12; ++got) {
        while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
        double v = 0;
        const auto [end, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), v);
        if (ec != std::errc() || !std::isfinite(v)) break;
        m[got % 4][got / 4] = v;
        rest.remove_prefix(std::size_t(end - rest.data()));
      }
      if (got == 12) ext.worldFromIndex = m;
    } else if (!line.empty() && line.front() != '#') {
      const std::size_t eq = line.find('=');
      if (eq == std::string_view::npos || eq == 0) continue;  // not ours to judge
      ext.metadata[unescapeLineBreaks(line.substr(0, eq), true)] =
          unescapeLineBreaks(line.substr(eq + 1), true);
    }
  }
  return ext;
}

// Reads the extensions between the header and vox_offset (the 4-byte flag
// first), keeping volsample's own; the rest are skipped. Stops at anything
// malformed, as niftilib does: extensions never make a file unreadable.
std::optional<OurExtension> readExtensions(Input& in, std::uint64_t bytes, bool swap) {
  std::optional<OurExtension> ours;
  std::uint8_t flag[4] = {};
  if (bytes < 4) return ours;
  if (in.read(flag, 4) != 4) fail(in.path(), "truncated header extensions");
  bytes -= 4;
  while (flag[0] != 0 && bytes >= 8) {
    std::int32_t sizeCode[2];
    if (in.read(sizeCode, 8) != 8) fail(in.path(), "truncated header extensions");
    bytes -= 8;
    if (swap) nifti_swap_4bytes(2, sizeCode);
    const std::int64_t esize = sizeCode[0];
    if (esize < 8 || std::uint64_t(esize - 8) > bytes) break;
    const std::uint64_t textBytes = std::uint64_t(esize - 8);
    if (sizeCode[1] == NIFTI_ECODE_COMMENT && textBytes <= kMaxExtensionText && !ours) {
      std::string text(std::size_t(textBytes), '\0');
      if (in.read(text.data(), text.size()) != text.size())
        fail(in.path(), "truncated header extensions");
      ours = parseOurExtension(text);
    } else {
      in.skip(textBytes, "header extensions");
    }
    bytes -= textBytes;
  }
  in.skip(bytes, "header extensions");
  return ours;
}

// Same transform up to the float32 rounding of the header's fields.
bool sameAffine(const glm::dmat4& precise, const glm::dmat4& header) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r)
      if (std::abs(precise[c][r] - header[c][r]) > 1e-5 * (1.0 + std::abs(header[c][r])))
        return false;
  return true;
}

}  // namespace

namespace {

// readNifti, or with `header` only the header's grid (readNiftiGrid).
NiftiVolume readNiftiFile(const std::string& path, const NiftiReadOptions& options,
                          NiftiGrid* header) {
  quietNiftilib();
  Input in(path);

  // --- header: its size says the version and the byte order
  std::uint8_t raw[540] = {};
  if (in.read(raw, 4) < 4) fail(path, "too short to be a NIfTI file");
  std::int32_t hdrSize;
  std::memcpy(&hdrSize, raw, 4);
  bool swap = false;
  std::int32_t swapped = hdrSize;
  nifti_swap_4bytes(1, &swapped);
  if (hdrSize != 348 && hdrSize != 540) {
    if (swapped != 348 && swapped != 540)
      fail(path, fmt::format("not a NIfTI file (header size {}, expected 348 or 540)", hdrSize));
    swap = true;
    hdrSize = swapped;
  }
  const std::size_t headerBytes = std::size_t(hdrSize);
  if (std::size_t got = in.read(raw + 4, headerBytes - 4); got < headerBytes - 4)
    fail(path, fmt::format("truncated header: expected {} bytes, got {}", headerBytes, got + 4));
  const Fields f = hdrSize == 348 ? parseNifti1(raw, swap, path) : parseNifti2(raw, swap, path);

  // --- dimensions and sample type
  std::array<std::int64_t, 3> n{1, 1, 1};
  std::int64_t extra = 1;
  for (int i = 1; i <= f.dim[0]; ++i) {
    if (f.dim[i] < 1) fail(path, fmt::format("invalid header: dim[{}] = {}", i, f.dim[i]));
    // Checked before multiplying: NIfTI-2 dims are 64-bit (fuzzing finding N1).
    if (f.dim[i] > (std::int64_t(1) << 40) || (i > 3 && extra > (std::int64_t(1) << 40) / f.dim[i]))
      fail(path, fmt::format("invalid header: absurd dimensions (dim[{}] = {})", i, f.dim[i]));
    if (i <= 3)
      n[std::size_t(i - 1)] = f.dim[i];
    else
      extra *= f.dim[i];
  }
  if (extra != 1)
    fail(path, fmt::format("{}D image with {} volumes: only 3D images (or 4D with one volume) are "
                           "supported",
                           f.dim[0], extra));
  const auto type = sampleType(f.datatype);
  if (!type)
    fail(path, fmt::format("unsupported datatype {} ({})", f.datatype,
                           nifti_datatype_string(f.datatype)));
  const double countD = double(n[0]) * double(n[1]) * double(n[2]);
  if (countD * 8 > 9e18) fail(path, "invalid header: absurd dimensions");
  const std::size_t count = std::size_t(n[0] * n[1] * n[2]);
  const std::uint64_t dataBytes = std::uint64_t(count) * std::uint64_t(type->size);
  if (!std::isfinite(f.voxOffset) || f.voxOffset < 0 || f.voxOffset > double(std::int64_t(1) << 40))
    fail(path, fmt::format("invalid header: vox_offset = {}", f.voxOffset));

  // --- volsample's extension (metadata, the affine in full precision)
  std::optional<OurExtension> ours;
  std::uint64_t offset = 0;
  if (f.onefile) {
    // The 4-byte extension flag follows the header; data starts after it.
    offset = std::max<std::uint64_t>(std::uint64_t(f.voxOffset), headerBytes + 4);
    ours = readExtensions(in, offset - headerBytes, swap);
  }

  // --- the affine, as the standard ranks them
  NiftiVolume result;
  glm::dmat4 affine(1.0);
  if (f.sformCode > 0) {
    affine = f.sform;
    result.transformSource = "sform";
  } else if (f.qformCode > 0) {
    affine = f.qform;
    result.transformSource = "qform";
  } else {
    for (int a = 0; a < 3; ++a) {
      const double p = std::abs(f.pixdim[a + 1]);
      affine[a][a] = std::isfinite(p) && p > 0 ? p : 1.0;
    }
    result.transformSource = "pixdim";
  }
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r)
      if (!std::isfinite(affine[c][r]))
        fail(path, fmt::format("invalid {}: non-finite entry", result.transformSource));
  // A file volsample wrote carries the exact doubles; used only while they
  // still agree with the header (another tool may have moved the image).
  if (ours && ours->worldFromIndex && result.transformSource != "pixdim" &&
      sameAffine(*ours->worldFromIndex, affine))
    affine = *ours->worldFromIndex;

  // The grid is the affine itself (origin, spacing, directions), flipped and
  // rotated axes included, so voxel (i, j, k) is the file's voxel (i, j, k):
  // a mask made on this grid indexes like the scan. Only a sheared affine has
  // no such grid: then origin 0 and the column lengths as spacing, and only
  // worldFromIndex places the data (a later stage resamples it).
  Grid grid;
  grid.dims = n;
  for (int a = 0; a < 3; ++a)
    if (glm::length(glm::dvec3(affine[a])) == 0)
      fail(path, fmt::format("degenerate {}: axis {} has zero length", result.transformSource, a));
  result.worldFromIndex = affine;
  if (!gridFromMatrix(n, affine, grid).empty()) {
    for (int a = 0; a < 3; ++a) grid.spacing[a] = glm::length(glm::dvec3(affine[a]));
    const glm::dmat4& m = affine;
    result.volume.metadata()["nifti_world_from_index"] =
        fmt::format("{} {} {} {}; {} {} {} {}; {} {} {} {}", m[0][0], m[1][0], m[2][0], m[3][0],
                    m[0][1], m[1][1], m[2][1], m[3][1], m[0][2], m[1][2], m[2][2], m[3][2]);
  } else {
    // Exactly the grid's (orthonormalized) matrix, so every stage agrees.
    result.worldFromIndex = grid.worldFromIndexMatrix();
  }
  result.sformCode = f.sformCode;
  result.qformCode = f.qformCode;
  if (header) {
    if (f.dim[0] < 3 || n[2] == 1)
      fail(path, fmt::format("a {}D image ({}x{}x{}): a grid needs three dimensions", f.dim[0],
                             n[0], n[1], n[2]));
    if (!result.volume.metadata().empty())  // a sheared affine (see above)
      fail(path, fmt::format("sheared {}: its voxels lie on no grid of orthogonal axes",
                             result.transformSource));
    *header = {grid, result.transformSource, f.sformCode, f.qformCode};
    return result;
  }

  // --- where the samples are
  std::optional<Input> imageFile;
  Input* data = &in;
  if (!f.onefile) {
    imageFile.emplace(imageFileOf(path));
    data = &*imageFile;
    offset = std::uint64_t(f.voxOffset);
    data->skip(offset, "image file (shorter than vox_offset)");
  }
  // A plain file's size is known: reject a short one before allocating.
  if (data->plain() && data->fileSize() < offset + dataBytes)
    fail(data->path(), fmt::format("truncated data: expected {} bytes, got {}", dataBytes,
                                   data->fileSize() > offset ? data->fileSize() - offset : 0));
  // Deflate expands at most 1032:1, so a gzip file's size bounds its data too.
  if (const double most = 1032.0 * double(data->fileSize()) + 1024.0;
      !data->plain() && double(offset) + double(dataBytes) > most)
    fail(data->path(), fmt::format("the header asks for {} bytes of data, but {} bytes of gzip "
                                   "data can hold at most {:.0f} (deflate expands at most 1032:1)",
                                   dataBytes, data->fileSize(), most));

  // volsample's own density encoding keeps its dtype (NiftiReadOptions).
  const bool keep = options.keepDensityDType && f.inter == 0 &&
                    ((f.datatype == DT_UINT8 && float(f.slope) == float(1.0 / 255.0)) ||
                     (f.datatype == DT_UINT16 && float(f.slope) == float(1.0 / 65535.0)));
  const DType dtype = !keep                    ? DType::Float32
                      : f.datatype == DT_UINT8 ? DType::UInt8
                                               : DType::UInt16;
  checkAllocation(
      std::uint64_t(count) * dtypeSize(dtype),
      fmt::format("{}: a {}x{}x{} {} volume", path, n[0], n[1], n[2], dtypeName(dtype)));
  std::map<std::string, std::string> metadata = std::move(result.volume.metadata());
  result.volume = Volume(grid, dtype);
  result.volume.metadata() = std::move(metadata);
  result.volume.setStoredType(sampleTypeName(*type));  // info reports what the file holds
  auto truncated = [&](std::uint64_t got) {
    fail(data->path(),
         fmt::format("{}: expected {} bytes, got {}",
                     data->truncatedStream() ? "truncated gzip data" : "truncated data", dataBytes,
                     got));
  };
  const bool needSwap = swap && type->size > 1;
  if (keep) {
    // Stored integers straight into the volume: no conversion, no copy.
    for (std::uint64_t pos = 0; pos < dataBytes;) {
      const std::size_t want = std::size_t(std::min<std::uint64_t>(dataBytes - pos, 1u << 30));
      const std::size_t got = data->read(result.volume.data() + pos, want);
      pos += got;
      if (got < want) truncated(pos);
    }
    if (needSwap) nifti_swap_Nbytes(count, type->size, result.volume.data());
  } else {
    float* dst = result.volume.as<float>();
    const bool scale = f.slope != 0 && std::isfinite(f.slope) && std::isfinite(f.inter);
    const std::size_t perChunk = kChunkBytes / std::size_t(type->size);
    std::vector<std::uint8_t> chunk(perChunk * std::size_t(type->size));
    for (std::size_t done = 0; done < count;) {
      const std::size_t k = std::min(perChunk, count - done);
      const std::size_t want = k * std::size_t(type->size);
      const std::size_t got = data->read(chunk.data(), want);
      if (got < want) truncated(done * std::size_t(type->size) + got);
      if (needSwap) nifti_swap_Nbytes(k, type->size, chunk.data());
      samplesToFloat(chunk.data(), k, *type, dst + done);
      if (scale)
        for (std::size_t i = 0; i < k; ++i)
          dst[done + i] = float(double(dst[done + i]) * f.slope + f.inter);
      done += k;
    }
  }
  if (!data->plain()) data->checkTrailer();

  if (ours) {
    // A file volsample wrote: its metadata, exactly (a rotated affine's note stays).
    for (auto& [key, value] : ours->metadata) result.volume.metadata()[key] = std::move(value);
    return result;
  }
  result.volume.metadata()["nifti_transform"] = result.transformSource;
  if (!f.descrip.empty()) result.volume.metadata()["nifti_descrip"] = f.descrip;
  return result;
}

}  // namespace

NiftiVolume readNifti(const std::string& path, const NiftiReadOptions& options) {
  return readNiftiFile(path, options, nullptr);
}

NiftiGrid readNiftiGrid(const std::string& path) {
  NiftiGrid g;
  readNiftiFile(path, {}, &g);
  return g;
}

// ==================================================================== write

void writeNifti(const Volume& volume, const std::string& path, const NiftiWriteOptions& options) {
  const std::int64_t frames = options.frames;
  if (frames < 1 || volume.grid().dims[2] % frames != 0)
    fail(path, fmt::format("{} frames do not divide the volume's {} slices", frames,
                           volume.grid().dims[2]));
  Grid g = volume.grid();
  g.dims[2] /= frames;
  for (int a = 0; a < 3; ++a)
    if (g.dims[a] <= 0) fail(path, "cannot write an empty volume");
  // NIfTI-1 counts voxels per axis in int16.
  for (int a = 0; a < 3; ++a)
    if (g.dims[a] > 32767)
      fail(path, fmt::format("{} voxels along axis {}: NIfTI-1 allows at most 32767 (use .nrrd or "
                             ".vdb)",
                             g.dims[a], a));
  if (!allFinite(g.origin) || !allFinite(g.spacing) || g.spacing.x <= 0 || g.spacing.y <= 0 ||
      g.spacing.z <= 0)
    fail(path, "grid origin and spacing must be finite, spacing > 0");
  if (volume.byteSize() != std::size_t(g.voxelCount() * frames) * dtypeSize(volume.dtype()))
    fail(path, "volume data size does not match its grid");
  for (int code : {options.sformCode, options.qformCode})
    if (code < NIFTI_XFORM_UNKNOWN || code > NIFTI_XFORM_TEMPLATE_OTHER)
      fail(path, fmt::format("invalid sform/qform code {} (must be 0..5)", code));

  // --- the extension: metadata and the affine in full precision
  const glm::dmat4 affine = g.worldFromIndexMatrix();
  std::string text =
      fmt::format("{} metadata: key=value lines, '\\' and line breaks escaped\n", kOurMarker);
  text += kAffineLine;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) text += fmt::format(" {}", affine[c][r]);  // shortest round trip
  text += '\n';
  for (const auto& [key, value] : volume.metadata()) {
    if (key.empty() || key.front() == '#' || key.find_first_of("=\r\n") != std::string::npos)
      fail(path, fmt::format("invalid metadata key '{}' (must be non-empty, without '=' or line "
                             "breaks, not starting with '#')",
                             escapeLineBreaks(key, true)));
    text += fmt::format("{}={}\n", key, escapeLineBreaks(value, true));
  }
  // esize counts its own 8 bytes and is a multiple of 16; the rest is padding.
  const std::size_t esize = (8 + text.size() + 15) / 16 * 16;
  text.resize(esize - 8, '\0');

  // --- the header
  nifti_1_header h;
  std::memset(&h, 0, sizeof h);
  h.sizeof_hdr = 348;
  h.dim[0] = frames > 1 ? 4 : 3;
  for (int a = 0; a < 3; ++a) h.dim[a + 1] = std::int16_t(g.dims[a]);
  for (int a = 4; a < 8; ++a) h.dim[a] = 1;
  if (frames > 32767) fail(path, fmt::format("{} frames: NIfTI-1 allows at most 32767", frames));
  h.dim[4] = std::int16_t(frames);
  switch (volume.dtype()) {
    case DType::UInt8:
      h.datatype = DT_UINT8;
      h.scl_slope = float(1.0 / 255.0);
      break;
    case DType::UInt16:
      h.datatype = DT_UINT16;
      h.scl_slope = float(1.0 / 65535.0);
      break;
    case DType::Float32:
      h.datatype = DT_FLOAT32;
      h.scl_slope = 1.0f;  // explicit: some readers treat 0 as "unknown"
      break;
  }
  h.bitpix = std::int16_t(8 * dtypeSize(volume.dtype()));
  h.scl_inter = 0.0f;
  h.cal_min = 0.0f;  // the display range of D
  h.cal_max = 1.0f;
  h.vox_offset = float(352 + esize);
  h.xyzt_units = NIFTI_UNITS_UNKNOWN;
  std::snprintf(h.descrip, sizeof h.descrip, "volsample density D in [0, 1]");
  if (options.labels) {
    // The stored integers are the labels: no density scaling.
    if (volume.dtype() == DType::Float32) fail(path, "labels must be uint8 or uint16");
    h.scl_slope = 1.0f;
    h.intent_code = NIFTI_INTENT_LABEL;
    double top = 0;
    const std::size_t n = std::size_t(volume.grid().voxelCount());
    for (std::size_t i = 0; i < n; ++i)
      top = std::max(top, volume.dtype() == DType::UInt8 ? double(volume.as<std::uint8_t>()[i])
                                                         : double(volume.as<std::uint16_t>()[i]));
    h.cal_max = float(top);
    std::snprintf(h.descrip, sizeof h.descrip, "volsample labels: 1 + object index, 0 none");
  }
  if (frames > 1) h.pixdim[4] = 1.0f;  // one step per object along the 4th axis
  std::memcpy(h.magic, "n+1\0", 4);

  // sform: the affine's rows; qform: the same transform as a quaternion,
  // pixdim and an offset (niftilib's decomposition, exact for any rotation).
  h.sform_code = std::int16_t(options.sformCode);
  h.qform_code = std::int16_t(options.qformCode);
  mat44 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.m[r][c] = float(affine[c][r]);
  for (int c = 0; c < 4; ++c) {
    h.srow_x[c] = m.m[0][c];
    h.srow_y[c] = m.m[1][c];
    h.srow_z[c] = m.m[2][c];
  }
  float qfac = 1.0f;
  nifti_mat44_to_quatern(m, &h.quatern_b, &h.quatern_c, &h.quatern_d, &h.qoffset_x, &h.qoffset_y,
                         &h.qoffset_z, &h.pixdim[1], &h.pixdim[2], &h.pixdim[3], &qfac);
  h.pixdim[0] = qfac;

  // --- header, extension flag and extension, then the samples
  std::vector<std::uint8_t> prefix(352 + esize);
  std::memcpy(prefix.data(), &h, sizeof h);
  prefix[348] = 1;  // extension flag: extensions follow
  const std::int32_t sizeCode[2] = {std::int32_t(esize), NIFTI_ECODE_COMMENT};
  std::memcpy(prefix.data() + 352, sizeCode, 8);
  std::memcpy(prefix.data() + 360, text.data(), text.size());

  AtomicFile file(path);
  if (endsWith(lower(path), ".gz")) {
    // One stream: the prefix, then the samples (native byte order, which the
    // header's own byte order announces).
    const std::size_t head = prefix.size(), total = head + volume.byteSize();
    auto bytes = [&](std::size_t pos, std::size_t n, std::vector<std::uint8_t>& scratch) {
      if (pos >= head) return static_cast<const std::uint8_t*>(volume.data() + (pos - head));
      scratch.resize(n);
      const std::size_t fromHead = std::min(n, head - pos);
      std::memcpy(scratch.data(), prefix.data() + pos, fromHead);
      std::memcpy(scratch.data() + fromHead, volume.data(), n - fromHead);
      return static_cast<const std::uint8_t*>(scratch.data());
    };
    writeGzip(file, total, bytes, options.gzipLevel);
  } else {
    file.write(prefix.data(), prefix.size());
    file.write(volume.data(), volume.byteSize());
  }
  file.commit();
}

}  // namespace vs
