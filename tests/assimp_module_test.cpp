// assimp is a module (src/mesh/assimp_module_api.h): the CLI does not link
// it, a command that reads no mesh file other than OFF never loads it, and a
// missing or foreign module is a clear vs::Error naming where it was looked
// for. Each case runs the CLI in its own process (the library opens the
// module once per process).
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "test_support.h"

namespace vs {
namespace {

using test::TempDir;

constexpr const char* kMissingModule =
    "VOLSAMPLE_ASSIMP_MODULE=/nonexistent/libvolsample_assimp.so";

// A unit tetrahedron, as OBJ and as OFF.
void writeMeshes(const TempDir& d) {
  std::ofstream(d.work() / "tet.obj") << "v 2 2 2\nv 6 2 2\nv 2 6 2\nv 2 2 6\n"
                                         "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  std::ofstream(d.work() / "tet.off") << "OFF\n4 4 0\n2 2 2\n6 2 2\n2 6 2\n2 2 6\n"
                                         "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
}

TEST(AssimpModule, MissingModuleIsAClearErrorAndNoFile) {
  TempDir d;
  writeMeshes(d);
  const test::CliRun r =
      test::runCli(d, "voxelize tet.obj --res 16 -o t.nrrd --quiet", kMissingModule);
  EXPECT_EQ(r.rc, 1) << r.err;
  EXPECT_NE(r.err.find("mesh formats other than OFF (assimp) not found: "
                       "/nonexistent/libvolsample_assimp.so: no such file"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.work() / "t.nrrd"));
}

TEST(AssimpModule, OffNeedsNoModule) {
  TempDir d;
  writeMeshes(d);
  const test::CliRun r =
      test::runCli(d, "voxelize tet.off --res 16 -o t.nrrd --quiet", kMissingModule);
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(d.work() / "t.nrrd"));
}

TEST(AssimpModule, AForeignLibraryIsRefused) {
  TempDir d;
  writeMeshes(d);
  std::ofstream(d.work() / "fake.so") << "not an ELF file";
  for (const std::string& module : {(d.work() / "fake.so").string(), std::string("libc.so.6")}) {
    const test::CliRun r = test::runCli(d, "voxelize tet.obj --res 16 -o t.nrrd --quiet",
                                        "VOLSAMPLE_ASSIMP_MODULE='" + module + "'");
    EXPECT_EQ(r.rc, 1) << module << ": " << r.err;
    EXPECT_NE(r.err.find("mesh formats other than OFF (assimp) not found"), std::string::npos)
        << r.err;
    EXPECT_FALSE(std::filesystem::exists(d.work() / "t.nrrd"));
  }
}

TEST(AssimpModule, FoundNextToTheProgramAndTheSameAsOff) {
  TempDir d;
  writeMeshes(d);
  const test::CliRun obj = test::runCli(d, "voxelize tet.obj --res 16 -o obj.nrrd --encoding raw",
                                        "env -u VOLSAMPLE_ASSIMP_MODULE");
  ASSERT_EQ(obj.rc, 0) << obj.err;
  const test::CliRun off = test::runCli(d, "voxelize tet.off --res 16 -o off.nrrd --encoding raw",
                                        "env -u VOLSAMPLE_ASSIMP_MODULE");
  ASSERT_EQ(off.rc, 0) << off.err;
  // The same voxels (the headers differ in the object's name only).
  const auto voxels = [&](const char* file) {
    const std::string bytes = test::readFile(d.work() / file);
    return bytes.substr(bytes.find("\n\n") + 2);
  };
  EXPECT_EQ(voxels("obj.nrrd").size(), std::size_t(27 * 27 * 27));
  EXPECT_EQ(voxels("obj.nrrd"), voxels("off.nrrd"));
}

TEST(AssimpModule, TheCliDoesNotLinkAssimp) {
  const std::string out = test::cliLibraries();
  if (out.empty()) GTEST_SKIP() << "no ldd";
  EXPECT_EQ(out.find("libassimp"), std::string::npos) << out;
  EXPECT_EQ(out.find("libdraco"), std::string::npos) << out;
}

}  // namespace
}  // namespace vs
