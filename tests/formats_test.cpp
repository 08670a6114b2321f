// The volume format registry (io/volume_formats.h) and the formats it adds:
// NIfTI-1 output (io/nifti.h), OpenVDB input, output and the sparse sink
// (io/vdb.h). Every written file is read back equal; the formats' own Python
// readers (nibabel, pyopenvdb) check placement and values when installed.
#include <gtest/gtest.h>
#include <oneapi/tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/core/volume.h"
#include "volsample/io/nifti.h"
#include "volsample/io/vdb.h"
#include "volsample/io/volume_formats.h"
#include "volsample/sampled/dataset.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

using vs::test::readFile;
using vs::test::TempDir;
using vs::test::writeFile;

using vs::test::expectError;

// Spacing and origin that float32 cannot hold exactly: a round trip through
// the NIfTI header's float fields alone would move them.
using vs::test::oddGrid;

// A ball of density: 0 outside, full inside, partial values in a shell, so
// the VDB has empty blocks, full tiles and leaves.
vs::Volume ballVolume(vs::DType dtype, const vs::Grid& g, vs::Vec3 centre, double radius) {
  vs::Volume v(g, dtype);
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const double r = glm::length(vs::Vec3(double(i), double(j), double(k)) - centre);
        const float d = float(std::clamp(radius - r + 0.5, 0.0, 1.0));
        const std::size_t n = g.linear(i, j, k);
        switch (dtype) {
          case vs::DType::UInt8:
            v.as<std::uint8_t>()[n] = vs::quantizeU8(d);
            break;
          case vs::DType::UInt16:
            v.as<std::uint16_t>()[n] = vs::quantizeU16(d);
            break;
          case vs::DType::Float32:
            v.as<float>()[n] = d;
            break;
        }
      }
  return v;
}

std::map<std::string, std::string> sampleMetadata() {
  return {{"volsample_model", "distance"},
          {"volsample_filter", "bartlett"},
          {"volsample_object0_threshold", "0.5"},
          {"volsample_object0_name", "a name with spaces, a \\ and a\nline break"}};
}

void expectSameVolume(const vs::Volume& got, const vs::Volume& want, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(got.dtype(), want.dtype());
  EXPECT_EQ(got.grid().dims, want.grid().dims);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(got.grid().origin[a], want.grid().origin[a]) << "axis " << a;
    EXPECT_EQ(got.grid().spacing[a], want.grid().spacing[a]) << "axis " << a;
  }
  ASSERT_EQ(got.byteSize(), want.byteSize());
  EXPECT_EQ(std::memcmp(got.data(), want.data(), got.byteSize()), 0) << "samples differ";
  EXPECT_EQ(got.metadata(), want.metadata());
}

using vs::test::kDTypes;

// ---------------------------------------------------------------- Python readers

bool pythonHas(const std::string& module) {
  const std::string cmd = "/usr/bin/python3 -c 'import " + module + "' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

// Runs a Python script with arguments; returns its stdout, and its exit status in rc.
std::string runPython(const TempDir& dir, const std::string& script, const std::string& args,
                      int& rc) {
  const std::string file = dir.file("check.py");
  writeFile(file, script);
  const std::string cmd = "/usr/bin/python3 '" + file + "' " + args + " 2>&1";
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) {
    rc = -1;
    return "";
  }
  std::string out;
  char buf[4096];
  std::size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, got);
  const int status = pclose(p);
  rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

std::vector<double> numbers(const std::string& text) {
  std::istringstream in(text);
  std::vector<double> out;
  double v;
  while (in >> v) out.push_back(v);
  return out;
}

}  // namespace

// ==================================================================== registry

