// Trust under bad input, interruption and absurd requests (docs/RELIABILITY.md):
// resource limits refused before the work with the number they would need,
// writes that leave nothing when killed, the defaults a new user meets, and
// one test per fuzzing finding (its input is kept in fuzz/corpus/<target>/).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <thread>

#include "nifti_files.h"
#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/core/volume.h"
#include "volsample/io/atomic_file.h"
#include "volsample/io/nifti.h"
#include "volsample/io/nrrd.h"
#include "volsample/mesh/mesh.h"
#include "volsample/render/render.h"
#include "volsample/render/render_settings.h"
#include "volsample/scene/scene.h"

namespace {

using vs::test::readFile;
using vs::test::TempDir;
using vs::test::writeFile;
namespace fs = std::filesystem;

// The message of the vs::Error fn throws ("" when it throws none).
std::string errorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const vs::Error& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR_HAS(fn, ...)                                                 \
  do {                                                                            \
    const std::string msg_ = errorOf([&] { fn; });                                \
    ASSERT_FALSE(msg_.empty()) << "no vs::Error from " #fn;                       \
    for (const char* part_ : {__VA_ARGS__})                                       \
      EXPECT_NE(msg_.find(part_), std::string::npos) << part_ << " in: " << msg_; \
  } while (0)

// Maximum compression: the inputs that claim the most for their size.
std::string gzip(const std::string& data) { return vs::test::gzipBytes(data, 9, 9); }

const char* kSphere = R"({"type": "sphere", "center": [8, 8, 8], "radius": 4})";

std::string sceneWith(const std::string& grid, const std::string& objects,
                      const std::string& rest = "") {
  return R"({"grid": )" + grid + R"(, "objects": [)" + objects + "]" + rest + "}";
}

// =========================================================== resource limits

TEST(ReliabilityLimits, HugeSceneGridIsRefusedWithItsVoxelCount) {
  EXPECT_ERROR_HAS(
      vs::parseScene(sceneWith(R"({"dims": [65536, 65536, 65536]})", kSphere), "s.json"),
      "s.json: grid.dims", "2.81e+14 voxels (at least 256.0 TiB of memory)",
      "over the limit of 3.52e+13");
  // Each axis alone was already bounded; a sane big grid still parses.
  EXPECT_ERROR_HAS(vs::parseScene(sceneWith(R"({"dims": [70000, 1, 1]})", kSphere), "s.json"),
                   "grid.dims[0]", "absurdly large");
  EXPECT_NO_THROW(vs::parseScene(sceneWith(R"({"dims": [4096, 4096, 4096]})", kSphere), "s.json"));
  // A tiled (distributed) lattice's grid, never allocated whole.
  EXPECT_NO_THROW(
      vs::parseScene(sceneWith(R"({"dims": [16384, 16384, 16384]})", kSphere), "s.json"));
}

// Fuzz finding S1: a dimension written as a float beyond int64's range was cast
// to int64 (undefined behaviour) before it was checked.
TEST(ReliabilityLimits, IntegerBeyondInt64IsRefusedByName) {
  for (const char* dims :
       {"[1.66667e+39, 8, 8]", "[-1e300, 8, 8]", "[18446744073709551615, 8, 8]", "[9.3e18, 8, 8]"})
    EXPECT_ERROR_HAS(
        vs::parseScene(sceneWith(std::string(R"({"dims": )") + dims + "}", kSphere), "s.json"),
        "s.json: grid.dims[0]", "out of range for an integer");
  // A whole number written as a float is still an integer.
  EXPECT_NO_THROW(vs::parseScene(sceneWith(R"({"dims": [16.0, 8, 8e0]})", kSphere), "s.json"));
  EXPECT_ERROR_HAS(vs::parseScene(sceneWith(R"({"dims": [16.5, 8, 8]})", kSphere), "s.json"),
                   "grid.dims[0]", "must be an integer");
}

TEST(ReliabilityLimits, DeepCsgAndDeepJsonAreRefused) {
  // 70 nested csg unions around a sphere.
  std::string obj = kSphere;
  for (int i = 0; i < 70; ++i) obj = R"({"type": "csg", "op": "union", "children": [)" + obj + "]}";
  EXPECT_ERROR_HAS(vs::parseScene(sceneWith(R"({"dims": [16, 16, 16]})", obj), "s.json"),
                   "s.json: ", "csg nodes are nested more than 64 deep");
  // 60 levels are fine.
  obj = kSphere;
  for (int i = 0; i < 60; ++i) obj = R"({"type": "csg", "op": "union", "children": [)" + obj + "]}";
  EXPECT_NO_THROW(vs::parseScene(sceneWith(R"({"dims": [16, 16, 16]})", obj), "s.json"));
  // Arrays nested a million deep (in "description", which is never walked) are
  // refused while parsing, before anything recursive sees them.
  const std::string deep = std::string(1000000, '[') + std::string(1000000, ']');
  EXPECT_ERROR_HAS(vs::parseScene(R"({"description": )" + deep + "}", "s.json"),
                   "s.json: invalid JSON", "nested more than 200 levels");
}

TEST(ReliabilityLimits, AbsurdRendersAreRefusedBeforeTracing) {
  EXPECT_ERROR_HAS(vs::parseRenderSettings(nlohmann::json::parse(
                       R"({"width": 16384, "height": 16384, "tracer": "analytic", "spp": 4096})")),
                   "render: 16384 x 16384 pixels x 4096 samples", "1.1e+12 primary rays",
                   "limit of 4.29e+09");
  EXPECT_NO_THROW(vs::parseRenderSettings(nlohmann::json::parse(
      R"({"width": 16384, "height": 16384, "spp": 4096})")));  // discrete: 1 ray
  // The library checks again at render time (the CLI's options come later).
  const vs::Scene scene = vs::parseScene(
      sceneWith(
          R"({"dims": [16, 16, 16]})", kSphere,
          R"(, "camera": {"type": "pinhole", "eye": [8, 8, 40], "look_at": [8, 8, 8], "up": [0, 1, 0], "fov_deg": 30})"),
      "s.json");
  vs::RenderInputs in = vs::renderInputsFromScene(scene, "s.json");
  in.settings.width = in.settings.height = 16384;
  in.settings.tracer = vs::TracerKind::Analytic;
  in.settings.spp = 4096;
  EXPECT_ERROR_HAS(vs::render(in), "primary rays");
}

TEST(ReliabilityLimits, OffHeaderPromisingMoreThanTheFileHoldsIsRefused) {
  TempDir d;
  writeFile(d / "big.off", "OFF\n1000000000 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_ERROR_HAS(vs::loadMesh(d / "big.off"), "big.off: line 2",
                   "promises 1000000000 vertices and 1000000000 faces",
                   "need at least 13999999999 bytes");
  writeFile(d / "ok.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2");
  EXPECT_EQ(vs::loadMesh(d / "ok.off").triangles.size(), 1u);
}

TEST(ReliabilityLimits, HugeMeshesAreRefusedBeforeTheWork) {
  const std::uint64_t old = vs::memoryLimit();
  vs::setMemoryLimit(std::uint64_t(1) << 20);
  std::vector<vs::Vec3> v(20000, vs::Vec3(0.0));
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = vs::Vec3(double(i), double(i % 7), 0.0);
  std::vector<std::array<std::uint32_t, 3>> t(10000, {0, 1, 7});
  EXPECT_ERROR_HAS(vs::cleanMesh(v, t, "m.obj"),
                   "m.obj: a mesh of 20000 vertices and 10000 triangles needs 3.4 MiB",
                   "memory limit");
  vs::setMemoryLimit(old);
  EXPECT_NO_THROW(vs::cleanMesh(v, {{0, 1, 7}}, "m.obj"));
}

TEST(ReliabilityLimits, NrrdHeadersClaimingTerabytesAreRefusedFromTheFileSize) {
  TempDir d;
  const std::string head = "NRRD0004\ntype: float\ndimension: 3\nsizes: 10000 10000 10000\n";
  writeFile(d / "raw.nrrd", head + "endian: little\nencoding: raw\n\n" + std::string(64, '\0'));
  EXPECT_ERROR_HAS(vs::readNrrd(d.file("raw.nrrd")), "raw.nrrd",
                   "truncated data: expected 4000000000000 bytes, got 64");
  writeFile(d / "gz.nrrd",
            head + "endian: little\nencoding: gzip\n\n" + gzip(std::string(1 << 16, '\0')));
  EXPECT_ERROR_HAS(vs::readNrrd(d.file("gz.nrrd")), "gz.nrrd",
                   "asks for 4000000000000 bytes of data", "(deflate expands at most 1032:1)");
  writeFile(d / "txt.nrrd", head + "encoding: ascii\n\n1 2 3 4\n");
  EXPECT_ERROR_HAS(vs::readNrrd(d.file("txt.nrrd")), "txt.nrrd", "asks for 1000000000000 values",
                   "hold at most 4");
  // A huge byte skip no longer overflows the file offset.
  writeFile(d / "skip.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n"
            "byte skip: 9223372036854775000\n\nx");
  EXPECT_ERROR_HAS(vs::readNrrd(d.file("skip.nrrd")), "truncated data: expected 1 bytes, got 0");
}

TEST(ReliabilityLimits, NiftiHeadersClaimingTerabytesAreRefusedFromTheFileSize) {
  TempDir d;
  nifti_1_header h = vs::test::int16Header1(32000, 32000, 32000);
  std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
  bytes += std::string(4, '\0') + std::string(4096, '\0');
  writeFile(d / "big.nii", bytes);
  EXPECT_ERROR_HAS(vs::readNifti(d.file("big.nii")), "big.nii", "65536000000000 bytes");
  writeFile(d / "big.nii.gz", gzip(bytes));
  EXPECT_ERROR_HAS(vs::readNifti(d.file("big.nii.gz")), "big.nii.gz",
                   "asks for 65536000000000 bytes", "1032:1");
}

TEST(ReliabilityLimits, TheMemoryLimitCapsEveryVolume) {
  const std::uint64_t old = vs::memoryLimit();
  vs::setMemoryLimit(std::uint64_t(1) << 20);
  vs::Grid g;
  g.dims = {128, 128, 128};
  EXPECT_ERROR_HAS(vs::Volume(g, vs::DType::UInt8), "a 128x128x128 uint8 volume needs 2.0 MiB",
                   "over the memory limit of 1.0 MiB");
  vs::setMemoryLimit(old);
  EXPECT_NO_THROW(vs::Volume(g, vs::DType::UInt8));
}

// ========================================================== fuzzing findings

// N1 (fuzz/corpus/nifti/regress-n1-dim-overflow.nii): a NIfTI-2 header whose
// dim[4] * dim[5] overflows int64 was undefined behaviour; now an error.
TEST(ReliabilityFindings, NiftiTwoDimsThatOverflowAreRefused) {
  TempDir d;
  const std::string bytes =
      readFile(fs::path(VOLSAMPLE_SOURCE_DIR) / "fuzz/corpus/nifti/regress-n1-dim-overflow.nii");
  ASSERT_GE(bytes.size(), 540u);
  writeFile(d / "n1.nii", bytes);
  EXPECT_ERROR_HAS(vs::readNifti(d.file("n1.nii")), "n1.nii: invalid header: absurd dimensions");
  // The same check on a hand-made NIfTI-2 header: dims 3 x 2^41 x 1.
  std::string h(540 + 4, '\0');
  const std::int32_t size = 540;
  std::memcpy(h.data(), &size, 4);
  std::memcpy(h.data() + 4, "n+2\0\r\n\032\n", 8);
  const std::int16_t type[2] = {16, 32};
  std::memcpy(h.data() + 12, type, 4);
  const std::int64_t dims[8] = {3, 3, std::int64_t(1) << 41, 1, 1, 1, 1, 1};
  std::memcpy(h.data() + 16, dims, sizeof dims);
  const std::int64_t voxOffset = 544;
  std::memcpy(h.data() + 168, &voxOffset, 8);
  writeFile(d / "wide.nii", h);
  EXPECT_ERROR_HAS(vs::readNifti(d.file("wide.nii")), "absurd dimensions (dim[2] = 2199023255552)");
}

// M2 (fuzz/corpus/mesh/regress-assimp-ply-hang.ply): assimp 5.2 looped
// forever on a malformed PLY header; volsample now checks the header first,
// and refuses element counts the file cannot hold.
TEST(ReliabilityFindings, PlyHeadersAreCheckedBeforeAssimpSeesThem) {
  TempDir d;
  const std::string hang =
      readFile(fs::path(VOLSAMPLE_SOURCE_DIR) / "fuzz/corpus/mesh/regress-assimp-ply-hang.ply");
  ASSERT_FALSE(hang.empty());
  writeFile(d / "hang.ply", hang);
  EXPECT_ERROR_HAS(vs::loadMesh(d / "hang.ply"), "hang.ply: line 4: not a PLY header line");
  const std::string head =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  writeFile(d / "big.ply", head + std::string(64, '\0'));
  EXPECT_ERROR_HAS(vs::loadMesh(d / "big.ply"), "big.ply: the PLY header promises elements",
                   "at least 12000000001 bytes", "only 64 bytes");
  writeFile(d / "fmt.ply", "ply\nformat ascii 2.0\nend_header\n");
  EXPECT_ERROR_HAS(vs::loadMesh(d / "fmt.ply"), "fmt.ply: line 2: unknown PLY format");
  writeFile(d / "open.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
  EXPECT_ERROR_HAS(vs::loadMesh(d / "open.ply"), "open.ply: truncated PLY header");
  // A good one still loads, through assimp.
  writeFile(d / "ok.ply",
            "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(vs::loadMesh(d / "ok.ply").triangles.size(), 1u);
}

// ================================================================ kill safety

// A voxelize writing a big raw volume is killed with SIGKILL while its output
// file is open; the old output must be intact and nothing else left behind.
TEST(ReliabilityKill, AKilledWriterLeavesTheOldFileAndNoDebris) {
  TempDir d;
  writeFile(d / "scene.json",
            sceneWith(R"({"dims": [400, 400, 400]})",
                      R"({"type": "sphere", "center": [200, 200, 200], "radius": 150})"));
  writeFile(d / "out.nrrd", "the old output");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // The child only execs: nothing that could hold a lock of the parent's.
    if (::chdir(d.work().c_str()) != 0) ::_exit(127);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1), ::dup2(null, 2);
    ::execl(VOLSAMPLE_CLI, VOLSAMPLE_CLI, "voxelize", "scene.json", "-o", "out.nrrd", "--dtype",
            "float32", "--encoding", "raw", "--quiet", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until the writer holds a file open in the folder (its temporary).
  const std::string fdDir = "/proc/" + std::to_string(pid) + "/fd";
  const std::string prefix = fs::canonical(d.work()).string() + "/";
  bool writing = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!writing && std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fdDir, ec)) {
      const fs::path target = fs::read_symlink(e.path(), ec);
      if (!ec && target.string().rfind(prefix, 0) == 0 &&
          target.filename().string().rfind("scene.json", 0) != 0)
        writing = true;
    }
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) break;  // finished before we saw it
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  ASSERT_TRUE(writing) << "never saw the writer's temporary file";
  std::this_thread::sleep_for(std::chrono::milliseconds(20));  // let it write some data
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  EXPECT_EQ(readFile(d / "out.nrrd"), "the old output");
  std::vector<std::string> names = d.entries();
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"out.nrrd", "scene.json"}));
}

