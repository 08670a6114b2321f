// The real `volsample` binary, run in a fresh temporary directory: good runs
// (files readable, options overriding the scene, help texts) and bad input,
// where every run must exit non-zero with exactly one line on stderr naming
// the problem and where, and leave no file behind (not even a temporary).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <zlib.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "nifti_files.h"
#include "test_support.h"
#include "volsample/io/nrrd.h"
#include "volsample/io/png.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {
namespace {

namespace fs = std::filesystem;

#ifndef VOLSAMPLE_CLI
#error "VOLSAMPLE_CLI must name the built volsample binary"
#endif

// test::TempDir: work/ is the CLI's working directory (and the one whose
// listing is checked), logs/ keeps its stdout and stderr.
using test::CliRun;
using test::listing;
using test::readFile;
using test::TempDir;
using test::writeFile;
CliRun cli(const TempDir& d, const std::string& args) { return test::runCli(d, args); }

std::string show(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : ", ") + x;
  return "{" + out + "}";
}

std::size_t lines(const std::string& s) {
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
}

// A failed run: non-zero status, exactly one line on stderr containing every
// needle, and the working directory exactly as it was.
void expectCleanFailure(const CliRun& r, const std::vector<std::string>& needles, const TempDir& d,
                        const std::set<std::string>& before) {
  EXPECT_NE(r.rc, 0);
  EXPECT_EQ(lines(r.err), 1u) << "stderr: " << r.err;
  EXPECT_TRUE(!r.err.empty() && r.err.back() == '\n') << "stderr: " << r.err;
  for (const std::string& n : needles)
    EXPECT_NE(r.err.find(n), std::string::npos) << "'" << n << "' missing from: " << r.err;
  EXPECT_EQ(show(listing(d.work())), show(before)) << "a failed run left files behind";
}

// A small scene: anisotropic spacing and an off-zero origin, so geometry
// mix-ups show. Voxel unit 0.5, so the filter reaches 1.5 world units.
const char* kScene = R"({
  "grid": { "dims": [20, 18, 16], "origin": [-1.5, 2, 0.25], "spacing": [1, 1.25, 0.5] },
  "model": "distance",
  "dtype": "uint8",
  "objects": [
    { "type": "sphere", "center": [8, 12, 4], "radius": 4 },
    { "type": "box", "min": [2, 4, 1], "max": [10, 10, 5] }
  ]
})";

// A 12^3 scene with the given objects (and extra top-level keys), for bad-input cases.
std::string sceneWith(const std::string& objects, const std::string& extra = "") {
  return R"({ "grid": { "dims": [12, 12, 12] }, )" + extra + R"("objects": [ )" + objects + " ] }";
}

// --- Good runs -------------------------------------------------------------------

TEST(CliVoxelize, WritesTheLibrarysVolumeAsNrrdAndAPreviewPng) {
  TempDir d;
  writeFile(d / "scene.json", kScene);
  const CliRun r = cli(d, "voxelize scene.json -o out.nrrd --preview prev.png");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(show(listing(d.work())), show({"out.nrrd", "prev.png", "scene.json"}));

  const Volume v = readNrrd((d / "out.nrrd").string());
  EXPECT_EQ(v.grid().dims, (std::array<std::int64_t, 3>{20, 18, 16}));
  EXPECT_EQ(v.grid().spacing, Vec3(1, 1.25, 0.5));
  EXPECT_EQ(v.grid().origin, Vec3(-1.5, 2, 0.25));
  EXPECT_EQ(v.dtype(), DType::UInt8);
  EXPECT_EQ(v.metadata().at("volsample_model"), "distance");
  EXPECT_EQ(v.metadata().at("volsample_objects"), "2");

  // The same densities as the library gives for the scene.
  const Scene scene = loadScene(d / "scene.json");
  VoxelizeOptions opt;
  opt.model = scene.model;
  opt.dtype = scene.dtype;
  opt.filter = scene.filter;
  const Volume lib = voxelize(scene.grid, scene.objects, opt).volume;
  ASSERT_EQ(v.byteSize(), lib.byteSize());
  EXPECT_EQ(std::memcmp(v.data(), lib.data(), v.byteSize()), 0);
  int full = 0, partial = 0;
  for (std::size_t i = 0; i < v.byteSize(); ++i) {
    full += v.data()[i] == 255;
    partial += v.data()[i] > 0 && v.data()[i] < 255;
  }
  EXPECT_GT(full, 50);
  EXPECT_GT(partial, 50);

  const Image png = readPng((d / "prev.png").string());
  EXPECT_EQ(png.width, 20);
  EXPECT_EQ(png.height, 18);
}

