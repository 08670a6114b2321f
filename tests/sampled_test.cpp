// Sampled data with voxelized geometry (docs/SAMPLED.md; paper Sec. 3,
// Figs. 7, 8): volume objects from NIfTI and NRRD, placement, resampling,
// windowing, matte-volume CSG, the dataset's own grid, the molecule generator
// and bad input. Every file is made here; nothing needs data from outside the repository.
#include <gtest/gtest.h>
#include <nifti/nifti1.h>
#include <sys/wait.h>
#include <zlib.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "nifti_files.h"
#include "sampled_support.h"
#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/io/nrrd.h"
#include "volsample/render/dvr.h"
#include "volsample/render/light.h"
#include "volsample/render/material.h"
#include "volsample/sampled/atoms.h"
#include "volsample/sampled/dataset.h"
#include "volsample/sampled/field.h"
#include "volsample/sampled/molecule.h"
#include "volsample/sampled/sampled_shape.h"
#include "volsample/sampled/window.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/transformed.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

namespace fs = std::filesystem;
using vs::Vec3;

using vs::test::readFile;
using vs::test::TempDir;
using vs::test::writeFile;
using vs::test::writeNifti;

using namespace vs::test::sampled;

void setSform(nifti_1_header& h, std::array<float, 4> x, std::array<float, 4> y,
              std::array<float, 4> z) {
  h.sform_code = NIFTI_XFORM_ALIGNED_ANAT;
  std::memcpy(h.srow_x, x.data(), sizeof h.srow_x);
  std::memcpy(h.srow_y, y.data(), sizeof h.srow_y);
  std::memcpy(h.srow_z, z.data(), sizeof h.srow_z);
}

// A volume object over `file`, windowed so raw value v becomes v / 1000, with
// nearest-sample lookup (so a voxel's value names the voxel).
vs::SampledFieldPtr loadField(const TempDir& d, const std::string& file,
                              const std::string& extra = "") {
  const vs::Scene s = sceneIn(d, R"({"grid": {"dims": [4, 4, 4]}, "objects": [
      {"type": "volume", "file": ")" +
                                     file + R"(", "window": [0, 1000],
       "interpolation": "nearest")" + extra +
                                     "}]}");
  EXPECT_EQ(s.objects.size(), 1u);
  return std::static_pointer_cast<const vs::SampledField>(*s.objects.at(0).sampledField());
}

// File voxel (i, j, k) must be found at `world`.
void expectVoxelAt(const vs::SampledField& f, int i, int j, int k, const Vec3& world) {
  EXPECT_FLOAT_EQ(f.at(world), float(value(i, j, k)) / 1000.0f)
      << "voxel " << i << " " << j << " " << k << " at " << world.x << " " << world.y << " "
      << world.z;
}

TEST(SampledPlacement, QformOnly) {
  TempDir d;
  nifti_1_header h = header();
  h.qform_code = NIFTI_XFORM_SCANNER_ANAT;
  h.qoffset_x = 5, h.qoffset_y = 6, h.qoffset_z = 7;
  writeNifti(d.file("q.nii.gz"), h, int16Data());
  const auto f = loadField(d, "q.nii.gz");
  expectVoxelAt(*f, 1, 2, 1, Vec3(7, 12, 11));
  expectVoxelAt(*f, 4, 3, 2, Vec3(13, 15, 15));
  EXPECT_EQ(f->at(Vec3(5 - 2, 6, 7)), 0.0f);  // one voxel before the first: outside
}

TEST(SampledPlacement, SformOnlyWithFlippedAxisAndBothWhereSformWins) {
  TempDir d;
  nifti_1_header h = header();
  setSform(h, {-2, 0, 0, 50}, {0, 3, 0, -6}, {0, 0, -4, 1});  // i along -x, k along -z
  writeNifti(d.file("s.nii"), h, int16Data());
  const auto s = loadField(d, "s.nii");
  for (int i = 0; i < kNx; ++i) expectVoxelAt(*s, i, 2, 1, Vec3(50 - 2 * i, 0, -3));
  expectVoxelAt(*s, 0, 0, 2, Vec3(50, -6, -7));

  h.qform_code = NIFTI_XFORM_SCANNER_ANAT;  // a qform elsewhere: the sform still decides
  h.qoffset_x = 1000;
  writeNifti(d.file("b.nii"), h, int16Data());
  const auto b = loadField(d, "b.nii");
  expectVoxelAt(*b, 3, 1, 2, Vec3(44, -3, -7));
}

