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

vs::Scene sceneIn(const TempDir& d, const std::string& json) {
  return vs::parseScene(json, "scene.json", d.path());
}

template <class F>
void expectError(F&& f, const std::vector<std::string>& needles) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const vs::Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    for (const auto& n : needles)
      EXPECT_NE(msg.find(n), std::string::npos) << n << " not in: " << msg;
  }
}

// --- NIfTI files made by hand (tests/nifti_files.h) ----------------------------

// 5 x 4 x 3 int16 image, value 1 + i + 10 j + 100 k (all distinct, none zero).
constexpr int kNx = 5, kNy = 4, kNz = 3;
int value(int i, int j, int k) { return 1 + i + 10 * j + 100 * k; }

nifti_1_header header() { return vs::test::int16Header1(kNx, kNy, kNz); }

std::string int16Data() { return vs::test::int16Samples(kNx, kNy, kNz, value); }

void writeNifti(const std::string& path, const nifti_1_header& h, const std::string& data) {
  std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
  bytes += std::string(4, '\0');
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

// --- The molecule generator -------------------------------------------------------

TEST(SampledMolecule, GaussianAtomsCarryTheirElectronsAndAreThreadIndependent) {
  TempDir d;
  writeFile(d.file("w.xyz"), "3\nwater\nO 0 0 0\nH 0.757 0.586 0\nH -0.757 0.586 0\n");
  const auto atoms = vs::readXyz(d.file("w.xyz"));
  ASSERT_EQ(atoms.size(), 3u);
  vs::MoleculeOptions o;
  o.spacing = 0.1;
  o.threads = 1;
  const vs::Volume a = vs::moleculeDensity(atoms, o);
  o.threads = 2;
  const vs::Volume b = vs::moleculeDensity(atoms, o);
  ASSERT_EQ(a.byteSize(), b.byteSize());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.byteSize()), 0);
  double sum = 0, peak = 0;
  for (std::size_t n = 0; n < std::size_t(a.grid().voxelCount()); ++n) {
    sum += a.as<float>()[n];
    peak = std::max(peak, double(a.as<float>()[n]));
  }
  EXPECT_NEAR(sum * 0.001, 10.0, 0.05);  // 8 + 1 + 1 electrons
  const double sO = 1.52 / 3;
  EXPECT_NEAR(peak, 8 * std::pow(2 * vs::kPi * sO * sO, -1.5), 0.05 * peak);

  writeFile(d.file("bad.xyz"), "4\nshort\nO 0 0 0\n");
  expectError([&] { vs::readXyz(d.file("bad.xyz")); }, {"bad.xyz", "4 atoms", "lists 1"});
  writeFile(d.file("el.xyz"), "1\n\nXx 0 0 0\n");
  expectError([&] { vs::readXyz(d.file("el.xyz")); }, {"el.xyz:3", "unknown element 'Xx'"});
}

TEST(SampledAtoms, OneElementTableAndOneXyzReaderForMoleculesAndSpheres) {
  TempDir d;
  // The table: case-insensitive symbols, Z and Bondi radii (Ca, Fe: Mantina).
  ASSERT_NE(vs::findElement("cl"), nullptr);
  EXPECT_EQ(vs::findElement("Cl")->atomicNumber, 17);
  EXPECT_EQ(vs::findElement("CL")->vanDerWaalsRadius, 1.75);
  EXPECT_EQ(vs::findElement("fe")->vanDerWaalsRadius, 1.94);
  EXPECT_EQ(vs::findElement("U")->atomicNumber, 92);
  EXPECT_EQ(vs::findElement("Xx"), nullptr);
  EXPECT_EQ(vs::findElement(""), nullptr);
  // The reader keeps each atom's line; blank lines, CRLF and extra columns are fine.
  writeFile(d.file("a.xyz"), "2\r\ncomment\r\n\r\nC 1 +2 3e0 extra\r\nxx -1 0 0.5\r\n");
  const std::vector<vs::Atom> atoms = vs::readXyzAtoms(d.file("a.xyz"));
  ASSERT_EQ(atoms.size(), 2u);
  EXPECT_EQ(atoms[0].element, "C");
  EXPECT_EQ(atoms[0].position, Vec3(1, 2, 3));
  EXPECT_EQ(atoms[0].line, 4u);
  EXPECT_EQ(atoms[1].element, "xx");  // not checked by the reader itself
  EXPECT_EQ(atoms[1].line, 5u);
  expectError([&] { vs::readXyz(d.file("a.xyz")); }, {"a.xyz:5", "unknown element 'xx'"});
  writeFile(d.file("n.xyz"), "1\n\nC 0 nan 0\n");
  expectError([&] { vs::readXyzAtoms(d.file("n.xyz")); },
              {"n.xyz:3", "expected 'element x y z', got 'C 0 nan 0'"});
  expectError([&] { vs::readXyzAtoms(d.file("missing.xyz")); }, {"missing.xyz: cannot open"});
}