TEST(CliVoxelize, CommandLineOptionsOverrideTheScene) {
  TempDir d;
  writeFile(d / "scene.json", kScene);
  {
    ASSERT_EQ(cli(d, "voxelize scene.json -o point.nrrd --model point").rc, 0);
    const Volume v = readNrrd((d / "point.nrrd").string());
    EXPECT_EQ(v.metadata().at("volsample_model"), "point");
    int zeros = 0, full = 0, other = 0;
    for (std::size_t i = 0; i < v.byteSize(); ++i)
      (v.data()[i] == 0 ? zeros : v.data()[i] == 255 ? full : other)++;
    EXPECT_EQ(other, 0) << "point sampling gives only 0 and 255";
    EXPECT_GT(zeros, 100);
    EXPECT_GT(full, 100);
  }
  {
    ASSERT_EQ(cli(d, "voxelize scene.json -o f.nrrd --dtype float32").rc, 0);
    const Volume v = readNrrd((d / "f.nrrd").string());
    EXPECT_EQ(v.dtype(), DType::Float32);
    EXPECT_EQ(v.metadata().at("volsample_model"), "distance");  // from the scene
  }
  {
    const CliRun r = cli(d,
                         "voxelize scene.json -o p.nrrd --model paper --dtype uint16 --filter box "
                         "--radius 2 --threads 1 --encoding raw");
    ASSERT_EQ(r.rc, 0) << r.err;
    const Volume v = readNrrd((d / "p.nrrd").string());
    EXPECT_EQ(v.dtype(), DType::UInt16);
    EXPECT_EQ(v.metadata().at("volsample_model"), "paper");
    EXPECT_EQ(v.metadata().at("volsample_filter"), "box");
    EXPECT_EQ(std::stod(v.metadata().at("volsample_filter_radius")), 2.0);
    EXPECT_LT(std::stod(v.metadata().at("volsample_object0_threshold")), 0.5);  // a sphere
    EXPECT_NE(readFile(d / "p.nrrd").find("encoding: raw"), std::string::npos);
  }
  {
    // No options: the scene's model and dtype; and threads do not change the output.
    std::string s = kScene;
    s.replace(s.find("\"distance\""), 10, "\"paper\"");
    s.replace(s.find("\"uint8\""), 7, "\"uint16\"");
    writeFile(d / "paper.json", s);
    ASSERT_EQ(cli(d, "voxelize paper.json -o a.nrrd --threads 1").rc, 0);
    ASSERT_EQ(cli(d, "voxelize paper.json -o b.nrrd --threads 2").rc, 0);
    const Volume a = readNrrd((d / "a.nrrd").string());
    EXPECT_EQ(a.dtype(), DType::UInt16);
    EXPECT_EQ(a.metadata().at("volsample_model"), "paper");
    EXPECT_EQ(readFile(d / "a.nrrd"), readFile(d / "b.nrrd"));
  }
}

