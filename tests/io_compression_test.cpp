// The "compression" write option (io/volume_format.h): every format that
// declares it decodes to the same voxels at every setting, the gzip formats
// get smaller as the level rises, and bad values are refused before any file
// is written.
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "test_support.h"
#include "volsample/core/volume.h"
#include "volsample/io/gzip_writer.h"
#include "volsample/io/volume_formats.h"

namespace {

using vs::test::expectError;
using vs::test::expectSameVolume;
using vs::test::readFile;
using vs::test::TempDir;

// A smooth ball with a noisy shell: compressible, but not trivially.
vs::Volume texturedBall(vs::DType dtype) {
  vs::Grid g;
  g.dims = {61, 47, 39};
  g.spacing = vs::Vec3(0.5, 0.5, 0.75);
  vs::Volume v(g, dtype);
  unsigned state = 12345;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const double r = std::hypot(i - 30.0, j - 23.0, (k - 19.0) * 1.5);
        state = state * 1103515245u + 12345u;
        const double noise = double((state >> 16) & 255) / 255.0;
        double d = std::clamp(18.0 - r, 0.0, 1.0);
        if (d > 0 && d < 1) d = 0.5 * d + 0.5 * noise;
        vs::withSampleType(dtype, [&](auto zero) {
          using T = decltype(zero);
          v.as<T>()[g.linear(i, j, k)] = vs::quantizeAs<T>(float(d));
        });
      }
  v.metadata() = {{"volsample_model", "distance"}};
  return v;
}

std::vector<std::string> compressedExtensions() {
  std::vector<std::string> out;
  for (const vs::VolumeFormat& f : vs::volumeFormats())
    for (const vs::FormatOption& o : f.options)
      if (o.key == "compression")
        for (const std::string& e : f.extensions)
          if (f.write && e != ".nii") out.push_back(e);  // .nii: no gzip
  return out;
}

}  // namespace

