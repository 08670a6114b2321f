// MRC2014 maps (io/mrc.h): round trips of every dtype, the header field by
// field, the origin rule, the streaming sink, foreign files (big-endian,
// permuted axes, modes 0, 1, 12), damaged files and the refusals; the CLI's
// info, --like, volume objects and molecule through the registry.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/core/volume.h"
#include "volsample/io/mrc.h"
#include "volsample/io/volume_formats.h"

namespace {

using vs::test::expectError;
using vs::test::expectSameVolume;
using vs::test::readFile;
using vs::test::TempDir;
using vs::test::writeFile;

vs::Grid testGrid() { return vs::test::oddGrid({13, 9, 7}); }

// Voxel (i, j, k) gets a value unique to it (float32: also negative ones).
vs::Volume rampVolume(vs::DType dtype, const vs::Grid& g) {
  vs::Volume v(g, dtype);
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const std::size_t n = g.linear(i, j, k);
        const double x = double(i + 13 * j + 117 * k);
        switch (dtype) {
          case vs::DType::UInt8:
            v.as<std::uint8_t>()[n] = std::uint8_t(std::int64_t(x) % 256);
            break;
          case vs::DType::UInt16:
            v.as<std::uint16_t>()[n] = std::uint16_t(std::int64_t(x * 61) % 65536);
            break;
          case vs::DType::Float32:
            v.as<float>()[n] = float(x / 100.0 - 3.0);
            break;
        }
      }
  v.metadata() = {{"volsample_model", "exact"},
                  {"volsample_object0_name", "a \"name\" with a \\ and a\nline break"}};
  return v;
}

template <class T>
T at(const std::string& bytes, std::size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof v);
  return v;
}
template <class T>
void put(std::string& bytes, std::size_t offset, T v) {
  std::memcpy(bytes.data() + offset, &v, sizeof v);
}

using vs::test::kDTypes;

TEST(Mrc, EveryDTypeRoundTripsExactlyWithGridAndMetadata) {
  TempDir d;
  for (vs::DType t : kDTypes)
    for (const char* ext : {".mrc", ".map"}) {
      const vs::Volume v = rampVolume(t, testGrid());
      const std::string path = d.file(std::string("v_") + std::string(vs::dtypeName(t)) + ext);
      vs::writeVolume(v, path);
      expectSameVolume(vs::readVolume(path), v);
      const vs::Grid g = vs::readVolumeGrid(path).grid;
      EXPECT_EQ(g.origin, v.grid().origin);
      EXPECT_EQ(g.spacing, v.grid().spacing);
    }
}

TEST(Mrc, HeaderFieldsAreMrc2014WithXFastestSamplesAndStatistics) {
  TempDir d;
  for (vs::DType t : kDTypes) {
    SCOPED_TRACE(std::string(vs::dtypeName(t)));
    const vs::Volume v = rampVolume(t, testGrid());
    const vs::Grid& g = v.grid();
    const std::string path = d.file("h.mrc");
    vs::writeMrc(v, path);
    const std::string b = readFile(path);
    ASSERT_GE(b.size(), 1024u);
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(at<std::int32_t>(b, 4 * a), g.dims[a]);                      // nx, ny, nz
      EXPECT_EQ(at<std::int32_t>(b, 28 + 4 * a), g.dims[a]);                 // mx, my, mz
      EXPECT_EQ(at<float>(b, 40 + 4 * a), float(g.dims[a] * g.spacing[a]));  // cella
      EXPECT_EQ(at<float>(b, 52 + 4 * a), 90.f);                             // cellb
      EXPECT_EQ(at<std::int32_t>(b, 64 + 4 * a), a + 1);                     // mapc, mapr, maps
    }
    const std::int32_t mode = at<std::int32_t>(b, 12);
    EXPECT_EQ(mode, t == vs::DType::Float32 ? 2 : 6);
    EXPECT_EQ(at<std::int32_t>(b, 88), 1);  // ispg: one volume
    EXPECT_EQ(b.substr(104, 4), "MRCO");
    EXPECT_EQ(at<std::int32_t>(b, 108), 20140);
    EXPECT_EQ(b.substr(208, 4), "MAP ");
    EXPECT_EQ(b.substr(212, 4), std::string("\x44\x44\0\0", 4));
    EXPECT_EQ(at<std::int32_t>(b, 220), 2);  // nlabl
    EXPECT_EQ(b.substr(224, 10), "volsample:");
    const std::int32_t nsymbt = at<std::int32_t>(b, 92);
    EXPECT_GT(nsymbt, 0);
    EXPECT_EQ(nsymbt % 4, 0);
    EXPECT_EQ(b.substr(1024, 14), "{\"dims\":[13,9,");
    const std::size_t es = mode == 2 ? 4 : 2;
    const std::size_t data = 1024 + std::size_t(nsymbt);
    ASSERT_EQ(b.size(), data + std::size_t(g.voxelCount()) * es);
    // x fastest: the sample at (i + nx (j + ny k)) is voxel (i, j, k).
    double sum = 0, sum2 = 0, lo = 1e300, hi = -1e300;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const std::size_t n = g.linear(i, j, k);
          const double want = t == vs::DType::Float32  ? v.as<float>()[n]
                              : t == vs::DType::UInt16 ? v.as<std::uint16_t>()[n]
                                                       : v.as<std::uint8_t>()[n];
          const double got = es == 4 ? double(at<float>(b, data + 4 * n))
                                     : double(at<std::uint16_t>(b, data + 2 * n));
          ASSERT_EQ(got, want) << i << " " << j << " " << k;
          sum += want;
          sum2 += want * want;
          lo = std::min(lo, want);
          hi = std::max(hi, want);
        }
    const double count = double(g.voxelCount());
    const double mean = sum / count;
    EXPECT_EQ(at<float>(b, 76), float(lo));  // dmin
    EXPECT_EQ(at<float>(b, 80), float(hi));  // dmax
    EXPECT_NEAR(at<float>(b, 84), mean, 1e-5 * std::abs(mean) + 1e-6);
    EXPECT_NEAR(at<float>(b, 216), std::sqrt(sum2 / count - mean * mean), 1e-4 * (hi - lo));
  }
}