TEST(CliInfo, PrintsDimensionsSpacingOriginDtypeAndRange) {
  TempDir d;
  writeFile(d / "scene.json", kScene);
  ASSERT_EQ(cli(d, "voxelize scene.json -o out.nrrd").rc, 0);
  const CliRun r = cli(d, "info out.nrrd");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.err, "");
  auto line = [&](const std::string& key) {
    const auto p = r.out.find(key);
    if (p == std::string::npos) return std::string("<no " + key + " line>");
    return r.out.substr(p, r.out.find('\n', p) - p);
  };
  EXPECT_NE(line("dimensions").find("20 x 18 x 16"), std::string::npos) << r.out;
  EXPECT_NE(line("spacing").find("1 x 1.25 x 0.5"), std::string::npos) << r.out;
  EXPECT_NE(line("origin").find("-1.5, 2, 0.25"), std::string::npos) << r.out;
  EXPECT_NE(line("dtype").find("uint8"), std::string::npos) << r.out;
  EXPECT_NE(line("stored").find("min 0, max 255"), std::string::npos) << r.out;
  EXPECT_NE(line("density").find("min 0, max 1"), std::string::npos) << r.out;
  EXPECT_EQ(show(listing(d.work())), show({"out.nrrd", "scene.json"}));

  ASSERT_EQ(cli(d, "voxelize scene.json -o f.nrrd --dtype float32").rc, 0);
  const CliRun f = cli(d, "info f.nrrd");
  ASSERT_EQ(f.rc, 0);
  EXPECT_NE(f.out.find("float32"), std::string::npos) << f.out;
}

// A scan (a NIfTI file not written by volsample): info reports the sample
// type the file stores, not the float32 it was read as, and calls its values
// raw values: they are not densities until windowed (issue 18, item 8).
TEST(CliInfo, ReportsAScansStoredTypeAndRawValues) {
  TempDir d;
  constexpr int nx = 6, ny = 5, nz = 4;
  auto niftiBytes = [&](short datatype, short bitpix, auto value) {
    nifti_1_header h = test::int16Header1(nx, ny, nz);
    h.datatype = datatype;
    h.bitpix = bitpix;
    std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
    bytes += std::string(4, '\0');  // no extensions
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const auto v = value(i, j, k);
          bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
        }
    return bytes;
  };
  // uint8, gzipped as scans usually are: values 3 .. 3 + 5 + 40 + 150 = 198.
  const std::string u8 = niftiBytes(
      DT_UINT8, 8, [](int i, int j, int k) { return std::uint8_t(3 + i + 10 * j + 50 * k); });
  gzFile gz = gzopen((d / "scan.nii.gz").string().c_str(), "wb");
  ASSERT_NE(gz, nullptr);
  ASSERT_EQ(gzwrite(gz, u8.data(), unsigned(u8.size())), int(u8.size()));
  gzclose(gz);
  // int16 with negative values: -1000 .. -1000 + 5 + 4 * 20 + 3 * 300 = -15.
  writeFile(d / "ct.nii", niftiBytes(DT_INT16, 16, [](int i, int j, int k) {
              return std::int16_t(-1000 + i + 20 * j + 300 * k);
            }));

  struct Case {
    std::string file, type, range;
  };
  for (const Case& c : {Case{"scan.nii.gz", "uint8", "min 3, max 198"},
                        Case{"ct.nii", "int16", "min -1000, max -15"}}) {
    SCOPED_TRACE(c.file);
    const CliRun r = cli(d, "info " + c.file);
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.err, "");
    auto line = [&](const std::string& key) {
      const auto p = r.out.find(key);
      if (p == std::string::npos) return std::string("<no " + key + " line>");
      return r.out.substr(p, r.out.find('\n', p) - p);
    };
    // The stored type first; float32 only as what the reader converted to.
    EXPECT_EQ(line("dtype:").rfind("dtype:      " + c.type + " ", 0), 0u) << r.out;
    EXPECT_NE(line("dtype:").find("read as float32"), std::string::npos) << r.out;
    EXPECT_NE(line("value range (raw):").find(c.range), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("density"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("partial"), std::string::npos) << r.out;
    EXPECT_NE(line("dimensions").find("6 x 5 x 4"), std::string::npos) << r.out;
  }
}