TEST(VolumeFormats, FindsFormatsByTheLongestExtensionIgnoringCase) {
  ASSERT_NE(vs::findVolumeFormat("a/b.NII.GZ"), nullptr);
  EXPECT_EQ(vs::findVolumeFormat("a/b.NII.GZ")->name, "NIfTI-1");
  EXPECT_EQ(vs::findVolumeFormat("x.nrrd")->name, "NRRD");
  EXPECT_EQ(vs::findVolumeFormat("x.Vdb")->name, "OpenVDB");
  EXPECT_EQ(vs::findVolumeFormat("x.hdr")->write, nullptr);  // read only
  EXPECT_EQ(vs::findVolumeFormat("x.gz"), nullptr);
  EXPECT_EQ(vs::findVolumeFormat("x.nii.gzip"), nullptr);
  EXPECT_EQ(&vs::outputFormat("x.vdb"), vs::findVolumeFormat("y.vdb"));
  for (const vs::VolumeFormat& f : vs::volumeFormats()) {
    EXPECT_TRUE(f.read) << f.name;
    for (const std::string& e : f.extensions) EXPECT_EQ(vs::findVolumeFormat("v" + e), &f) << e;
  }
}

TEST(VolumeFormats, UnknownOrReadOnlyOutputIsRefusedListingTheWritableOnesAndMakesNoFile) {
  TempDir dir;
  const vs::Volume v = ballVolume(vs::DType::UInt8, oddGrid(), vs::Vec3(9, 7, 5), 4);
  const std::vector<std::string> listed = {"unknown output format", ".nrrd", ".nii", ".nii.gz",
                                           ".vdb"};
  auto with = [&](const std::string& path) {
    std::vector<std::string> parts = {path};
    parts.insert(parts.end(), listed.begin(), listed.end());
    return parts;
  };
  expectError([&] { vs::outputFormat(dir.file("out.xyz")); }, with(dir.file("out.xyz")));
  expectError([&] { vs::writeVolume(v, dir.file("out.vtk")); }, with(dir.file("out.vtk")));
  expectError([&] { vs::outputSink(dir.file("out.raw")); }, with(dir.file("out.raw")));
  expectError([&] { vs::writeVolume(v, dir.file("out.hdr")); },
              {"out.hdr", "read-only", ".nii.gz", ".vdb"});
  EXPECT_TRUE(dir.entries().empty()) << dir.entries().front();
  // Reading lists every readable extension.
  expectError([&] { vs::readVolume(dir.file("in.vtk")); },
              {"in.vtk", "unknown volume format", ".nrrd", ".hdr", ".vdb"});
}

TEST(VolumeFormats, EveryWritableFormatRoundTripsEveryDTypeExactly) {
  TempDir dir;
  // Every extension of every writable format of the registry (a new format is
  // tested here without editing this test).
  std::vector<std::string> extensions;
  for (const vs::VolumeFormat& f : vs::volumeFormats())
    if (f.write) extensions.insert(extensions.end(), f.extensions.begin(), f.extensions.end());
  EXPECT_GE(extensions.size(), 4u);  // .nrrd, .nii, .nii.gz, .vdb at least
  for (const std::string& ext : extensions)
    for (vs::DType t : kDTypes) {
      vs::Volume v = ballVolume(t, oddGrid(), vs::Vec3(9.3, 6.8, 5.1), 4.6);
      v.metadata() = sampleMetadata();
      const std::string path = dir.file(std::string("v_") + std::string(vs::dtypeName(t)) + ext);
      vs::writeVolume(v, path);
      expectSameVolume(vs::readVolume(path), v, path);
    }
  // Nothing but the outputs (no temporaries).
  EXPECT_EQ(dir.entries().size(), extensions.size() * std::size(kDTypes));
}

TEST(VolumeFormats, OutputSinkIsTheFormatsSinkOrADenseSinkWritingOnFinish) {
  TempDir dir;
  const vs::Grid g = oddGrid();
  auto vdb = vs::outputSink(dir.file("a.vdb"));
  EXPECT_NE(dynamic_cast<vs::VdbFileSink*>(vdb.get()), nullptr);
  EXPECT_EQ(vdb->slabDepth(), 8);

  auto nii = vs::outputSink(dir.file("a.nii.gz"));
  auto* dense = dynamic_cast<vs::DenseSink*>(nii.get());
  ASSERT_NE(dense, nullptr);
  dense->begin(g, g.box(), vs::DType::UInt16, {{"volsample_model", "exact"}});
  const vs::SlabView slab = dense->acquire(g.box());
  slab.as<std::uint16_t>()[g.linear(3, 4, 5)] = 40000;
  dense->commit(slab);
  EXPECT_TRUE(dir.entries().empty());  // written in finish(), not before
  dense->finish();
  const vs::Volume back = vs::readVolume(dir.file("a.nii.gz"));
  EXPECT_EQ(back.dtype(), vs::DType::UInt16);
  EXPECT_EQ(back.as<std::uint16_t>()[g.linear(3, 4, 5)], 40000);
  EXPECT_EQ(back.metadata().at("volsample_model"), "exact");
}