TEST(Mrc, TheOriginIsNstartVoxelsWhenWholeElseTheOriginFieldNeverBoth) {
  TempDir d;
  vs::Grid g = testGrid();
  g.spacing = vs::Vec3(0.5, 0.25, 2.0);
  g.origin = vs::Vec3(-3.0, 1.25, 8.0);  // -6, 5, 4 voxels
  vs::Volume v = rampVolume(vs::DType::UInt8, g);
  vs::writeMrc(v, d.file("whole.mrc"));
  std::string b = readFile(d / "whole.mrc");
  EXPECT_EQ(at<std::int32_t>(b, 16), -6);
  EXPECT_EQ(at<std::int32_t>(b, 20), 5);
  EXPECT_EQ(at<std::int32_t>(b, 24), 4);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(at<float>(b, 196 + 4 * a), 0.f);
  EXPECT_EQ(vs::readMrcGrid(d.file("whole.mrc")).origin, g.origin);

  g.origin.y = 1.3;  // not whole on one axis: the origin field on all three
  v = rampVolume(vs::DType::UInt8, g);
  vs::writeMrc(v, d.file("part.mrc"));
  b = readFile(d / "part.mrc");
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(at<std::int32_t>(b, 16 + 4 * a), 0);
    EXPECT_EQ(at<float>(b, 196 + 4 * a), float(g.origin[a]));
  }
  EXPECT_EQ(vs::readMrcGrid(d.file("part.mrc")).origin, g.origin);

  // Without the extended header (another tool rewrote it), the header's own
  // fields still place the map, to float32 precision.
  put<std::int32_t>(b, 92, 0);
  b.erase(1024, std::size_t(at<std::int32_t>(readFile(d / "part.mrc"), 92)));
  writeFile(d / "plain.mrc", b);
  const vs::Volume plain = vs::readMrc(d.file("plain.mrc"));
  EXPECT_EQ(plain.dtype(), vs::DType::UInt16);  // without the note, what mode 6 holds
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(plain.grid().origin[a], g.origin[a], 1e-6);
    EXPECT_NEAR(plain.grid().spacing[a], g.spacing[a], 1e-6);
  }
  EXPECT_EQ(plain.metadata().count("mrc_label0"), 1u);
}

