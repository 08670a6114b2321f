// File I/O: NRRD, NIfTI, PNG, slices, atomic writes.
#include <gtest/gtest.h>
#include <nifti/nifti1.h>
#include <nifti/nifti2.h>
#include <oneapi/tbb/global_control.h>
#include <sys/resource.h>
#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "nifti_files.h"
#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/core/strings.h"
#include "volsample/core/volume.h"
#include "volsample/io/atomic_file.h"
#include "volsample/io/info.h"
#include "volsample/io/nifti.h"
#include "volsample/io/nrrd.h"
#include "volsample/io/png.h"
#include "volsample/io/slice.h"
#include "volsample/io/volume_formats.h"

namespace fs = std::filesystem;

namespace {

using vs::test::readFile;
using vs::test::TempDir;
using vs::test::writeFile;

void truncateFile(const std::string& path, std::size_t keep) {
  writeFile(path, readFile(path).substr(0, keep));
}

using vs::test::expectError;
using vs::test::gzipBytes;

vs::Grid testGrid() {
  vs::Grid g;
  g.dims = {5, 4, 3};
  g.origin = vs::Vec3(1.5, -2.25, 10.0);
  g.spacing = vs::Vec3(0.5, 0.75, 2.0);
  return g;
}

vs::Volume patternVolume(vs::DType dtype, const vs::Grid& g = testGrid()) {
  vs::Volume v(g, dtype);
  const std::size_t n = std::size_t(g.voxelCount());
  for (std::size_t i = 0; i < n; ++i) {
    switch (dtype) {
      case vs::DType::UInt8:
        v.as<std::uint8_t>()[i] = std::uint8_t(i * 37 + 3);
        break;
      case vs::DType::UInt16:
        v.as<std::uint16_t>()[i] = std::uint16_t(i * 4099 + 7);
        break;
      case vs::DType::Float32:
        v.as<float>()[i] = float(std::sin(double(i)) * 3.7 - 0.1);
        break;
    }
  }
  v.metadata()["threshold.sphere"] = "0.5";
  v.metadata()["note"] = "two\nlines \\ and a backslash";
  v.metadata()["a"] = "x:=y: z";
  return v;
}

void expectSameVolume(const vs::Volume& a, const vs::Volume& b) {
  EXPECT_EQ(a.dtype(), b.dtype());
  EXPECT_EQ(a.grid().dims, b.grid().dims);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a.grid().origin[k], b.grid().origin[k]);
    EXPECT_EQ(a.grid().spacing[k], b.grid().spacing[k]);
  }
  ASSERT_EQ(a.byteSize(), b.byteSize());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.byteSize()), 0);
  EXPECT_EQ(a.metadata(), b.metadata());
}

std::string header(const std::string& path) {
  const std::string text = readFile(path);
  return text.substr(0, text.find("\n\n") + 1);
}

}  // namespace

// ===================================================================== NRRD

TEST(Strings, HeaderEscapesRoundTripAndParseFiniteNumbers) {
  const std::string text = "a\\b\nc\rd\\n";
  // NRRD's rule: backslash and line feed; volsample's NIfTI text: carriage return too.
  EXPECT_EQ(vs::escapeLineBreaks(text), "a\\\\b\\nc\rd\\\\n");
  EXPECT_EQ(vs::escapeLineBreaks(text, true), "a\\\\b\\nc\\rd\\\\n");
  for (bool cr : {false, true})
    EXPECT_EQ(vs::unescapeLineBreaks(vs::escapeLineBreaks(text, cr), cr), text) << cr;
  EXPECT_EQ(vs::unescapeLineBreaks("x\\ry\\q"), "x\\ry\\q");  // unknown escapes stay
  EXPECT_EQ(vs::unescapeLineBreaks("x\\ry", true), "x\ry");
  double v = 0;
  EXPECT_TRUE(vs::parseFiniteNumber(" +1.5\r", v));
  EXPECT_EQ(v, 1.5);
  for (const char* bad : {"", "1.5x", "inf", "nan", "1e999", "- 1"})
    EXPECT_FALSE(vs::parseFiniteNumber(bad, v)) << bad;
  EXPECT_EQ(vs::lower("A.NII.Gz"), "a.nii.gz");
  EXPECT_EQ(vs::trim(" \t x y \r\n"), "x y");
  EXPECT_TRUE(vs::endsWith("a.nii.gz", ".gz"));
  EXPECT_FALSE(vs::endsWith("gz", ".gz"));
  vs::TextLines lines("one\r\n\nthree");
  std::string_view line;
  std::vector<std::string> got;
  while (lines.next(line)) got.push_back(std::to_string(lines.number()) + ":" + std::string(line));
  EXPECT_EQ(got, (std::vector<std::string>{"1:one", "2:", "3:three"}));
}

TEST(NrrdTest, RoundTripAllDtypesAndEncodings) {
  TempDir dir;
  for (vs::DType dtype : {vs::DType::UInt8, vs::DType::UInt16, vs::DType::Float32}) {
    for (vs::NrrdEncoding enc : {vs::NrrdEncoding::Raw, vs::NrrdEncoding::Gzip}) {
      SCOPED_TRACE(std::string(vs::dtypeName(dtype)) +
                   (enc == vs::NrrdEncoding::Raw ? " raw" : " gzip"));
      const vs::Volume v = patternVolume(dtype);
      const std::string path = dir.file("v.nrrd");
      vs::writeNrrd(v, path, enc);
      expectSameVolume(v, vs::readNrrd(path));
    }
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"v.nrrd"});  // no temporaries left
}