TEST(SampledPlacement, RotatedQformAndSceneTransform) {
  TempDir d;
  nifti_1_header h = header();
  h.qform_code = NIFTI_XFORM_SCANNER_ANAT;
  h.quatern_d = float(std::sqrt(0.5));  // 90 degrees about z: i along +y, j along -x
  h.qoffset_x = 1, h.qoffset_y = 2, h.qoffset_z = 3;
  writeNifti(d.file("r.nii"), h, int16Data());
  const auto r = loadField(d, "r.nii");
  expectVoxelAt(*r, 2, 1, 1, Vec3(1 - 3, 2 + 4, 3 + 4));
  // Oblique data give an oriented grid: the scan's own lattice.
  const vs::Scene oblique = sceneIn(d, R"({"grid": {"from": "r"}, "objects": [{"type": "volume",
                   "name": "r", "file": "r.nii"}]})");
  EXPECT_NEAR(glm::length(oblique.grid.worldFromIndex(2, 1, 1) - vs::Vec3(1 - 3, 2 + 4, 3 + 4)), 0,
              1e-5);
  EXPECT_FALSE(oblique.grid.axisAligned());

  // The scene's transform moves the data: translate, then a rotation about a pivot.
  nifti_1_header p = header();  // pixdim only: voxel (i, j, k) at (2i, 3j, 4k)
  writeNifti(d.file("p.nii"), p, int16Data());
  const auto t = loadField(d, "p.nii", R"(, "translate": [10, 0, -1])");
  expectVoxelAt(*t, 3, 2, 1, Vec3(16, 6, 3));
  const auto rz =
      loadField(d, "p.nii", R"(, "rotate": [0, 0, 90], "pivot": [0, 0, 0], "scale": 2)");
  expectVoxelAt(*rz, 3, 2, 1, Vec3(-12, 12, 8));  // (6, 6, 4) * 2, turned about z
  // The override replaces the file's geometry.
  const auto o = loadField(d, "r.nii", R"(, "origin": [-1, -1, -1], "spacing": 0.5)");
  expectVoxelAt(*o, 4, 3, 2, Vec3(1, 0.5, 0));
}

TEST(SampledPlacement, NrrdAndTheDatasetsOwnGridReproduceTheSamples) {
  TempDir d;
  vs::Grid g;
  g.dims = {7, 6, 5};
  g.origin = Vec3(-3, 1.5, 2);
  g.spacing = Vec3(0.5, 0.75, 1.25);
  vs::Volume v(g, vs::DType::UInt8);
  for (std::size_t n = 0; n < std::size_t(g.voxelCount()); ++n)
    v.as<std::uint8_t>()[n] = std::uint8_t((n * 37) % 256);
  vs::writeNrrd(v, d.file("v.nrrd"));
  const vs::Scene s = sceneIn(d, R"({"grid": {"from": "scan"}, "objects": [
      {"type": "volume", "name": "scan", "file": "v.nrrd", "interpolation": "cubic"}]})");
  EXPECT_EQ(s.grid.dims, g.dims);
  EXPECT_EQ(s.grid.origin, g.origin);
  EXPECT_EQ(s.grid.spacing, g.spacing);
  for (int threads : {1, 2}) {
    vs::VoxelizeOptions opt;
    opt.threads = threads;
    const vs::VoxelizeResult r = vs::voxelize(s.grid, s.objects, opt);
    // uint8 densities in, the automatic window [0, 255], on the lattice: the same bytes.
    EXPECT_EQ(std::memcmp(r.volume.data(), v.data(), v.byteSize()), 0) << threads;
  }
}

// --- Resampling -----------------------------------------------------------------

// A linear ramp in world coordinates, stored in a float32 NRRD.
double ramp(const Vec3& p) { return 0.3 + 0.01 * p.x - 0.02 * p.y + 0.015 * p.z; }