TEST(VolumeFormats, EachFormatOwnsItsWriteOptionsAndTheRegistryChecksThem) {
  TempDir dir;
  // Every option is declared by the format that reads it, once in the list.
  std::vector<std::string> keys;
  for (const vs::FormatOption& o : vs::formatOptions()) keys.push_back(o.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"encoding", "compression", "sform_code", "qform_code",
                                            "chunks"}));
  EXPECT_EQ(vs::findVolumeFormat("a.nrrd")->options.at(0).values,
            (std::vector<std::string>{"gzip", "raw"}));
  EXPECT_EQ(vs::findVolumeFormat("a.vdb")->options.size(), 1u);  // compression

  const vs::Volume v = ballVolume(vs::DType::UInt8, oddGrid(), vs::Vec3(9, 7, 5), 4);
  // NRRD reads "encoding"; NIfTI reads the codes and ignores "encoding".
  vs::VolumeWriteOptions o;
  o.format = {{"encoding", "raw"}, {"sform_code", "1"}, {"qform_code", "4"}};
  vs::writeVolume(v, dir.file("a.nrrd"), o);
  EXPECT_NE(readFile(dir / "a.nrrd").find("\nencoding: raw\n"), std::string::npos);
  vs::writeVolume(v, dir.file("a.nii"), o);
  const std::string nii = readFile(dir / "a.nii");
  std::int16_t qform = 0, sform = 0;
  std::memcpy(&qform, nii.data() + 252, 2);
  std::memcpy(&sform, nii.data() + 254, 2);
  EXPECT_EQ(qform, 4);
  EXPECT_EQ(sform, 1);
  // A NIfTI reference passes its codes on as write options.
  const vs::ReferenceGrid ref = vs::readVolumeGrid(dir.file("a.nii"));
  EXPECT_EQ(ref.writeOptions, (vs::FormatOptions{{"qform_code", "4"}, {"sform_code", "1"}}));
  EXPECT_TRUE(vs::readVolumeGrid(dir.file("a.nrrd")).writeOptions.empty());

  // Unknown keys and refused values fail before any file is written.
  vs::VolumeWriteOptions bad;
  bad.format = {{"zstd_level", "3"}};
  expectError([&] { vs::writeVolume(v, dir.file("b.nrrd"), bad); },
              {"unknown volume format option \"zstd_level\"",
               "encoding, compression, sform_code, qform_code or chunks"});
  bad.format = {{"encoding", "zip"}};
  expectError([&] { vs::outputSink(dir.file("b.nii"), bad); },
              {"encoding must be \"gzip\" or \"raw\" (got \"zip\")"});
  bad.format = {{"sform_code", "one"}};
  expectError([&] { vs::writeVolume(v, dir.file("b.nrrd"), bad); },
              {"sform_code must be an integer (got \"one\")"});
  EXPECT_EQ(dir.entries().size(), 2u);
}

// ==================================================================== NIfTI