TEST(NrrdTest, HeaderHasSpecFields) {
  TempDir dir;
  const std::string path = dir.file("h.nrrd");
  vs::writeNrrd(patternVolume(vs::DType::UInt16), path);
  const std::string h = header(path);
  EXPECT_EQ(h.rfind("NRRD0004\n", 0), 0u);
  EXPECT_NE(h.find("\ntype: uint16\n"), std::string::npos) << h;
  EXPECT_NE(h.find("\ndimension: 3\n"), std::string::npos) << h;
  EXPECT_NE(h.find("\nsizes: 5 4 3\n"), std::string::npos) << h;
  EXPECT_NE(h.find("\nspace directions: (0.5,0,0) (0,0.75,0) (0,0,2)\n"), std::string::npos) << h;
  EXPECT_NE(h.find("\nspace origin: (1.5,-2.25,10)\n"), std::string::npos) << h;
  EXPECT_NE(h.find("\nendian: little\n"), std::string::npos) << h;
  EXPECT_NE(h.find("\nencoding: gzip\n"), std::string::npos) << h;
  // Metadata sorted, escaped.
  const auto a = h.find("\na:=x:=y: z\n"), note = h.find("\nnote:=two\\nlines \\\\ and");
  const auto thr = h.find("\nthreshold.sphere:=0.5\n");
  ASSERT_NE(a, std::string::npos) << h;
  ASSERT_NE(note, std::string::npos) << h;
  ASSERT_NE(thr, std::string::npos) << h;
  EXPECT_LT(a, note);
  EXPECT_LT(note, thr);
  // The gzip payload is a real gzip stream.
  const std::string data = readFile(path).substr(h.size() + 1);
  ASSERT_GE(data.size(), 2u);
  EXPECT_EQ(std::uint8_t(data[0]), 0x1f);
  EXPECT_EQ(std::uint8_t(data[1]), 0x8b);
}

TEST(NrrdTest, ReadsShortBigEndianNegativeDirection) {
  TempDir dir;
  const std::string path = dir.file("hand.nrrd");
  std::string text =
      "NRRD0004\n"
      "# a comment\n"
      "type: short\n"
      "dimension: 3\n"
      "space: left-posterior-superior\n"
      "sizes: 3 2 2\n"
      "space directions: (-2,0,0) (0,1,0) (0,0,0.5)\n"
      "kinds: domain domain domain\n"
      "endian: big\n"
      "encoding: raw\n"
      "space origin: (10,20,30)\n"
      "who:=me\n"
      "\n";
  auto value = [](int i, int j, int k) { return 100 * i + 10 * j + k - 50; };
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) {
        const std::uint16_t v = std::uint16_t(std::int16_t(value(i, j, k)));
        text += char(v >> 8);
        text += char(v & 0xff);
      }
  writeFile(path, text);
  const vs::Volume v = vs::readNrrd(path);
  EXPECT_EQ(v.dtype(), vs::DType::Float32);
  // The file's grid: i runs along -x, the samples keep the file's order.
  EXPECT_EQ(v.grid().spacing, vs::Vec3(2, 1, 0.5));
  EXPECT_EQ(v.grid().origin, vs::Vec3(10, 20, 30));
  EXPECT_EQ(v.grid().directions[0], vs::Vec3(-1, 0, 0));
  EXPECT_EQ(v.metadata().at("who"), "me");
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) {
        const vs::Vec3 world(10 - 2.0 * i, 20 + j, 30 + 0.5 * k);  // as the file says
        const vs::Vec3 idx = v.grid().indexFromWorld(world);
        const vs::Vec3 r = glm::round(idx);
        EXPECT_NEAR(glm::length(idx - r), 0.0, 1e-12);
        EXPECT_EQ(v.density(std::int64_t(r.x), std::int64_t(r.y), std::int64_t(r.z)),
                  value(i, j, k));
      }
}

TEST(NrrdTest, ReadsSpacingsGzAndCellCentres) {
  TempDir dir;
  const std::string path = dir.file("sp.nrrd");
  std::string data;
  for (int i = 0; i < 2 * 3 * 4; ++i) data += char(i * 10);
  writeFile(path,
            "NRRD0002\r\ntype: unsigned char\r\ndimension: 3\r\nsizes: 2 3 4\r\n"
            "spacings: 1 2 3\r\ncenters: cell cell cell\r\naxis mins: 0 0 0\r\n"
            "encoding: gz\r\n\r\n" +
                gzipBytes(data));
  const vs::Volume v = vs::readNrrd(path);
  EXPECT_EQ(v.dtype(), vs::DType::UInt8);
  EXPECT_EQ(v.grid().spacing, vs::Vec3(1, 2, 3));
  EXPECT_EQ(v.grid().origin, vs::Vec3(0.5, 1, 1.5));
  EXPECT_EQ(std::memcmp(v.data(), data.data(), data.size()), 0);
}