TEST(ReliabilityKill, StaleNamedTemporariesOfDeadWritersAreRemoved) {
  TempDir d;
  const std::string out = d.file("v.nrrd");
  writeFile(out, "old");
  // A pid that surely is not running: a reaped child's.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const std::string dead = out + ".tmp-" + std::to_string(child) + "-0";
  const std::string live = out + ".tmp-" + std::to_string(::getppid()) + "-0";
  const std::string fresh = out + ".tmp-" + std::to_string(child) + "-1";
  const std::string other = d.file("v.nrrd.tmp-x");
  for (const std::string& p : {dead, live, fresh, other}) writeFile(p, "debris");
  const timespec old[2] = {{std::time(nullptr) - 3600, 0}, {std::time(nullptr) - 3600, 0}};
  for (const std::string& p : {dead, live, other})
    ASSERT_EQ(::utimensat(AT_FDCWD, p.c_str(), old, 0), 0);
  {
    vs::AtomicFile f(out);  // the next writer of v.nrrd cleans up
    f.write("new", 3);
    f.commit();
  }
  EXPECT_EQ(readFile(out), "new");
  EXPECT_FALSE(fs::exists(dead));  // dead writer, untouched for an hour
  EXPECT_TRUE(fs::exists(live));   // its writer still runs
  EXPECT_TRUE(fs::exists(fresh));  // written just now: maybe a writer in another pid namespace
  EXPECT_TRUE(fs::exists(other));  // not a name AtomicFile makes
}