TEST(NiftiWriter, HeaderHoldsTheAffineScalingCodesAndOurExtension) {
  TempDir dir;
  vs::Volume v = ballVolume(vs::DType::UInt8, oddGrid(), vs::Vec3(9, 7, 5), 4);
  v.metadata() = sampleMetadata();
  vs::writeNifti(v, dir.file("a.nii"), {.sformCode = 1, .qformCode = 4});
  const std::string bytes = readFile(dir / "a.nii");
  ASSERT_GE(bytes.size(), 352u);
  auto at = [&](std::size_t off, auto value) {
    std::memcpy(&value, bytes.data() + off, sizeof value);
    return value;
  };
  EXPECT_EQ(at(0, std::int32_t()), 348);
  EXPECT_EQ(bytes.substr(344, 4), std::string("n+1\0", 4));
  const float voxOffset = at(108, float());
  EXPECT_EQ(std::fmod(voxOffset, 16.f), 0.f);
  EXPECT_GT(voxOffset, 352.f);  // the extension
  EXPECT_EQ(bytes.size(), std::size_t(voxOffset) + v.byteSize());
  EXPECT_EQ(at(112, float()), float(1.0 / 255.0));  // scl_slope
  EXPECT_EQ(at(252, std::int16_t()), 4);            // qform_code
  EXPECT_EQ(at(254, std::int16_t()), 1);            // sform_code
  EXPECT_EQ(bytes[348], 1);                         // extensions follow
  EXPECT_EQ(at(356, std::int32_t()), 6);            // NIFTI_ECODE_COMMENT
  EXPECT_NE(bytes.find("volsample_"), std::string::npos);

  // The reader's float path gives D; the default keeps nothing of our dtype.
  const vs::NiftiVolume scaled = vs::readNifti(dir.file("a.nii"));
  EXPECT_EQ(scaled.volume.dtype(), vs::DType::Float32);
  EXPECT_EQ(scaled.transformSource, "sform");
  const std::size_t c = v.grid().linear(9, 7, 5);
  EXPECT_NEAR(scaled.volume.as<float>()[c], 1.0, 1e-6);

  expectError([&] { vs::writeNifti(v, dir.file("b.nii"), {.sformCode = 9}); },
              {"b.nii", "sform/qform code 9"});
  v.metadata()["bad=key"] = "x";
  expectError([&] { vs::writeNifti(v, dir.file("c.nii.gz")); }, {"c.nii.gz", "bad=key"});
  EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(NiftiWriter, NibabelSeesDAtTheGridsWorldPositions) {
  if (!pythonHas("nibabel")) GTEST_SKIP() << "python3-nibabel is not installed";
  TempDir dir;
  for (vs::DType t : kDTypes) {
    const vs::Grid g = oddGrid();
    const vs::Volume v = ballVolume(t, g, vs::Vec3(9.3, 6.8, 5.1), 4.6);
    const std::string path =
        dir.file(std::string("n_") + std::string(vs::dtypeName(t)) + ".nii.gz");
    vs::writeVolume(v, path);
    // Prints: the sform affine, the qform affine (16 each), the codes, then
    // D and the world position of voxel (i, j, k) from the affine.
    int rc = 0;
    const std::string out = runPython(dir, R"(
import sys, nibabel, numpy as np
img = nibabel.load(sys.argv[1])
hdr = img.header
print(*img.affine.ravel())
print(*hdr.get_qform().ravel())
print(int(hdr['sform_code']), int(hdr['qform_code']))
d = img.get_fdata()
i, j, k = (int(x) for x in sys.argv[2:5])
print(d.shape[0], d.shape[1], d.shape[2], d[i, j, k])
print(*nibabel.affines.apply_affine(img.affine, [i, j, k]))
)",
                                      "'" + path + "' 14 7 5", rc);
    ASSERT_EQ(rc, 0) << out;
    const std::vector<double> n = numbers(out);
    ASSERT_EQ(n.size(), 16u + 16u + 2u + 4u + 3u) << out;
    const double want[16] = {g.spacing.x, 0, 0,           g.origin.x, 0, g.spacing.y, 0, g.origin.y,
                             0,           0, g.spacing.z, g.origin.z, 0, 0,           0, 1};
    for (int e = 0; e < 16; ++e) {
      EXPECT_NEAR(n[std::size_t(e)], want[e], 1e-5 * (1 + std::abs(want[e]))) << "sform " << e;
      EXPECT_NEAR(n[16 + std::size_t(e)], want[e], 1e-5 * (1 + std::abs(want[e]))) << "qform " << e;
    }
    EXPECT_EQ(n[32], 2);  // NIFTI_XFORM_ALIGNED_ANAT, both
    EXPECT_EQ(n[33], 2);
    EXPECT_EQ(n[34], 19);
    EXPECT_EQ(n[35], 14);
    EXPECT_EQ(n[36], 11);
    EXPECT_NEAR(n[37], v.density(14, 7, 5), 1e-6) << vs::dtypeName(t);
    EXPECT_GT(n[37], 0.0);
    EXPECT_LT(n[37], 1.0);  // a partial voxel: the scaling is what matters
    const vs::Vec3 w = g.worldFromIndex(14, 7, 5);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(n[38 + std::size_t(a)], w[a], 1e-5);
  }
}