// --- Direct volume rendering -------------------------------------------------------

// A float32 NRRD of n^3 samples, all `v`, with voxel (0, 0, 0) at `origin`.
void writeBlock(const std::string& path, int n, float v, const Vec3& origin) {
  vs::Grid g;
  g.dims = {n, n, n};
  g.origin = origin;
  vs::Volume vol(g, vs::DType::Float32);
  std::fill(vol.as<float>(), vol.as<float>() + g.voxelCount(), v);
  vs::writeNrrd(vol, path);
}

vs::RenderOutput renderScene(const vs::Scene& s, int threads = 0) {
  vs::RenderInputs in = vs::renderInputsFromScene(s, "scene");
  in.settings.threads = threads;
  in.model = s.model;
  in.filter = s.filter;
  return vs::render(in);
}

Vec3 pixel(const vs::RenderOutput& o, int x, int y) {
  const std::size_t i = (std::size_t(y) * std::size_t(o.width) + std::size_t(x)) * 3;
  return Vec3(o.color[i], o.color[i + 1], o.color[i + 2]);
}

TEST(SampledDvr, FrontToBackCompositingFollowsTheOpacityLawAndStopsEarly) {
  TempDir d;
  writeBlock(d.file("slab.nrrd"), 20, 1.0f, Vec3(0.0));  // density 1 for z in [0, 19]
  auto scene = [&](const std::string& extra) {
    return sceneIn(d, R"({"grid": {"dims": [24, 24, 24], "origin": [-2, -2, -2]},
      "objects": [{"type": "volume", "file": "slab.nrrd", "window": [0, 1]}],
      "camera": {"type": "orthographic", "eye": [9.5, 9.5, 50], "look_at": [9.5, 9.5, 0],
                 "up": [0, 1, 0], "width": 4},
      "render": {"mode": "dvr", "width": 4, "height": 4, "step": 0.5, "volume_shading": "none",
                 "transfer_function": [{"value": 0.99, "color": [1, 0.5, 0.25], "opacity": 0},
                                       {"value": 1, "color": [1, 0.5, 0.25], "opacity": 0.1}])" +
                          extra + "}}");
  };
  const vs::RenderOutput full = renderScene(scene(R"(, "opacity_cutoff": 1)"));
  // 39 samples (z = 19, 18.5, ..., 0) of opacity 0.1 per voxel, each corrected to half a voxel.
  const double want = 1.0 - std::pow(0.9, 19.5);
  EXPECT_NEAR(pixel(full, 1, 2).x, want, 1e-5);
  EXPECT_NEAR(pixel(full, 1, 2).y, 0.5 * want, 1e-5);
  const vs::RenderOutput early = renderScene(scene(R"(, "opacity_cutoff": 0.5)"));
  EXPECT_GE(pixel(early, 1, 2).x, 0.5);
  EXPECT_LT(pixel(early, 1, 2).x, 0.5 + 0.1);
  EXPECT_LT(early.stats.samples, full.stats.samples * 2 / 3);  // rays stopped early
  // Empty-space skipping skips only transparent samples: the same image.
  const vs::RenderOutput noskip =
      renderScene(scene(R"(, "opacity_cutoff": 1, "skip_empty": false)"));
  EXPECT_EQ(noskip.color, full.color);
  EXPECT_GT(noskip.stats.samples, full.stats.samples);
}

