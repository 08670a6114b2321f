// Sampled data rendered and read (docs/SAMPLED.md; paper Sec. 3, Figs. 7, 8):
// the molecule generator, the element table and XYZ reader, direct volume
// rendering and bad input through the command line.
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