TEST(CliSlice, WritesAPngOfTheSliceSize) {
  TempDir d;
  writeFile(d / "scene.json", kScene);
  ASSERT_EQ(cli(d, "voxelize scene.json -o v.nrrd").rc, 0);
  struct Case {
    std::string args;
    int w, h;
  };
  for (const Case& c :
       {Case{"", 20, 18}, Case{"--axis z --index 0", 20, 18}, Case{"--axis x", 18, 16},
        Case{"--axis y --index 17", 20, 16}, Case{"--axis z --scale 3", 60, 54}}) {
    SCOPED_TRACE(c.args);
    const CliRun r = cli(d, "slice v.nrrd -o s.png " + c.args);
    ASSERT_EQ(r.rc, 0) << r.err;
    const Image img = readPng((d / "s.png").string());
    EXPECT_EQ(img.width, c.w);
    EXPECT_EQ(img.height, c.h);
  }
  // The middle z slice crosses both objects: not blank.
  ASSERT_EQ(cli(d, "slice v.nrrd -o mid.png --index 6").rc, 0);
  const Image img = readPng((d / "mid.png").string());
  int white = 0;
  for (std::uint8_t p : img.pixels) white += p == 255;
  EXPECT_GT(white, 10);
}

TEST(CliHelp, EverySubcommandDocumentsItsOptionsAndDefaults) {
  TempDir d;
  struct Sub {
    std::string name;
    std::vector<std::string> valued;  // options with a default to state
    std::vector<std::string> other;   // required options and flags
  };
  const std::vector<Sub> subs = {
      {"voxelize",
       {"--dtype", "--model", "--filter", "--radius", "--sigma", "--threads", "--encoding"},
       {"--output", "--preview", "--quiet", "--stats"}},
      {"info", {}, {"file"}},
      {"slice", {"--axis", "--index", "--scale", "--window"}, {"--output", "--colormap"}},
  };
  for (const Sub& s : subs) {
    SCOPED_TRACE(s.name);
    const CliRun r = cli(d, s.name + " --help");
    EXPECT_EQ(r.rc, 0);
    const std::string& h = r.out;
    for (const std::string& o : s.other) EXPECT_NE(h.find(o), std::string::npos) << h;
    for (const std::string& o : s.valued) {
      const auto p = h.find(o);
      ASSERT_NE(p, std::string::npos) << o << " not in\n" << h;
      // The option's entry runs to the next line that starts an option.
      const auto next = h.find("\n  -", p);
      const std::string entry = h.substr(p, next == std::string::npos ? next : next - p);
      EXPECT_NE(entry.find("Default"), std::string::npos) << o << ": " << entry;
    }
  }
  // Value lists and the documented defaults in particular.
  const std::string vh = cli(d, "voxelize --help").out;
  for (const char* v : {"uint8", "uint16", "float32", "paper", "distance", "exact", "point",
                        "bartlett", "box", "gaussian", "else 3", "Default: 0"})
    EXPECT_NE(vh.find(v), std::string::npos) << v;
  const CliRun top = cli(d, "--help");
  EXPECT_EQ(top.rc, 0);
  for (const char* sub : {"voxelize", "info", "slice"})
    EXPECT_NE(top.out.find(sub), std::string::npos) << sub;
  EXPECT_EQ(show(listing(d.work())), "{}");
}

// --- Bad scene files ---------------------------------------------------------------

struct BadScene {
  std::string name, scene;
  std::vector<std::string> needles;  // besides the file name
  std::string extraArgs = "";
};