TEST(NrrdTest, ReadsAsciiAndUnsignedInt) {
  TempDir dir;
  const std::string path = dir.file("a.nrrd");
  writeFile(path,
            "NRRD0004\ntype: uint\ndimension: 3\nsizes: 2 1 2\nencoding: ascii\n\n"
            "1 2\n3000000 4\n");
  const vs::Volume v = vs::readNrrd(path);
  EXPECT_EQ(v.dtype(), vs::DType::Float32);
  EXPECT_EQ(v.as<float>()[2], 3000000.0f);
  EXPECT_EQ(v.as<float>()[3], 4.0f);
}

TEST(NrrdTest, BadInputsThrowNamingTheFile) {
  TempDir dir;
  const std::string good =
      "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n" + std::string(8, 'x');
  auto check = [&](const std::string& name, const std::string& content,
                   const std::vector<std::string>& parts) {
    SCOPED_TRACE(name);
    const std::string path = dir.file(name);
    writeFile(path, content);
    std::vector<std::string> all{name};
    all.insert(all.end(), parts.begin(), parts.end());
    expectError([&] { vs::readNrrd(path); }, all);
  };
  auto replace = [&](std::string from, std::string to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  ASSERT_NO_THROW({
    writeFile(dir.file("good.nrrd"), good);
    vs::readNrrd(dir.file("good.nrrd"));
  });
  check("magic.nrrd", replace("NRRD0004", "NRRX0004"), {"magic"});
  check("empty.nrrd", "", {"magic"});
  check("zero.nrrd", replace("sizes: 2 2 2", "sizes: 2 0 2"), {"sizes"});
  check("neg.nrrd", replace("sizes: 2 2 2", "sizes: 2 -3 2"), {"sizes"});
  check("word.nrrd", replace("sizes: 2 2 2", "sizes: 2 x 2"), {"sizes"});
  check("two.nrrd", replace("sizes: 2 2 2", "sizes: 2 2"), {"sizes"});
  check("huge.nrrd", replace("sizes: 2 2 2", "sizes: 100000 100000 100000"), {});
  std::string hugeGz = replace("sizes: 2 2 2", "sizes: 100000 100000 100000");
  hugeGz.replace(hugeGz.find("encoding: raw"), 13, "encoding: gzip");
  check("hugegz.nrrd", hugeGz, {"gzip data can hold at most", "1032:1"});
  check("type.nrrd", replace("uchar", "quaternion"), {"unknown type"});
  check("notype.nrrd", replace("type: uchar\n", ""), {"missing", "type"});
  check("dim.nrrd", replace("dimension: 3", "dimension: 4"), {"dimension"});
  check("enc.nrrd", replace("encoding: raw", "encoding: bzip2"), {"encoding"});
  check("noenc.nrrd", replace("encoding: raw\n", ""), {"missing", "encoding"});
  check("nan.nrrd", replace("encoding: raw\n", "encoding: raw\nspace origin: (0,nan,0)\n"),
        {"NaN"});
  check("rot.nrrd",
        replace("encoding: raw\n", "encoding: raw\nspace directions: (1,1,0) (0,1,0) (0,0,1)\n"),
        {"not perpendicular"});
  check("noendian.nrrd", replace("uchar", "short"), {"endian"});
  check("raw.nrrd", good.substr(0, good.size() - 3), {"truncated data", "expected 8 bytes, got 5"});
  check("detached.nrrd", replace("encoding: raw\n", "encoding: raw\ndata file: x.raw\n"),
        {"detached"});
  expectError([&] { vs::readNrrd(dir.file("missing.nrrd")); }, {"missing.nrrd", "cannot open"});
}

TEST(NrrdTest, GzipOfManyBlocksIsOneStandardMemberForAnyThreadCount) {
  // 3.4 MB of float32: four 1 MiB deflate blocks written in parallel.
  TempDir dir;
  vs::Grid g;
  g.dims = {101, 90, 94};
  vs::Volume v(g, vs::DType::Float32);
  for (std::size_t i = 0; i < std::size_t(g.voxelCount()); ++i)
    v.as<float>()[i] = float(i % 977 == 0 ? std::sin(double(i)) : double((i / 4096) % 7) / 7.0);
  const std::string one = dir.file("one.nrrd"), two = dir.file("two.nrrd");
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    vs::writeNrrd(v, one, vs::NrrdEncoding::Gzip);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    vs::writeNrrd(v, two, vs::NrrdEncoding::Gzip);
  }
  const std::string bytes = readFile(one);
  EXPECT_EQ(bytes, readFile(two));
  expectSameVolume(v, vs::readNrrd(one));
  // zlib's own gzip decoder (CRC and length checked) gives the samples back
  // from a single member.
  const std::size_t start = header(one).size() + 1;
  z_stream zs{};
  ASSERT_EQ(inflateInit2(&zs, 15 + 16), Z_OK);
  std::vector<unsigned char> out(v.byteSize() + 16);
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data() + start));
  zs.avail_in = static_cast<uInt>(bytes.size() - start);
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(inflate(&zs, Z_FINISH), Z_STREAM_END);
  EXPECT_EQ(zs.avail_in, 0u);  // nothing after the first member
  EXPECT_EQ(zs.total_out, v.byteSize());
  inflateEnd(&zs);
  EXPECT_EQ(std::memcmp(out.data(), v.data(), v.byteSize()), 0);
}