TEST(SampledDvr, AMirrorShowsTheScanAndThreadsDoNotChangeTheImage) {
  TempDir d;
  // An opaque red block on the path of the rays reflected by a floor mirror
  // seen at 45 degrees (orthographic, so every pixel's reflection is parallel).
  writeBlock(d.file("blob.nrrd"), 9, 1.0f, Vec3(14, 28, 14));
  auto scene = [&](double reflectivity) {
    return sceneIn(d, R"({"grid": {"dims": [64, 64, 40]},
      "objects": [{"type": "volume", "file": "blob.nrrd", "window": [0, 1]},
                  {"type": "box", "min": [2, 2, 1], "max": [62, 62, 4], "material":
                   {"color": [0.5, 0.5, 0.5], "reflectivity": )" +
                          std::to_string(reflectivity) + R"(}}],
      "camera": {"type": "orthographic", "eye": [74.4, 32, 46.4], "look_at": [32, 32, 4],
                 "up": [0, 0, 1], "width": 6},
      "lights": [{"type": "directional", "direction": [0, 0, -1]}],
      "render": {"mode": "dvr", "width": 8, "height": 8, "volume_shading": "none",
                 "transfer_function": [{"value": 0.4, "color": [1, 0, 0], "opacity": 0},
                                       {"value": 0.5, "color": [1, 0, 0], "opacity": 1}]}})");
  };
  const vs::RenderOutput mirror = renderScene(scene(0.9), 1);
  const vs::RenderOutput plain = renderScene(scene(0.0), 1);
  const Vec3 m = pixel(mirror, 4, 4), p = pixel(plain, 4, 4);
  EXPECT_GT(m.x - m.y, 0.5) << m.x << " " << m.y;             // the red scan, in the mirror
  EXPECT_LT(std::abs(p.x - p.y), 0.02) << p.x << " " << p.y;  // grey floor
  EXPECT_GT(mirror.stats.reflectionRays, 0u);
  EXPECT_EQ(renderScene(scene(0.9), 2).color, mirror.color);
  EXPECT_FALSE(std::isnan(mirror.position[(4 * 8 + 4) * 3]));  // the AOV has the floor hit
}

TEST(SampledDvr, BadTransferFunctionsAndKeysNameTheKeyPath) {
  using nlohmann::json;
  expectError(
      [] {
        vs::parseDvrSettings(json::parse(R"({"transfer_function": [
      {"value": 0.5}, {"value": 0.5}]})"));
      },
      {"render.transfer_function[1].value", "must increase"});
  expectError(
      [] {
        vs::parseDvrSettings(json::parse(R"({"transfer_function": [
      {"value": 0.5, "alpha": 1}]})"));
      },
      {"render.transfer_function[0].alpha", "unknown key"});
  expectError(
      [] {
        vs::parseDvrSettings(json::parse(R"({"transfer_function": [
      {"value": 0.5, "opacity": 2}]})"));
      },
      {"render.transfer_function[0].opacity", "[0, 1]"});
  expectError([] { vs::parseDvrSettings(json::parse(R"({"volume_shading": "flat"})")); },
              {"render.volume_shading"});
  expectError(
      [] {
        vs::parseRenderSettings(json::parse(R"({"mode": "surface",
      "transfer_function": []})"));
      },
      {"render.transfer_function"});
  const vs::TransferFunction tf({{0.2, Vec3(1), 0}, {0.4, Vec3(1), 0}, {0.6, Vec3(1), 0.5}});
  EXPECT_EQ(tf.transparentBelow(), 0.4);
  Vec3 c;
  double a;
  tf.evaluate(0.5, c, a);
  EXPECT_DOUBLE_EQ(a, 0.25);
}

// --- Bad input through the command line: one line, non-zero, no output ------------

using vs::test::CliRun;

CliRun cli(const TempDir& d, const std::string& args) { return vs::test::runCli(d, args); }

std::set<std::string> listing(const TempDir& d) { return vs::test::listing(d.path()); }