TEST(ReliabilityKill, TempPathServesLibrariesThatOpenFilesThemselves) {
  TempDir d;
  const std::string out = d.file("grid.vdb");
  writeFile(out, "old");
  {
    vs::AtomicFile f(out);
    if (f.unnamed()) {
      EXPECT_EQ(f.tempPath().rfind("/proc/self/fd/", 0), 0u) << f.tempPath();
    }
    std::ofstream lib(f.tempPath(), std::ios::binary | std::ios::trunc);  // as OpenVDB does
    lib << "written by a library";
    lib.close();
    ASSERT_TRUE(lib);
    EXPECT_EQ(readFile(out), "old");
    EXPECT_EQ(d.entries(), std::vector<std::string>{"grid.vdb"});  // no name until commit
    f.commit();
  }
  EXPECT_EQ(readFile(out), "written by a library");
  EXPECT_EQ(d.entries(), std::vector<std::string>{"grid.vdb"});
  {
    vs::AtomicFile f(out);
    std::ofstream(f.tempPath()) << "abandoned";
  }  // never committed
  EXPECT_EQ(readFile(out), "written by a library");
  EXPECT_EQ(d.entries(), std::vector<std::string>{"grid.vdb"});
}

// =================================================================== defaults

TEST(ReliabilityDefaults, CoverageIsTheDefaultAntialiasing) {
  EXPECT_EQ(vs::RenderSettings{}.antialias, vs::Antialias::Coverage);
  EXPECT_EQ(vs::parseRenderSettings(nullptr).antialias, vs::Antialias::Coverage);
}