TEST(NrrdTest, DamagedGzipThrows) {
  TempDir dir;
  vs::Grid g;
  g.dims = {32, 32, 32};
  vs::Volume v(g, vs::DType::Float32);
  for (std::size_t i = 0; i < std::size_t(g.voxelCount()); ++i)
    v.as<float>()[i] = float(std::sin(double(i) * 0.37));  // compresses poorly: a long stream
  const std::string path = dir.file("gz.nrrd");
  vs::writeNrrd(v, path, vs::NrrdEncoding::Gzip);
  const std::string full = readFile(path);
  const std::size_t dataStart = header(path).size() + 1;

  writeFile(path, full.substr(0, dataStart + (full.size() - dataStart) / 2));
  expectError([&] { vs::readNrrd(path); }, {"gz.nrrd", "truncated gzip data"});

  writeFile(path, full.substr(0, full.size() - 3));  // only the trailer is cut
  expectError([&] { vs::readNrrd(path); }, {"gz.nrrd", "truncated gzip"});

  std::string corrupt = full;
  for (std::size_t i = dataStart + 100; i < dataStart + 140; ++i) corrupt[i] = char(~corrupt[i]);
  writeFile(path, corrupt);
  expectError([&] { vs::readNrrd(path); }, {"gz.nrrd"});

  std::string badCrc = full;
  badCrc[full.size() - 6] = char(~badCrc[full.size() - 6]);  // inside the CRC-32
  writeFile(path, badCrc);
  expectError([&] { vs::readNrrd(path); }, {"gz.nrrd", "corrupt gzip"});
}

// ============================================================= atomic files

TEST(IoAtomicFileTest, CommitReplacesAndLeavesNoTemporary) {
  TempDir dir;
  const std::string path = dir.file("out.bin");
  writeFile(path, "old");
  {
    vs::AtomicFile f(path);
    f.write("new content", 11);
    EXPECT_EQ(readFile(path), "old");  // untouched until commit
    f.commit();
  }
  EXPECT_EQ(readFile(path), "new content");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.bin"});
}

TEST(IoAtomicFileTest, AbandonedWriteKeepsExistingFile) {
  TempDir dir;
  const std::string path = dir.file("out.bin");
  writeFile(path, "precious");
  {
    vs::AtomicFile f(path);
    f.write("partial", 7);
  }  // no commit: as when an exception unwinds
  EXPECT_EQ(readFile(path), "precious");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.bin"});
}

TEST(IoAtomicFileTest, UnwritableDirectoryThrowsAndLeavesNothing) {
  TempDir dir;
  const std::string missing = dir.file("no/such/dir/out.nrrd");
  expectError([&] { vs::writeNrrd(patternVolume(vs::DType::UInt8), missing); },
              {"out.nrrd", "cannot create"});
  expectError([&] { vs::writePng(vs::Image{1, 1, 1, {0}}, dir.file("no/x.png")); }, {"x.png"});
  EXPECT_TRUE(dir.entries().empty());
  if (::geteuid() != 0) {  // root ignores directory permissions
    const fs::path ro = dir.path() / "ro";
    fs::create_directory(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    expectError([&] { vs::writeNrrd(patternVolume(vs::DType::UInt8), (ro / "v.nrrd").string()); },
                {"v.nrrd"});
    EXPECT_TRUE(fs::is_empty(ro));
    fs::permissions(ro, fs::perms::owner_all);
  }
}

TEST(IoAtomicFileTest, FailureMidWriteKeepsExistingFile) {
  TempDir dir;
  const std::string path = dir.file("v.nrrd");
  vs::writeNrrd(patternVolume(vs::DType::UInt8), path);
  const std::string before = readFile(path);
  // A file size limit makes the write fail part-way, like a full disk.
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto oldHandler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  vs::Grid g;
  g.dims = {64, 64, 64};
  bool threw = false;
  try {
    vs::writeNrrd(vs::Volume(g, vs::DType::UInt8), path, vs::NrrdEncoding::Raw);
  } catch (const vs::Error& e) {
    threw = true;
    EXPECT_NE(std::string(e.what()).find("v.nrrd"), std::string::npos) << e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, oldHandler);
  EXPECT_TRUE(threw);
  EXPECT_EQ(readFile(path), before);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"v.nrrd"});
  expectSameVolume(vs::readNrrd(path), patternVolume(vs::DType::UInt8));
}

TEST(IoAtomicFileTest, InvalidMetadataKeyThrowsBeforeWriting) {
  TempDir dir;
  const std::string path = dir.file("v.nrrd");
  writeFile(path, "precious");
  vs::Volume v = patternVolume(vs::DType::UInt8);
  v.metadata()["bad\nkey"] = "1";
  expectError([&] { vs::writeNrrd(v, path); }, {"v.nrrd", "metadata key"});
  EXPECT_EQ(readFile(path), "precious");
}

// ==================================================================== NIfTI

