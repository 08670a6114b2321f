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

using vs::test::expectError;
using vs::test::expectSameVolume;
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
  // 3.4 MB of float32: four 1 MiB deflate blocks written in parallel, by
  // each deflate engine (ISA-L by default, zlib for numbered levels).
  for (const vs::GzipLevel level :
       {vs::kDefaultGzipLevel, vs::GzipLevel{vs::GzipLevel::Engine::Zlib, 6}}) {
    SCOPED_TRACE(level.engine == vs::GzipLevel::Engine::Isal ? "ISA-L" : "zlib");
    TempDir dir;
    vs::Grid g;
    g.dims = {101, 90, 94};
    vs::Volume v(g, vs::DType::Float32);
    for (std::size_t i = 0; i < std::size_t(g.voxelCount()); ++i)
      v.as<float>()[i] = float(i % 977 == 0 ? std::sin(double(i)) : double((i / 4096) % 7) / 7.0);
    const std::string one = dir.file("one.nrrd"), two = dir.file("two.nrrd");
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
      vs::writeNrrd(v, one, vs::NrrdEncoding::Gzip, 1, level);
    }
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
      vs::writeNrrd(v, two, vs::NrrdEncoding::Gzip, 1, level);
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