TEST(ReliabilityDefaults, DvrHonoursTricubicHits) {
  // A dvr render of a sphere (no scan): the hit positions of the AOV move when
  // the hits are refined on the tricubic interpolant.
  const std::string text = sceneWith(
      R"({"dims": [24, 24, 24]})",
      R"({"type": "sphere", "center": [11.7, 12.2, 11.9], "radius": 6.3})",
      R"(, "camera": {"type": "orthographic", "eye": [12, 12, 60], "look_at": [12, 12, 12],
                      "up": [0, 1, 0], "width": 16},
         "render": {"mode": "dvr", "width": 16, "height": 16, "transfer_function":
                    [{"value": 0.1, "color": [1, 1, 1], "opacity": 0}]})");
  auto positions = [&](const char* hits) {
    const vs::Scene s = vs::parseScene(text, "s.json");
    vs::RenderInputs in = vs::renderInputsFromScene(s, "s.json");
    in.settings.cubicHits = std::string(hits) == "tricubic";
    // "hits" refines the trilinear reconstruction's crossings (the others find
    // their own: render_reconstruction_test.cpp).
    in.settings.reconstruction = vs::Reconstruction::Trilinear;
    in.settings.threads = 1;
    in.model = s.model;
    in.filter = s.filter;
    return vs::render(in).position;  // dvr voxelizes the geometry itself
  };
  const std::vector<float> lin = positions("trilinear"), cub = positions("tricubic");
  ASSERT_EQ(lin.size(), cub.size());
  int hits = 0, moved = 0;
  for (std::size_t i = 0; i < lin.size(); i += 3) {
    if (std::isnan(lin[i + 2]) || std::isnan(cub[i + 2])) continue;
    ++hits;
    if (std::abs(lin[i + 2] - cub[i + 2]) > 1e-5f) ++moved;
  }
  EXPECT_GT(hits, 50);
  EXPECT_GT(moved, hits / 2) << "dvr ignored --hits tricubic";
}

}  // namespace
