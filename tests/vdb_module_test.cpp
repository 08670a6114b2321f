// OpenVDB is a module (io/vdb.h, src/io/vdb_module_api.h): the CLI does not
// link it, a command that writes no .vdb never loads it, and a missing or
// foreign module is a clear vs::Error, not a crash. Each case runs the CLI in
// its own process (the library opens the module once per process).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "test_support.h"

namespace vs {
namespace {

using test::TempDir;

constexpr const char* kMissingModule = "VOLSAMPLE_VDB_MODULE=/nonexistent/libvolsample_vdb.so";

void writeScene(const TempDir& d) {
  std::ofstream(d.work() / "tiny.json")
      << R"({"grid": {"dims": [8, 8, 8], "origin": [0, 0, 0], "spacing": 1.0},
             "objects": [{"type": "sphere", "center": [4, 4, 4], "radius": 2.5}]})";
}

TEST(VdbModule, MissingModuleIsAClearErrorAndNoFile) {
  TempDir d;
  writeScene(d);
  const test::CliRun r = test::runCli(d, "voxelize tiny.json -o t.vdb --quiet", kMissingModule);
  EXPECT_EQ(r.rc, 1) << r.err;
  EXPECT_NE(r.err.find("OpenVDB support not found: /nonexistent/libvolsample_vdb.so"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.work() / "t.vdb"));
  // Reading a .vdb says the same.
  std::ofstream(d.work() / "in.vdb") << "not a vdb";
  const test::CliRun read = test::runCli(d, "info in.vdb", kMissingModule);
  EXPECT_NE(read.rc, 0);
  EXPECT_NE(read.err.find("OpenVDB support not found"), std::string::npos) << read.err;
}

TEST(VdbModule, OtherFormatsNeedNoModule) {
  TempDir d;
  writeScene(d);
  const test::CliRun r = test::runCli(d, "voxelize tiny.json -o t.nrrd --quiet", kMissingModule);
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(d.work() / "t.nrrd"));
}

TEST(VdbModule, AForeignLibraryIsRefused) {
  TempDir d;
  writeScene(d);
  // A shared object that loads but is not the module: a text file that does
  // not, and libc, which has no entry point of ours.
  std::ofstream(d.work() / "fake.so") << "not an ELF file";
  for (const std::string& module : {(d.work() / "fake.so").string(), std::string("libc.so.6")}) {
    const test::CliRun r = test::runCli(d, "voxelize tiny.json -o t.vdb --quiet",
                                        "VOLSAMPLE_VDB_MODULE='" + module + "'");
    EXPECT_EQ(r.rc, 1) << module << ": " << r.err;
    EXPECT_NE(r.err.find("OpenVDB support not found"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(d.work() / "t.vdb"));
  }
}

TEST(VdbModule, FoundNextToTheProgramWithoutHelp) {
  TempDir d;
  writeScene(d);
  const test::CliRun w =
      test::runCli(d, "voxelize tiny.json -o t.vdb --quiet", "env -u VOLSAMPLE_VDB_MODULE");
  ASSERT_EQ(w.rc, 0) << w.err;
  const test::CliRun r = test::runCli(d, "info t.vdb", "env -u VOLSAMPLE_VDB_MODULE");
  EXPECT_EQ(r.rc, 0) << r.err;
}

TEST(VdbModule, TheCliDoesNotLinkOpenVdb) {
  const std::string out = test::cliLibraries();
  if (out.empty()) GTEST_SKIP() << "no ldd";
  EXPECT_EQ(out.find("libopenvdb"), std::string::npos) << out;
  EXPECT_EQ(out.find("libboost_iostreams"), std::string::npos) << out;
}

}  // namespace
}  // namespace vs