TEST(NiftiWriter, DamagedGzipInputsNameTheFile) {
  TempDir dir;
  const vs::Volume v =
      ballVolume(vs::DType::UInt8, oddGrid({40, 40, 40}), vs::Vec3(20, 20, 20), 15);
  const std::string path = dir.file("t.nii.gz");
  vs::writeVolume(v, path);
  const std::string good = readFile(path);
  writeFile(path, good.substr(0, good.size() / 2));
  expectError([&] { vs::readVolume(path); }, {path, "truncated gzip"});
  writeFile(path, good.substr(0, good.size() - 4));  // the trailer's length cut off
  expectError([&] { vs::readVolume(path); }, {path, "gzip"});
  std::string corrupt = good;
  for (std::size_t i = 40; i < 80; ++i) corrupt[i] = char(corrupt[i] ^ 0x5a);
  writeFile(path, corrupt);
  expectError([&] { vs::readVolume(path); }, {path});
}

// ==================================================================== OpenVDB

TEST(VdbFiles, PyopenvdbSeesTheDensityGridActiveVoxelsTilesAndTransform) {
  if (!pythonHas("pyopenvdb")) GTEST_SKIP() << "python3-openvdb is not installed";
  TempDir dir;
  vs::Grid g = oddGrid({48, 40, 44});
  g.spacing = vs::Vec3(0.5, 0.5, 0.5);  // uniform: pyopenvdb's voxelSize is one number per axis
  vs::Volume v = ballVolume(vs::DType::UInt8, g, vs::Vec3(23.5, 19.2, 21.7), 17.0);
  v.metadata() = sampleMetadata();
  const std::string path = dir.file("ball.vdb");
  vs::writeVolume(v, path);
  std::size_t nonzero = 0;
  for (std::size_t n = 0; n < v.byteSize(); ++n) nonzero += v.data()[n] != 0;

  int rc = 0;
  const std::string out = runPython(dir, R"(
import sys, pyopenvdb as vdb
grids = vdb.readAllGridMetadata(sys.argv[1])
g = vdb.read(sys.argv[1], 'density')
print(len(grids), g.name == 'density', g.gridClass == 'fog volume', g.background)
print(g.activeVoxelCount(), g.activeLeafVoxelCount())
a = g.getConstAccessor()
i, j, k = (int(x) for x in sys.argv[2:5])
print(a.getValue((i, j, k)), int(a.isValueOn((i, j, k))), a.getValue((0, 0, 0)), int(a.isValueOn((0, 0, 0))))
print(*g.transform.indexToWorld((i, j, k)))
print(g.transform.typeName)
print(g['volsample_model'] == 'distance', g['volsample_dtype'], g['volsample_dims'])
)",
                                    "'" + path + "' 30 19 21", rc);
  ASSERT_EQ(rc, 0) << out;
  std::istringstream in(out);
  int gridCount = 0, isDensity = 0, isFog = 0;
  double background = -1;
  std::string t;
  in >> gridCount >> t;
  isDensity = t == "True";
  in >> t;
  isFog = t == "True";
  in >> background;
  EXPECT_EQ(gridCount, 1);
  EXPECT_TRUE(isDensity) << out;
  EXPECT_TRUE(isFog) << out;
  EXPECT_EQ(background, 0.0);
  std::size_t active = 0, leafActive = 0;
  in >> active >> leafActive;
  EXPECT_EQ(active, nonzero);     // tiles count their voxels
  EXPECT_LT(leafActive, active);  // the interior is tiles, not leaves
  double value = -1, outside = -1;
  int on = 0, outsideOn = 1;
  in >> value >> on >> outside >> outsideOn;
  EXPECT_NEAR(value, v.density(30, 19, 21), 1e-7);
  EXPECT_GT(value, 0.0);
  EXPECT_EQ(on, 1);
  EXPECT_EQ(outside, 0.0);
  EXPECT_EQ(outsideOn, 0);
  const vs::Vec3 w = g.worldFromIndex(30, 19, 21);
  for (int a = 0; a < 3; ++a) {
    double x = 0;
    in >> x;
    EXPECT_NEAR(x, w[a], 1e-9) << "axis " << a;
  }
  std::string mapType, model, dtype, dims;
  in >> mapType;
  EXPECT_EQ(mapType, "UniformScaleTranslateMap");
  in >> model >> dtype;
  std::getline(in, dims);
  EXPECT_EQ(model, "True");
  EXPECT_EQ(dtype, "uint8");
  EXPECT_EQ(dims, " 48 40 44");
}