TEST(Compression, TheSharedOptionMapsNamesToEachFormatsLevels) {
  const vs::CompressionLevels blosc{1, 5, 9};
  EXPECT_EQ(vs::compressionLevel({}, blosc), 5);
  EXPECT_EQ(vs::compressionLevel({{"compression", "fast"}}, blosc), 1);
  EXPECT_EQ(vs::compressionLevel({{"compression", "default"}}, blosc), 5);
  EXPECT_EQ(vs::compressionLevel({{"compression", "best"}}, blosc), 9);
  EXPECT_EQ(vs::compressionLevel({{"compression", "4"}}, blosc), 4);
  // The gzip formats: names to a deflate engine and level, numbers to zlib's.
  using Engine = vs::GzipLevel::Engine;
  EXPECT_EQ(vs::gzipLevel({}), vs::kDefaultGzipLevel);
  EXPECT_EQ(vs::gzipLevel({{"compression", "fast"}}), vs::kGzipFastLevel);
  EXPECT_EQ(vs::gzipLevel({{"compression", "default"}}), vs::kDefaultGzipLevel);
  EXPECT_EQ(vs::gzipLevel({{"compression", "best"}}), vs::kGzipBestLevel);
  EXPECT_EQ(vs::gzipLevel({{"compression", "4"}}), (vs::GzipLevel{Engine::Zlib, 4}));
  EXPECT_EQ(vs::kDefaultGzipLevel.engine, Engine::Isal);
  EXPECT_EQ(vs::kGzipBestLevel, (vs::GzipLevel{Engine::Zlib, 9}));
  EXPECT_THROW(vs::gzipLevel({{"compression", "0"}}), vs::Error);
  // Every compressed format declares it: NRRD, NIfTI and OpenVDB at least.
  const std::vector<std::string> names = vs::formatsWithOption("compression");
  for (const char* want : {"NRRD", "NIfTI-1", "OpenVDB"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
}

TEST(Compression, EverySettingDecodesToTheSameVoxels) {
  TempDir dir;
  const std::vector<std::string> extensions = compressedExtensions();
  ASSERT_GE(extensions.size(), 3u);  // .nrrd, .nii.gz, .vdb
  for (vs::DType t : {vs::DType::UInt8, vs::DType::Float32}) {
    const vs::Volume v = texturedBall(t);
    for (const std::string& ext : extensions)
      for (const char* setting : {"fast", "default", "best", "1", "9"}) {
        vs::VolumeWriteOptions o;
        o.format = {{"compression", setting}};
        const std::string path =
            dir.file(std::string("v_") + setting + "_" + std::string(vs::dtypeName(t)) + ext);
        vs::writeVolume(v, path, o);
        SCOPED_TRACE(path);
        expectSameVolume(vs::readVolume(path), v);
      }
  }
}

TEST(Compression, GzipOutputsShrinkAsTheLevelRisesAndStayOneZlibReadableMember) {
  TempDir dir;
  const vs::Volume v = texturedBall(vs::DType::UInt16);
  for (const std::string ext : {".nrrd", ".nii.gz"}) {
    std::vector<std::uintmax_t> sizes;
    // fast and default are both ISA-L's level 1 (docs/FORMATS.md says why).
    for (const char* setting : {"fast", "default", "best"}) {
      vs::VolumeWriteOptions o;
      o.format = {{"compression", setting}};
      const std::string path = dir.file(std::string("s_") + setting + ext);
      vs::writeVolume(v, path, o);
      sizes.push_back(std::filesystem::file_size(path));
    }
    EXPECT_EQ(sizes[0], sizes[1]) << ext;
    EXPECT_GT(sizes[1], sizes[2]) << ext;
  }
  // zlib's own inflate reads the .nii.gz of each engine as one member to its end.
  for (const char* name : {"s_default.nii.gz", "s_best.nii.gz"}) {
    SCOPED_TRACE(name);
    const std::string gz = readFile(dir / name);
    z_stream zs{};
    ASSERT_EQ(inflateInit2(&zs, 15 + 16), Z_OK);
    std::string out(gz.size() * 64 + (1 << 20), '\0');
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(gz.data()));
    zs.avail_in = uInt(gz.size());
    zs.next_out = reinterpret_cast<Bytef*>(out.data());
    zs.avail_out = uInt(out.size());
    EXPECT_EQ(inflate(&zs, Z_FINISH), Z_STREAM_END);
    EXPECT_EQ(zs.avail_in, 0u);             // nothing after the one member
    EXPECT_GT(zs.total_out, v.byteSize());  // header, extension and samples
    inflateEnd(&zs);
  }
}

TEST(Compression, BadValuesAreRefusedBeforeAnyFileIsWritten) {
  TempDir dir;
  const vs::Volume v = texturedBall(vs::DType::UInt8);
  for (const char* bad : {"zstd", "0", "10", "-1", ""}) {
    vs::VolumeWriteOptions o;
    o.format = {{"compression", bad}};
    expectError([&] { vs::writeVolume(v, dir.file("b.nrrd"), o); },
                {"compression must be", "\"fast\"", "\"9\""});
    expectError([&] { vs::outputSink(dir.file("b.vdb"), o); }, {"compression must be"});
  }
  EXPECT_TRUE(dir.entries().empty());
}

#ifdef VOLSAMPLE_CLI
TEST(Compression, TheCliOptionReachesEveryCompressedOutput) {
  TempDir d;
  vs::test::writeFile(d / "s.json", R"({"grid": {"dims": [24, 24, 24], "spacing": 1},
      "objects": [{"type": "sphere", "center": [12, 12, 12], "radius": 7}]})");
  for (const char* out : {"a.nrrd", "a.nii.gz", "a.vdb"}) {
    const auto fast =
        vs::test::runCli(d, std::string("voxelize s.json -o fast_") + out + " --compression fast");
    ASSERT_EQ(fast.rc, 0) << fast.err;
    const auto best =
        vs::test::runCli(d, std::string("voxelize s.json -o best_") + out + " --compression 9");
    ASSERT_EQ(best.rc, 0) << best.err;
    expectSameVolume(vs::readVolume(d.file(std::string("fast_") + out)),
                     vs::readVolume(d.file(std::string("best_") + out)));
  }
  const auto bad = vs::test::runCli(d, "voxelize s.json -o c.nrrd --compression zstd");
  EXPECT_NE(bad.rc, 0);
  EXPECT_NE(bad.err.find("--compression"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(d / "c.nrrd"));
}
#endif