TEST(Mrc, TheStreamingSinkWritesWriteMrcsBytesAndAtomically) {
  TempDir d;
  const vs::Grid g = testGrid();
  const vs::IndexBox region{{2, 1, 0}, {11, 9, 7}};
  for (vs::DType t : kDTypes) {
    SCOPED_TRACE(std::string(vs::dtypeName(t)));
    const vs::Volume whole = rampVolume(t, g);
    const std::string name = "sink_" + std::string(vs::dtypeName(t)) + ".mrc";
    auto sink = vs::outputSink(d.file(name));
    sink->begin(g, region, t, whole.metadata());
    const std::int64_t depth =
        std::max<std::int64_t>(1, std::min<std::int64_t>(sink->slabDepth(), 3));
    for (std::int64_t z = region.lo[2]; z < region.hi[2]; z += depth) {
      vs::IndexBox box = region;
      box.lo[2] = z;
      box.hi[2] = std::min(region.hi[2], z + depth);
      const vs::SlabView slab = sink->acquire(box);
      const std::vector<std::uint8_t> bytes = vs::test::blockBytes(whole, box);
      std::memcpy(slab.data, bytes.data(), bytes.size());
      sink->commit(slab);
      EXPECT_FALSE(std::filesystem::exists(d / name));  // named only when complete
    }
    sink->finish();
    vs::Volume sub(g.subGrid(region), t);
    const std::vector<std::uint8_t> bytes = vs::test::blockBytes(whole, region);
    std::memcpy(sub.data(), bytes.data(), bytes.size());
    sub.metadata() = whole.metadata();
    vs::writeMrc(sub, d.file("dense.mrc"));
    EXPECT_EQ(readFile(d / name), readFile(d / "dense.mrc"));
    expectSameVolume(vs::readVolume(d.file(name)), sub);
  }
  EXPECT_EQ(d.entries().size(), 4u);  // three maps and dense.mrc: no temporaries
}

TEST(Mrc, OrientedGridsLabelsAndFractionsAreRefusedAndLeaveNoFile) {
  TempDir d;
  vs::Grid g = testGrid();
  const double c = std::cos(0.3), s = std::sin(0.3);
  g.directions = vs::Mat3(vs::Vec3(c, s, 0), vs::Vec3(-s, c, 0), vs::Vec3(0, 0, 1));
  const vs::Volume v = rampVolume(vs::DType::Float32, g);
  expectError([&] { vs::writeVolume(v, d.file("o.mrc")); }, {"o.mrc", "oriented", ".nrrd"});
  auto sink = vs::outputSink(d.file("o.map"));
  expectError([&] { sink->begin(g, g.box(), vs::DType::UInt8, {}); }, {"o.map", "oriented"});
  expectError([&] { vs::outputFormat(d.file("l.mrc"), vs::VolumeContent::Labels); },
              {"l.mrc", "not labels", ".nrrd"});
  expectError([&] { vs::outputFormat(d.file("f.map"), vs::VolumeContent::Fractions); },
              {"f.map", "fractions"});
  EXPECT_TRUE(d.entries().empty());
}

// A hand-made foreign map: `mode`, big- or little-endian, file axes mapped by
// `map`, the samples given in file order.
std::string foreignMap(std::int32_t mode, bool big, std::array<std::int32_t, 3> n,
                       std::array<std::int32_t, 3> map, std::array<std::int32_t, 3> start,
                       const std::string& samples) {
  std::string b(1024, '\0');
  auto i32 = [&](std::size_t o, std::int32_t v) {
    std::uint32_t u = std::uint32_t(v);
    if (big) u = __builtin_bswap32(u);
    put(b, o, u);
  };
  auto f32 = [&](std::size_t o, float v) { i32(o, std::bit_cast<std::int32_t>(v)); };
  for (int a = 0; a < 3; ++a) {
    i32(4 * a, n[a]);
    i32(16 + 4 * a, start[a]);
    i32(64 + 4 * a, map[a]);
  }
  // mx, my, mz and cella are per world axis x, y, z: voxel size 2, 3, 4.
  for (int c = 0; c < 3; ++c) {
    i32(28 + 4 * (map[c] - 1), n[c]);
    f32(40 + 4 * (map[c] - 1), float(n[c] * (map[c] + 1)));
  }
  i32(12, mode);
  b.replace(208, 4, "MAP ");
  b.replace(212, 4, big ? std::string("\x11\x11\0\0", 4) : std::string("\x44\x44\0\0", 4));
  return b + samples;
}