TEST(VdbFiles, ForeignGridsReadAsTheirActiveBoundingBox) {
  if (!pythonHas("pyopenvdb")) GTEST_SKIP() << "python3-openvdb is not installed";
  TempDir dir;
  int rc = 0;
  const std::string out = runPython(dir, R"(
import sys, pyopenvdb as vdb
d = sys.argv[1]
g = vdb.FloatGrid()
g.name = 'smoke'
g.transform = vdb.createLinearTransform(voxelSize=0.5)
a = g.getAccessor()
a.setValueOn((5, 6, 7), 0.25)
a.setValueOn((8, 6, 9), -2.0)
m = vdb.Vec3SGrid()
m.name = 'velocity'
vdb.write(d + '/foreign.vdb', grids=[m, g])
vdb.write(d + '/vectors.vdb', grids=[m])
big = vdb.FloatGrid()
big['volsample_dims'] = '100000 100000 100000'
big['volsample_dtype'] = 'float32'
vdb.write(d + '/huge.vdb', grids=[big])
)",
                                    "'" + dir.path().string() + "'", rc);
  ASSERT_EQ(rc, 0) << out;
  const vs::Volume v = vs::readVolume(dir.file("foreign.vdb"));
  EXPECT_EQ(v.dtype(), vs::DType::Float32);
  EXPECT_EQ(v.grid().dims, (std::array<std::int64_t, 3>{4, 1, 3}));
  EXPECT_EQ(v.grid().origin, vs::Vec3(2.5, 3.0, 3.5));  // index (5, 6, 7)
  EXPECT_EQ(v.grid().spacing, vs::Vec3(0.5));
  EXPECT_EQ(v.as<float>()[v.grid().linear(0, 0, 0)], 0.25f);
  EXPECT_EQ(v.as<float>()[v.grid().linear(3, 0, 2)], -2.0f);  // raw values stay
  EXPECT_EQ(v.as<float>()[v.grid().linear(1, 0, 1)], 0.0f);
  expectError([&] { vs::readVolume(dir.file("vectors.vdb")); },
              {"vectors.vdb", "no FloatGrid", "velocity"});
  expectError([&] { vs::readVolume(dir.file("huge.vdb")); }, {"huge.vdb", "100000x100000x100000"});
}