TEST(SampledResampling, TrilinearAndCubicReproduceALinearRampExactly) {
  TempDir d;
  vs::Grid g;
  g.dims = {12, 10, 9};
  g.origin = Vec3(-2, 1, 0.5);
  g.spacing = Vec3(1, 1.5, 0.75);
  vs::Volume v(g, vs::DType::Float32);
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        v.as<float>()[g.linear(i, j, k)] = float(ramp(g.worldFromIndex(i, j, k)));
  vs::writeNrrd(v, d.file("ramp.nrrd"));
  for (const char* interp : {"trilinear", "cubic"}) {
    SCOPED_TRACE(interp);
    // Another grid, offset and finer, inside the data (two samples in for the cubic).
    const vs::Scene s = sceneIn(d, std::string(R"({"grid": {"dims": [15, 11, 8],
        "origin": [0.13, 4.27, 2.11], "spacing": [0.41, 0.63, 0.37]}, "dtype": "float32",
        "objects": [{"type": "volume", "file": "ramp.nrrd", "window": [0, 1],
                     "interpolation": ")") +
                                       interp + R"("}]})");
    const vs::VoxelizeResult r =
        vs::voxelize(s.grid, s.objects, {vs::Model::Distance, {}, vs::DType::Float32});
    double worst = 0;
    for (std::int64_t k = 0; k < s.grid.dims[2]; ++k)
      for (std::int64_t j = 0; j < s.grid.dims[1]; ++j)
        for (std::int64_t i = 0; i < s.grid.dims[0]; ++i)
          worst = std::max(
              worst, std::abs(r.volume.density(i, j, k) - ramp(s.grid.worldFromIndex(i, j, k))));
    EXPECT_LT(worst, 2e-7);  // float32 rounding of the samples only
  }
  // Cubic is not trilinear: on a quadratic it is closer between samples.
  std::vector<float> q(20 * 3 * 3);
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 20; ++i) q[std::size_t(i + 20 * (j + 3 * k))] = float(i * i) / 400.0f;
  auto vals = std::make_shared<const std::vector<float>>(q);
  const vs::SampledField lin({20, 3, 3}, vals, glm::dmat4(1.0), vs::Interpolation::Trilinear);
  const vs::SampledField cub({20, 3, 3}, vals, glm::dmat4(1.0), vs::Interpolation::CatmullRom);
  const double truth = 10.5 * 10.5 / 400.0;
  EXPECT_LT(std::abs(cub.at(Vec3(10.5, 1, 1)) - truth), 1e-6);
  EXPECT_GT(std::abs(lin.at(Vec3(10.5, 1, 1)) - truth), 5e-4);
}

// --- Windowing ------------------------------------------------------------------

TEST(SampledWindow, RangeLevelWidthPercentilesAndAuto) {
  std::vector<float> v(100);
  for (int i = 0; i < 100; ++i) v[std::size_t(i)] = float(i);
  using K = vs::WindowSpec::Kind;
  auto win = [&](vs::WindowSpec s) { return vs::resolveWindow(s, v.data(), v.size()); };
  EXPECT_EQ(win({K::Range, 10, 20}), (std::pair<double, double>{10, 20}));
  EXPECT_EQ(win({K::LevelWidth, 40, 20}), (std::pair<double, double>{30, 50}));
  EXPECT_EQ(win({K::Auto}), (std::pair<double, double>{0, 99}));
  const auto p = win({K::Percentiles, 10, 90});
  EXPECT_NEAR(p.first, 9.9, 1e-9);  // numpy.percentile(range(100), 10)
  EXPECT_NEAR(p.second, 89.1, 1e-9);
  std::vector<float> z(v);
  for (int i = 0; i < 50; ++i) z[std::size_t(i)] = 0;  // half empty background
  vs::WindowSpec nz{K::Percentiles, 0, 100};
  nz.ignoreZero = true;
  EXPECT_EQ(vs::resolveWindow(nz, z.data(), z.size()), (std::pair<double, double>{50, 99}));
  std::vector<float> c(5, 0.25f);
  EXPECT_EQ(vs::resolveWindow({K::Auto}, c.data(), c.size()), (std::pair<double, double>{0, 1}));
  expectError(
      [&] {
        vs::resolveWindow({K::Percentiles, 50, 50}, v.data(), v.size());
      },
      {"percentiles"});
  std::vector<float> w{-5, 0, 5, 10, 15};
  vs::applyWindow(0, 10, w.data(), w.size());
  EXPECT_EQ(w, (std::vector<float>{0, 0, 0.5f, 1, 1}));
}