TEST(Mrc, ForeignMapsBigEndianPermutedAxesAndEveryRealModeRead) {
  TempDir d;
  const std::array<std::int32_t, 3> n{4, 3, 2};  // columns, rows, sections
  auto value = [](int c, int r, int s) { return c + 10 * r + 100 * s - 120; };
  for (bool big : {false, true})
    for (std::int32_t mode : {0, 1, 2, 12}) {
      SCOPED_TRACE(std::to_string(mode) + (big ? " big" : " little"));
      std::string samples;
      for (int s = 0; s < n[2]; ++s)
        for (int r = 0; r < n[1]; ++r)
          for (int c = 0; c < n[0]; ++c) {
            const int x = mode == 0 ? value(c, r, s) / 2 : value(c, r, s);
            if (mode == 0) {
              samples += char(std::int8_t(x));
            } else {
              std::uint32_t u = 0;
              int size = 2;
              if (mode == 1) {
                u = std::uint16_t(std::int16_t(x));
              } else if (mode == 2) {
                u = std::bit_cast<std::uint32_t>(float(x));
                size = 4;
              } else {  // float16 of a small integer: exact
                const float f = float(x);
                const std::uint32_t bits = std::bit_cast<std::uint32_t>(f);
                const std::uint32_t sign = (bits >> 16) & 0x8000u;
                const int e = int((bits >> 23) & 0xff) - 127 + 15;
                u = x == 0 ? 0 : sign | (std::uint32_t(e) << 10) | ((bits >> 13) & 0x3ffu);
              }
              for (int byte = 0; byte < size; ++byte)
                samples += char(big ? u >> (8 * (size - 1 - byte)) : u >> (8 * byte));
            }
          }
      // Columns along z, rows along x, sections along y; nstart places it.
      writeFile(d / "f.mrc", foreignMap(mode, big, n, {3, 1, 2}, {1, 2, 3}, samples));
      const vs::Volume v = vs::readVolume(d.file("f.mrc"));
      ASSERT_EQ(v.dtype(), vs::DType::Float32);
      EXPECT_EQ(v.grid().dims, (std::array<std::int64_t, 3>{3, 2, 4}));
      EXPECT_EQ(v.grid().spacing, vs::Vec3(2, 3, 4));
      // The world axis of columns (z) starts at nstart 1, rows (x) at 2, sections (y) at 3.
      EXPECT_EQ(v.grid().origin, vs::Vec3(2 * 2, 3 * 3, 1 * 4));
      for (int s = 0; s < n[2]; ++s)
        for (int r = 0; r < n[1]; ++r)
          for (int c = 0; c < n[0]; ++c) {
            const int want = mode == 0 ? value(c, r, s) / 2 : value(c, r, s);
            EXPECT_EQ(v.as<float>()[v.grid().linear(r, s, c)], float(want));
          }
      EXPECT_EQ(vs::readVolumeGrid(d.file("f.mrc")).grid.dims, v.grid().dims);
    }
}

TEST(Mrc, DamagedFilesAreErrorsNamingTheFile) {
  TempDir d;
  vs::writeMrc(rampVolume(vs::DType::UInt16, testGrid()), d.file("good.mrc"));
  const std::string good = readFile(d / "good.mrc");
  auto broken = [&](const std::string& name, auto&& edit) {
    std::string b = good;
    edit(b);
    writeFile(d / name, b);
    return d.file(name);
  };
  const std::string shortData = broken("short.mrc", [](std::string& b) { b.resize(b.size() - 1); });
  expectError([&] { vs::readVolume(shortData); }, {"short.mrc", "truncated data"});
  expectError([&] { vs::readVolumeGrid(shortData); }, {"short.mrc", "truncated data"});
  const std::string shortHeader = broken("head.mrc", [](std::string& b) { b.resize(500); });
  expectError([&] { vs::readVolume(shortHeader); }, {"head.mrc", "truncated header", "500"});
  const std::string complexMode =
      broken("complex.mrc", [](std::string& b) { put<std::int32_t>(b, 12, 4); });
  expectError([&] { vs::readVolume(complexMode); }, {"complex.mrc", "mode 4", "complex"});
  const std::string badMode =
      broken("mode.mrc", [](std::string& b) { put<std::int32_t>(b, 12, 99); });
  expectError([&] { vs::readVolume(badMode); }, {"mode.mrc", "mode 99"});
  const std::string notMap = broken("map.mrc", [](std::string& b) { b.replace(208, 4, "PAM "); });
  expectError([&] { vs::readVolume(notMap); }, {"map.mrc", "map field", "'PAM '"});
  const std::string huge = broken("huge.mrc", [](std::string& b) {
    for (int a = 0; a < 3; ++a) put<std::int32_t>(b, 4 * a, 2000000000);
  });
  expectError([&] { vs::readVolume(huge); }, {"huge.mrc", "truncated data", "2000000000"});
  const std::string negative =
      broken("neg.mrc", [](std::string& b) { put<std::int32_t>(b, 4, -5); });
  expectError([&] { vs::readVolume(negative); }, {"neg.mrc", "invalid dimensions"});
  const std::string axes = broken("axes.mrc", [](std::string& b) { put<std::int32_t>(b, 68, 1); });
  expectError([&] { vs::readVolume(axes); }, {"axes.mrc", "axis mapping", "1, 1, 3"});
  const std::string ext =
      broken("ext.mrc", [](std::string& b) { put<std::int32_t>(b, 92, 1 << 30); });
  expectError([&] { vs::readVolume(ext); }, {"ext.mrc", "nsymbt"});
  const std::string skew = broken("skew.mrc", [](std::string& b) { put<float>(b, 60, 120.f); });
  expectError([&] { vs::readVolume(skew); }, {"skew.mrc", "skewed"});
  expectError([&] { vs::readVolume(d.file("missing.mrc")); }, {"missing.mrc", "cannot open"});
}