TEST(VdbFiles, TruncatedCorruptOrMissingFilesNameTheFile) {
  TempDir dir;
  const vs::Volume v =
      ballVolume(vs::DType::UInt16, oddGrid({40, 36, 30}), vs::Vec3(20, 18, 15), 12);
  const std::string path = dir.file("t.vdb");
  vs::writeVolume(v, path);
  const std::string good = readFile(path);
  ASSERT_GT(good.size(), 200u);
  for (std::size_t keep : {std::size_t(0), std::size_t(7), std::size_t(60), good.size() / 3,
                           good.size() / 2, good.size() - 9, good.size() - 1}) {
    SCOPED_TRACE(keep);
    writeFile(path, good.substr(0, keep));
    expectError([&] { vs::readVolume(path); }, {path});
  }
  writeFile(path, "not an OpenVDB file at all, just some text that is long enough to look");
  expectError([&] { vs::readVolume(path); }, {path});
  expectError([&] { vs::readVolume(dir.file("missing.vdb")); }, {"missing.vdb", "cannot open"});
  // A damaged grid header (the metadata and transform right after the file
  // header) is refused, not read as garbage.
  std::string corrupt = good;
  for (std::size_t i = 40; i < 200; ++i) corrupt[i] = char(corrupt[i] ^ 0xa5);
  writeFile(path, corrupt);
  expectError([&] { vs::readVolume(path); }, {path});
}

// The module writes the leaves' buffers in parallel batches of 16,384 leaves
// (vdb_openvdb.cpp, ParallelWriteTree): more leaves than one batch, written on
// one thread and on three, give the same file but for the header's random
// UUID (36 characters from byte 21), and read back as the volume.
TEST(VdbFiles, ParallelLeafBuffersGiveTheSameFileForAnyThreadCount) {
  TempDir dir;
  vs::Grid g;
  g.dims = {272, 256, 128};  // 34 x 32 x 16 = 17,408 leaves, none constant
  vs::Volume v(g, vs::DType::UInt8);
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        v.as<std::uint8_t>()[g.linear(i, j, k)] = std::uint8_t(1 + (i * 7 + j * 3 + k) % 250);
  for (int threads : {1, 3}) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    vs::writeVdb(v, dir.file("t" + std::to_string(threads) + ".vdb"));
  }
  std::string one = readFile(dir / "t1.vdb"), three = readFile(dir / "t3.vdb");
  ASSERT_EQ(one.size(), three.size());
  ASSERT_GT(one.size(), 57u);
  one.replace(21, 36, 36, '-');
  three.replace(21, 36, 36, '-');
  EXPECT_TRUE(one == three);
  expectSameVolume(vs::readVolume(dir.file("t3.vdb")), v, "3 threads");
}

TEST(VdbFiles, ReservedMetadataKeysAreRefusedAndLeaveNoFile) {
  TempDir dir;
  vs::Volume v = ballVolume(vs::DType::UInt8, oddGrid(), vs::Vec3(9, 7, 5), 4);
  v.metadata()["class"] = "level set";
  expectError([&] { vs::writeVdb(v, dir.file("r.vdb")); }, {"r.vdb", "'class'", "reserved"});
  // The sink refuses them in begin(), before any voxel is computed.
  vs::VdbFileSink sink(dir.file("s.vdb"));
  expectError(
      [&] {
        sink.begin(v.grid(), v.grid().box(), v.dtype(), {{"name", "x"}});
      },
      {"s.vdb", "'name'", "reserved"});
  EXPECT_TRUE(dir.entries().empty());
}