const std::vector<BadScene>& badScenes() {
  static const std::vector<BadScene> cases = {
      {"malformed JSON",
       "{ \"grid\": { \"dims\": [8, 8, 8] },\n  \"objects\": [\n"
       "    { \"type\": \"sphere\" \"center\": [4, 4, 4], \"radius\": 2 } ] }",
       {"JSON", "line 3", "column"}},
      {"truncated JSON", "{ \"grid\": { \"dims\": [8, 8, 8] }, \"objects\": [", {"JSON"}},
      {"unknown top-level key",
       R"({ "grid": { "dims": [8, 8, 8] }, "colour": 1, "objects": [] })",
       {"colour", "unknown key"}},
      {"unknown object key",
       sceneWith(R"({ "type": "sphere", "center": [4, 4, 4], "radius": 2 },
                    { "type": "sphere", "center": [4, 4, 4], "radius": 2, "colour": 1 })"),
       {"objects[1].colour", "unknown key"}},
      {"unknown grid key",
       R"({ "grid": { "dims": [8, 8, 8], "size": 3 }, "objects": [] })",
       {"grid.size", "unknown key"}},
      {"string radius",
       sceneWith(R"({ "type": "sphere", "center": [4, 4, 4], "radius": "2" })"),
       {"objects[0].radius", "number"}},
      {"negative radius",
       sceneWith(R"({ "type": "sphere", "center": [4, 4, 4], "radius": -2 })"),
       {"objects[0].radius", "positive", "-2"}},
      {"zero radius",
       sceneWith(R"({ "type": "sphere", "center": [4, 4, 4], "radius": 0 })"),
       {"objects[0].radius", "positive"}},
      {"short vector",
       sceneWith(R"({ "type": "sphere", "center": [4, 4], "radius": 1 })"),
       {"objects[0].center", "3"}},
      {"overflowing box",
       sceneWith(R"({ "type": "box", "min": [-1e308, 0, 0], "max": [1e308, 4, 4] })"),
       {"objects[0]", "non-finite"}},
      {"zero dims",
       R"({ "grid": { "dims": [8, 0, 8] }, "objects": [] })",
       {"grid.dims[1]", "positive"}},
      {"negative dims", R"({ "grid": { "dims": [-8, 8, 8] }, "objects": [] })", {"grid.dims[0]"}},
      {"fractional dims",
       R"({ "grid": { "dims": [8, 8.5, 8] }, "objects": [] })",
       {"grid.dims[1]", "integer"}},
      {"dims beyond the limit",
       R"({ "grid": { "dims": [70000, 8, 8] }, "objects": [] })",
       {"grid.dims[0]", "70000"}},
      {"zero spacing",
       R"({ "grid": { "dims": [8, 8, 8], "spacing": [1, 0, 1] }, "objects": [] })",
       {"grid.spacing[1]", "positive"}},
      {"missing grid", R"({ "objects": [] })", {"grid", "missing"}},
      {"missing objects", R"({ "grid": { "dims": [8, 8, 8] } })", {"objects", "missing"}},
      {"missing radius",
       sceneWith(R"({ "type": "sphere", "center": [4, 4, 4] })"),
       {"objects[0]", "radius", "missing"}},
      {"missing type",
       sceneWith(R"({ "center": [4, 4, 4], "radius": 2 })"),
       {"objects[0]", "type", "missing"}},
      {"unknown object type",
       sceneWith(R"({ "type": "blob", "center": [4, 4, 4], "radius": 2 })"),
       {"objects[0].type", "blob"}},
      {"unknown model", sceneWith("", R"("model": "blob", )"), {"model", "blob"}},
      {"unknown kernel",
       sceneWith("", R"("filter": { "kernel": "sinc" }, )"),
       {"filter.kernel", "sinc"}},
      {"zero filter radius", sceneWith("", R"("filter": { "radius": 0 }, )"), {"filter.radius"}},
      {"cylinder base == top",
       sceneWith(R"({ "type": "cylinder", "base": [4, 4, 4], "top": [4, 4, 4], "radius": 2 })"),
       {"objects[0]", "coincide"}},
      {"collinear polygon",
       sceneWith(R"({ "type": "polygon", "vertices": [[1, 1, 1], [2, 2, 2], [4, 4, 4]] })"),
       {"objects[0]", "collinear"}},
      {"self-intersecting polygon",
       sceneWith(
           R"({ "type": "polygon", "vertices": [[1, 1, 5], [8, 8, 5], [8, 1, 5], [1, 8, 5]] })"),
       {"objects[0]", "self-intersect"}},
      {"torus minor >= major",
       sceneWith(
           R"({ "type": "torus", "center": [6, 6, 6], "axis": [0, 0, 1], "major": 2, "minor": 3 })"),
       {"objects[0]"}},
      {"zero normal",
       sceneWith(R"({ "type": "disk", "center": [6, 6, 6], "normal": [0, 0, 0], "radius": 3 })"),
       {"objects[0]"}},
      {"negative thickness",
       sceneWith(
           R"({ "type": "disk", "center": [6, 6, 6], "normal": [0, 0, 1], "radius": 3, "thickness": -1 })"),
       {"objects[0].thickness"}},
      {"difference with one child",
       sceneWith(R"({ "type": "csg", "op": "difference", "children": [
                      { "type": "sphere", "center": [4, 4, 4], "radius": 2 } ] })"),
       {"objects[0].children", "difference"}},
      {"unknown csg op",
       sceneWith(R"({ "type": "csg", "op": "xor", "children": [
                      { "type": "sphere", "center": [4, 4, 4], "radius": 2 },
                      { "type": "sphere", "center": [5, 4, 4], "radius": 2 } ] })"),
       {"objects[0].op", "xor"}},
      {"bad nested child",
       sceneWith(R"({ "type": "sphere", "center": [4, 4, 4], "radius": 2 },
                    { "type": "csg", "op": "union", "children": [
                      { "type": "sphere", "center": [4, 4, 4], "radius": 2 },
                      { "type": "sphere", "center": [5, 4, 4], "radius": -3 } ] })"),
       {"objects[1].children[1].radius", "-3"}},
      {"command-line radius 0", kScene, {"radius"}, "--radius 0"},
  };
  return cases;
}