// --- Matte volumes ----------------------------------------------------------------

// A 16^3 random field (values in [0, 1], smooth enough to have structure).
void writeNoise(const std::string& path) {
  vs::Grid g;
  g.dims = {16, 16, 16};
  vs::Volume v(g, vs::DType::Float32);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  for (std::size_t n = 0; n < std::size_t(g.voxelCount()); ++n) v.as<float>()[n] = u(rng);
  vs::writeNrrd(v, path);
}

std::string mattes(const std::string& op, const std::string& a, const std::string& b,
                   const std::string& algebra = "minmax") {
  return R"({"type": "csg", "op": ")" + op + R"(", "algebra": ")" + algebra +
         R"(", "children": [)" + a + ", " + b + "]}";
}

TEST(SampledMatte, OperatorsStayInUnitRangeAndObeyTheIdentities) {
  TempDir d;
  writeNoise(d.file("n.nrrd"));
  const std::string vol = R"({"type": "volume", "file": "n.nrrd", "window": [0, 1]})";
  const std::string sph = R"({"type": "sphere", "center": [8, 7, 9], "radius": 5.5})";
  const std::string grid = R"("grid": {"dims": [20, 20, 20], "origin": [-2, -2, -2]}, )";
  std::string objs;
  for (const char* alg : {"minmax", "product"})
    for (const char* op : {"union", "intersection", "difference"})
      objs += (objs.empty() ? "" : ", ") + mattes(op, vol, sph, alg);
  objs += ", " + mattes("difference", sph, vol) + ", " + vol + ", " + sph;
  const vs::Scene s = sceneIn(d, "{" + grid + R"("objects": [)" + objs + "]}");
  auto tables = vs::Eq1Tables::forFilter(vs::Filter(s.filter));
  std::vector<std::unique_ptr<vs::ObjectDensity>> D;
  for (const vs::Object& o : s.objects)
    D.push_back(std::make_unique<vs::ObjectDensity>(o, vs::Model::Distance, tables, 1.0));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3, 19);
  int partial = 0;
  for (int t = 0; t < 3000; ++t) {
    const Vec3 p(u(rng), u(rng), u(rng));
    const double a = D[7]->at(p), b = D[8]->at(p);
    partial += a > 0.05 && a < 0.95 && b > 0.05 && b < 0.95;
    double v[7];
    for (int i = 0; i < 7; ++i) {
      v[i] = D[std::size_t(i)]->at(p);
      EXPECT_GE(v[i], 0.0);
      EXPECT_LE(v[i], 1.0);
    }
    EXPECT_FLOAT_EQ(v[0], std::max(a, b));
    EXPECT_FLOAT_EQ(v[1], std::min(a, b));
    EXPECT_FLOAT_EQ(v[2], std::min(a, 1 - b));
    EXPECT_NEAR(v[3], a + b - a * b, 1e-6);
    EXPECT_NEAR(v[4], a * b, 1e-6);
    EXPECT_NEAR(v[5], a * (1 - b), 1e-6);
    EXPECT_FLOAT_EQ(v[6], std::min(b, 1 - a));
    // De Morgan and the partition of a by b, in both algebras.
    EXPECT_NEAR(1 - v[0], std::min(1 - a, 1 - b), 1e-6);
    EXPECT_NEAR(v[4] + v[5], a, 1e-6);
    EXPECT_NEAR(v[3], v[4] + v[5] + b * (1 - a), 1e-6);  // a + b - ab as a partition
  }
  EXPECT_GT(partial, 100);  // the identities were tested on fractional values
}