// Feeds the sink by hand, slab by slab, as the voxelizer does, and compares
// the file with writeVdb of the same dense block.
TEST(VdbFileSink, SlabBySlabEqualsWriteVdbOfTheDenseRegion) {
  TempDir dir;
  vs::Grid g;
  g.dims = {53, 41, 47};
  g.origin = vs::Vec3(-1.25, 3.5, 0.1);
  g.spacing = vs::Vec3(0.25, 0.3, 0.2);
  // A region whose lo is not on a leaf boundary and whose size is not a multiple of 8.
  const vs::IndexBox region{{3, 5, 2}, {50, 38, 45}};
  for (vs::DType t : kDTypes)
    for (std::int64_t depth : {std::int64_t(0), std::int64_t(5), std::int64_t(3)}) {
      SCOPED_TRACE(std::string(vs::dtypeName(t)) + " depth " + std::to_string(depth));
      const vs::Grid sub = g.subGrid(region);
      vs::Volume dense = ballVolume(t, sub, vs::Vec3(22.4, 16.3, 20.8), 15.2);
      const std::map<std::string, std::string> md = sampleMetadata();
      dense.metadata() = md;

      vs::VdbFileSink sink(dir.file("sink.vdb"));
      sink.begin(g, region, t, md);
      // depth 0: what the sink asks for (8); 5 and 3 split leaves across slabs.
      const std::int64_t step = depth == 0 ? sink.slabDepth() : depth;
      ASSERT_EQ(sink.slabDepth(), 8);
      const std::size_t es = vs::dtypeSize(t);
      for (std::int64_t z = region.lo[2]; z < region.hi[2]; z += step) {
        vs::IndexBox box = region;
        box.lo[2] = z;
        box.hi[2] = std::min(region.hi[2], z + step);
        const vs::SlabView slab = sink.acquire(box);
        ASSERT_EQ(slab.box, box);
        const std::size_t bytes = std::size_t(box.voxelCount()) * es;
        for (std::size_t n = 0; n < bytes; ++n) ASSERT_EQ(slab.data[n], 0) << "not zero-filled";
        // The slab's planes are contiguous planes of the dense region.
        std::memcpy(slab.data,
                    dense.data() +
                        std::size_t(z - region.lo[2]) * std::size_t(sub.dims[0] * sub.dims[1]) * es,
                    bytes);
        sink.commit(slab);
      }
      EXPECT_TRUE(std::filesystem::exists(dir / "sink.vdb") == false);  // only in finish()
      sink.finish();
      vs::writeVdb(dense, dir.file("dense.vdb"));

      const vs::Volume fromSink = vs::readVolume(dir.file("sink.vdb"));
      expectSameVolume(fromSink, dense, "sink");
      expectSameVolume(vs::readVolume(dir.file("dense.vdb")), dense, "writeVdb");
      // The same sparse tree: same size on disk within the header's UUID.
      EXPECT_EQ(std::filesystem::file_size(dir / "sink.vdb"),
                std::filesystem::file_size(dir / "dense.vdb"));
      std::filesystem::remove(dir / "sink.vdb");
    }
  vs::VdbFileSink sink(dir.file("bad.vdb"));
  sink.begin(g, region, vs::DType::UInt8, {});
  vs::IndexBox outside = region;
  outside.hi[0] += 1;
  expectError([&] { sink.acquire(outside); }, {"bad.vdb", "outside the region"});
}

TEST(VdbFileSink, VoxelizerIntoTheSinkEqualsTheDenseVoxelization) {
  TempDir dir;
  const vs::Scene scene = vs::parseScene(R"({
    "grid": { "dims": [45, 38, 41], "origin": [-1.3, 0.4, 0.25], "spacing": [1, 1, 1.1] },
    "objects": [
      { "type": "sphere", "center": [20, 18, 20], "radius": 13 },
      { "type": "box", "min": [6, 6, 6], "max": [16, 30, 14], "rotate": [10, 0, 25] }
    ]
  })",
                                         "sink");
  vs::VoxelizeOptions opt;
  opt.region = vs::IndexBox{{2, 1, 3}, {44, 37, 40}};
  vs::VoxelizeResult dense = vs::voxelize(scene.grid, scene.objects, opt);
  auto sink = vs::outputSink(dir.file("s.vdb"));
  const vs::VoxelizeSummary summary = vs::voxelizeToSink(scene.grid, scene.objects, opt, *sink);
  dense.volume.metadata() = summary.metadata;
  const vs::Volume back = vs::readVolume(dir.file("s.vdb"));
  expectSameVolume(back, dense.volume, "voxelizer");
  EXPECT_EQ(back.metadata().at("volsample_model"), "distance");

  // And a volume object can use it (sampled/dataset.h reads through the registry).
  const vs::Dataset d = vs::loadDataset(dir.file("s.vdb"));
  EXPECT_EQ(d.dims, back.grid().dims);
  EXPECT_EQ(d.transformSource, "vdb");
  ASSERT_TRUE(d.storedRange);
  EXPECT_EQ(d.storedRange->second, 255.0);
}