TEST(CliBadInput, BadScenesFailCleanlyNamingFileAndKey) {
  for (const BadScene& c : badScenes()) {
    SCOPED_TRACE(c.name);
    TempDir d;
    writeFile(d / "scene.json", c.scene);
    const auto before = listing(d.work());
    const CliRun r = cli(d, "voxelize scene.json -o out.nrrd " + c.extraArgs);
    std::vector<std::string> needles = c.needles;
    if (c.extraArgs.empty()) needles.push_back("scene.json");
    expectCleanFailure(r, needles, d, before);
  }
}

// JSON has no NaN or inf; 1e999 is the spelling that overflows to inf.
const std::vector<std::string>& overflowScenes() {
  static const std::vector<std::string> scenes = {
      sceneWith(R"({ "type": "sphere", "center": [4, 4, 4], "radius": 1e999 })"),
      R"({ "grid": { "dims": [8, 8, 8],
           "origin": [0, -1e999, 0] }, "objects": [] })"};
  return scenes;
}

TEST(CliBadInput, NumberOverflowFailsNamingTheFile) {
  for (const std::string& scene : overflowScenes()) {
    SCOPED_TRACE(scene);
    TempDir d;
    writeFile(d / "scene.json", scene);
    const auto before = listing(d.work());
    expectCleanFailure(cli(d, "voxelize scene.json -o out.nrrd"), {"scene.json", "1e999"}, d,
                       before);
  }
}

TEST(CliBadInput, NumberOverflowNamesTheLocation) {
  // BUG (src/scene/scene.cpp, parseScene): the overflow is reported as
  // "scene.json: invalid JSON: number overflow parsing '1e999'", with neither
  // the key path (objects[0].radius, grid.origin[1]) nor the line and column
  // that other JSON errors give.
  const char* where[] = {"objects[0].radius", "grid.origin[1]"};
  for (std::size_t i = 0; i < overflowScenes().size(); ++i) {
    TempDir d;
    writeFile(d / "scene.json", overflowScenes()[i]);
    const CliRun r = cli(d, "voxelize scene.json -o out.nrrd");
    EXPECT_TRUE(r.err.find(where[i]) != std::string::npos ||
                r.err.find("line") != std::string::npos)
        << r.err;
  }
}

TEST(CliBadInput, AbsurdDimsAreRefusedStatingTheSize) {
  TempDir d;
  writeFile(d / "scene.json",
            R"({ "grid": { "dims": [60000, 60000, 60000] }, "objects": [
                 { "type": "sphere", "center": [4, 4, 4], "radius": 2 } ] })");
  const auto before = listing(d.work());
  // 60000^3 bytes = 196.4 TiB.
  expectCleanFailure(cli(d, "voxelize scene.json -o out.nrrd"),
                     {"scene.json", "60000", "TiB", "memory"}, d, before);
}

