// File I/O: NIfTI-1 and NIfTI-2 placement, scaling and bad files; reading any volume by format.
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

using vs::test::expectError;
using vs::test::expectSameVolume;
using vs::test::readFile;
using vs::test::TempDir;
using vs::test::writeFile;
using vs::test::writeNifti;

void truncateFile(const std::string& path, std::size_t keep) {
  writeFile(path, readFile(path).substr(0, keep));
}
}  // namespace

namespace {

// 4 x 3 x 2 int16 image with value i + 10 j + 100 k.
constexpr int kNx = 4, kNy = 3, kNz = 2;
int niftiValue(int i, int j, int k) { return i + 10 * j + 100 * k; }

nifti_1_header baseHeader1() { return vs::test::int16Header1(kNx, kNy, kNz); }

std::string int16Data() { return vs::test::int16Samples(kNx, kNy, kNz, niftiValue); }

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