TEST(SampledBadInput, DamagedFilesAndBadKeysFailWithOneLineAndNoOutput) {
  TempDir d;
  nifti_1_header h = header();
  writeNifti(d.file("ok.nii"), h, int16Data());
  writeNifti(d.file("short.nii"), h, int16Data().substr(0, 50));  // truncated data
  nifti_1_header inconsistent = header();
  inconsistent.dim[2] = 0;  // a 3D image with an empty axis
  writeNifti(d.file("incons.nii"), inconsistent, int16Data());
  nifti_1_header fh = header();
  fh.datatype = DT_FLOAT32;
  fh.bitpix = 32;
  std::string fdata;
  for (int n = 0; n < kNx * kNy * kNz; ++n) {
    const float v = n == 7 ? std::nanf("") : float(n);
    fdata.append(reinterpret_cast<const char*>(&v), 4);
  }
  writeNifti(d.file("nan.nii"), fh, fdata);
  writeFile(d.file("bad.nrrd"),
            "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n" +
                std::string(10, 'x'));  // 10 of 64 bytes
  writeFile(d.file("dims.nrrd"),
            "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4\nencoding: raw\n\n" +
                std::string(16, 'x'));  // sizes disagree with dimension
  writeFile(d.file("c60.xyz"), "2\n\nC 0 0 0\n");

  auto scene = [&](const std::string& name, const std::string& obj,
                   const std::string& grid = R"({"dims": [8, 8, 8]})") {
    writeFile(d.file(name), R"({"grid": )" + grid + R"(, "objects": [)" + obj + "]}");
  };
  scene("trunc.json", R"({"type": "volume", "file": "short.nii"})");
  scene("incons.json", R"({"type": "volume", "file": "incons.nii"})");
  scene("nan.json", R"({"type": "volume", "file": "nan.nii"})");
  scene("nrrd.json", R"({"type": "csg", "op": "union", "children": [
                          {"type": "volume", "file": "bad.nrrd"}]})");
  scene("dims.json", R"({"type": "volume", "file": "dims.nrrd"})");
  scene("missing.json", R"({"type": "volume", "file": "nope.nii.gz"})");
  scene("win.json", R"({"type": "volume", "file": "ok.nii", "window": [5, 1]})");
  scene("pct.json", R"({"type": "volume", "file": "ok.nii", "window": {"percentiles": [5, 120]}})");
  scene("wkey.json", R"({"type": "volume", "file": "ok.nii", "window": {"lvl": 3}})");
  scene("interp.json", R"({"type": "volume", "file": "ok.nii", "interpolation": "sinc"})");
  scene("key.json", R"({"type": "volume", "file": "ok.nii", "colour": 1})");
  scene("from.json", R"({"type": "volume", "file": "ok.nii"})", R"({"from": "head"})");
  scene("alg.json", R"({"type": "csg", "op": "union", "algebra": "fuzzy", "children": [
                          {"type": "volume", "file": "ok.nii"}]})");

  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"voxelize trunc.json -o out.nrrd",
       {"trunc.json", "objects[0].file", "short.nii", "truncated"}},
      {"voxelize incons.json -o out.nrrd",
       {"incons.json", "objects[0].file", "incons.nii", "dim[2] = 0"}},
      {"voxelize nan.json -o out.nrrd", {"nan.json", "nan.nii", "sample (2, 1, 0)", "nan"}},
      {"voxelize nrrd.json -o out.nrrd", {"nrrd.json", "objects[0].children[0].file", "bad.nrrd"}},
      {"voxelize dims.json -o out.nrrd", {"dims.json", "objects[0].file", "dims.nrrd", "sizes"}},
      {"voxelize missing.json -o out.nrrd", {"missing.json", "objects[0].file", "nope.nii.gz"}},
      {"voxelize win.json -o out.nrrd", {"win.json", "objects[0].window", "hi must exceed lo"}},
      {"voxelize pct.json -o out.nrrd", {"pct.json", "objects[0].window.percentiles"}},
      {"voxelize wkey.json -o out.nrrd", {"wkey.json", "objects[0].window.lvl", "unknown key"}},
      {"voxelize interp.json -o out.nrrd", {"interp.json", "objects[0].interpolation", "sinc"}},
      {"voxelize key.json -o out.nrrd", {"key.json", "objects[0].colour", "unknown key"}},
      {"voxelize from.json -o out.nrrd", {"from.json", "grid.from", "'head'"}},
      {"voxelize alg.json -o out.nrrd", {"alg.json", "objects[0].algebra", "fuzzy"}},
      {"molecule c60.xyz -o out.nrrd", {"c60.xyz", "2 atoms", "lists 1"}},
  };
  const auto before = listing(d);
  for (const auto& [args, needles] : cases) {
    SCOPED_TRACE(args);
    const CliRun r = cli(d, args);
    EXPECT_NE(r.rc, 0);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const auto& n : needles)
      EXPECT_NE(r.err.find(n), std::string::npos) << n << " in " << r.err;
    EXPECT_EQ(listing(d), before) << "a failed run left a file";
    fs::remove(d.file("out.nrrd"));
  }
  // The generator documents its options and defaults.
  const std::string help = d.file("help.txt");
  ASSERT_EQ(std::system(("'" VOLSAMPLE_CLI "' molecule --help > '" + help + "'").c_str()), 0);
  const std::string helpText = readFile(help);
  fs::remove(help);
  for (const char* o : {"--spacing", "--margin", "--sigma-scale", "--threads", "--encoding"}) {
    const auto p = helpText.find(o);
    ASSERT_NE(p, std::string::npos) << o;
    EXPECT_NE(helpText.substr(p, helpText.find("\n  -", p) - p).find("Default"), std::string::npos)
        << o;
  }
  // And the good file works, straight onto its own grid.
  scene("good.json", R"({"type": "volume", "name": "scan", "file": "ok.nii"})",
        R"({"from": "scan"})");
  EXPECT_EQ(cli(d, "voxelize good.json -o out.nrrd").rc, 0);
  const vs::Volume out = vs::readNrrd(d.file("out.nrrd"));
  EXPECT_EQ(out.grid().dims, (std::array<std::int64_t, 3>{kNx, kNy, kNz}));
  EXPECT_EQ(out.grid().spacing, Vec3(2, 3, 4));
  // Automatic window min..max = 1..(value of the last voxel).
  EXPECT_EQ(out.as<std::uint8_t>()[0], 0);
  EXPECT_EQ(out.as<std::uint8_t>()[std::size_t(out.grid().voxelCount() - 1)], 255);
}

}  // namespace