namespace {

// 4 x 3 x 2 int16 image with value i + 10 j + 100 k.
constexpr int kNx = 4, kNy = 3, kNz = 2;
int niftiValue(int i, int j, int k) { return i + 10 * j + 100 * k; }

nifti_1_header baseHeader1() { return vs::test::int16Header1(kNx, kNy, kNz); }

std::string int16Data() { return vs::test::int16Samples(kNx, kNy, kNz, niftiValue); }

template <class Header>
void writeNifti(const std::string& path, const Header& h, const std::string& data) {
  std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
  bytes += std::string(4, '\0');  // no extensions
  bytes += data;
  if (path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0) {
    gzFile f = gzopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(gzwrite(f, bytes.data(), unsigned(bytes.size())), int(bytes.size()));
    gzclose(f);
  } else {
    writeFile(path, bytes);
  }
}

// The file index (i, j, k) must land at `world` with its value (times slope + inter).
void expectVoxelAt(const vs::NiftiVolume& nv, int i, int j, int k, const vs::Vec3& world,
                   double slope = 1, double inter = 0) {
  const vs::Vec3 idx = nv.volume.grid().indexFromWorld(world);
  const vs::Vec3 r = glm::round(idx);
  EXPECT_NEAR(glm::length(idx - r), 0.0, 1e-9) << idx.x << " " << idx.y << " " << idx.z;
  EXPECT_DOUBLE_EQ(nv.volume.density(std::int64_t(r.x), std::int64_t(r.y), std::int64_t(r.z)),
                   niftiValue(i, j, k) * slope + inter);
  const glm::dvec4 w = nv.worldFromIndex * glm::dvec4(r, 1.0);
  EXPECT_NEAR(glm::length(vs::Vec3(w) - world), 0.0, 1e-9);
}

}  // namespace

TEST(NiftiTest, QformOnly) {
  TempDir dir;
  for (const char* name : {"q.nii", "q.nii.gz"}) {
    SCOPED_TRACE(name);
    nifti_1_header h = baseHeader1();
    h.qform_code = NIFTI_XFORM_SCANNER_ANAT;
    h.qoffset_x = 5;
    h.qoffset_y = 6;
    h.qoffset_z = 7;
    writeNifti(dir.file(name), h, int16Data());
    const vs::NiftiVolume nv = vs::readNifti(dir.file(name));
    EXPECT_EQ(nv.transformSource, "qform");
    EXPECT_EQ(nv.volume.dtype(), vs::DType::Float32);
    EXPECT_EQ(nv.volume.grid().dims, (std::array<std::int64_t, 3>{kNx, kNy, kNz}));
    EXPECT_EQ(nv.volume.grid().spacing, vs::Vec3(2, 3, 4));
    EXPECT_EQ(nv.volume.grid().origin, vs::Vec3(5, 6, 7));
    expectVoxelAt(nv, 1, 2, 1, vs::Vec3(7, 12, 11));
    expectVoxelAt(nv, 3, 0, 0, vs::Vec3(11, 6, 7));
  }
}

TEST(NiftiTest, SformOnlyWithFlippedAxis) {
  TempDir dir;
  nifti_1_header h = baseHeader1();
  h.sform_code = NIFTI_XFORM_ALIGNED_ANAT;
  const float sx[4] = {-2, 0, 0, 50}, sy[4] = {0, 3, 0, -6}, sz[4] = {0, 0, 4, 1};
  std::memcpy(h.srow_x, sx, sizeof sx);
  std::memcpy(h.srow_y, sy, sizeof sy);
  std::memcpy(h.srow_z, sz, sizeof sz);
  writeNifti(dir.file("s.nii"), h, int16Data());
  const vs::NiftiVolume nv = vs::readNifti(dir.file("s.nii"));
  EXPECT_EQ(nv.transformSource, "sform");
  // The file's own grid: i runs along -x, voxels keep the file's order.
  EXPECT_EQ(nv.volume.grid().spacing, vs::Vec3(2, 3, 4));
  EXPECT_EQ(nv.volume.grid().origin, vs::Vec3(50, -6, 1));
  EXPECT_EQ(nv.volume.grid().directions[0], vs::Vec3(-1, 0, 0));
  EXPECT_EQ(nv.volume.density(1, 2, 1), niftiValue(1, 2, 1));
  for (int i = 0; i < kNx; ++i) expectVoxelAt(nv, i, 2, 1, vs::Vec3(50 - 2 * i, 0, 5));
}

TEST(NiftiTest, SformWinsOverQform) {
  TempDir dir;
  nifti_1_header h = baseHeader1();
  h.qform_code = NIFTI_XFORM_SCANNER_ANAT;
  h.sform_code = NIFTI_XFORM_MNI_152;
  const float sx[4] = {2, 0, 0, 100}, sy[4] = {0, 3, 0, 100}, sz[4] = {0, 0, 4, 100};
  std::memcpy(h.srow_x, sx, sizeof sx);
  std::memcpy(h.srow_y, sy, sizeof sy);
  std::memcpy(h.srow_z, sz, sizeof sz);
  writeNifti(dir.file("b.nii"), h, int16Data());
  const vs::NiftiVolume nv = vs::readNifti(dir.file("b.nii"));
  EXPECT_EQ(nv.transformSource, "sform");
  EXPECT_EQ(nv.volume.grid().origin, vs::Vec3(100, 100, 100));
  expectVoxelAt(nv, 1, 1, 1, vs::Vec3(102, 103, 104));
}