TEST(CliBadInput, ThicknessZeroUnderThePaperModelNamesTheObject) {
  TempDir d;
  writeFile(d / "scene.json",
            sceneWith(R"({ "type": "disk", "center": [6, 6, 6], "normal": [0, 0, 1], "radius": 3,
                           "thickness": 0 })",
                      R"("model": "paper", )"));
  const auto before = listing(d.work());
  expectCleanFailure(cli(d, "voxelize scene.json -o out.nrrd"),
                     {"scene.json", "objects[0]", "thickness 0"}, d, before);
  // The distance model accepts it.
  EXPECT_EQ(cli(d, "voxelize scene.json -o out.nrrd --model distance").rc, 0);
}

TEST(CliBadInput, GridWhoseExtentOverflowsIsRejected) {
  // BUG (src/scene/scene.cpp, parseGrid): every number is finite, but voxel centres
  // origin + spacing * i overflow to inf; the run succeeds and writes a NRRD
  // whose extent is infinite.
  TempDir d;
  writeFile(d / "scene.json",
            R"({ "grid": { "dims": [8, 8, 8], "spacing": 1e308 }, "objects": [
                 { "type": "sphere", "center": [4, 4, 4], "radius": 2 } ] })");
  const auto before = listing(d.work());
  expectCleanFailure(cli(d, "voxelize scene.json -o out.nrrd"), {"scene.json", "grid"}, d, before);
}

// --- Bad command lines -----------------------------------------------------------

TEST(CliBadInput, MissingFilesAndDirectories) {
  TempDir d;
  writeFile(d / "scene.json", kScene);
  const auto before = listing(d.work());
  expectCleanFailure(cli(d, "voxelize nosuch.json -o out.nrrd"), {"nosuch.json"}, d, before);
  expectCleanFailure(cli(d, "voxelize scene.json -o nodir/out.nrrd"), {"nodir/out.nrrd"}, d,
                     before);
  expectCleanFailure(cli(d, "info nosuch.nrrd"), {"nosuch.nrrd"}, d, before);
  expectCleanFailure(cli(d, "info scene.json"), {"scene.json"}, d, before);  // not a volume
  expectCleanFailure(cli(d, "slice nosuch.nrrd -o s.png"), {"nosuch.nrrd"}, d, before);
}

TEST(CliBadInput, UnknownOptionValuesFail) {
  TempDir d;
  writeFile(d / "scene.json", kScene);
  const auto before = listing(d.work());
  for (const char* args : {"--model blob", "--dtype int7", "--filter sinc", "--threads -1"}) {
    SCOPED_TRACE(args);
    const CliRun r = cli(d, std::string("voxelize scene.json -o out.nrrd ") + args);
    EXPECT_NE(r.rc, 0);
    const std::string value = std::string(args).substr(std::string(args).find(' ') + 1);
    EXPECT_NE(r.err.find(value), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(std::string(args).substr(0, std::string(args).find(' '))),
              std::string::npos)
        << r.err;
    EXPECT_EQ(show(listing(d.work())), show(before));
  }
}

TEST(CliBadInput, UsageErrorsPrintExactlyOneLine) {
  // BUG (cli/main.cpp, main: `return app.exit(e)` for CLI::ParseError): CLI11
  // prints the error and then "Run with --help for more information." on a
  // second line, e.g. for `--model blob`:
  //   --model: blob not in {paper,distance,exact,point}
  //   Run with --help for more information.
  TempDir d;
  writeFile(d / "scene.json", kScene);
  const auto before = listing(d.work());
  expectCleanFailure(cli(d, "voxelize scene.json -o out.nrrd --model blob"), {"--model", "blob"}, d,
                     before);
  expectCleanFailure(cli(d, "voxelize scene.json -o out.nrrd --threads -1"), {"--threads"}, d,
                     before);
  expectCleanFailure(cli(d, "voxelize scene.json"), {"--output"}, d, before);
}