// The culling bound of a volume is sound: wherever it is positive the field is
// exactly 0, under a rotated, scaled placement and every interpolation.
TEST(SampledMatte, TheVolumesDistanceBoundIsSound) {
  std::vector<float> v(6 * 5 * 4, 1.0f);
  auto vals = std::make_shared<const std::vector<float>>(v);
  glm::dmat4 m(1.0);
  const vs::Mat3 r = vs::rotationFromEulerDeg(Vec3(20, -35, 50)) * 1.7;
  for (int c = 0; c < 3; ++c) m[c] = glm::dvec4(r[c], 0.0);
  m[3] = glm::dvec4(3, -2, 5, 1);
  std::mt19937 rng(11);
  for (auto interp :
       {vs::Interpolation::Nearest, vs::Interpolation::Trilinear, vs::Interpolation::CatmullRom}) {
    const auto f = std::make_shared<const vs::SampledField>(std::array<std::int64_t, 3>{6, 5, 4},
                                                            vals, m, interp);
    const vs::SampledShape shape(f);
    const vs::Aabb b = shape.bounds();
    std::uniform_real_distribution<double> ux(b.lo.x - 3, b.hi.x + 3), uy(b.lo.y - 3, b.hi.y + 3),
        uz(b.lo.z - 3, b.hi.z + 3);
    int outside = 0, inside = 0;
    for (int t = 0; t < 20000; ++t) {
      const Vec3 p(ux(rng), uy(rng), uz(rng));
      const double d = shape.signedDistance(p);
      EXPECT_GE(d, 0.0);  // never "deep inside": a volume's bricks are never filled
      if (d > 0) {
        ++outside;
        EXPECT_EQ(f->at(p), 0.0f);
      } else if (f->at(p) > 0) {
        ++inside;
      }
    }
    EXPECT_GT(outside, 1000);
    EXPECT_GT(inside, 1000);
  }
}

// The voxelizer (brick culling, interior fill, runs) gives every voxel exactly
// the density of the tree: no brick of a volume is skipped or filled wrongly.
TEST(SampledMatte, VoxelizerAgreesWithTheTreeAtEveryVoxelUnderEveryModel) {
  TempDir d;
  writeNoise(d.file("n.nrrd"));
  const std::string vol = R"({"type": "volume", "file": "n.nrrd", "window": [0.2, 0.8],
                               "translate": [9, 1, 3]})";
  const std::string big = R"({"type": "sphere", "center": [16, 12, 12], "radius": 10})";
  const std::string box = R"({"type": "box", "min": [2, 2, 2], "max": [30, 20, 9]})";
  for (const std::string& tree :
       {mattes("difference", vol, big), mattes("difference", big, vol), mattes("union", big, vol),
        mattes("intersection", box, vol),
        mattes("difference", box, mattes("union", vol, big), "product")}) {
    const vs::Scene s =
        sceneIn(d, R"({"grid": {"dims": [40, 28, 26], "origin": [-4, -3, -1]}, "objects": [)" +
                       tree + "]}");
    for (vs::Model m :
         {vs::Model::Distance, vs::Model::Paper, vs::Model::Exact, vs::Model::Point}) {
      SCOPED_TRACE(std::string(vs::modelName(m)) + " " + tree);
      vs::VoxelizeOptions opt;
      opt.model = m;
      opt.dtype = vs::DType::Float32;
      const vs::VoxelizeResult r = vs::voxelize(s.grid, s.objects, opt);
      auto tables = vs::Eq1Tables::forFilter(vs::Filter(opt.filter));
      const vs::ObjectDensity D(s.objects[0], m, tables, 1.0);
      int bad = 0, fractional = 0;
      for (std::int64_t k = 0; k < s.grid.dims[2]; ++k)
        for (std::int64_t j = 0; j < s.grid.dims[1]; ++j)
          for (std::int64_t i = 0; i < s.grid.dims[0]; ++i) {
            const double want = std::clamp(D.at(s.grid.worldFromIndex(i, j, k)), 0.0, 1.0);
            const double got = r.volume.density(i, j, k);
            bad += std::abs(got - want) > 1e-6;
            fractional += got > 0.01 && got < 0.99;
          }
      EXPECT_EQ(bad, 0);
      EXPECT_GT(fractional, 100);
    }
  }
}

}  // namespace