TEST(NiftiTest, QfacFlipsZ) {
  TempDir dir;
  nifti_1_header h = baseHeader1();
  h.qform_code = NIFTI_XFORM_SCANNER_ANAT;
  h.pixdim[0] = -1;  // qfac: k runs along -z
  h.qoffset_z = 10;
  writeNifti(dir.file("f.nii.gz"), h, int16Data());
  const vs::NiftiVolume nv = vs::readNifti(dir.file("f.nii.gz"));
  EXPECT_EQ(nv.volume.grid().spacing, vs::Vec3(2, 3, 4));
  EXPECT_EQ(nv.volume.grid().origin, vs::Vec3(0, 0, 10));
  EXPECT_EQ(nv.volume.grid().directions[2], vs::Vec3(0, 0, -1));
  expectVoxelAt(nv, 2, 1, 0, vs::Vec3(4, 3, 10));
  expectVoxelAt(nv, 2, 1, 1, vs::Vec3(4, 3, 6));
}

TEST(NiftiTest, PixdimFallbackAndScaling) {
  TempDir dir;
  nifti_1_header h = baseHeader1();
  h.datatype = DT_UINT8;
  h.bitpix = 8;
  h.scl_slope = 0.5f;
  h.scl_inter = 10;
  std::string data;
  for (int k = 0; k < kNz; ++k)
    for (int j = 0; j < kNy; ++j)
      for (int i = 0; i < kNx; ++i) data += char(niftiValue(i, j, k));
  writeNifti(dir.file("p.nii"), h, data);
  const vs::NiftiVolume nv = vs::readNifti(dir.file("p.nii"));
  EXPECT_EQ(nv.transformSource, "pixdim");
  EXPECT_EQ(nv.volume.grid().origin, vs::Vec3(0, 0, 0));
  expectVoxelAt(nv, 3, 2, 1, vs::Vec3(6, 6, 4), 0.5, 10);
}

TEST(NiftiTest, RotatedQformKeepsAffine) {
  TempDir dir;
  nifti_1_header h = baseHeader1();
  h.qform_code = NIFTI_XFORM_SCANNER_ANAT;
  h.quatern_d = float(std::sqrt(0.5));  // 90 degrees about z
  writeNifti(dir.file("r.nii"), h, int16Data());
  const vs::NiftiVolume nv = vs::readNifti(dir.file("r.nii"));
  EXPECT_EQ(nv.volume.grid().origin, vs::Vec3(0, 0, 0));
  EXPECT_NEAR(nv.volume.grid().spacing.x, 2, 1e-6);
  EXPECT_NEAR(nv.volume.grid().spacing.y, 3, 1e-6);
  // i runs along +y, j along -x.
  const glm::dvec4 w = nv.worldFromIndex * glm::dvec4(1, 1, 1, 1);
  EXPECT_NEAR(w.x, -3, 1e-5);
  EXPECT_NEAR(w.y, 2, 1e-5);
  EXPECT_NEAR(w.z, 4, 1e-5);
  EXPECT_EQ(nv.volume.density(1, 1, 1), niftiValue(1, 1, 1));
  // The grid is the rotated affine itself.
  EXPECT_NEAR(glm::length(nv.volume.grid().directions[0] - vs::Vec3(0, 1, 0)), 0, 1e-6);
  EXPECT_NEAR(glm::length(nv.volume.grid().worldFromIndex(1, 1, 1) - vs::Vec3(w)), 0, 1e-5);
  EXPECT_FALSE(nv.volume.metadata().count("nifti_world_from_index"));
}

TEST(NiftiTest, Nifti2Sform) {
  TempDir dir;
  nifti_2_header h;
  std::memset(&h, 0, sizeof h);
  h.sizeof_hdr = 540;
  std::memcpy(h.magic, "n+2\0\r\n\032\n", 8);
  h.dim[0] = 4;
  h.dim[1] = kNx;
  h.dim[2] = kNy;
  h.dim[3] = kNz;
  for (int i = 4; i < 8; ++i) h.dim[i] = 1;
  h.datatype = DT_INT16;
  h.bitpix = 16;
  h.pixdim[1] = h.pixdim[2] = h.pixdim[3] = 1;
  h.vox_offset = 544;
  h.sform_code = 1;
  h.srow_x[0] = 0.5;
  h.srow_x[3] = -1;
  h.srow_y[1] = -0.25;
  h.srow_z[2] = 1;
  writeNifti(dir.file("n2.nii"), h, int16Data());
  const vs::NiftiVolume nv = vs::readNifti(dir.file("n2.nii"));
  EXPECT_EQ(nv.transformSource, "sform");
  EXPECT_EQ(nv.volume.grid().spacing, vs::Vec3(0.5, 0.25, 1));
  expectVoxelAt(nv, 2, 1, 1, vs::Vec3(0, -0.25, 1));
}

