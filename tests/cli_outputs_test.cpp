// `volsample voxelize` outputs as a user meets them: the format follows the
// extension of -o (NRRD, NIfTI, OpenVDB) and every reader takes every one;
// `--region` writes the block of the whole grid's result; bad extensions and
// regions fail with one line and leave no file.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "test_support.h"
#include "volsample/io/volume_formats.h"

namespace vs {
namespace {

#ifndef VOLSAMPLE_CLI
#error "VOLSAMPLE_CLI must name the built volsample binary"
#endif

using test::CliRun;
using test::listing;
using test::TempDir;
using test::writeFile;

const char* kScene = R"({
  "grid": {"dims": [40, 36, 30], "origin": [0.5, -1.0, 2.0], "spacing": [1.0, 0.75, 1.25]},
  "objects": [
    {"type": "sphere", "center": [20, 12, 20], "radius": 9},
    {"type": "box", "min": [3, 2, 4], "max": [14, 20, 30]},
    {"type": "torus", "center": [28, 14, 22], "axis": [0.3, 1, 0.2], "major": 8, "minor": 2.5}
  ]
})";

std::size_t lines(const std::string& s) {
  return std::size_t(std::count(s.begin(), s.end(), '\n'));
}

using test::blockBytes;

std::vector<std::uint8_t> bytes(const Volume& v) {
  return std::vector<std::uint8_t>(v.data(), v.data() + v.byteSize());
}

TEST(CliOutputs, EveryExtensionWritesItsFormatAndEveryReaderReadsIt) {
  TempDir d;
  writeFile(d / "s.json", kScene);
  for (const char* dtype : {"uint8", "uint16", "float32"}) {
    SCOPED_TRACE(dtype);
    std::vector<Volume> vols;
    for (const char* ext : {"nrrd", "nii", "nii.gz", "vdb", "zarr", "ome.zarr"}) {
      const std::string out = std::string("v-") + dtype + "." + ext;
      const CliRun r =
          test::runCli(d, "voxelize s.json -q --dtype " + std::string(dtype) + " -o " + out);
      ASSERT_EQ(r.rc, 0) << ext << ": " << r.err;
      vols.push_back(readVolume(d.file(out)));
      // The other commands read it too.
      const CliRun info = test::runCli(d, "info " + out);
      EXPECT_EQ(info.rc, 0) << info.err;
      EXPECT_NE(info.out.find("40 x 36 x 30"), std::string::npos) << info.out;
      EXPECT_EQ(test::runCli(d, "slice " + out + " -o " + out + ".png").rc, 0);
    }
    for (std::size_t f = 1; f < vols.size(); ++f) {
      EXPECT_EQ(vols[f].dtype(), vols[0].dtype()) << f;
      EXPECT_EQ(vols[f].grid().dims, vols[0].grid().dims);
      for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(vols[f].grid().origin[a], vols[0].grid().origin[a], 1e-9) << f;
        EXPECT_NEAR(vols[f].grid().spacing[a], vols[0].grid().spacing[a], 1e-9) << f;
      }
      EXPECT_TRUE(bytes(vols[f]) == bytes(vols[0])) << "format " << f << " differs from NRRD";
      EXPECT_EQ(vols[f].metadata().at("volsample_object2_type"), "torus") << f;
    }
  }
}

TEST(CliOutputs, RegionIsTheBlockOfTheWholeVolumeInEveryFormat) {
  TempDir d;
  writeFile(d / "s.json", kScene);
  ASSERT_EQ(test::runCli(d, "voxelize s.json -q -o whole.nrrd").rc, 0);
  const Volume whole = readVolume(d.file("whole.nrrd"));
  const IndexBox b{{7, 3, 11}, {33, 36, 19}};
  for (const char* ext : {"nrrd", "nii.gz", "vdb"}) {
    const std::string out = std::string("part.") + ext;
    const CliRun r = test::runCli(d, "voxelize s.json -q --region 7 3 11 33 36 19 -o " + out);
    ASSERT_EQ(r.rc, 0) << r.err;
    const Volume part = readVolume(d.file(out));
    EXPECT_EQ(part.grid().dims, b.dims()) << ext;
    EXPECT_TRUE(bytes(part) == blockBytes(whole, b)) << ext;
    const Vec3 want = whole.grid().worldFromIndex(7, 3, 11);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(part.grid().origin[a], want[a], 1e-9) << ext;
  }
}

TEST(CliOutputs, PreviewComesFromTheOutputInEveryFormat) {
  TempDir d;
  writeFile(d / "s.json", kScene);
  for (const char* ext : {"nrrd", "vdb"}) {
    const CliRun r = test::runCli(d, std::string("voxelize s.json -q --preview p.png -o o.") + ext);
    ASSERT_EQ(r.rc, 0) << r.err;
    const CliRun s = test::runCli(d, std::string("slice o.") + ext + " -o want.png");
    ASSERT_EQ(s.rc, 0) << s.err;
    EXPECT_EQ(test::readFile(d / "p.png"), test::readFile(d / "want.png")) << ext;
  }
}

TEST(CliOutputs, UnknownExtensionsAndBadRegionsFailCleanly) {
  TempDir d;
  writeFile(d / "s.json", kScene);
  const std::set<std::string> before = listing(d.work());
  struct Case {
    std::string args;
    std::vector<std::string> needles;
  };
  const Case cases[] = {
      {"voxelize s.json -o out.vtk", {"out.vtk", ".nrrd", ".nii.gz", ".vdb"}},
      {"voxelize s.json -o out", {"out", ".nrrd"}},
      {"voxelize s.json -o out.vtk --preview p.png", {"out.vtk", ".vdb"}},
      {"voxelize s.json -o o.nrrd --region 0 0 0 41 36 30", {"s.json", "--region", "40, 36, 30"}},
      {"voxelize s.json -o o.vdb --region 5 5 5 5 9 9", {"--region"}},
      {"voxelize s.json -o o.nrrd --region -1 0 0 4 4 4", {"--region"}},
      {"voxelize s.json -o o.nrrd --region 1 2 3", {"--region"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const CliRun r = test::runCli(d, c.args);
    EXPECT_NE(r.rc, 0);
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    for (const std::string& n : c.needles) EXPECT_NE(r.err.find(n), std::string::npos) << r.err;
    EXPECT_EQ(listing(d.work()), before) << "a failed run left a file";
  }
}

TEST(CliOutputs, StatsSayWhereTheTimeGoes) {
  TempDir d;
  writeFile(d / "s.json", kScene);
  const CliRun r = test::runCli(d, "voxelize s.json -q --stats -o o.vdb");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find("voxelized 3 objects in "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("wrote o.vdb (40 x 36 x 30 uint8) in "), std::string::npos) << r.err;
}

}  // namespace
}  // namespace vs