TEST(CliBadInput, TruncatedNrrdAndBadSliceIndex) {
  TempDir d;
  writeFile(d / "scene.json", kScene);
  ASSERT_EQ(cli(d, "voxelize scene.json -o raw.nrrd --encoding raw").rc, 0);
  ASSERT_EQ(cli(d, "voxelize scene.json -o gz.nrrd").rc, 0);
  for (const char* name : {"raw.nrrd", "gz.nrrd"}) {
    const std::string bytes = readFile(d / name);
    writeFile(d / (std::string("cut-") + name), bytes.substr(0, bytes.size() / 2));
  }
  const auto before = listing(d.work());
  expectCleanFailure(cli(d, "info cut-raw.nrrd"), {"cut-raw.nrrd", "truncated"}, d, before);
  expectCleanFailure(cli(d, "info cut-gz.nrrd"), {"cut-gz.nrrd"}, d, before);
  expectCleanFailure(cli(d, "slice cut-raw.nrrd -o s.png"), {"cut-raw.nrrd"}, d, before);
  // dims are 20 x 18 x 16.
  expectCleanFailure(cli(d, "slice raw.nrrd -o s.png --index 16"), {"index", "16", "range"}, d,
                     before);
  expectCleanFailure(cli(d, "slice raw.nrrd -o s.png --axis x --index 20"), {"index", "20"}, d,
                     before);
  expectCleanFailure(cli(d, "slice raw.nrrd -o s.png --index -5"), {"index", "-5"}, d, before);
}

// --- Existing outputs --------------------------------------------------------------

TEST(CliOutput, AnExistingOutputIsUntouchedWhenALaterRunFails) {
  TempDir d;
  writeFile(d / "scene.json", kScene);
  writeFile(d / "bad.json",
            sceneWith(R"({ "type": "sphere", "center": [4, 4, 4], "radius": -1 })"));
  writeFile(d / "plate.json",
            sceneWith(R"({ "type": "disk", "center": [6, 6, 6], "normal": [0, 0, 1], "radius": 3,
                           "thickness": 0 })",
                      R"("model": "exact", )"));
  ASSERT_EQ(cli(d, "voxelize scene.json -o out.nrrd").rc, 0);
  ASSERT_EQ(cli(d, "slice out.nrrd -o s.png").rc, 0);
  const std::string nrrd = readFile(d / "out.nrrd"), png = readFile(d / "s.png");
  const auto before = listing(d.work());
  // Failing in the parser, while voxelizing, and on the command line.
  for (const char* args : {"voxelize bad.json -o out.nrrd", "voxelize plate.json -o out.nrrd",
                           "voxelize scene.json -o out.nrrd --radius 0",
                           "voxelize scene.json -o out.nrrd --radius 100"}) {
    SCOPED_TRACE(args);
    expectCleanFailure(cli(d, args), {}, d, before);
    EXPECT_EQ(readFile(d / "out.nrrd"), nrrd);
  }
  expectCleanFailure(cli(d, "slice out.nrrd -o s.png --index 99"), {"99"}, d, before);
  EXPECT_EQ(readFile(d / "s.png"), png);
  EXPECT_EQ(readFile(d / "out.nrrd"), nrrd);
}

TEST(CliOutput, FailedPreviewLeavesNoVolume) {
  // BUG (cli/main.cpp, runVoxelize): the NRRD is committed before the preview
  // PNG is attempted, so `--preview nodir/p.png` exits 1 ("nodir/p.png: cannot
  // create file in 'nodir'") but leaves out.nrrd behind (or replaces an
  // existing one).
  TempDir d;
  writeFile(d / "scene.json", kScene);
  const auto before = listing(d.work());
  expectCleanFailure(cli(d, "voxelize scene.json -o out.nrrd --preview nodir/p.png"),
                     {"nodir/p.png"}, d, before);
}

}  // namespace
}  // namespace vs