TEST(NiftiTest, BadFilesThrowNamingTheFile) {
  TempDir dir;
  const nifti_1_header h = baseHeader1();
  writeNifti(dir.file("t.nii"), h, int16Data());
  truncateFile(dir.file("t.nii"), 352 + 10);
  expectError([&] { vs::readNifti(dir.file("t.nii")); },
              {"t.nii", "truncated data", "expected 48 bytes, got 10"});

  // A .nii.gz of a large image cut in the middle of the compressed stream.
  nifti_1_header big = baseHeader1();
  big.dim[1] = big.dim[2] = big.dim[3] = 40;
  big.datatype = DT_FLOAT32;
  big.bitpix = 32;
  std::string data(40 * 40 * 40 * 4, '\0');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = char((i * 7919) ^ (i >> 5));
  writeNifti(dir.file("t.nii.gz"), big, data);
  const std::string gz = readFile(dir.file("t.nii.gz"));
  writeFile(dir.file("t.nii.gz"), gz.substr(0, gz.size() / 2));
  expectError([&] { vs::readNifti(dir.file("t.nii.gz")); }, {"t.nii.gz", "truncated gzip data"});
  writeFile(dir.file("t.nii.gz"), gz.substr(0, gz.size() - 2));
  expectError([&] { vs::readNifti(dir.file("t.nii.gz")); }, {"t.nii.gz", "truncated gzip"});

  writeFile(dir.file("short.nii"), std::string(reinterpret_cast<const char*>(&h), 200));
  expectError([&] { vs::readNifti(dir.file("short.nii")); }, {"short.nii", "truncated header"});

  nifti_1_header bad = h;
  std::memcpy(bad.magic, "xyz", 4);
  writeNifti(dir.file("magic.nii"), bad, int16Data());
  expectError([&] { vs::readNifti(dir.file("magic.nii")); }, {"magic.nii", "magic"});

  writeFile(dir.file("text.nii"), std::string(400, 'a'));
  expectError([&] { vs::readNifti(dir.file("text.nii")); }, {"text.nii", "header size"});

  nifti_1_header fourD = h;
  fourD.dim[0] = 4;
  fourD.dim[4] = 2;
  writeNifti(dir.file("4d.nii"), fourD, int16Data() + int16Data());
  expectError([&] { vs::readNifti(dir.file("4d.nii")); }, {"4d.nii", "3D"});

  nifti_1_header zero = h;
  zero.dim[2] = 0;
  writeNifti(dir.file("zero.nii"), zero, "");
  expectError([&] { vs::readNifti(dir.file("zero.nii")); }, {"zero.nii", "dim[2]"});

  nifti_1_header off = h;
  off.vox_offset = 1e30f;
  writeNifti(dir.file("off.nii"), off, int16Data());
  expectError([&] { vs::readNifti(dir.file("off.nii")); }, {"off.nii", "vox_offset"});

  nifti_1_header rgb = h;
  rgb.datatype = DT_RGB24;
  writeNifti(dir.file("rgb.nii"), rgb, int16Data());
  expectError([&] { vs::readNifti(dir.file("rgb.nii")); }, {"rgb.nii", "datatype"});

  expectError([&] { vs::readNifti(dir.file("none.nii")); }, {"none.nii", "cannot open"});
}

// ====================================================================== PNG

TEST(PngTest, RoundTripGrayAndRgb) {
  TempDir dir;
  for (int channels : {1, 3}) {
    vs::Image img{7, 5, channels, {}};
    for (int i = 0; i < 7 * 5 * channels; ++i) img.pixels.push_back(std::uint8_t(i * 13));
    const std::string path = dir.file("img" + std::to_string(channels) + ".png");
    vs::writePng(img, path);
    const vs::Image back = vs::readPng(path);
    EXPECT_EQ(back.width, 7);
    EXPECT_EQ(back.height, 5);
    EXPECT_EQ(back.channels, channels);
    EXPECT_EQ(back.pixels, img.pixels);
  }
  EXPECT_EQ(dir.entries().size(), 2u);
}

TEST(PngTest, BadInputsThrow) {
  TempDir dir;
  writeFile(dir.file("not.png"), "hello");
  expectError([&] { vs::readPng(dir.file("not.png")); }, {"not.png"});
  expectError([&] { vs::writePng(vs::Image{2, 2, 1, {1, 2, 3}}, dir.file("w.png")); }, {"w.png"});
  EXPECT_FALSE(fs::exists(dir.file("w.png")));
}

// ==================================================================== slices

namespace {
// float32 4 x 3 x 2 volume whose value encodes its index (all within [0, 1]).
vs::Volume indexVolume() {
  vs::Grid g;
  g.dims = {4, 3, 2};
  vs::Volume v(g, vs::DType::Float32);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) v.as<float>()[g.linear(i, j, k)] = float(i + 4 * j + 12 * k) / 23;
  return v;
}
std::uint8_t gray(int i, int j, int k) {
  return std::uint8_t(std::lround(255.0 * double(float(i + 4 * j + 12 * k) / 23)));
}
}  // namespace