#ifdef VOLSAMPLE_CLI
TEST(Mrc, TheCliWritesAndReadsMapsThroughTheRegistry) {
  TempDir d;
  writeFile(d / "s.json",
            R"({"grid": {"dims": [20, 16, 12], "spacing": 0.5, "origin": [1, -3, 0.25]},
      "objects": [{"type": "sphere", "center": [6, 1, 3], "radius": 2.5}]})");
  auto run = vs::test::runCli(d, "voxelize s.json -o s.mrc -q --dtype uint16");
  ASSERT_EQ(run.rc, 0) << run.err;
  const vs::Volume map = vs::readVolume(d.file("s.mrc"));
  EXPECT_EQ(map.dtype(), vs::DType::UInt16);
  EXPECT_EQ(map.grid().origin, vs::Vec3(1, -3, 0.25));
  EXPECT_EQ(map.metadata().at("volsample_model"), "distance");

  run = vs::test::runCli(d, "info s.mrc");
  ASSERT_EQ(run.rc, 0) << run.err;
  EXPECT_NE(run.out.find("20 x 16 x 12"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("origin:     (1, -3, 0.25)"), std::string::npos) << run.out;

  // --like a map: the same grid; a "volume" object reads the map back.
  writeFile(d / "t.json", R"({"grid": {"dims": [4, 4, 4]},
      "objects": [{"type": "sphere", "center": [6, 1, 3], "radius": 2.5}]})");
  run = vs::test::runCli(d, "voxelize t.json --like s.mrc -o t.map -q --dtype uint16");
  ASSERT_EQ(run.rc, 0) << run.err;
  EXPECT_EQ(readFile(d / "t.map"), readFile(d / "s.mrc"));
  writeFile(d / "v.json", R"({"grid": {"like": "s.mrc"},
      "objects": [{"type": "volume", "file": "s.mrc"}]})");
  run = vs::test::runCli(d, "voxelize v.json -o v.nrrd -q --dtype float32");
  ASSERT_EQ(run.rc, 0) << run.err;
  const vs::Volume v = vs::readVolume(d.file("v.nrrd"));
  EXPECT_EQ(v.grid().dims, map.grid().dims);
  double most = 0;
  for (std::size_t n = 0; n < std::size_t(v.grid().voxelCount()); ++n)
    most = std::max(most, std::abs(v.density(n) - map.density(n)));
  EXPECT_LT(most, 0.02);  // the volume object's own filter, not a copy

  run = vs::test::runCli(d, "slice s.mrc -o s.png");
  EXPECT_EQ(run.rc, 0) << run.err;

  writeFile(d / "w.xyz", "2\nwater-ish\nO 0 0 0\nH 0.96 0 0\n");
  run = vs::test::runCli(d, "molecule w.xyz -o w.map --spacing 0.25");
  ASSERT_EQ(run.rc, 0) << run.err;
  const vs::Volume m = vs::readVolume(d.file("w.map"));
  EXPECT_EQ(m.dtype(), vs::DType::Float32);
  EXPECT_GT(m.grid().voxelCount(), 1000);
}
#endif

}  // namespace