TEST(SliceTest, OrientationPerAxis) {
  const vs::Volume v = indexVolume();
  {
    const vs::Image z = vs::sliceImage(v, {.axis = 2, .index = 1});
    ASSERT_EQ(z.width, 4);
    ASSERT_EQ(z.height, 3);
    ASSERT_EQ(z.channels, 1);
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) EXPECT_EQ(*z.at(x, y), gray(x, 2 - y, 1)) << x << "," << y;
  }
  {
    const vs::Image xs = vs::sliceImage(v, {.axis = 0, .index = 2});
    ASSERT_EQ(xs.width, 3);
    ASSERT_EQ(xs.height, 2);
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) EXPECT_EQ(*xs.at(x, y), gray(2, x, 1 - y));
  }
  {
    const vs::Image ys = vs::sliceImage(v, {.axis = 1});  // middle: j = 1
    ASSERT_EQ(ys.width, 4);
    ASSERT_EQ(ys.height, 2);
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 4; ++x) EXPECT_EQ(*ys.at(x, y), gray(x, 1, 1 - y));
  }
}

TEST(SliceTest, ScaleWindowAndColormap) {
  const vs::Volume v = indexVolume();
  const vs::Image s = vs::sliceImage(v, {.axis = 2, .index = 0, .scale = 3});
  ASSERT_EQ(s.width, 12);
  ASSERT_EQ(s.height, 9);
  EXPECT_EQ(*s.at(3 * 3 + 2, 0), gray(3, 2, 0));
  EXPECT_EQ(*s.at(0, 8), gray(0, 0, 0));

  const vs::Image w =
      vs::sliceImage(v, {.axis = 2, .index = 0, .windowLow = 0.0, .windowHigh = 0.1});
  EXPECT_EQ(*w.at(3, 0), 255);  // above the window: clamped
  EXPECT_EQ(*w.at(0, 2), 0);

  const vs::Image c = vs::sliceImage(v, {.axis = 2, .index = 0, .colormap = true});
  ASSERT_EQ(c.channels, 3);
  EXPECT_EQ(c.at(0, 2)[0], 68);  // viridis(0) = #440154
  EXPECT_EQ(c.at(0, 2)[1], 1);
  EXPECT_EQ(c.at(0, 2)[2], 84);

  // Values outside [0, 1]: the default window is the data's range.
  vs::Volume raw = indexVolume();
  for (std::size_t i = 0; i < 24; ++i) raw.as<float>()[i] = float(i) * 10 - 50;
  const vs::Image r = vs::sliceImage(raw, {.axis = 2, .index = 0});
  EXPECT_EQ(*r.at(0, 2), 0);
  const vs::Image r1 = vs::sliceImage(raw, {.axis = 2, .index = 1});
  EXPECT_EQ(*r1.at(3, 0), 255);
}

TEST(SliceTest, BadIndexThrows) {
  const vs::Volume v = indexVolume();
  expectError([&] { vs::sliceImage(v, {.axis = 2, .index = 2}); }, {"0..1"});
  expectError([&] { vs::sliceImage(v, {.axis = 0, .index = -5}); }, {"0..3"});
  expectError([&] { vs::sliceImage(v, {.axis = 3}); }, {"axis"});
  expectError([&] { vs::sliceImage(v, {.scale = 0}); }, {"scale"});
}

TEST(SliceTest, SideBySide) {
  const vs::Image a{2, 2, 1, {10, 20, 30, 40}};
  const vs::Image b{3, 1, 3, {1, 2, 3, 4, 5, 6, 7, 8, 9}};
  const vs::Image s = vs::sideBySide({a, b}, 1);
  ASSERT_EQ(s.width, 6);
  ASSERT_EQ(s.height, 2);
  ASSERT_EQ(s.channels, 3);
  EXPECT_EQ(s.at(1, 1)[2], 40);  // gray spread over RGB
  EXPECT_EQ(s.at(2, 0)[0], 0);   // the gap
  EXPECT_EQ(s.at(3, 0)[0], 1);
  EXPECT_EQ(s.at(5, 0)[2], 9);
  EXPECT_EQ(s.at(5, 1)[0], 0);  // below the shorter image
}

// ===================================================================== info

TEST(IoInfoTest, DescribeAndReadVolume) {
  TempDir dir;
  vs::Grid g;
  g.dims = {4, 3, 2};
  g.spacing = vs::Vec3(0.5);
  vs::Volume v(g, vs::DType::UInt8);
  v.data()[0] = 255;
  v.data()[1] = 128;
  v.data()[2] = 1;
  v.metadata()["model"] = "distance";
  const std::string text = vs::describeVolume(v);
  EXPECT_NE(text.find("4 x 3 x 2"), std::string::npos) << text;
  EXPECT_NE(text.find("uint8"), std::string::npos) << text;
  EXPECT_NE(text.find("max 255"), std::string::npos) << text;
  EXPECT_NE(text.find("2 voxels strictly between 0 and 1"), std::string::npos) << text;
  EXPECT_NE(text.find("model = distance"), std::string::npos) << text;

  vs::writeNrrd(v, dir.file("v.NRRD"));
  expectSameVolume(vs::readVolume(dir.file("v.NRRD")), v);
  writeNifti(dir.file("n.nii"), baseHeader1(), int16Data());
  EXPECT_EQ(vs::readVolume(dir.file("n.nii")).density(1, 2, 1), niftiValue(1, 2, 1));
  expectError([&] { vs::readVolume(dir.file("v.vtk")); }, {"v.vtk", "unknown volume format"});
}
